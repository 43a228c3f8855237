"""The package re-exports its public names, lazily."""

from __future__ import annotations

import subprocess
import sys

import pytest

import logs


def test_every_public_name_resolves():
    for name in logs.__all__:
        assert getattr(logs, name) is not None, name
    assert logs.read_run.__module__ == "logs.run" and logs.atomic_write.__module__ == "logs.atomic"
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        logs.nope  # noqa: B018


def test_errors_import_stays_light():
    code = "import sys, logs.errors, logs.atomic; print('pandas' in sys.modules, 'mcap' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]

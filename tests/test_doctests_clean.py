"""Doctests clean up after themselves: the examples that write files leave the temporary folder empty."""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import tempfile
from pathlib import Path


PACKAGES = ("logs", "sim", "design", "bnanalysis")


def _modules():
    """The modules whose doctests touch the file system (``tempfile`` in an example), found by their source."""
    for pkg in PACKAGES:
        spec = importlib.util.find_spec(pkg)
        for path in sorted(Path(p) for root in spec.submodule_search_locations for p in Path(root).rglob("*.py")):
            text = path.read_text(encoding="utf-8")
            if ">>> " in text and "tempfile" in text and path.name != "__main__.py":
                rel = path.relative_to(Path(next(iter(spec.submodule_search_locations))).parent).with_suffix("")
                yield ".".join(rel.parts).removesuffix(".__init__")


def test_doctests_leave_no_temporary_files(tmp_path, monkeypatch):
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    ran = 0
    for name in _modules():
        mod = importlib.import_module(name)
        finder = doctest.DocTestFinder(exclude_empty=True)
        if not any(t.examples for t in finder.find(mod)):
            continue
        res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=False)
        assert res.failed == 0, name
        ran += res.attempted
    assert ran > 0 and {"logs.atomic", "logs.run"} <= set(_modules())
    assert sorted(p.name for p in scratch.iterdir()) == []

"""The exact shortcuts change no result for any search variant: flip+rewire moves, restarts, ILS, annealing."""

from __future__ import annotations

import numpy as np
import pytest

from design.config import DesignConfig, paper_schedule
from design.descent import run_descent


@pytest.mark.parametrize("method,move", [("descent", "flip+rewire"), ("restarts", "flip"), ("ils", "flip"),
                                         ("annealing", "flip+rewire"), ("restarts", "flip+rewire")])
def test_shortcuts_on_and_off_give_the_same_search(method, move):
    cfg = DesignConfig(schedule=paper_schedule((40, 80), (40, 80)), n_train=6, n_test=0, method=method, move=move,
                       patience=15, kick=2)
    a = run_descent(cfg, 5)
    b = run_descent(cfg.replace(shortcuts=False), 5)
    assert np.array_equal(a.history["current_error"], b.history["current_error"])
    assert np.array_equal(a.history["accepted"], b.history["accepted"])
    assert a.network == b.network and a.error == b.error
    assert a.steps_simulated <= b.steps_simulated
    if method in ("restarts", "ils"):  # a restart/kick happened: the current error rose (a descent never lets it)
        assert np.any(np.diff(a.history["current_error"]) > 0)

"""The phase-1 network of a run is the full run's network at the end of phase 1."""

from __future__ import annotations

import numpy as np
import pytest

from design.config import DesignConfig, paper_schedule
from design.descent import run_descent
from design.phase1 import phase1_network, phase1_table


def test_phase1_network_is_where_the_full_run_was_at_the_phase_change():
    cfg = DesignConfig(schedule=paper_schedule((60, 40), (60, 120)), n_train=6, n_test=5)
    full = run_descent(cfg, 7)
    net, err = phase1_network(cfg, 7)
    h = full.history
    assert err == h["current_error"][h["phase"] == 0][-1]
    # re-evaluated on the phase-2 task, it is where the full run started phase 2
    from design.objective import mean_error
    from design.pipeline import design_sets

    sets = design_sets(cfg)
    assert mean_error(net, sets[1].train, task=cfg.schedule[1].task) == pytest.approx(full.phase_start_errors[1], abs=1e-12)
    t = phase1_table(cfg, [7])
    assert t["objective"].iloc[0] == err and t["train_mean"].iloc[0] == pytest.approx(err, abs=1e-12)
    assert t["train_median"].iloc[0] <= 1 and np.isfinite(t[["test_mean", "photo_t1000_median"]].to_numpy()).all()

"""The landscape, reconstruction and views work on any task: the obstacles task's inputs are its 8 proximity bits."""

import numpy as np

from bnanalysis.attractors import synchronous_landscape
from bnanalysis.reconstruction import reconstruct
from bnanalysis.run_analysis import load_subject, recording_arrays
from design.config import task_config
from design.pipeline import design_run
from sim.coupling import ProxCoupling
from sim.recording import read_sensors


def test_obstacle_run_is_reconstructed_on_its_proximity_words(tmp_path):
    cfg = task_config("obstacles", iterations=40, steps=60, n_train=3, n_test=1, n_nodes=11)
    design_run(cfg, 2, tmp_path / "d")
    net, coupling, run = load_subject(tmp_path / "d" / "train.mcap")
    assert coupling == ProxCoupling()
    land = synchronous_landscape(net, coupling)
    assert tuple(land.inputs) == tuple(range(8)) and tuple(land.outputs) == (8, 9)
    assert len(land.words) == 256  # every 8-bit word can occur
    states, words, init = recording_arrays(run, coupling)
    rec = reconstruct(net, coupling, states, words, landscape=land, initial_state=init)
    sens = read_sensors(tmp_path / "d" / "train.mcap")
    bits = np.stack([sens[f"prox{i}"] for i in range(1, 9)], axis=1)
    assert rec.steps["word"].tolist() == ["".join(map(str, row)) for row in bits]
    assert (rec.steps["attractor"] >= 0).all()

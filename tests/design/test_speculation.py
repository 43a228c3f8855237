"""Several candidate flips in one pass (speculation) give exactly the one-by-one search."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from design.config import DesignConfig, Phase, paper_schedule
from design.descent import run_descent
from sim import Coupling, TaskConfig, WorldConfig, batch_of, make_trials, random_network
from sim import incremental as inc
from sim.kernel import kernel_network
from sim.network_io import load_network

DESIGNED = Path(__file__).parent / "data" / "designed_run001.json"


def _same_search(a, b):
    for f in a.history.dtype.names:
        assert np.array_equal(a.history[f], b.history[f], equal_nan=True), f
    assert a.network == b.network and a.error == b.error and a.phase_start_errors == b.phase_start_errors
    assert np.array_equal(a.train_errors, b.train_errors)
    assert a.steps_simulated == b.steps_simulated and a.steps_full == b.steps_full


@pytest.mark.parametrize("world", [WorldConfig(), WorldConfig(sensor_noise=0.1, actuator_noise=0.1)])
@pytest.mark.parametrize("n_trials", [5, 21, 30])
def test_resimulate_many_equals_each_candidate_alone(world, n_trials):
    c = Coupling()
    task = TaskConfig(steps=300, clap_range=(120, 180))
    net = random_network(20, 3, rng=n_trials).with_roles(inputs=c.input_nodes, outputs=c.output_nodes)
    batch = batch_of(make_trials(n_trials, task, 20, 7), task.steps, world)
    kn = kernel_network(net, c)
    kn = type(kn)(np.array(kn.regs), kn.k, np.array(kn.tables), kn.free)
    ref = inc.record_reference(kn, batch, c, world)
    masks, one, many = inc.table_masks(kn), inc.new_scratch(ref), inc.new_scratch_many(ref)
    G = inc.max_candidates(n_trials)
    rng = np.random.default_rng(n_trials)
    seen = {"rejected": 0, "unread": 0, "evaluated": 0}
    for _ in range(40):
        cands = np.array([(int(rng.choice(kn.free)), int(rng.integers(8))) for _ in range(G)])
        bounds = rng.uniform(0.2, 0.8, G) if rng.random() < 0.7 else None
        got = inc.resimulate_many(kn, batch, ref, cands, masks, many, bounds)
        for g, ((node, row), res) in enumerate(zip(cands, got)):
            kn.tables[node, row] ^= 1
            masks[node, row] ^= inc._FULL
            alone = inc.resimulate(kn, batch, c, world, ref, int(node), int(row), masks, one, None if bounds is None else bounds[g])
            kn.tables[node, row] ^= 1
            masks[node, row] ^= inc._FULL
            assert (res.affected, res.rejected, res.steps_simulated, res.first, res.last) == (
                alone.affected, alone.rejected, alone.steps_simulated, alone.first, alone.last)
            assert np.array_equal(res.sums, alone.sums)
            seen["rejected" if res.rejected else "unread" if res.affected == 0 else "evaluated"] += 1
        # commit one of them: the reference is then exactly that of the new network
        g = int(rng.integers(G))
        if not got[g].rejected:
            node, row = cands[g]
            kn.tables[node, row] ^= 1
            masks[node, row] ^= inc._FULL
            inc.commit_many(got[g], g, ref, many, batch)
            fresh = inc.record_reference(kn, batch, c, world)
            # exact for the nodes that reach an output (and the inputs); the others' stored states may lag (relevant_nodes)
            kept = inc.relevant_nodes(kn, c) | np.isin(np.arange(kn.n), c.input_nodes)
            assert np.array_equal(fresh.words[:, kept], ref.words[:, kept]) and np.array_equal(fresh.pose, ref.pose)
            assert np.array_equal(fresh.score, ref.score) and np.array_equal(fresh.sums, ref.sums)
    assert min(seen.values()) > 0, seen


def test_too_many_candidates_for_one_pass_is_refused():
    c, w = Coupling(), WorldConfig()
    task = TaskConfig(steps=20, clap_range=(5, 10))
    net = random_network(20, 3, rng=0)
    batch = batch_of(make_trials(30, task, 20, 0), 20, w)
    kn = kernel_network(net, c)
    ref = inc.record_reference(kn, batch, c, w)
    with pytest.raises(ValueError, match="One pass holds 1 to 2 candidates of 30 trials; got 3"):
        inc.resimulate_many(kn, batch, ref, np.array([(5, 0), (6, 1), (7, 2)]), inc.table_masks(kn), inc.new_scratch_many(ref))


@pytest.mark.parametrize("method", ["descent", "annealing"])
@pytest.mark.parametrize("seed", [3, 4])
def test_speculative_search_equals_the_sequential_one_short_runs(method, seed):
    cfg = DesignConfig(schedule=paper_schedule((150, 300), steps=(150, 300)), method=method, n_train=20)
    _same_search(run_descent(cfg, seed, speculate=True), run_descent(cfg, seed, speculate=False))


def test_speculation_is_not_used_where_moves_depend_on_the_search():
    cfg = DesignConfig(schedule=paper_schedule((40, 40), steps=(60, 80)), method="restarts", patience=10, n_train=10)
    _same_search(run_descent(cfg, 2, speculate=True), run_descent(cfg, 2, speculate=False))


@pytest.mark.slow
def test_speculative_search_equals_the_sequential_one_at_paper_length():
    net = load_network(DESIGNED)
    cfg = DesignConfig(schedule=(Phase(iterations=300, task=TaskConfig()),), n_train=30, n_test=0)
    a, b = run_descent(cfg, 11, network=net, speculate=True), run_descent(cfg, 11, network=net, speculate=False)
    _same_search(a, b)
    assert (a.history["status"] == 1).any() and (a.history["accepted"] == 1).any()

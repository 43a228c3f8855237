"""The partial re-simulation of composed tasks equals their full evaluation, bit for bit, and its commits keep the
stored trajectories exact (0/1 and real-valued scores, noise, an update scheme)."""

from __future__ import annotations

import numpy as np
import pytest

from sim import WorldConfig, random_network
from sim import incremental as inc
from sim._kernels.primitives import FULL
from sim.incremental.composed import resimulate_task
from sim.tasks import ClapLight, Obstacles, PhototaxisObstacles
from sim.update import UpdateScheme


def _case(task, seed, n=16, update=None):
    net = random_network(20, 3, rng=seed)
    kn = task.kernel_network(net)
    batch = task.batch(task.make_trials(n, net.n, seed), net.n, None if update is None else UpdateScheme.parse(update))
    return kn, batch


def _flip(kn, masks, node, row):
    kn.tables[node, row] ^= 1
    masks[node, row] ^= FULL


def _check_flips(task, kn, batch, seed, flips=40):
    stored = inc.record_stored(kn, batch, task.coupling, task.world, task=task)
    assert np.array_equal(stored.sums, task.evaluate(kn, batch).sums)
    masks, scratch = inc.table_masks(kn), inc.new_scratch(stored)
    rng = np.random.default_rng(seed)
    read = 0
    for _ in range(flips):
        node = int(rng.choice(kn.free))
        row = int(rng.integers(1 << int(kn.k[node])))
        _flip(kn, masks, node, row)
        full = task.evaluate(kn, batch)
        res = resimulate_task(task, kn, batch, stored, node, row, masks, scratch)
        assert res.sums.dtype == full.sums.dtype and np.array_equal(res.sums, full.sums)
        read += res.affected != 0
        if rng.random() < 0.4:  # accept: the stored trajectories must be those of the new network
            inc.commit(res, stored, scratch, batch)
            fresh = inc.record_stored(kn, batch, task.coupling, task.world, task=task)
            kept = inc.relevant_nodes(kn, task.coupling) | np.isin(np.arange(kn.n), task.coupling.input_nodes)
            assert np.array_equal(fresh.words[:, kept], stored.words[:, kept]) and np.array_equal(fresh.pose, stored.pose)
            assert np.array_equal(fresh.steps, stored.steps) and np.array_equal(fresh.sums, stored.sums)
            assert np.array_equal(fresh.zcum, stored.zcum)
            assert fresh.readw is None or np.array_equal(fresh.readw[:, kept], stored.readw[:, kept])
        else:
            _flip(kn, masks, node, row)
    assert read > 0
    return stored, masks, scratch


def test_binary_scores_equal_the_full_evaluation_and_the_bound_holds():
    task = PhototaxisObstacles().with_trials(PhototaxisObstacles().trials.replace(steps=300))
    kn, batch = _case(task, 1)
    stored, masks, scratch = _check_flips(task, kn, batch, 1)
    assert stored.steps.dtype == np.bool_
    rng = np.random.default_rng(2)
    rejected = 0
    for _ in range(60):
        node, row = int(rng.choice(kn.free)), int(rng.integers(8))
        _flip(kn, masks, node, row)
        true = task.evaluate(kn, batch).mean_error
        bound = true + rng.normal(0, 0.02)
        res = resimulate_task(task, kn, batch, stored, node, row, masks, scratch, bound, keep=False)
        if res.rejected:
            rejected += 1
            assert true > bound
        elif res.affected:
            assert np.array_equal(res.sums, task.evaluate(kn, batch).sums)
        _flip(kn, masks, node, row)
    assert rejected > 0


def test_real_valued_scores_are_summed_in_the_kernels_order():
    task = Obstacles().with_trials(Obstacles().trials.replace(steps=250))
    assert task.score_dtype == "<f8"
    kn, batch = _case(task, 10, n=12)
    first = inc.record_stored(kn, batch, task.coupling, task.world, task=task).steps
    assert first.dtype == np.float64 and np.mean((first > 0) & (first < 1)) > 0.1  # (scores between 0 and 1, near obstacles)
    _check_flips(task, kn, batch, 10)


def test_the_paper_task_through_its_parts_equals_its_own_pass_with_noise_and_an_update_scheme():
    """The pass built from clap-light's parts gives what the paper's SIMD pass and the full evaluation give, with
    sensor and actuator noise, under an update scheme whose reads are recorded per step."""
    task = ClapLight(world=WorldConfig(sensor_noise=0.1, actuator_noise=0.1)).with_trials(
        ClapLight().trials.replace(steps=200, clap_range=(80, 120)))
    kn, batch = _case(task, 5, n=10, update="random-order")
    stored = inc.record_stored(kn, batch, task.coupling, task.world, task=task)
    paper = inc.record_stored(kn, batch, task.coupling, task.world)
    assert stored.readw is not None and np.array_equal(stored.words, paper.words) and np.array_equal(stored.pose, paper.pose)
    _check_flips(task, kn, batch, 5, flips=25)
    paper = inc.record_stored(kn, batch, task.coupling, task.world)  # (of the network the flips above left)
    ours = inc.record_stored(kn, batch, task.coupling, task.world, task=task)
    masks, scratch, mine = inc.table_masks(kn), inc.new_scratch(paper), inc.new_scratch(ours)
    rng = np.random.default_rng(6)
    for _ in range(20):
        node, row = int(rng.choice(kn.free)), int(rng.integers(8))
        _flip(kn, masks, node, row)
        a = inc.resimulate(kn, batch, task.coupling, task.world, paper, node, row, masks, scratch)
        b = resimulate_task(task, kn, batch, ours, node, row, masks, mine)
        assert np.array_equal(a.sums, b.sums) and a.affected == b.affected and (a.first, a.last) == (b.first, b.last)
        _flip(kn, masks, node, row)


def test_a_design_run_of_a_composed_task_is_the_same_search_with_every_shortcut():
    from design.config import task_config
    from design.descent import run_descent

    config = task_config("phototaxis-obstacles", iterations=300, steps=200)
    fast, slow = run_descent(config, seed=4), run_descent(config.replace(shortcuts=False), seed=4)
    for field in ("node", "row", "accepted", "current_error"):
        assert np.array_equal(fast.history[field], slow.history[field])
    assert fast.error == slow.error and np.array_equal(fast.train_errors, slow.train_errors)


def test_the_simulator_of_a_composed_task_has_no_speculation_and_refuses_a_bound_it_cannot_keep():
    task = PhototaxisObstacles().with_trials(PhototaxisObstacles().trials.replace(steps=50))
    kn, batch = _case(task, 7, n=4)
    sim = inc.IncrementalSimulator(kn, batch, task.coupling, task.world, task=task)
    assert sim.width == 0 and np.array_equal(sim.trial_errors, task.evaluate(kn, batch).errors)
    with pytest.raises(ValueError, match="propose_many needs a synchronous batch without update draws and the paper's"):
        sim.propose_many([(int(kn.free[0]), 0)])
    stored = inc.record_stored(kn, batch, task.coupling, task.world, task=task)
    unbounded = type("Unbounded", (PhototaxisObstacles,), {"SCORES_AT_MOST_ONE": False})()
    with pytest.raises(ValueError, match="has scores above 1 .* no bound applies"):
        resimulate_task(unbounded, kn, batch, stored, int(kn.free[0]), 0, inc.table_masks(kn), inc.new_scratch(stored), 0.5)

"""Incremental re-simulation equals full simulation, and commits keep the stored trajectories exact."""

from __future__ import annotations

import numpy as np
import pytest

from sim import Coupling, TaskConfig, WorldConfig, batch_of, make_trials, random_network
from sim import incremental as inc
from sim.kernel import evaluate, kernel_network
from logs.errors import ParameterError


def _setup(seed, world, task, n_trials=30, k=3, update=None):
    c = Coupling()
    net = random_network(20, k, rng=seed).with_roles(inputs=c.input_nodes, outputs=c.output_nodes)
    batch = batch_of(make_trials(n_trials, task, 20, seed + 100), task.steps, world, update=update)
    kn = kernel_network(net, c)
    kn = type(kn)(np.array(kn.regs), kn.k, np.array(kn.tables), kn.free)
    return c, batch, kn


CASES = [
    (5, WorldConfig(), TaskConfig(steps=400, clap_range=(200, 260)), 3),
    (6, WorldConfig(sensor_noise=0.1, actuator_noise=0.1), TaskConfig(steps=300, n_claps=2, clap_range=(50, 80)), 3),
    (7, WorldConfig(), TaskConfig(steps=200, n_claps=0, start_state="random"), 2),
    (8, WorldConfig(), TaskConfig(steps=150, clap_range=(70, 90)), 4),
    (10, WorldConfig(), TaskConfig(steps=300, clap_range=(150, 200)), 3, "noisy:0.01"),  # synchronous with update flips
    (11, WorldConfig(actuator_noise=0.1), TaskConfig(steps=200, clap_range=(80, 120)), 2, "noisy:0.05"),
    (12, WorldConfig(), TaskConfig(steps=200, clap_range=(80, 120)), 3, "random-order"),  # reads recorded per step
    (13, WorldConfig(sensor_noise=0.05), TaskConfig(steps=150, clap_range=(60, 90)), 3, "random-node+flip:0.02"),
    (14, WorldConfig(), TaskConfig(steps=150, n_claps=2, clap_range=(40, 70)), 2, "count:5"),
]


@pytest.mark.parametrize("seed,world,task,k,update", [case + (None,) * (5 - len(case)) for case in CASES])
def test_resimulation_equals_full_evaluation(seed, world, task, k, update):
    from sim.update import UpdateScheme

    c, batch, kn = _setup(seed, world, task, k=k, update=None if update is None else UpdateScheme.parse(update))
    assert (ref_flips := inc.flip_words(batch, kn.n)) is None or ref_flips.any()
    ref = inc.record_reference(kn, batch, c, world)
    assert np.array_equal(ref.sums, evaluate(kn, batch, c, world).sums)
    masks, scratch = inc.table_masks(kn), inc.new_scratch(ref)
    rng = np.random.default_rng(seed)
    unread = 0
    for _ in range(120):
        node, row = int(rng.choice(kn.free)), int(rng.integers(1 << k))
        kn.tables[node, row] ^= 1
        masks[node, row] ^= inc._FULL
        full = evaluate(kn, batch, c, world)
        res = inc.resimulate(kn, batch, c, world, ref, node, row, masks, scratch)
        assert np.array_equal(full.sums, res.sums)
        unread += res.affected == 0
        if rng.random() < 0.5:  # accept: the stored trajectories must be those of the new network
            inc.commit(res, ref, scratch, batch)
            fresh = inc.record_reference(kn, batch, c, world)
            # exact for the nodes that reach an output (and the inputs); the others' stored states may lag (relevant_nodes)
            kept = inc.relevant_nodes(kn, c) | np.isin(np.arange(kn.n), c.input_nodes)
            assert np.array_equal(fresh.words[:, kept], ref.words[:, kept]) and np.array_equal(fresh.pose, ref.pose)
            assert np.array_equal(fresh.score, ref.score) and np.array_equal(fresh.sums, ref.sums)
            assert np.array_equal(fresh.zcum, ref.zcum)  # (recomputed from the first changed step only: the same sums)
            assert (fresh.readw is None) == (update is None or "random" not in update and "count" not in update)
            assert fresh.readw is None or np.array_equal(fresh.readw[:, kept], ref.readw[:, kept])  # the per-step reads merged too
        else:
            kn.tables[node, row] ^= 1
            masks[node, row] ^= inc._FULL
    assert unread < 120


def test_bound_never_rejects_a_candidate_within_it():
    c, batch, kn = _setup(9, WorldConfig(), TaskConfig(steps=300, clap_range=(150, 200)))
    ref = inc.record_reference(kn, batch, c, WorldConfig())
    masks, scratch = inc.table_masks(kn), inc.new_scratch(ref)
    rng = np.random.default_rng(1)
    rejected = 0
    for _ in range(150):
        node, row = int(rng.choice(kn.free)), int(rng.integers(8))
        kn.tables[node, row] ^= 1
        masks[node, row] ^= inc._FULL
        true = evaluate(kn, batch, c, WorldConfig()).mean_error
        bound = float(np.mean(evaluate(kn, batch, c, WorldConfig()).errors)) + rng.normal(0, 0.02)
        res = inc.resimulate(kn, batch, c, WorldConfig(), ref, node, row, masks, scratch, bound)
        if res.rejected:
            rejected += 1
            assert true > bound
        kn.tables[node, row] ^= 1
        masks[node, row] ^= inc._FULL
    assert rejected > 0


def test_more_than_64_trials_is_refused():
    c, batch, kn = _setup(1, WorldConfig(), TaskConfig(steps=20, clap_range=(5, 10)), n_trials=65)
    with pytest.raises(ParameterError, match="at most 64 trials; got 65"):
        inc.record_reference(kn, batch, c, WorldConfig())


def test_speculation_needs_the_deterministic_update():
    from sim.update import UpdateScheme

    task = TaskConfig(steps=30, clap_range=(10, 15))
    for scheme in ("noisy:0.1", "random-order"):
        c, batch, kn = _setup(2, WorldConfig(), task, update=UpdateScheme.parse(scheme))
        assert inc.supports(batch)
        ref = inc.record_reference(kn, batch, c, WorldConfig())
        with pytest.raises(ParameterError, match="has update draws"):
            inc.resimulate_many(kn, batch, ref, np.array([[int(kn.free[0]), 0]]), inc.table_masks(kn), inc.new_scratch_many(ref))

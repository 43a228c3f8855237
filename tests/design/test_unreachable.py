"""Nodes with no path to an output (sim.incremental.relevant_nodes): found exactly on a hand-built wiring, and
the evaluator's shortcut for their flips (design.evaluator.UNREACHABLE) gives the errors of full evaluation."""

from __future__ import annotations

import numpy as np
import pytest

from design.evaluator import EVALUATED, REJECTED_EARLY, UNREACHABLE, FlipEvaluator
from sim import Coupling, TaskConfig, WorldConfig, batch_of, make_trials, random_network
from sim import incremental as inc
from sim.kernel import evaluate, kernel_network
from sim.network import BooleanNetwork
from sim.update import UpdateScheme


def _hand_built() -> BooleanNetwork:
    """12 nodes with the default coupling (0 sound, 1-4 light, 5-6 wheels): 7, 8, 9 reach the wheels; 10 and
    11 regulate only each other and the inputs (whose regulators the sensors override) and node 0 reads them."""
    regs = [
        [10, 11, 1],  # 0: input (its regulators do not count)
        [0, 2, 3], [1, 3, 4], [2, 4, 0], [3, 0, 1],  # 1-4: inputs
        [7, 1, 0], [8, 5, 2],  # 5, 6: the wheels
        [9, 3, 7],  # 7 -> 5
        [4, 8, 6],  # 8 -> 6
        [0, 1, 2],  # 9 -> 7
        [11, 5, 6],  # 10: reads the wheels, regulates only 11 and the input 0
        [10, 7, 8],  # 11
    ]
    rng = np.random.default_rng(3)
    tables = [rng.integers(0, 2, 8).tolist() for _ in regs]
    c = Coupling()
    return BooleanNetwork(regs, tables, inputs=c.input_nodes, outputs=c.output_nodes)


def test_relevant_nodes_of_a_hand_built_wiring():
    c = Coupling()
    reach = inc.relevant_nodes(kernel_network(_hand_built(), c), c)
    # the wheels and 7, 8, 9, and the inputs that regulate them; not 10, 11
    assert np.flatnonzero(reach).tolist() == [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]


def test_relevant_nodes_of_every_node_when_all_reach_the_outputs():
    c = Coupling()
    net = _hand_built()
    regs = [list(r) for r in net.regulators]
    regs[6] = [8, 11, 2]  # now 11 (and through it 10) regulates a wheel
    net = BooleanNetwork(regs, net.tables, inputs=c.input_nodes, outputs=c.output_nodes)
    assert inc.relevant_nodes(kernel_network(net, c), c).all()


@pytest.mark.parametrize("update", [None, "noisy:0.02", "random-order"])
def test_unreachable_flips_are_exact_and_the_reference_stays_exact(update):
    """Flips of nodes that reach no output are decided without simulation (status UNREACHABLE) and leave the
    error as the full evaluation gives it; after accepting them, re-simulated candidates are still exact."""
    c, w = Coupling(), WorldConfig()
    task = TaskConfig(steps=150, clap_range=(60, 90))
    net = _hand_built()
    batch = batch_of(make_trials(12, task, net.n, 5), task.steps, w, update=None if update is None else UpdateScheme.parse(update))
    ev = FlipEvaluator(kernel_network(net, c), c, w)
    ev.set_batch(batch)
    full = FlipEvaluator(kernel_network(net, c), c, w, shortcuts=False)
    full.set_batch(batch)
    rng = np.random.default_rng(1)
    seen = {UNREACHABLE: 0, EVALUATED: 0}
    for _ in range(60):
        node, row = int(rng.choice(ev.kn.free)), int(rng.integers(8))
        status, err = ev.propose_flip(node, row, np.inf)
        _, expect = full.propose_flip(node, row, np.inf)
        assert status != REJECTED_EARLY
        assert (status == UNREACHABLE) == (node in (10, 11))
        assert err == expect  # bit for bit
        seen[status] = seen.get(status, 0) + 1
        if rng.random() < 0.6:
            ev.accept()
            full.accept()
        else:
            ev.reject()
            full.reject()
        assert np.array_equal(ev.kn.tables, full.kn.tables)
        assert ev.error == evaluate(ev.kn, batch, c, w).mean_error
    assert seen[UNREACHABLE] > 5 and seen[EVALUATED] > 5


def test_random_wirings_often_leave_free_nodes_unreachable():
    """In the paper's random wiring (N = 20, K = 3, 5 clamped inputs) some free nodes often reach no wheel."""
    c = Coupling()
    counts = []
    for seed in range(20):
        net = random_network(20, 3, rng=seed).with_roles(inputs=c.input_nodes, outputs=c.output_nodes)
        reach = inc.relevant_nodes(kernel_network(net, c), c)
        assert reach[list(c.output_nodes)].all()
        counts.append(int((~reach[7:]).sum()))
    assert max(counts) > 0

"""sim._kernels.primitives: the SIMD lane loops do exactly the scalar physics, lane by lane; the kernels built on them
equal the reference on lane counts around the vector width."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from sim._kernels import primitives as pr
from sim import world as W
from sim.coupling import Coupling
from sim.kernel import simulate
from sim.network import random_network
from sim.reference import run_reference
from sim.task_config import TaskConfig
from sim.trials import TrialSpec, batch_of, make_trials
from sim.world import WorldConfig


@numba.njit
def _sectors(xs, ys, cs, sn, m, P, out):
    pr.lane_sectors(xs, ys, cs, sn, m, P, out)


@numba.njit
def _moves(xs, ys, ths, cs, sn, wl, wr, m, P, par, sc):
    pr.lane_moves(xs, ys, ths, cs, sn, wl, wr, m, P, par, sc)


@numba.njit
def _updates(words, regs, kdeg, masks, free):
    """(update into a new array, update3 in place on pack3's rows) of the same words, and all_k3."""
    new = np.zeros(words.size, dtype=np.uint64)
    pr.update(words, new, regs, kdeg, masks, free, np.zeros(masks.shape[1], dtype=np.uint64))
    k3 = pr.all_k3(kdeg, free)
    b = words.copy()
    if k3:
        pr.update3(b, pr.pack3(regs, masks, free), np.zeros(free.size, dtype=np.uint64))
    return new, b, k3


@numba.njit
def _words(secs, m, cv, out):
    pr.light_words(secs, m, cv, out)


@numba.njit
def _events(tr, sel, c0, m, T, out):
    pr.event_words(tr, sel, c0, m, T, out)


@numba.njit
def _bits(word, m, out):
    pr.lane_wheels(word, ~word, m, out, np.zeros(64, dtype=np.uint8))  # (the bits of the first word)
    return pr.lane_word(out, m), pr.popcount(word)


def _poses(rng, n):
    th = rng.uniform(-math.pi, math.pi, 64)
    xs, ys = rng.uniform(0.0, 1.0, 64), rng.uniform(0.0, 1.0, 64)
    # edge cases: the light exactly ahead, behind, on a sector border, at the robot's position
    xs[:4], ys[:4], th[:4] = [0.5, 0.5, 0.5, 1.0], [0.5, 0.5, 1.0, 1.0], [math.pi / 4, -3 * math.pi / 4, math.pi / 8, 0.0]
    return xs, ys, th, np.cos(th), np.sin(th)


@pytest.mark.parametrize("m", [1, 15, 16, 17, 30, 33, 64])
def test_lane_sectors_and_light_words_equal_the_scalar_sensor(m):
    rng = np.random.default_rng(m)
    P = pr.physics(WorldConfig(light_x=float(rng.uniform()), light_y=1.0))
    xs, ys, th, cs, sn = _poses(rng, m)
    secs = np.ones(64, dtype=np.int64)
    _sectors(xs, ys, cs, sn, m, P, secs)
    assert [int(v) for v in secs[:m]] == [W.sector_cs(xs[j], ys[j], cs[j], sn[j], P.light_x, P.light_y) for j in range(m)]
    for code in ("gray", "johnson"):
        table = Coupling(light_code=code).code_table
        out = np.zeros(4, dtype=np.uint64)
        _words(secs, m, pr.code_values(table), out)
        expect = [sum(int(table[secs[j], b]) << j for j in range(m)) for b in range(4)]
        assert [int(w) for w in out] == expect


@pytest.mark.parametrize("m", [1, 17, 30, 64])
@pytest.mark.parametrize("world", [WorldConfig(), WorldConfig(speed=0.05, wheel_base=0.04, body_radius=0.05)])
def test_lane_moves_equal_the_scalar_drive_and_score(m, world):
    rng = np.random.default_rng(m)
    P = pr.physics(world)
    xs, ys, th, cs, sn = _poses(rng, m)
    xs[4:8] = [0.0, 1.0, world.lo, world.hi]  # at and beyond the walls
    lw, rw = rng.integers(0, 2, 64).astype(np.uint8), rng.integers(0, 2, 64).astype(np.uint8)
    wl, wr = (np.uint64(sum(int(b) << j for j, b in enumerate(bits))) for bits in (lw, rw))
    par = rng.integers(0, 2, 64).astype(np.uint8)
    got = [a.copy() for a in (xs, ys, th, cs, sn)]
    sc = np.zeros(64, dtype=np.bool_)
    _moves(*got, wl, wr, m, P, par, sc)
    for j in range(m):
        vl, vr = world.speed * lw[j], world.speed * rw[j]
        pc = W.pivot_constants(vl, vr, world.dt, world.wheel_base) if vl != vr else (0.0, 0.0, 1.0, 0.0, 1.0, 0.0)
        new = W.move_cs(xs[j], ys[j], th[j], cs[j], sn[j], vl, vr, world.dt, *pc, world.lo, world.hi)
        assert tuple(a[j] for a in got) == new
        before, after = W.distance2(xs[j], ys[j], 1.0, 1.0), W.distance2(new[0], new[1], 1.0, 1.0)
        assert sc[j] == ((after > before) if par[j] else (after < before))


@pytest.mark.parametrize("k", [3, 2, "mixed"])
@pytest.mark.parametrize("lane_masks", [False, True])
def test_update3_equals_the_general_update(k, lane_masks):
    """The in-degree-3 rows (pack3/update3) give the general update's words bit for bit, also for truth tables
    that differ from lane to lane (the incremental re-simulation's candidate masks); all_k3 says when they apply."""
    rng = np.random.default_rng(7 if k == "mixed" else k)
    N, inputs = 20, 7
    kdeg = np.full(N, 3 if k == "mixed" else k, dtype=np.int64)
    if k == "mixed":
        kdeg[[9, 14]] = [2, 1]
    regs = np.zeros((N, 3), dtype=np.int64)
    for i in range(N):
        regs[i, : kdeg[i]] = rng.choice(np.delete(np.arange(N), i), kdeg[i], replace=False)
    free = np.arange(inputs, N, dtype=np.int64)
    if lane_masks:
        masks = rng.integers(0, 2**63, (N, 8)).astype(np.uint64) * np.uint64(2) + rng.integers(0, 2, (N, 8)).astype(np.uint64)
    else:
        masks = np.where(rng.integers(0, 2, (N, 8)) == 1, pr.FULL, np.uint64(0)).astype(np.uint64)
    for _ in range(20):
        words = rng.integers(0, 2**63, N).astype(np.uint64) * np.uint64(2) + rng.integers(0, 2, N).astype(np.uint64)
        general, rows, k3 = _updates(words, regs, kdeg, masks, free)
        assert bool(k3) == (k == 3)
        if k3:
            assert [int(w) for w in rows] == [int(w) for w in general]
        assert [int(w) for w in general[:inputs]] == [int(w) for w in words[:inputs]]  # inputs kept


def test_lane_wheels_word_and_popcount_round_trip():
    rng = np.random.default_rng(0)
    for m in (1, 16, 30, 64):
        for _ in range(20):
            word = np.uint64(int(rng.integers(0, 2**63)) * 2 + int(rng.integers(0, 2)))
            out = np.zeros(64, dtype=np.uint8)
            back, count = _bits(word, m, out)
            mask = (1 << m) - 1
            assert int(back) == int(word) & mask and count == bin(int(word)).count("1")
            assert [int(b) for b in out[:m]] == [(int(word) >> j) & 1 for j in range(m)]


@pytest.mark.parametrize("n_trials,steps", [(1, 1), (5, 2), (30, 40), (70, 40)])
def test_event_words_hold_every_step_at_which_a_trial_changes(n_trials, steps):
    """Every (step, lane) at which the per-trial event code does something, found by running it for every lane at
    every step, is in the words -- and the words hold exactly step 1, the perturbation, clap and after-clap steps."""
    task = TaskConfig(steps=steps, n_claps=3 if steps > 10 else 1, clap_range=(1, 5) if steps > 10 else (1, steps))
    specs = list(make_trials(n_trials, task, 7, n_trials))
    specs[0] = TrialSpec(x=0.5, y=0.5, heading=0.0, state0=(0,) * 7, claps=(1, steps) if steps > 1 else (1,), perturb_step=steps)
    batch = batch_of(specs, steps, WorldConfig())
    tr = pr.trial_arrays(batch)
    sel = np.arange(n_trials, dtype=np.int64)[::-1].copy()  # a selection that is not the identity
    for c0 in range(0, n_trials, 64):
        m = min(64, n_trials - c0)
        out = np.full(steps + 2, 12345, dtype=np.uint64)  # (overwritten, step 0 and T + 1 included)
        _events(tr, sel, c0, m, steps, out)
        assert int(out[0]) == 0 and int(out[steps + 1]) == 0
        assert int(out[1]) == (1 << m) - 1
        for j in range(m):
            g = sel[c0 + j]
            expect = {1} | ({int(batch.perturb_step[g])} - {0}) | {int(c) for c in batch.claps[g, : batch.n_claps[g]]}
            expect |= {int(c) + 1 for c in batch.claps[g, : batch.n_claps[g]] if c < steps}
            marked = {t for t in range(steps + 2) if (int(out[t]) >> j) & 1}
            assert marked == expect
            ph = 0
            for t in range(1, steps + 1):  # the event code at every step: it acts only at marked steps
                p, clap = _advance_phase(ph, batch, g, t)
                if p != ph or clap or batch.perturb_step[g] == t:
                    assert t in marked, (j, t)
                ph = p


def _advance_phase(ph, batch, g, t):
    """:func:`sim._kernels.primitives.advance_phase` in Python (its compiled form is inlined in the kernels)."""
    while ph < batch.n_claps[g] and batch.claps[g, ph] < t:
        ph += 1
    return ph, bool(ph < batch.n_claps[g] and batch.claps[g, ph] == t)


@pytest.mark.parametrize("n_trials", [1, 15, 16, 17, 31, 33, 48])
@pytest.mark.parametrize("world", [WorldConfig(), WorldConfig(sensor_noise=0.2, actuator_noise=0.1)])
def test_kernel_equals_reference_around_the_vector_width(n_trials, world):
    task = TaskConfig(steps=60, n_claps=2, clap_range=(1, 8), start_state="random")
    net = random_network(20, 3, rng=n_trials)
    specs = make_trials(n_trials, task, 20, n_trials + 1)
    assert run_reference(net, specs, world=world, task=task).equals(simulate(net, specs, world=world, task=task))


def test_the_pivot_table_is_checked_to_be_its_own_mirror(monkeypatch):
    """lane_moves serves both pivots with row 0 and a sign: the table refuses rows that are not exact mirrors."""
    world = WorldConfig()
    pv = pr.pivot_table(world)
    assert np.array_equal(pv[1], pv[0] * np.array([-1.0, 1.0, 1.0, -1.0, 1.0, -1.0]))
    real = W.pivot_constants
    monkeypatch.setattr(pr._world, "pivot_constants", lambda vl, vr, dt, L: tuple(  # (the second row's chord one ulp off)
        float(np.nextafter(v, 1.0)) if vl > vr and i == 1 else v for i, v in enumerate(real(vl, vr, dt, L))))
    with pytest.raises(RuntimeError, match="not each other's mirror"):
        pr.pivot_table(world)


def test_lane_moves_keep_a_heading_of_minus_zero_bit_for_bit():
    """A lane that goes straight or stands still keeps its heading's bits (a pivot's formula with angle 0 is not used
    for the heading)."""
    P = pr.physics(WorldConfig())
    xs, ys = np.full(64, 0.5), np.full(64, 0.4)
    th, cs, sn = np.full(64, -0.0), np.ones(64), np.zeros(64)
    sc = np.zeros(64, dtype=np.bool_)
    _moves(xs, ys, th, cs, sn, np.uint64(0b0101), np.uint64(0b0011), 4, P, np.zeros(64, dtype=np.uint8), sc)
    assert np.signbit(th[0]) and np.signbit(th[3])  # straight (both wheels) and stopped (neither): -0.0 kept
    assert th[1] > 0 and th[2] < 0  # the pivots turn it

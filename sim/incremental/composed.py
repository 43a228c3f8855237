"""Exact partial re-simulation of any composed task: the pass of :mod:`sim.incremental.resimulate`, built from a task's parts.

A composed task's robot (:mod:`sim.tasks.parts`) holds nothing beyond its pose and its network's state: its parts are
functions of the pose, the step, the trial's draws and the task's elements.  So the argument of
:mod:`sim.incremental` holds for every such task -- a trial that reads a flipped entry is re-simulated from the block
of its first read until its pose and relevant state are again the stored ones at a block's first step -- and
:func:`resimulate_task` runs it with the task's own parts, compiled into the pass as they are into the batch kernel
(:func:`sim._kernels.composed.compose`).  Lane by lane: the parts are called for the active lanes alone (the
paper's ``clap-light`` keeps its own SIMD pass, :func:`sim.incremental.resimulate.resimulate`).

What differs from the paper's pass is the score: a task's step scores may be real numbers, whose sums depend on their
order.  The stored trajectories keep each step's score (:attr:`sim.incremental.stored.StoredTrajectories.steps`),
the pass keeps those of the steps it simulates, and the phase sums of every trial that read the entry are summed
again step by step in the kernel's order, so they are the kernel's to the bit (tests compare them with the task's
full evaluation).  Early rejection uses the lower bound of the kernel's, the weighted ``1 - s`` of every step known
so far, where the task's scores are at most 1 (:attr:`sim.tasks.Task.SCORES_AT_MOST_ONE`).
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import textwrap
from pathlib import Path

import numpy as np

from logs.errors import ParameterError
from sim._kernels import primitives as pr
from sim._kernels.composed import LANE_PARTS, compose, drive_any
from sim._kernels.primitives import FULL
from sim._kernels.update_kernel import scheme_update
from sim.incremental import lanes as _lanes
from sim.incremental import stored as _stored
from sim.incremental.lanes import BLOCK, checkpoint, join_poses, lowest_lane, next_read
from sim.incremental.resimulate import Resimulation, _Scratch
from sim.incremental.stored import StoredTrajectories, read_schedule, stored_arrays
from sim.kernel import BOUND_MARGIN, KernelNetwork, entry_point, interruptible
from sim.trials import TrialBatch

__all__ = ["resimulate_task"]

sense = actuate = constrain = score = noise = None  # the task's parts: set in each composition's own module (_pass)
sense_lane = move_lane = None  # one lane's parts (sim._kernels.composed.LANE_PARTS): compiled in the same module


def resim(node, row, net, is_input, A, E, tr, P, FW, D, tabs, St, S, use_bound, bound_total, keep, V, noisy, kinds):  # pragma: no cover - compiled (a template: see sim._kernels.composed.compose)
    # the pass of sim.incremental.resimulate._resim, lane by lane through the task's parts (sense, noise, actuate,
    # constrain, score), each step's scores kept in S.steps and the affected trials' phase sums summed again at the end
    regs, kdeg, masks, free = net
    n = St.sums.shape[0]
    T = St.words.shape[0] - 1
    N = kdeg.size
    M = A.inputs.size
    O = A.outputs.size
    one = np.uint64(1)
    valid = FULL if n == 64 else (one << np.uint64(n)) - one
    # 1. the lanes reading (node, row) at each step and in each block
    reads = np.zeros(T + 1, dtype=np.uint64)
    breads = np.zeros((T - 1) // BLOCK + 1, dtype=np.uint64)
    frontier = np.full(n, T, dtype=np.int64)
    affected, first_read, last_read = read_schedule(St, regs, is_input, node, row, kdeg[node], valid, D is None, reads, breads,
                                                    frontier)
    sums = St.sums.copy()
    if affected == 0:
        return sums, affected, False, 0, 0, 0
    first = checkpoint(first_read, T)
    lb = 0.0  # the lower bound of the candidate's error sum: the stored 1 - s up to each lane's frontier, + lz
    for j in range(n):
        lb += St.zcum[frontier[j], j]
    if use_bound and lb > bound_total:
        return sums, affected, True, 0, first, 0
    # 2. lock-step re-simulation of the active lanes
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
    buf = np.zeros(masks.shape[1], dtype=np.uint64)
    upd = St.relevant  # (only the nodes that reach an output are updated, as in sim.incremental.resimulate)
    k3 = pr.all_k3(kdeg, free)
    pv = pr.pack3v(regs, masks, upd, N) if k3 and upd.size > 0 else np.zeros((0, 8), dtype=np.uint64)
    vec = pv.shape[0] > 0
    pk = pr.pack3(regs, masks, upd) if k3 and not vec else np.zeros((0, 12), dtype=np.uint64)
    nf = np.zeros(free.size, dtype=np.uint64)
    pm = np.zeros(N, dtype=np.uint64)
    mt = np.zeros(masks.shape[1], dtype=np.uint64)
    sel = np.arange(n)
    xs = np.zeros(64)
    ys = np.zeros(64)
    ths = np.zeros(64)
    cs = np.zeros(64)
    sn = np.zeros(64)
    ph = np.zeros(64, dtype=np.int64)
    cf = np.zeros(64)
    reading = np.zeros(64)
    lbits = np.zeros((64, max(M, 1)), dtype=np.uint8)
    vals = np.zeros((64, max(V, 8)))
    outs = np.zeros(max(O, 2), dtype=np.uint8)
    sc = np.zeros(1, dtype=kinds[0].dtype)
    for j in range(n):
        ph[j] = St.phase[first, j]
        cf[j] = tr.coef[j, ph[j]]
    lz = 0.0
    simulated = 0
    last_active = 0
    active = np.uint64(0)
    for t in range(first, T + 1):
        pcw = St.pchange[t]
        while pcw:
            j, bit = lowest_lane(pcw)
            pcw ^= bit
            ph[j] = St.phase[t, j]
            cf[j] = tr.coef[j, ph[j]]
        pt = St.perturbed[t] & active
        while pt:
            j, bit = lowest_lane(pt)
            pt ^= bit
            ths[j] = pr.turn(ths[j], tr.perturb_angle[j])
            cs[j], sn[j] = pr.heading(ths[j])
        if (t - 1) % BLOCK == 0:  # a block's first step: merges, then joins
            q = (t - 1) // BLOCK
            if active != 0:
                diff = np.uint64(0)
                for fi in range(St.relevant.size):
                    i = St.relevant[fi]
                    diff |= words[i] ^ St.words[t - 1, i]
                cand = active & ~diff & ~breads[q]
                while cand:
                    j, bit = lowest_lane(cand)
                    cand ^= bit
                    if (xs[j] == St.pose[q, 0, j] and ys[j] == St.pose[q, 1, j] and ths[j] == St.pose[q, 2, j]
                            and cs[j] == St.pose[q, 3, j] and sn[j] == St.pose[q, 4, j]):
                        active &= ~bit
                        back = checkpoint(next_read(reads, j, t, T), T)
                        lb += St.zcum[back - 1, j] - St.zcum[t - 1, j]
            join = breads[q] & ~active
            if join != 0:
                for i in range(N):
                    words[i] = (words[i] & ~join) | (St.words[t - 1, i] & join)
                join_poses(St.pose, q, join, sel, xs, ys, ths, cs, sn)
                active |= join
            if keep:
                a = active
                while a:
                    j, bit = lowest_lane(a)
                    a ^= bit
                    S.pose[q, 0, j] = xs[j]
                    S.pose[q, 1, j] = ys[j]
                    S.pose[q, 2, j] = ths[j]
                    S.pose[q, 3, j] = cs[j]
                    S.pose[q, 4, j] = sn[j]
        S.active[t] = active  # (every step the pass visits: the sums below read it)
        if active == 0:
            if t > last_read:
                break
            continue
        last_active = t
        # the task's sensors at the active lanes' poses -> their input bits
        for b in range(M):
            words[A.inputs[b]] &= ~active
        a = active
        while a:
            j, bit = lowest_lane(a)
            a ^= bit
            sense_lane(xs, ys, cs, sn, j, j, t, (St.sound[t] & bit) != 0, E, A.inputs, words, reading, vals, lbits, tr, noisy, bit)
        # the update of the free nodes (as the batch kernel)
        if D is None:
            if vec:
                pr.update3v(words, pv)
            elif k3:
                pr.update3(words, pk, nf)
            else:
                pr.update(words, new, regs, kdeg, masks, upd, buf)
                for i in range(N):
                    words[i] = new[i]
            if FW is not None:
                for fi in range(free.size):
                    i = free[fi]
                    words[i] ^= FW[t, i]
            if keep:
                for i in range(N):
                    S.words[t, i] = words[i]
        else:
            rt = S.readw[t]
            rt[:, :] = 0
            scheme_update(words, new, pr.Net(regs, kdeg, tabs, free), masks, buf, mt, pm, rt, True, D, sel, 0, n, active, t)
            for i in range(N):
                S.words[t, i] = words[i]
        # the active lanes' actuators, move, constraint and score
        a = active
        while a:
            j, bit = lowest_lane(a)
            a ^= bit
            sc[0] = move_lane(xs, ys, ths, cs, sn, j, j, words, A.outputs, E, P, tr, t, ph[j], reading, lbits, outs)
            S.steps[t, j] = sc[0]
            lz += cf[j] * (1.0 - sc[0])
        simulated += pr.popcount(active)
        if use_bound and lb + lz > bound_total:
            return sums, affected, True, simulated, first, last_active
    # 3. the phase sums of the trials that read the entry, step by step in the kernel's order
    cnt = np.zeros(sums.shape[1], dtype=kinds[1].dtype)
    a = affected
    while a:
        j, bit = lowest_lane(a)
        a ^= bit
        cnt[:] = 0
        for t in range(1, T + 1):
            if t >= first and t <= last_active and (S.active[t] & bit) != 0:
                cnt[St.phase[t, j]] += S.steps[t, j]
            else:
                cnt[St.phase[t, j]] += St.steps[t, j]
        for p in range(sums.shape[1]):
            sums[j, p] = 0
            sums[j, p] += cnt[p]
    return sums, affected, False, simulated, first, last_active


_TEMPLATE = LANE_PARTS + "\n\n" + textwrap.dedent(inspect.getsource(resim))
_NAMES = {"BLOCK": BLOCK, "checkpoint": checkpoint, "lowest_lane": lowest_lane, "next_read": next_read, "join_poses": join_poses,
          "read_schedule": read_schedule, "scheme_update": scheme_update, "drive_any": drive_any}


@functools.lru_cache(maxsize=1)
def _sources_digest() -> str:
    """A digest of the sources the pass inlines besides the task's kernel (its template and the helpers it calls)."""
    h = hashlib.sha256()
    for module in (_lanes, _stored):
        h.update(Path(module.__file__).read_bytes())
    h.update(_TEMPLATE.encode())
    return h.hexdigest()


def _pass(task):
    """The compiled pass of ``task`` (one per task's kernel digest and process; numba caches it on disk)."""
    digest = hashlib.sha256((task.kernel_digest() + _sources_digest()).encode()).hexdigest()
    return compose(task.parts(), digest, "bnrobotics_resim_", _TEMPLATE, _NAMES, "resim")[0]


_BINARY = (np.zeros(0, dtype=np.bool_), np.zeros(0, dtype=np.int64))
_REAL = (np.zeros(0), np.zeros(0))


def resimulate_task(
    task, kn: KernelNetwork, batch: TrialBatch, stored: StoredTrajectories, node: int, row: int, masks: np.ndarray,
    scratch: tuple, bound: float | None = None, *, keep: bool = True,
) -> Resimulation:
    """:func:`sim.incremental.resimulate.resimulate` for a composed ``task`` (``stored`` from
    :func:`sim.incremental.stored.record_stored` with that task): the phase score sums of ``kn``, whose entry
    ``(node, row)`` differs from the stored network's, bit for bit those of ``task.evaluate``.  ``bound`` needs
    the task's scores at most 1 (:attr:`sim.tasks.Task.SCORES_AT_MOST_ONE`)."""
    if bound is not None and not task.SCORES_AT_MOST_ONE:
        raise ParameterError(f"The task {task.NAME!r} has scores above 1 (SCORES_AT_MOST_ONE is False): no bound applies.")
    is_input, wires, trials, physics = stored.records
    key = (id(kn.regs), id(kn.k), id(kn.free), id(kn.tables), id(masks), id(scratch[0]), id(task))
    if stored.entry is None or stored.entry[0] != key:
        _, E, _, _ = task._composition
        kinds = _BINARY if task.score_dtype == "u1" else _REAL
        rec = (pr.Net(kn.regs, kn.k, masks, kn.free), is_input, wires, E, trials, physics, stored.flipw, stored.draws,
               None if stored.draws is None else kn.tables, stored_arrays(stored), _Scratch(*scratch))
        tail = (task.parts().n_values, True if physics.noisy else None, kinds)
        stored.entry = (key, rec, tail, None)
    _, rec, tail, entry = stored.entry
    args = (int(node), int(row), *rec, bound is not None, 0.0 if bound is None else float((bound + BOUND_MARGIN) * batch.n), bool(keep),
            *tail)
    if entry is None:
        entry = entry_point(_pass(task), args)
        stored.entry = (key, rec, tail, entry)
    sums, affected, rejected, simulated, first, last = interruptible(entry, *args)
    return Resimulation(sums, int(affected), bool(rejected), int(simulated), int(first), int(last), bool(keep))

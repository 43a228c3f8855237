"""The one batch kernel of the composed tasks, built from a task's parts (:mod:`sim.tasks.parts`).

:func:`run` below is a template: the bit-sliced lock-step loop of :mod:`sim.kernel` (64 trials a word, the
shared update, read tracking, early rejection and update schemes of :mod:`sim._kernels.primitives` and
:mod:`sim._kernels.update_kernel`), whose two lane stages are a task's: ``sense_lanes`` (every lane's input
words from its pose) and ``move_lanes`` (every lane's actuators, move, constraint and score).  By default
they are :func:`default_sense_lanes` and :func:`default_move_lanes`, loops over the lanes that call the four
per-lane parts ``sense``, ``actuate``, ``constrain`` and ``score``; a task may give its own, faster forms
(:attr:`sim.tasks.parts.Parts.sense_lanes`, ``move_lanes``; the latter only in a noiseless world).
:func:`composed_kernel` compiles the template for one set of parts: the parts and the plain functions they
call are compiled (:func:`sim.tasks.parts.compile_part`) and inlined, so the task's code runs inside the
kernel's loops like the kernel's own.

**Caching.**  numba caches a function by the file that defines it and checks only that file's stamp.  Each
composition therefore gets its own file, ``bnrobotics_composed_<digest>.py`` in ``~/.cache/bnrobotics/composed``
(``$XDG_CACHE_HOME`` if set; files unused for :data:`KEEP_DAYS` days are removed), holding the template's
source; the digest covers the template, the parts' code and the code of every function they call
(:func:`sim.tasks.parts.part_digest`), the elements' field names and the kernel's sources, so an edit of a
task file gives a new file and never reuses old machine code.  A later process with the same task loads the
compiled kernel from numba's cache instead of compiling it (about 1 s instead of 25-40 s).

Each step of a lane: events (its perturbation turns it, a clap step sets ``clap`` and a phase change moves its
score sum to the next phase), the sensors at the pose, the input bits clamped, the network updated, the output
bits given to the actuators, the move of :func:`drive_any` (no walls), the constraint, the score.  A lane sums
its phase's scores in order (as the reference runner does) and adds the sum when the phase ends: 0/1 scores as
integers, others as float64.
"""

from __future__ import annotations

import inspect
import os
import sys
import tempfile
import textwrap
import threading
import time
import types
from collections import namedtuple
from pathlib import Path

import numba
import numpy as np

from logs.atomic import atomic_write_text
from sim._kernels import primitives as pr
from sim._kernels.primitives import FULL
from sim._kernels.update_kernel import scheme_update

__all__ = ["Wires", "CRecord", "KEEP_DAYS", "LANE_PARTS", "compose", "composed_kernel", "kernel_dir", "run", "default_sense_lanes", "default_move_lanes",
           "drive_any"]

Wires = namedtuple("Wires", ["inputs", "outputs"])
Wires.__doc__ = """The input nodes (in the coupling's input order) and output nodes, int64 arrays."""
CRecord = namedtuple("CRecord", ["on", "states", "pose", "bits", "values", "outs", "clap", "score", "final", "readw"])
CRecord.__doc__ = """What :func:`run` records (``on``) into arrays of shape (n, T, ...) (empty when off): states, pose
(x, y, theta, cos, sin), input bits, sensor values, output bits, clap bits, step scores, and the final pose (n, 5);
``readw`` (T + 1, N, 2**K) uint64, or empty: under an update scheme with read tracking, each step's reads as lane
words (what :mod:`sim.incremental`'s stored trajectories keep)."""


sense = actuate = constrain = score = noise = None  # the task's parts: set in each composition's own module (composed_kernel)
sense_lanes = move_lanes = None  # the lane stages: the task's own, or the defaults below (composed_kernel)


def sense_lane(xs, ys, cs, sn, j, g, t, clapped, E, inputs, words, reading, vals, lbits, tr, noisy, bit):  # pragma: no cover - compiled
    # lane j's (trial g's) sense at its pose (and its noise, in a noisy world): its bits into the input words (cleared
    # at its bit by the caller), its reading and values kept for the score and the record
    reading[j] = sense(xs[j], ys[j], cs[j], sn[j], t, clapped, E, vals[j], lbits[j])
    if noisy is not None:
        noise(tr.sector_offset[g, t - 1], vals[j], lbits[j], E)
    for b in range(inputs.size):
        if lbits[j, b]:
            words[inputs[b]] |= bit


def move_lane(xs, ys, ths, cs, sn, j, g, words, outputs, E, P, tr, t, phase, reading, lbits, outs):  # pragma: no cover - compiled
    # lane j's (trial g's) outputs -> actuate (times the trial's wheel factors under noise) -> move -> constrain; its score
    one = np.uint64(1)
    sh = np.uint64(j)
    for k in range(outputs.size):
        outs[k] = (words[outputs[k]] >> sh) & one
    vl, vr = actuate(outs, E)
    if P.noisy:
        vl = vl * tr.wheel_factor[g, t - 1, 0]
        vr = vr * tr.wheel_factor[g, t - 1, 1]
    x0 = xs[j]
    y0 = ys[j]
    nx, ny, ths[j], cs[j], sn[j] = drive_any(x0, y0, ths[j], cs[j], sn[j], vl, vr, P)
    x1, y1, blocked = constrain(x0, y0, nx, ny, E)
    xs[j] = x1
    ys[j] = y1
    return score(x0, y0, x1, y1, outs, reading[j], lbits[j], blocked, phase, E)


def default_sense_lanes(xs, ys, cs, sn, m, t, snd, E, inputs, words, reading, vals, lbits, scratch, wscratch, tr, sel, c0, noisy):  # pragma: no cover - compiled
    # every lane's sense_lane
    one = np.uint64(1)
    for b in range(inputs.size):
        words[inputs[b]] = np.uint64(0)
    for j in range(m):
        bit = one << np.uint64(j)
        sense_lane(xs, ys, cs, sn, j, sel[c0 + j], t, (snd & bit) != 0, E, inputs, words, reading, vals, lbits, tr, noisy, bit)


def default_move_lanes(xs, ys, ths, cs, sn, m, words, outputs, E, P, tr, sel, c0, t, ph, par, reading, lbits, outs, sc):  # pragma: no cover - compiled
    # every lane's move_lane
    for j in range(m):
        sc[j] = move_lane(xs, ys, ths, cs, sn, j, sel[c0 + j], words, outputs, E, P, tr, t, ph[j], reading, lbits, outs)


def run(net, A, E, tr, P, D, rec, opt, T, noisy, kinds):  # pragma: no cover - compiled (a template: see composed_kernel)
    # noisy: None in a noiseless world, else True: numba compiles a specialisation without the per-lane noise path (with
    # it in the loop body, the paper's task through its lane stages ran at 0.82 x sim.kernel instead of 0.98 x)
    # kinds: (a step score, a score sum) of the dtypes the task's scores take: (bool, int64) for 0/1 scores, else float64
    regs, kdeg, tabs, free = net
    sel = opt.sel
    n = sel.size
    N = kdeg.size
    K = regs.shape[1]
    M = A.inputs.size
    O = A.outputs.size
    V = rec.values.shape[2] if rec.on else 0
    sums = np.zeros((tr.x.size, tr.coef.shape[1]), dtype=kinds[1].dtype)
    acc = np.zeros(tabs.shape, dtype=np.uint64)
    masks = pr.table_masks(tabs)
    k3 = pr.all_k3(kdeg, free)
    pv = pr.pack3v(regs, masks, free, N) if k3 else np.zeros((0, 8), dtype=np.uint64)
    vec = pv.shape[0] > 0
    pk = pr.pack3(regs, masks, free) if k3 and not vec else np.zeros((0, 12), dtype=np.uint64)
    nf = np.zeros(free.size, dtype=np.uint64)
    buf = np.zeros(1 << K, dtype=np.uint64)
    mt = np.zeros(1 << K, dtype=np.uint64)
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
    pm = np.zeros(N, dtype=np.uint64)
    # the lanes' state, structure of arrays
    xs = np.zeros(64)
    ys = np.zeros(64)
    ths = np.zeros(64)
    cs = np.zeros(64)
    sn = np.zeros(64)
    ph = np.zeros(64, dtype=np.int64)
    par = np.zeros(64, dtype=np.uint8)  # the phase's parity, for a lane stage's SIMD loop (a byte: int64 phases cost 5 %)
    cnt = np.zeros(64, dtype=kinds[1].dtype)  # the lane's score sum of its current phase, not yet added to sums
    cf = np.zeros(64)
    sc = np.zeros(64, dtype=kinds[0].dtype)
    reading = np.zeros(64)
    lbits = np.zeros((64, max(M, 1)), dtype=np.uint8)
    vals = np.zeros((64, max(V, 8)))
    outs = np.zeros(max(O, 2), dtype=np.uint8)
    scratch = np.zeros(64, dtype=np.int64)  # (for a task's own lane stages)
    wscratch = np.zeros(64, dtype=np.uint64)
    one = np.uint64(1)
    evw = np.zeros(T + 2, dtype=np.uint64)
    lb = opt.lb_start
    simulated = 0
    for c0 in range(0, n, 64):
        m = min(64, n - c0)
        valid = FULL if m == 64 else (one << np.uint64(m)) - one
        for i in range(N):
            w = np.uint64(0)
            for j in range(m):
                if tr.state0[sel[c0 + j], i]:
                    w |= one << np.uint64(j)
            words[i] = w
        for j in range(m):
            g = sel[c0 + j]
            xs[j] = tr.x[g]
            ys[j] = tr.y[g]
            ths[j] = tr.heading[g]
            cs[j], sn[j] = pr.heading(ths[j])
            ph[j] = 0
            par[j] = 0
            cnt[j] = 0
            cf[j] = tr.coef[g, 0]
        if opt.track:
            acc[:, :] = 0
        pr.event_words(tr, sel, c0, m, T, evw)
        for t in range(1, T + 1):
            # 0. events of the lanes that can have one at this step: perturbation, phase, clap
            snd = np.uint64(0)
            ew = evw[t]
            while ew != 0:
                low = ew & (~ew + one)
                ew ^= low
                j = pr.popcount(low - one)
                g = sel[c0 + j]
                if tr.perturb_step[g] == t:
                    ths[j] = pr.turn(ths[j], tr.perturb_angle[g])
                    cs[j], sn[j] = pr.heading(ths[j])
                p, clap = pr.advance_phase(ph[j], tr.claps, g, tr.n_claps[g], t)
                if p != ph[j]:
                    sums[g, ph[j]] += cnt[j]
                    cnt[j] = 0
                    ph[j] = p
                    par[j] = p & 1
                    cf[j] = tr.coef[g, p]
                if clap:
                    snd |= low
            # 1. the task's sensors at the current pose -> the input words
            sense_lanes(xs, ys, cs, sn, m, t, snd, E, A.inputs, words, reading, vals, lbits, scratch, wscratch, tr, sel, c0, noisy)
            if rec.on:
                for j in range(m):
                    g = sel[c0 + j]
                    sh = np.uint64(j)
                    rec.pose[g, t - 1, 0] = xs[j]
                    rec.pose[g, t - 1, 1] = ys[j]
                    rec.pose[g, t - 1, 2] = ths[j]
                    rec.pose[g, t - 1, 3] = cs[j]
                    rec.pose[g, t - 1, 4] = sn[j]
                    rec.clap[g, t - 1] = (snd >> sh) & one
                    for b in range(M):
                        rec.bits[g, t - 1, b] = (words[A.inputs[b]] >> sh) & one
                    for b in range(V):
                        rec.values[g, t - 1, b] = vals[j, b]
            # 2. the update of the free nodes from the clamped state
            if D is None:  # (numba prunes the branch not taken)
                if opt.track:
                    pr.track_reads(words, regs, kdeg, free, valid, mt, acc)
                if vec:
                    pr.update3v(words, pv)
                elif k3:
                    pr.update3(words, pk, nf)
                else:
                    pr.update(words, new, regs, kdeg, masks, free, buf)
                    for i in range(N):
                        words[i] = new[i]
            else:
                into = rec.readw[t] if rec.readw.shape[0] > 0 else acc  # (each step's reads, when recorded)
                scheme_update(words, new, net, masks, buf, mt, pm, into, opt.track, D, sel, c0, m, valid, t)
            # 3. the output words -> the task's actuators, move, constraint and score (a task's own lane stage: noiseless)
            if noisy is not None:
                default_move_lanes(xs, ys, ths, cs, sn, m, words, A.outputs, E, P, tr, sel, c0, t, ph, par, reading, lbits, outs, sc)
            else:
                move_lanes(xs, ys, ths, cs, sn, m, words, A.outputs, E, P, tr, sel, c0, t, ph, par, reading, lbits, outs, sc)
            for j in range(pr.lanes(m)):  # (lanes >= m count too, harmlessly: a SIMD loop)
                cnt[j] += sc[j]
            if opt.use_bound:
                for j in range(m):
                    lb += cf[j] * (1.0 - sc[j])
            if rec.on:
                for j in range(m):
                    g = sel[c0 + j]
                    sh = np.uint64(j)
                    rec.score[g, t - 1] = sc[j]
                    for k in range(O):
                        rec.outs[g, t - 1, k] = (words[A.outputs[k]] >> sh) & one
                    for i in range(N):
                        rec.states[g, t - 1, i] = (words[i] >> sh) & one
            simulated += m
            if opt.use_bound and lb > opt.bound_total:
                for j in range(m):
                    sums[sel[c0 + j], ph[j]] += cnt[j]
                return sums, simulated, True, np.empty(0)
        for j in range(m):
            sums[sel[c0 + j], ph[j]] += cnt[j]
        if opt.track:
            pr.flush_reads(acc, kdeg, free, sel, c0, m, opt.reads)
        if rec.on:
            pr.record_final(rec.final, sel, c0, m, xs, ys, ths, cs, sn)
    # the errors (sim.scoring.errors_from_sums bit for bit), here rather than in a call of their own from Python
    errors = pr.errors_of_sums(sums, tr.coef) if tr.coef.shape[1] < 8 else np.empty(0)
    return sums, simulated, False, errors


@numba.njit(cache=True, nogil=True, inline="always")
def drive_any(x, y, th, c, s, vl, vr, P):  # pragma: no cover - compiled
    """One move at any wheel speeds (no walls: ``P.lo``/``P.hi`` infinite): the two noiseless pivots' constants
    looked up (:func:`sim._kernels.primitives.pivot_table`), any other pair's computed, as the reference does."""
    if vl == vr:
        return pr.move_cs(x, y, th, c, s, vl, vr, P.dt, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, P.lo, P.hi)
    pv = P.pivots
    if not P.noisy and vl == 0.0 and vr == P.speed:
        k = 0
    elif not P.noisy and vl == P.speed and vr == 0.0:
        k = 1
    else:
        a, chord, ch, sh, ca, sa = pr.pivot_constants(vl, vr, P.dt, P.wheel_base)
        return pr.move_cs(x, y, th, c, s, vl, vr, P.dt, a, chord, ch, sh, ca, sa, P.lo, P.hi)
    return pr.move_cs(x, y, th, c, s, vl, vr, P.dt, pv[k, 0], pv[k, 1], pv[k, 2], pv[k, 3], pv[k, 4], pv[k, 5], P.lo, P.hi)


def _no_noise(offset, values, bits, E):
    """The sensor noise of a task without any (its world's ``sensor_noise`` is 0): nothing."""
    return None


# ----------------------------------------------------------------------------- composition
_LOCK = threading.Lock()
_KERNELS: dict[str, object] = {}


def kernel_dir() -> Path:
    """Where the composed kernels' files go: ``$XDG_CACHE_HOME/bnrobotics/composed`` (default ``~/.cache/...``),
    or a folder under the system's temporary directory when that is not writable."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    for d in (Path(base) / "bnrobotics" / "composed", Path(tempfile.gettempdir()) / f"bnrobotics-composed-{os.getuid()}"):
        try:
            d.mkdir(parents=True, exist_ok=True)
            if os.access(d, os.W_OK):
                return d
        except OSError:
            continue
    raise OSError("no writable folder for the composed kernels (tried the cache home and the temporary directory)")


LANE_PARTS = "\n\n".join(textwrap.dedent(inspect.getsource(f)) for f in (sense_lane, move_lane))
"""The source of one lane's sense and move from the parts, for every template composed with them (the batch kernel's
default lane stages, :mod:`sim.incremental.composed`'s re-simulation)."""
_TEMPLATE = LANE_PARTS + "\n\n" + "\n\n".join(textwrap.dedent(inspect.getsource(f)) for f in (default_sense_lanes, default_move_lanes, run))


KEEP_DAYS = 7
"""Kernel files of other compositions unused for this many days are removed when a new one is written."""


def _prune(folder: Path, keep: Path) -> None:
    limit = time.time() - KEEP_DAYS * 86400
    for f in folder.glob("bnrobotics_composed_*.py"):
        try:
            if f != keep and f.stat().st_mtime < limit:
                f.unlink()
        except OSError:
            pass


def compose(parts, digest: str, prefix: str, source: str, names: dict, entry: str):
    """The compiled function ``entry`` of a module made from the template ``source`` with the task's parts (``parts``,
    a :class:`sim.tasks.parts.Parts`) compiled into its globals beside ``names``; the module's file is
    ``<prefix><digest>.py`` in :func:`kernel_dir` (numba's cache key).  Returns ``(dispatcher, module)``, one per
    prefix and digest and process.  (The batch kernel below and :mod:`sim.incremental.composed`'s re-simulation.)"""
    from sim.tasks.parts import compile_part

    key = prefix + digest
    hit = _KERNELS.get(key)
    if hit is not None:
        return hit
    with _LOCK:
        hit = _KERNELS.get(key)
        if hit is not None:
            return hit
        name = f"{prefix}{digest[:24]}"
        path = kernel_dir() / f"{name}.py"
        source = f"# A compiled function of one composed task (generated by {__name__}; safe to delete).\n" + source
        if not path.is_file() or path.read_text() != source:
            atomic_write_text(path, source)
            _prune(path.parent, keep=path)
        else:
            os.utime(path)  # marks it used, for the pruning
        module = types.ModuleType(name)
        module.__file__ = str(path)
        memo: dict = {}
        module.__dict__.update({"np": np, "pr": pr, "FULL": FULL, "scheme_update": scheme_update, "drive_any": drive_any,
                                "sense": compile_part(parts.sense, memo), "actuate": compile_part(parts.actuate, memo),
                                "constrain": compile_part(parts.constrain, memo), "score": compile_part(parts.score, memo),
                                "noise": compile_part(parts.noise or _no_noise, memo), **names})
        exec(compile(source, str(path), "exec"), module.__dict__)
        for helper in ("sense_lane", "move_lane"):  # (one lane's parts: inlined where a template calls them)
            if helper in module.__dict__:
                module.__dict__[helper] = numba.njit(inline="always", nogil=True)(module.__dict__[helper])
        for stage in ("sense_lanes", "move_lanes"):
            if f"default_{stage}" not in module.__dict__:
                continue
            own = getattr(parts, stage)
            module.__dict__[stage] = (compile_part(own, memo) if own is not None
                                      else numba.njit(inline="always", nogil=True)(module.__dict__[f"default_{stage}"]))
        if "default_move_lanes" in module.__dict__:
            module.__dict__["default_move_lanes"] = numba.njit(inline="always", nogil=True)(module.default_move_lanes)
        sys.modules[name] = module
        hit = (numba.njit(cache=True, nogil=True)(module.__dict__[entry]), module)
        _KERNELS[key] = hit
        return hit


def composed_kernel(parts, fields: tuple[str, ...], digest: str):
    """``(kernel, Elements)``: the compiled kernel of ``parts`` (a :class:`sim.tasks.parts.Parts`) and the named-tuple
    class of its elements record (``fields``).  ``digest`` identifies the parts' code and the fields.  One per digest
    and process; numba caches the kernel on disk across processes (the record's class lives in the kernel's module,
    so numba's cache index finds it again)."""
    prefix = "bnrobotics_composed_"
    cls = namedtuple("Elements", fields, module=f"{prefix}{digest[:24]}")
    kernel, module = compose(parts, digest, prefix, _TEMPLATE, {"Elements": cls}, "run")
    return kernel, module.Elements

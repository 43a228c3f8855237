"""The compiled primitives every kernel shares (numba): physics, sensors, update, score, and their records.

One set of compiled functions, used by the bit-sliced kernel (:mod:`sim.kernel`), the incremental
re-simulation (:mod:`sim.incremental`), the update of the other schemes (:mod:`sim._kernels.update_kernel`) and
the composed tasks' kernel (:mod:`sim._kernels.composed`):

* the physics of :mod:`sim.world` (the very functions the reference runner calls, compiled here);
* :func:`drive` (one move, the pivot constants looked up or computed), :func:`sense_light` (the light
  sector, with the sensor noise), :func:`advance_phase` (the clap phase and the sound bit),
  :func:`event_words` (the steps at which a trial's events happen), :func:`score` (the paper's score rule);
* the bit-sliced synchronous :func:`update` (one node: :func:`tree3`, :func:`node_value`), its form for
  networks of in-degree 3 (:func:`pack3`, :func:`update3`), the same in AVX-512 vectors for up to 16 free
  nodes among 24 (:func:`pack3v`, :func:`update3v`: :mod:`sim._kernels.simd_update`) and the read
  tracking :func:`track_reads` / :func:`track_node` / :func:`flush_reads`;
* *lane* loops over the structure-of-arrays state of up to 64 trials (``xs, ys, ths, cs, sn``: one
  float array per pose component, lane ``j`` = bit ``j`` of the state words): :func:`lane_sectors`,
  :func:`light_words`, :func:`lane_wheels`, :func:`lane_moves`.  Each is a plain loop of straight-line
  float code that LLVM turns into SIMD instructions (no fast-math: the operations and their order are
  those of the scalar functions, so the results are bit for bit the reference's).

The kernels take their many arrays as a few *records* (named tuples, which numba compiles as
structs), built once from the configuration objects: :class:`Physics` from a
:class:`sim.world.WorldConfig`, :class:`Wiring` from a :class:`sim.coupling.Coupling`, :class:`Trials`
from a :class:`sim.trials.TrialBatch`, :class:`Net` from a :class:`sim.kernel.KernelNetwork`.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from sim import world as _world
from sim._kernels.lane_masks import nonzero16, planes16
from sim._kernels.simd_update import pack as pack3v, update as update3v  # (the in-degree-3 update in AVX-512 vectors)

__all__ = [
    "FULL", "Physics", "Wiring", "Trials", "Net", "physics", "wiring", "trial_arrays", "net_arrays", "pivot_table",
    "drive", "sense_light", "advance_phase", "event_words", "score", "tree3", "node_value", "all_k3", "update", "pack3", "update3",
    "pack3v", "update3v",
    "track_node", "track_reads", "flush_reads",
    "lanes", "lane_sectors", "code_values", "light_words", "code_nibbles", "lane_codes", "bit_planes", "code_words", "lane_word", "popcount", "lane_wheels", "lane_moves",
    "wheel_speeds", "table_masks", "record_final", "errors_of_sums",
]

FULL = np.uint64(0xFFFFFFFFFFFFFFFF)
"""A word with every lane set."""

# --------------------------------------------------------------------------- the physics of sim.world, compiled
move_cs = numba.njit(inline="always")(_world.move_cs)
pivot_constants = numba.njit(inline="always")(_world.pivot_constants)
heading = numba.njit(inline="always")(_world.heading_vector)
turn = numba.njit(inline="always")(_world.turn)
sector = numba.njit(inline="always")(_world.sector_cs)
sense = numba.njit(inline="always")(_world.sense_sector)
dist2 = numba.njit(inline="always")(_world.distance2)

# --------------------------------------------------------------------------- records
Physics = namedtuple("Physics", ["speed", "dt", "wheel_base", "lo", "hi", "light_x", "light_y", "pivots", "noisy"])
Physics.__doc__ = """The world's constants as the kernels read them (:func:`physics`); ``pivots``: :func:`pivot_table`."""
Wiring = namedtuple("Wiring", ["sound", "light", "code", "left", "right"])
Wiring.__doc__ = """The clap-light coupling: node indices (``light``: int64 array of 4) and the (9, 4) code table."""
Trials = namedtuple("Trials", ["x", "y", "heading", "state0", "claps", "n_claps", "perturb_step", "perturb_angle", "coef",
                               "sector_offset", "wheel_factor"])
Trials.__doc__ = """The arrays of a :class:`sim.trials.TrialBatch` (same names, same shapes)."""
Net = namedtuple("Net", ["regs", "k", "tables", "free"])
Net.__doc__ = """The arrays of a :class:`sim.kernel.KernelNetwork`."""


def pivot_table(world) -> np.ndarray:
    """The pivot constants of the two noiseless pivots: row 0 left wheel stopped, row 1 right wheel stopped.

    Row 1 is row 0 with ``a``, ``sin(a/2)`` and ``sin a`` negated, bit for bit (the angle is negated exactly, and
    ``sin``/``cos`` are odd/even in the C library): :func:`lane_moves` relies on it, so it is checked here."""
    pv = np.array([_world.pivot_constants(0.0, world.speed, world.dt, world.wheel_base),
                   _world.pivot_constants(world.speed, 0.0, world.dt, world.wheel_base)])
    if not np.array_equal(pv[1], pv[0] * np.array([-1.0, 1.0, 1.0, -1.0, 1.0, -1.0])):
        raise RuntimeError(f"The two pivots' constants are not each other's mirror on this platform ({pv.tolist()}); "
                           f"sim._kernels.primitives.lane_moves assumes they are.")
    return pv


def physics(world, *, walls: bool = True, noisy: bool | None = None) -> Physics:
    """The :class:`Physics` record of ``world`` (``walls=False``: no clamping, for a task whose walls stop the robot)."""
    inf = float("inf")
    return Physics(float(world.speed), float(world.dt), float(world.wheel_base), float(world.lo) if walls else -inf,
                   float(world.hi) if walls else inf, float(world.light_x), float(world.light_y), pivot_table(world),
                   bool(world.noisy if noisy is None else noisy))


def wiring(coupling) -> Wiring:
    """The :class:`Wiring` record of a clap-light ``coupling``."""
    return Wiring(int(coupling.sound), np.array(coupling.light, dtype=np.int64), np.ascontiguousarray(coupling.code_table, dtype=np.uint8),
                  int(coupling.left), int(coupling.right))


def trial_arrays(batch) -> Trials:
    """The :class:`Trials` record of a :class:`sim.trials.TrialBatch`."""
    return Trials(batch.x, batch.y, batch.heading, batch.state0, batch.claps, batch.n_claps, batch.perturb_step,
                  batch.perturb_angle, batch.coef, batch.sector_offset, batch.wheel_factor)


def net_arrays(kn) -> Net:
    """The :class:`Net` record of a :class:`sim.kernel.KernelNetwork` (the same arrays, not copies)."""
    return Net(kn.regs, kn.k, kn.tables, kn.free)


# --------------------------------------------------------------------------- one trial
@numba.njit(cache=True, nogil=True, inline="always")
def drive(x, y, th, c, s, vl, vr, P):  # pragma: no cover - compiled
    """One move with the pivot constants looked up (noiseless) or computed (noisy), as the reference does."""
    if vl == vr:
        return move_cs(x, y, th, c, s, vl, vr, P.dt, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, P.lo, P.hi)
    if P.noisy:
        a, chord, ch, sh, ca, sa = pivot_constants(vl, vr, P.dt, P.wheel_base)
        return move_cs(x, y, th, c, s, vl, vr, P.dt, a, chord, ch, sh, ca, sa, P.lo, P.hi)
    pv = P.pivots
    k = 0 if vl == 0.0 else 1
    return move_cs(x, y, th, c, s, vl, vr, P.dt, pv[k, 0], pv[k, 1], pv[k, 2], pv[k, 3], pv[k, 4], pv[k, 5], P.lo, P.hi)


@numba.njit(cache=True, nogil=True, inline="always")
def sense_light(x, y, c, s, P, offsets, g, t):  # pragma: no cover - compiled
    """The light sector trial ``g`` sees at step ``t`` (``offsets``: the batch's sensor-noise offsets, read when noisy)."""
    sec = sector(x, y, c, s, P.light_x, P.light_y)
    if P.noisy:
        sec = sense(sec, offsets[g, t - 1])
    return sec


@numba.njit(cache=True, nogil=True, inline="always")
def advance_phase(ph, claps, g, nclaps, t):  # pragma: no cover - compiled
    """(phase of step ``t``, whether ``t`` is a clap step) of trial ``g`` from its phase of step ``t - 1``."""
    while ph < nclaps and claps[g, ph] < t:
        ph += 1
    return ph, ph < nclaps and claps[g, ph] == t


@numba.njit(cache=True, nogil=True, inline="always")
def event_words(tr, sel, c0, m, T, out):  # pragma: no cover - compiled
    """``out[t]`` (``t = 1..T``) = the lanes ``j < m`` (trial ``sel[c0 + j]`` of the :class:`Trials` ``tr``) that may
    have an event at step ``t``: every lane at step 1, and each trial's perturbation step, clap steps and the steps
    after its claps.  ``out``: uint64 of length ``T + 2``.

    A trial's phase (:func:`advance_phase`) can change only at step 1 or the step after one of its claps, it hears a
    clap only at a clap step, and it is turned only at its perturbation step, whatever the order of its claps: a
    kernel that runs the per-trial event code at these lanes and steps only does what running it for every lane
    at every step does.
    """
    one = np.uint64(1)
    out[:] = 0
    out[1] = FULL if m == 64 else (one << np.uint64(m)) - one
    for j in range(m):
        g = sel[c0 + j]
        bit = one << np.uint64(j)
        ps = tr.perturb_step[g]
        if 1 <= ps <= T:
            out[ps] |= bit
        for p in range(tr.n_claps[g]):
            cl = tr.claps[g, p]
            if 1 <= cl <= T:
                out[cl] |= bit
            if 0 <= cl < T:
                out[cl + 1] |= bit


@numba.njit(cache=True, nogil=True, inline="always")
def score(before, after, phase):  # pragma: no cover - compiled
    """The paper's score: the move made the distance to the light smaller (even phase) or larger (odd phase)."""
    return (after > before) if phase & 1 else (after < before)


@numba.njit(cache=True, nogil=True, inline="always")
def wheel_speeds(lft, rgt, P, wfac, g, t):  # pragma: no cover - compiled
    """The two wheel speeds of trial ``g``'s binary outputs (``wfac``: the batch's actuator-noise factors, read when noisy).

    (The batch's arrays are indexed here rather than sliced per lane by the caller, which saves a view per
    lane and step; the design-run timing did not change measurably.)
    """
    vl = 0.0
    vr = 0.0
    if lft:
        vl = P.speed * wfac[g, t - 1, 0] if P.noisy else P.speed
    if rgt:
        vr = P.speed * wfac[g, t - 1, 1] if P.noisy else P.speed
    return vl, vr


@numba.njit(cache=True, nogil=True)
def errors_of_sums(sums, coef):  # pragma: no cover - compiled
    """:func:`sim.scoring.errors_from_sums` compiled (``1 - sum_p c_p S_p`` per trial, the phases summed left to
    right as numpy sums fewer than 8 of them): 0.5 rather than 10 us for a batch of 30 trials.  Callers pass
    fewer than 8 phases (:func:`sim.kernel.errors_of`); numpy sums more in pairs."""
    n, C = sums.shape
    out = np.empty(n)
    for j in range(n):
        acc = coef[j, 0] * sums[j, 0]
        for p in range(1, C):
            acc += coef[j, p] * sums[j, p]
        out[j] = 1.0 - acc
    return out


# --------------------------------------------------------------------------- bit-sliced network
@numba.njit(cache=True, nogil=True)
def node_value_tree(words, regs, k, masks, i, buf):  # pragma: no cover - compiled
    """:func:`node_value` for any in-degree ``k`` (a call, not inlined: inlining this loop beside the
    unrolled K = 3 tree made the update loops 3-4 x slower)."""
    size = 1 << k
    for r in range(size):
        buf[r] = masks[i, r]
    for jj in range(k - 1, -1, -1):
        x = words[regs[i, jj]]
        nx = ~x
        size >>= 1
        for r in range(size):
            buf[r] = (x & buf[2 * r + 1]) | (nx & buf[2 * r])
    return buf[0]


@numba.njit(cache=True, nogil=True, inline="always")
def tree3(words, regs, masks, i):  # pragma: no cover - compiled
    """:func:`node_value` of a node of in-degree 3 (the paper's K): the multiplexer tree unrolled."""
    x2 = words[regs[i, 2]]
    x1 = words[regs[i, 1]]
    x0 = words[regs[i, 0]]
    m01 = (x2 & masks[i, 1]) | (~x2 & masks[i, 0])
    m23 = (x2 & masks[i, 3]) | (~x2 & masks[i, 2])
    m45 = (x2 & masks[i, 5]) | (~x2 & masks[i, 4])
    m67 = (x2 & masks[i, 7]) | (~x2 & masks[i, 6])
    m03 = (x1 & m23) | (~x1 & m01)
    m47 = (x1 & m67) | (~x1 & m45)
    return (x0 & m47) | (~x0 & m03)


@numba.njit(cache=True, nogil=True, inline="always")
def node_value(words, regs, kdeg, masks, i, buf):  # pragma: no cover - compiled
    """Node i's next value in every lane of bit-sliced ``words``: its truth table (``masks[i, r]``: 0 or
    all ones) read through a multiplexer tree on its regulators, the last regulator (least significant
    bit of the row) first.  ``buf``: scratch of length ``2**Kmax`` (for in-degrees other than 3)."""
    k = kdeg[i]
    if k != 3:
        return node_value_tree(words, regs, k, masks, i, buf)
    return tree3(words, regs, masks, i)


@numba.njit(cache=True, nogil=True, inline="always")
def all_k3(kdeg, free):  # pragma: no cover - compiled
    """Whether every free node has in-degree 3 (then the update loops call :func:`tree3` alone: a loop
    with only the unrolled tree in it runs 2-3 x faster than one that may also call the general tree)."""
    for fi in range(free.size):
        if kdeg[free[fi]] != 3:
            return False
    return True


@numba.njit(cache=True, nogil=True, inline="always")
def update(words, new, regs, kdeg, masks, free, buf):  # pragma: no cover - compiled
    """One synchronous update of bit-sliced ``words`` into ``new`` (inputs copied, free nodes updated: :func:`node_value`)."""
    for i in range(words.size):
        new[i] = words[i]
    for fi in range(free.size):
        i = free[fi]
        k = kdeg[i]
        if k == 3:  # the paper's K: the same tree, unrolled
            new[i] = tree3(words, regs, masks, i)
            continue
        # the tree of node_value_tree written out here: a call in this loop, even one never made, made the
        # synchronous kernel 2 x slower (measured on fresh numba caches)
        size = 1 << k
        for r in range(size):
            buf[r] = masks[i, r]
        for jj in range(k - 1, -1, -1):
            x = words[regs[i, jj]]
            nx = ~x
            size >>= 1
            for r in range(size):
                buf[r] = (x & buf[2 * r + 1]) | (nx & buf[2 * r])
        new[i] = buf[0]


@numba.njit(cache=True, nogil=True)
def pack3(regs, masks, free):  # pragma: no cover - compiled
    """The free nodes' regulators and truth tables as one row each, for :func:`update3`, shape (F, 12), uint64.

    Row ``fi`` (node ``free[fi]``): its three regulators, then for each pair of rows ``(2p, 2p + 1)`` of its
    table (as words, ``masks``) the word of row ``2p`` and the XOR of the two, then the node itself.  Every free
    node must have in-degree 3 (:func:`all_k3`).  (Unsigned, so that an index into the words needs no check for
    a negative value before the load: :func:`update3` 17 % faster, docs/performance.md.)
    """
    F = free.size
    pk = np.zeros((F, 12), dtype=np.uint64)
    for fi in range(F):
        i = free[fi]
        for jj in range(3):
            pk[fi, jj] = np.uint64(regs[i, jj])
        for p in range(4):
            lo = masks[i, 2 * p]
            pk[fi, 3 + 2 * p] = lo
            pk[fi, 4 + 2 * p] = lo ^ masks[i, 2 * p + 1]
        pk[fi, 11] = np.uint64(i)
    return pk


@numba.njit(cache=True, nogil=True, inline="always")
def update3(words, pk, nf):  # pragma: no cover - compiled
    """One synchronous update of bit-sliced ``words``, in place, when every free node has in-degree 3.

    The same multiplexer tree as :func:`tree3`, written as ``a ^ ((a ^ b) & x)`` (= ``(x & b) | (~x & a)``
    bit for bit) on the rows of :func:`pack3`: one contiguous row per node and two operations per
    multiplexer of the first level.  ``nf``: scratch of length F (the free nodes, ``pk``'s rows).

    The kernels choose between this and :func:`update` once per call (:func:`all_k3`) and write the choice
    out in their step loop: the same choice inside a helper function inlined into that loop made a kernel
    step 1.35 x slower (656 against 481 ns, docs/performance.md).
    """
    F = pk.shape[0]  # (the free nodes' count from the rows, no array of them: two loops over an array argument's size
    # kept numba from pruning its arguments' reference counts, atomic decrements in every step: 5 % of a kernel step)
    for fi in range(F):
        x2 = words[pk[fi, 2]]
        x1 = words[pk[fi, 1]]
        x0 = words[pk[fi, 0]]
        m01 = pk[fi, 3] ^ (pk[fi, 4] & x2)
        m23 = pk[fi, 5] ^ (pk[fi, 6] & x2)
        m45 = pk[fi, 7] ^ (pk[fi, 8] & x2)
        m67 = pk[fi, 9] ^ (pk[fi, 10] & x2)
        m03 = m01 ^ ((m01 ^ m23) & x1)
        m47 = m45 ^ ((m45 ^ m67) & x1)
        nf[fi] = m03 ^ ((m03 ^ m47) & x0)
    for fi in range(F):
        words[pk[fi, 11]] = nf[fi]


@numba.njit(cache=True, nogil=True)
def table_masks(tabs):  # pragma: no cover - compiled
    """Truth tables (0/1) as words (0 / all ones), shape of ``tabs``, uint64."""
    masks = np.zeros(tabs.shape, dtype=np.uint64)
    for i in range(tabs.shape[0]):
        for r in range(tabs.shape[1]):
            if tabs[i, r]:
                masks[i, r] = FULL
    return masks


@numba.njit(cache=True, nogil=True, inline="always")
def track_node(words, regs, kdeg, i, valid, mt, acc):  # pragma: no cover - compiled
    """OR into ``acc[i, r]`` the lanes (of ``valid``) whose state ``words`` reads entry ``(i, r)`` of node ``i``."""
    k = kdeg[i]
    mt[0] = valid
    size = 1
    for jj in range(k):
        x = words[regs[i, jj]]
        for r in range(size - 1, -1, -1):
            p = mt[r]
            mt[2 * r + 1] = p & x
            mt[2 * r] = p & ~x
        size <<= 1
    for r in range(size):
        acc[i, r] |= mt[r]


@numba.njit(cache=True, nogil=True, inline="always")
def track_reads(words, regs, kdeg, free, valid, mt, acc):  # pragma: no cover - compiled
    """OR into ``acc[i, r]`` the lanes (of ``valid``) whose state ``words`` reads entry ``(i, r)`` this update."""
    for fi in range(free.size):
        track_node(words, regs, kdeg, free[fi], valid, mt, acc)


@numba.njit(cache=True, nogil=True, inline="always")
def flush_reads(acc, kdeg, free, sel, c0, m, reads):  # pragma: no cover - compiled
    """``reads[sel[c0 + j], i, r] = True`` for every lane ``j < m`` set in ``acc[i, r]``."""
    one = np.uint64(1)
    for fi in range(free.size):
        i = free[fi]
        for r in range(1 << kdeg[i]):
            a = acc[i, r]
            if a != 0:
                for j in range(m):
                    if (a >> np.uint64(j)) & one:
                        reads[sel[c0 + j], i, r] = True


# --------------------------------------------------------------------------- lanes (structure of arrays)
# The lane loops run over lanes(m) >= m lanes, a multiple of 16, so that LLVM's vector loop covers them all
# (no scalar remainder); the lanes beyond m hold harmless values (arrays of 64) and are masked off by the caller.


@numba.njit(cache=True, nogil=True, inline="always")
def lanes(m):  # pragma: no cover - compiled
    """``m`` rounded up to a multiple of 16 (at most 64)."""
    return (m + 15) & ~15


@numba.njit(cache=True, nogil=True, inline="always")
def lane_sectors(xs, ys, cs, sn, m, P, secs):  # pragma: no cover - compiled
    """``secs[j]`` = the light sector of lane ``j < m`` (noiseless; a SIMD loop)."""
    lx = P.light_x
    ly = P.light_y
    for j in range(lanes(m)):
        secs[j] = sector(xs[j], ys[j], cs[j], sn[j], lx, ly)


@numba.njit(cache=True, nogil=True)
def code_values(code):  # pragma: no cover - compiled
    """The sectors whose code has bit ``b`` set, as one 9-bit integer per bit: bit ``k`` of entry ``b`` is ``code[k, b]``, shape (4,), uint64."""
    cv = np.zeros(4, dtype=np.uint64)
    for k in range(code.shape[0]):
        for b in range(4):
            cv[b] |= np.uint64(code[k, b]) << np.uint64(k)
    return cv


@numba.njit(cache=True, nogil=True)
def code_nibbles(code):  # pragma: no cover - compiled
    """The code table as one integer of 4-bit entries: bit ``4 k + b`` is ``code[k, b]`` (bit ``b`` of sector ``k``'s
    code; sectors 0..8 of a (9, 4) table), uint64."""
    out = np.uint64(0)
    for k in range(code.shape[0]):
        for b in range(4):
            out |= np.uint64(code[k, b]) << np.uint64(4 * k + b)
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def lane_codes(xs, ys, cs, sn, m, P, nib, codes):  # pragma: no cover - compiled
    """``codes[j]`` = the 4-bit code of the light sector of lane ``j < m`` (noiseless; ``nib``: :func:`code_nibbles`),
    the code looked up in the sectors' SIMD loop by a shift of ``nib``: what :func:`light_words` of
    :func:`lane_sectors` gives, with :func:`code_words`, and a tenth of a kernel step less (docs/performance.md)."""
    lx = P.light_x
    ly = P.light_y
    u = np.uint64(nib)
    for j in range(lanes(m)):
        sec = sector(xs[j], ys[j], cs[j], sn[j], lx, ly)
        codes[j] = np.int64((u >> np.uint64(4 * sec)) & np.uint64(15))


@numba.njit(cache=True, nogil=True, inline="always")
def bit_planes(vals, m):  # pragma: no cover - compiled
    """Bits 0-3 of the lanes ``vals[j]``, ``j < lanes(m)``, as four words (plane ``q``: bit ``j`` = bit ``q`` of
    ``vals[j]``), 16 lanes per vector compare (:func:`sim._kernels.lane_masks.planes16`)."""
    p0 = np.uint64(0)
    p1 = np.uint64(0)
    p2 = np.uint64(0)
    p3 = np.uint64(0)
    low16 = np.uint64(0xFFFF)
    for c in range(0, lanes(m), 16):
        v = planes16(vals, c)
        sh = np.uint64(c)
        p0 |= (v & low16) << sh
        p1 |= ((v >> np.uint64(16)) & low16) << sh
        p2 |= ((v >> np.uint64(32)) & low16) << sh
        p3 |= (v >> np.uint64(48)) << sh
    return p0, p1, p2, p3


@numba.njit(cache=True, nogil=True, inline="always")
def code_words(codes, m, out):  # pragma: no cover - compiled
    """``out[b]`` = the word whose lane ``j < m`` is bit ``b`` of ``codes[j]`` (lanes >= m: 0): the codes' bit planes."""
    p0, p1, p2, p3 = bit_planes(codes, m)
    valid = FULL if m == 64 else (np.uint64(1) << np.uint64(m)) - np.uint64(1)
    out[0] = p0 & valid
    out[1] = p1 & valid
    out[2] = p2 & valid
    out[3] = p3 & valid


@numba.njit(cache=True, nogil=True, inline="always")
def _column(c, r):  # pragma: no cover - compiled
    """All ones if bit ``r`` of ``c`` is set, else 0 (a truth-table entry as a word)."""
    return np.uint64(0) - ((c >> np.uint64(r)) & np.uint64(1))


@numba.njit(cache=True, nogil=True, inline="always")
def light_words(secs, m, cv, out):  # pragma: no cover - compiled
    """``out[b]`` = the word whose lane ``j < m`` is bit ``b`` of the code of sector ``secs[j]`` (lanes >= m: 0).

    ``cv``: :func:`code_values` of the code table; sectors 0..8 (a value of 9..15 reads as a code of 0s, as a
    shift of ``cv`` past its 9 bits would).  The sectors' bits are first turned into four words (bit planes, 16
    lanes per vector compare: :func:`sim._kernels.lane_masks.planes16`), then each code bit is the same
    multiplexer tree as the network's update (:func:`tree3`) on the planes, with the code column as its truth
    table: a few dozen word operations instead of a variable shift per lane and code bit.
    """
    one = np.uint64(1)
    p0, p1, p2, p3 = bit_planes(secs, m)
    valid = FULL if m == 64 else (one << np.uint64(m)) - one
    below8 = ~p3 & valid  # sectors 0..7: the tree of bits 0-2
    eight = p3 & ~(p0 | p1 | p2) & valid  # sector 8
    for b in range(4):
        c = cv[b]
        m01 = _column(c, 0) ^ ((_column(c, 0) ^ _column(c, 1)) & p0)
        m23 = _column(c, 2) ^ ((_column(c, 2) ^ _column(c, 3)) & p0)
        m45 = _column(c, 4) ^ ((_column(c, 4) ^ _column(c, 5)) & p0)
        m67 = _column(c, 6) ^ ((_column(c, 6) ^ _column(c, 7)) & p0)
        m03 = m01 ^ ((m01 ^ m23) & p1)
        m47 = m45 ^ ((m45 ^ m67) & p1)
        out[b] = ((m03 ^ ((m03 ^ m47) & p2)) & below8) | (_column(c, 8) & eight)


@numba.njit(cache=True, nogil=True, inline="always")
def lane_word(flags, m):  # pragma: no cover - compiled
    """The word whose lane ``j`` is ``flags[j]`` (0/1 or bool), for the lanes ``j < m`` (the others 0): one vector
    compare and mask move per 16 lanes (:func:`sim._kernels.lane_masks.nonzero16`)."""
    w = np.uint64(0)
    for c in range(0, lanes(m), 16):
        w |= nonzero16(flags, c) << np.uint64(c)
    return w & (FULL if m == 64 else (np.uint64(1) << np.uint64(m)) - np.uint64(1))


@numba.njit(cache=True, nogil=True, inline="always")
def popcount(w):  # pragma: no cover - compiled
    """Number of lanes set in ``w``."""
    w = w - ((w >> np.uint64(1)) & np.uint64(0x5555555555555555))
    w = (w & np.uint64(0x3333333333333333)) + ((w >> np.uint64(2)) & np.uint64(0x3333333333333333))
    w = (w + (w >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return int((w * np.uint64(0x0101010101010101)) >> np.uint64(56))


@numba.njit(cache=True, nogil=True, inline="always")
def lane_wheels(wl, wr, m, lw, rw):  # pragma: no cover - compiled
    """``lw[j]``, ``rw[j]`` = lane ``j`` of the wheel words ``wl``, ``wr`` (0/1)."""
    one = np.uint64(1)
    for j in range(lanes(m)):
        sh = np.uint64(j)
        lw[j] = (wl >> sh) & one
        rw[j] = (wr >> sh) & one


@numba.njit(cache=True, nogil=True, inline="always")
def lane_moves(xs, ys, ths, cs, sn, wl, wr, m, P, parity, sc):  # pragma: no cover - compiled
    """Move every lane ``j < m`` (noiseless wheels: lane ``j`` of the wheel words ``wl``/``wr``) and score it
    (``parity[j]``: its phase's parity).

    What :func:`drive` and :func:`score` give, lane by lane, in one SIMD loop: ``sc[j]`` is the score.  The
    wheel bits are taken from the words inside the loop (not first unpacked by :func:`lane_wheels`: one loop and
    one round trip through memory less, about 7 % of a kernel step).

    Every lane takes the pivot's formula of :func:`sim.world.move_cs`, with constants that make it the other
    cases exactly: a straight move is a pivot of chord ``speed * dt`` and angle 0 (``x + d (c * 1 - s * 0)`` is
    ``x + d c`` bit for bit; a heading vector is never exactly -0), standing still one of chord 0, and the
    heading turns only in a pivot.  The two pivots' constants are each other's mirror (:func:`pivot_table`
    checks it), so one row and a sign serve both.  Against both formulas computed and blended per lane, the
    loop is a third faster on AVX2, whose 16 vector registers did not hold both rows of constants
    (docs/performance.md).
    """
    one = np.uint64(1)
    lx = P.light_x
    ly = P.light_y
    d = P.speed * P.dt
    lo = P.lo
    hi = P.hi
    pv = P.pivots
    a0, ch0, h0, g0, c0, s0 = pv[0, 0], pv[0, 1], pv[0, 2], pv[0, 3], pv[0, 4], pv[0, 5]
    for j in range(lanes(m)):
        sh = np.uint64(j)
        lft = ((wl >> sh) & one) != 0
        rgt = ((wr >> sh) & one) != 0
        piv = lft != rgt
        sg = -1.0 if lft else 1.0  # (row 1, the right wheel stopped, is row 0 negated in a, sin(a/2) and sin a)
        chord = ch0 if piv else (d if lft else 0.0)
        hc = h0 if piv else 1.0
        hs = sg * g0 if piv else 0.0
        ca = c0 if piv else 1.0
        sa = sg * s0 if piv else 0.0
        x = xs[j]
        y = ys[j]
        c = cs[j]
        s = sn[j]
        before = dist2(x, y, lx, ly)
        x = x + chord * (c * hc - s * hs)
        y = y + chord * (s * hc + c * hs)
        th = ths[j]
        turned = th + sg * a0
        if turned >= math.pi:
            turned = turned - 2.0 * math.pi
        elif turned < -math.pi:
            turned = turned + 2.0 * math.pi
        if x < lo:
            x = lo
        elif x > hi:
            x = hi
        if y < lo:
            y = lo
        elif y > hi:
            y = hi
        xs[j] = x
        ys[j] = y
        ths[j] = turned if piv else th
        cs[j] = c * ca - s * sa
        sn[j] = s * ca + c * sa
        sc[j] = score(before, dist2(x, y, lx, ly), parity[j])


@numba.njit(cache=True, nogil=True, inline="always")
def record_final(final, sel, c0, m, xs, ys, ths, cs, sn):  # pragma: no cover - compiled
    """``final[sel[c0 + j]]`` = the pose ``(x, y, theta, cos, sin)`` of lane ``j < m`` (a recording's last pose)."""
    for j in range(m):
        g = sel[c0 + j]
        final[g, 0] = xs[j]
        final[g, 1] = ys[j]
        final[g, 2] = ths[j]
        final[g, 3] = cs[j]
        final[g, 4] = sn[j]

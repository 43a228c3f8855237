"""The network's synchronous update restricted to the free nodes of a clamping, compiled.

A *clamping* fixes some nodes (for the robot: the input nodes).  Each free node's truth-table row
is then the OR of a constant part, read from the clamped regulators and the clamped values (the
input word), and a part read from the free regulators of the local state.  :class:`Clamping`
holds the free-regulator positions and shifts once per network; :meth:`Clamping.bases` turns
input words into the constant parts, one row per word.  The numba kernels below evaluate the
update on local states (see :mod:`bnanalysis.state_space`): a whole successor map for exhaustive
work, or a batch of states for sampling and measures.

Examples
--------
>>> from sim.network import BooleanNetwork
>>> net = BooleanNetwork([(1, 2), (0, 2), (0, 1)], [[0, 0, 0, 1], [0, 1, 1, 1], [0, 1, 1, 1]])
>>> cl = Clamping.of(net)
>>> successor_maps(cl, cl.bases(np.zeros((1, 0), np.uint8)))[0].tolist()
[0, 6, 4, 6, 2, 6, 7, 7]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba as nb
import numpy as np

from sim.network import BooleanNetwork

__all__ = ["Clamping", "successor_maps", "step_states", "find_cycles", "orbit"]


@dataclass(frozen=True, eq=False)
class Clamping:
    """The free nodes' update functions of a network with the nodes ``clamped`` held fixed.

    Build it with :meth:`Clamping.of`.

    Attributes
    ----------
    n : int
        Number of network nodes.
    clamped : tuple of int
        Clamped nodes, in word order.
    free : tuple of int
        Free nodes in increasing order (local bit ``a`` = node ``free[a]``).
    nf : ndarray of shape (f,), dtype=int64
        Number of free regulators of each free node.
    pos : ndarray of shape (f, kmax), dtype=int64
        Local bit of each free regulator (first ``nf[a]`` entries used).
    sh : ndarray of shape (f, kmax), dtype=int64
        Its shift in the truth-table row (first regulator = most significant bit).
    ncl : ndarray of shape (f,), dtype=int64
        Number of clamped regulators.
    cpos : ndarray of shape (f, kmax), dtype=int64
        Index into the word of each clamped regulator.
    csh : ndarray of shape (f, kmax), dtype=int64
        Its shift in the row.
    tab : ndarray of shape (f, 2**kmax), dtype=uint8
        Truth tables of the free nodes.
    """

    n: int
    clamped: tuple[int, ...]
    free: tuple[int, ...]
    nf: np.ndarray
    pos: np.ndarray
    sh: np.ndarray
    ncl: np.ndarray
    cpos: np.ndarray
    csh: np.ndarray
    tab: np.ndarray

    @classmethod
    def of(cls, net: BooleanNetwork, clamped: Sequence[int] = ()) -> Clamping:
        """The clamping of ``net`` holding ``clamped`` (node indices, assumed valid and distinct)."""
        clamped = tuple(int(j) for j in clamped)
        where = {j: q for q, j in enumerate(clamped)}
        free = tuple(i for i in range(net.n) if i not in where)
        local = {node: a for a, node in enumerate(free)}
        f = len(free)
        kmax = max((len(net.regulators[i]) for i in free), default=0)
        nf = np.zeros(f, np.int64)
        ncl = np.zeros(f, np.int64)
        pos = np.zeros((f, max(kmax, 1)), np.int64)
        sh = np.zeros_like(pos)
        cpos = np.zeros_like(pos)
        csh = np.zeros_like(pos)
        tab = np.zeros((f, 1 << kmax), np.uint8)
        for a, i in enumerate(free):
            regs = net.regulators[i]
            k = len(regs)
            for j, r in enumerate(regs):
                if r in where:
                    cpos[a, ncl[a]] = where[r]
                    csh[a, ncl[a]] = k - 1 - j
                    ncl[a] += 1
                else:
                    pos[a, nf[a]] = local[r]
                    sh[a, nf[a]] = k - 1 - j
                    nf[a] += 1
            tab[a, : 1 << k] = net.tables[i]
        return cls(net.n, clamped, free, nf, pos, sh, ncl, cpos, csh, tab)

    @property
    def n_free(self) -> int:
        """Number of free nodes f."""
        return len(self.free)

    def bases(self, words: np.ndarray) -> np.ndarray:
        """Constant row parts for input words.

        Parameters
        ----------
        words : ndarray of shape (W, len(clamped)), {0, 1}
            One word per row, bits in the order of :attr:`clamped`.

        Returns
        -------
        ndarray of shape (W, f), dtype=int64
        """
        w = np.asarray(words, dtype=np.int64)
        w = w.reshape(w.shape[0] if w.ndim == 2 else 1, len(self.clamped))
        out = np.zeros((w.shape[0], self.n_free), np.int64)
        for a in range(self.n_free):
            for q in range(int(self.ncl[a])):
                out[:, a] |= w[:, self.cpos[a, q]] << self.csh[a, q]
        return out


@nb.njit(cache=True, inline="always")
def _next(s, base, nf, pos, sh, tab):
    ns = np.int64(0)
    for a in range(nf.shape[0]):
        r = base[a]
        for j in range(nf[a]):
            r |= ((s >> pos[a, j]) & 1) << sh[a, j]
        ns |= np.int64(tab[a, r]) << a
    return ns


_BLOCK = 1 << 12


@nb.njit(cache=True, parallel=True)
def _successor_maps(bases, nf, pos, sh, tab, f):
    W = bases.shape[0]
    S = np.int64(1) << f
    out = np.empty((W, S), np.int32)
    nblk = (S + _BLOCK - 1) // _BLOCK
    for b in nb.prange(W * nblk):
        w = b // nblk
        lo = (b % nblk) * _BLOCK
        hi = min(lo + _BLOCK, S)
        base = bases[w]
        for s in range(lo, hi):
            out[w, s] = _next(s, base, nf, pos, sh, tab)
    return out


@nb.njit(cache=True, parallel=True)
def _step_states(states, bases, which, nf, pos, sh, tab):
    out = np.empty(states.shape[0], np.int64)
    for i in nb.prange(states.shape[0]):
        out[i] = _next(states[i], bases[which[i]], nf, pos, sh, tab)
    return out


# ---------------------------------------------------------------------------- bit-sliced successor maps
# 64 consecutive local states s = 64 q + t are evaluated at once: bit t of a uint64 "lane vector"
# is the value in state 64 q + t.  Local bit p < 6 of the state has the fixed lane pattern _LOW[p];
# a bit p >= 6 is constant over the 64 lanes (bit p - 6 of q).  Each free node's function of its
# free regulators (the clamped ones resolved by the word, :func:`_effective`) is evaluated on the
# lane vectors by a multiplexer tree, and the f result vectors are transposed back to 64 ints.
_LOW = np.array(
    [0xAAAAAAAAAAAAAAAA, 0xCCCCCCCCCCCCCCCC, 0xF0F0F0F0F0F0F0F0, 0xFF00FF00FF00FF00, 0xFFFF0000FFFF0000, 0xFFFFFFFF00000000],
    dtype=np.uint64,
)
_QB = 64  # groups of 64 states per parallel task
#: Above this many free regulators per node the multiplexer tree (2**k work) loses to the per-state kernel.
SLICED_MAX_K = 8


@nb.njit(cache=True)
def _effective(bases, nf, sh, tab):
    """Truth tables over the free regulators only (bit j of the index = free regulator j), per word."""
    W, f = bases.shape
    kmax = 0
    for a in range(f):
        kmax = max(kmax, nf[a])
    eff = np.zeros((W, f, 1 << kmax), np.uint8)
    for w in range(W):
        for a in range(f):
            for r in range(1 << nf[a]):
                row = bases[w, a]
                for j in range(nf[a]):
                    row |= ((r >> j) & 1) << sh[a, j]
                eff[w, a, r] = tab[a, row]
    return eff


@nb.njit(cache=True, parallel=True)
def _successor_maps_sliced(eff, nf, pos, f, low):
    W = eff.shape[0]
    S = np.int64(1) << f
    out = np.empty((W, S), np.int32)
    nq = max(S >> 6, 1)
    lanes = min(S, 64)
    nblk = (nq + _QB - 1) // _QB
    allones = np.uint64(0xFFFFFFFFFFFFFFFF)
    zero = np.uint64(0)
    M = eff.shape[2]
    for b in nb.prange(W * nblk):
        w = b // nblk
        q0 = (b % nblk) * _QB
        q1 = min(q0 + _QB, nq)
        vals = np.empty(M, np.uint64)
        X = np.empty(M, np.uint64)
        res = np.empty(f, np.uint64)
        acc = np.empty(64, np.int64)
        for q in range(q0, q1):
            for a in range(f):
                k = nf[a]
                for j in range(k):
                    p = pos[a, j]
                    if p < 6:
                        X[j] = low[p]
                    elif (q >> (p - 6)) & 1:
                        X[j] = allones
                    else:
                        X[j] = zero
                for r in range(1 << k):
                    vals[r] = allones if eff[w, a, r] else zero
                for j in range(k - 1, -1, -1):  # resolve free regulator j: vals[r] <- X_j ? vals[r + h] : vals[r]
                    h = 1 << j
                    x = X[j]
                    nx_ = ~x
                    for r in range(h):
                        vals[r] = (x & vals[r + h]) | (nx_ & vals[r])
                res[a] = vals[0]
            for t in range(64):
                acc[t] = 0
            for a in range(f):
                r = res[a]
                for t in range(64):
                    acc[t] |= np.int64((r >> np.uint64(t)) & np.uint64(1)) << a
            s0 = q << 6
            for t in range(lanes):
                out[w, s0 + t] = acc[t]
    return out


def successor_maps(cl: Clamping, bases: np.ndarray, *, kernel: str = "auto") -> np.ndarray:
    """The synchronous successor of every local state, for every word.

    Parameters
    ----------
    cl : Clamping
    bases : ndarray of shape (W, f), dtype=int64
        From :meth:`Clamping.bases`.
    kernel : {"auto", "sliced", "reference"}, default="auto"
        ``"sliced"`` evaluates 64 states at once on bit vectors; ``"reference"`` evaluates one
        state at a time (readable; the tests check that both agree).  ``"auto"`` uses the sliced
        kernel unless a node has more than :data:`SLICED_MAX_K` free regulators.

    Returns
    -------
    ndarray of shape (W, 2**f), dtype=int32
        ``out[w, s]`` is the local successor of local state ``s`` under word ``w`` (f <= 31).
    """
    bases = np.ascontiguousarray(bases, np.int64)
    f = cl.n_free
    if kernel == "auto":
        kernel = "sliced" if f and int(cl.nf.max()) <= SLICED_MAX_K else "reference"
    if kernel == "sliced" and f:
        eff = _effective(bases, cl.nf, cl.sh, cl.tab)
        return _successor_maps_sliced(eff, cl.nf, cl.pos, np.int64(f), _LOW)
    return _successor_maps(bases, cl.nf, cl.pos, cl.sh, cl.tab, np.int64(f))


def step_states(cl: Clamping, bases: np.ndarray, states: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
    """One synchronous step of many local states.

    Parameters
    ----------
    cl : Clamping
    bases : ndarray of shape (W, f), dtype=int64
    states : ndarray of shape (M,), dtype=int64
        Local states (f <= 62).
    which : ndarray of shape (M,), dtype=int64, optional
        Row of ``bases`` (the word) for each state; default all 0.

    Returns
    -------
    ndarray of shape (M,), dtype=int64
    """
    states = np.ascontiguousarray(states, np.int64)
    which = np.zeros(states.shape[0], np.int64) if which is None else np.ascontiguousarray(which, np.int64)
    return _step_states(states, np.ascontiguousarray(bases, np.int64), which, cl.nf, cl.pos, cl.sh, cl.tab)


@nb.njit(cache=True, parallel=True)
def _find_cycles(states, base, nf, pos, sh, tab, max_steps):
    M = states.shape[0]
    rep = np.empty(M, np.int64)
    period = np.empty(M, np.int64)
    transient = np.empty(M, np.int64)
    for i in nb.prange(M):
        x0 = states[i]
        # Brent: the period lam
        power = np.int64(1)
        lam = np.int64(1)
        tort = x0
        hare = _next(x0, base, nf, pos, sh, tab)
        steps = np.int64(1)
        while tort != hare and steps <= max_steps:
            if power == lam:
                tort = hare
                power *= 2
                lam = 0
            hare = _next(hare, base, nf, pos, sh, tab)
            lam += 1
            steps += 1
        if tort != hare:
            rep[i] = -1
            period[i] = -1
            transient[i] = -1
            continue
        # the transient mu: hare lam steps ahead of tort, both from x0
        tort = x0
        hare = x0
        for _ in range(lam):
            hare = _next(hare, base, nf, pos, sh, tab)
        mu = np.int64(0)
        while tort != hare:
            tort = _next(tort, base, nf, pos, sh, tab)
            hare = _next(hare, base, nf, pos, sh, tab)
            mu += 1
        best = hare
        y = _next(hare, base, nf, pos, sh, tab)
        for _ in range(lam - 1):
            if y < best:
                best = y
            y = _next(y, base, nf, pos, sh, tab)
        rep[i] = best
        period[i] = lam
        transient[i] = mu
    return rep, period, transient


@nb.njit(cache=True)
def _orbit(x, period, base, nf, pos, sh, tab):
    out = np.empty(period, np.int64)
    for q in range(period):
        out[q] = x
        x = _next(x, base, nf, pos, sh, tab)
    return out


def find_cycles(cl: Clamping, base: np.ndarray, states: np.ndarray, max_steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Iterate local states until they cycle (Brent's algorithm), under one word.

    Parameters
    ----------
    cl : Clamping
    base : ndarray of shape (f,), dtype=int64
        One row of :meth:`Clamping.bases`.
    states : ndarray of shape (M,), dtype=int64
        Initial local states.
    max_steps : int
        Give up on a state after this many steps of the period search.

    Returns
    -------
    rep : ndarray of shape (M,), dtype=int64
        Smallest local state of the cycle reached (-1 where ``max_steps`` ran out).
    period : ndarray of shape (M,), dtype=int64
        Its length (-1 likewise).
    transient : ndarray of shape (M,), dtype=int64
        Steps from the initial state to the first state on the cycle (-1 likewise).
    """
    return _find_cycles(
        np.ascontiguousarray(states, np.int64), np.ascontiguousarray(base, np.int64), cl.nf, cl.pos, cl.sh, cl.tab, np.int64(max_steps)
    )


def orbit(cl: Clamping, base: np.ndarray, state: int, length: int) -> np.ndarray:
    """``length`` successive local states from ``state`` (included): ndarray of shape (length,), int64."""
    return _orbit(np.int64(state), np.int64(length), np.ascontiguousarray(base, np.int64), cl.nf, cl.pos, cl.sh, cl.tab)

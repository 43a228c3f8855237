"""The batch kernels' data types and call helpers: the network in the kernel's form, an evaluation's
result, the records a compiled run fills, and how a compiled function is entered and interrupted.

Shared by :mod:`sim.kernel` (bit-sliced; every update scheme), :mod:`sim.incremental` and the task
kernels, so that none of them imports another's module.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from sim.coupling import Coupling
from sim.network import BooleanNetwork
from sim.scoring import errors_from_sums

__all__ = ["BOUND_MARGIN", "KernelNetwork", "kernel_network", "Evaluation", "entry_point", "interruptible", "Options", "errors_of"]

#: Margin of the early-rejection test: E values differing by less are treated as equal, far above
#: float rounding (~1e-15) and far below any real difference of two mean errors over <= 10^4-step trials.
BOUND_MARGIN = 1e-9


@dataclass(frozen=True)
class KernelNetwork:
    """A network in the kernel's form: padded regulators, in-degrees, truth tables as 0/~0 word masks."""

    regs: np.ndarray  # (N, Kmax) int64
    k: np.ndarray  # (N,) int64
    tables: np.ndarray  # (N, 2**Kmax) uint8
    free: np.ndarray  # (F,) int64: nodes updated by the network (all but the coupled inputs)

    @property
    def n(self) -> int:
        """Number of nodes."""
        return self.k.size


def kernel_network(net: BooleanNetwork, coupling: Coupling) -> KernelNetwork:
    """Convert ``net`` for the kernel under ``coupling`` (checks that the coupled nodes exist)."""
    coupling.check(net.n)
    regs, k, tabs = net.padded()
    # a writable copy, as the design's evaluator (which edits regs in place) holds: numba types an array's
    # writability into the signature, so one kind of array means one compiled specialisation of the kernel
    regs = np.array(regs)
    inputs = set(coupling.input_nodes)
    free = np.array([i for i in range(net.n) if i not in inputs], dtype=np.int64)
    return KernelNetwork(regs, k, np.array(tabs, dtype=np.uint8), free)


@dataclass(frozen=True)
class Evaluation:
    """Result of :func:`evaluate`.

    Attributes
    ----------
    errors : ndarray of shape (n,), float64, or None when rejected early
    sums : ndarray of shape (n, P), int64  (phase score sums; partial when rejected)
    reads : ndarray of shape (n, N, 2**Kmax), bool, or None  (``reads[j, i, r]``: trial j read entry (i, r))
    rejected : bool  (stopped because the error lower bound exceeded ``bound``)
    steps_simulated : int  (trial-steps actually simulated)
    """

    errors: np.ndarray | None
    sums: np.ndarray
    reads: np.ndarray | None
    rejected: bool
    steps_simulated: int

    @property
    def reads_any(self) -> np.ndarray | None:
        """Entries read by any trial, bool array of shape (N, 2**Kmax)."""
        return None if self.reads is None else self.reads.any(axis=0)

    @property
    def mean_error(self) -> float:
        """Mean error over the trials (``inf`` when rejected early)."""
        return float(np.mean(self.errors)) if self.errors is not None else float("inf")


def entry_point(compiled, args):
    """The compiled entry of the numba function ``compiled`` for the types of ``args`` (compiled or loaded now if needed).

    Calling it skips numba's type dispatch of every call (tens of microseconds for arguments that are
    records), so call it only with arguments of exactly these types -- the hot loops that use it keep
    their records and change only scalars of the same type between calls.
    """
    sig = tuple(compiled.typeof_pyval(a) for a in args)
    if sig not in compiled.overloads:
        compiled.compile(sig)
    return compiled.overloads[sig].entry_point


def interruptible(compiled, *args):
    """Call a compiled function; a Ctrl-C that arrives inside it comes out as KeyboardInterrupt.

    (numba reports a signal received during a nopython call as ``SystemError: ... returned a result
    with an exception set`` whose cause is the KeyboardInterrupt.)
    """
    try:
        return compiled(*args)
    except SystemError as exc:
        if isinstance(exc.__cause__, KeyboardInterrupt) or isinstance(exc.__context__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        raise


Options = namedtuple("Options", ["sel", "track", "reads", "use_bound", "lb_start", "bound_total"])
Options.__doc__ = """Which trials (``sel``), read tracking into ``reads``, early rejection at ``bound_total``."""


def errors_of(sums: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """:func:`sim.scoring.errors_from_sums`, bit for bit; compiled (:func:`sim._kernels.primitives.errors_of_sums`) for fewer than 8 phases."""
    from sim._kernels.primitives import errors_of_sums  # (numba: imported by the first call, not by this module)

    if 0 < coef.shape[1] < 8 and sums.shape == coef.shape and sums.dtype == np.int64 and coef.dtype == np.float64:
        return errors_of_sums(sums, coef)
    return errors_from_sums(sums, coef)

"""The compiled batch kernel of the paper's task: many trials of one network at once (numba).

Trials run in lock-step in groups of up to 64: the BN state is *bit-sliced*, one 64-bit word per
node whose bit ``j`` is that node's value in trial ``j``, so one synchronous update of every trial
costs ``2**k - 1`` word-wide multiplexers per node.  The loop is the one kernel of every task
(:mod:`sim._kernels.composed`), composed here from the parts of :class:`sim.tasks.ClapLight`: its
sensors and kinematics call the physics functions of :mod:`sim.world`, compiled from the same source
the readable reference (:mod:`sim.reference`) runs, so both do identical floating-point work and agree
bit for bit (tests check it).  Under an update scheme other than the paper's (a batch with ``draws``,
:mod:`sim.update`) only the update step differs: :func:`sim._kernels.update_kernel.scheme_update`.

Two entry points share one loop:

* :func:`simulate` records everything (a :class:`sim.trace.Trace`), for recordings and analysis;
* :func:`evaluate` only accumulates phase score sums, and can (a) record which truth-table entries
  any trial read, and (b) stop as soon as a lower bound of the mean error exceeds a given bound
  (early rejection in the design loop).  Both are exact: see :mod:`design.descent`.

They take the paper's coupling and world as arguments; :func:`paper_task` is the task object they run.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sim.coupling import Coupling
from sim.network import BooleanNetwork
from sim.task_config import TaskConfig
from sim.trace import Trace
from sim.trials import TrialBatch, TrialSpec
from sim.world import WorldConfig

__all__ = ["simulate", "evaluate", "errors_of", "paper_task", "Evaluation", "KernelNetwork", "kernel_network", "FULL"]

from sim._kernels.kernel_types import BOUND_MARGIN, Evaluation, KernelNetwork, Options, entry_point, errors_of, interruptible, kernel_network  # noqa: F401 (re-exported)
from sim._kernels.primitives import FULL, pivot_table  # noqa: F401 (re-exported: FULL is a lane mask with every one of the 64 lanes set)

_TASKS: dict[tuple, object] = {}
_MAX_TASKS = 16
_LAST: list = [None]  # (coupling, world, trials, task) of the last call: an evaluation loop passes the same objects


def paper_task(coupling: Coupling | None = None, world: WorldConfig | None = None, trials: TaskConfig | None = None):
    """The :class:`sim.tasks.ClapLight` of ``coupling``, ``world`` and ``trials`` (defaults: the paper's), one object per
    distinct configuration (its composed kernel and kept arguments live on it)."""
    last = _LAST[0]
    if last is not None and last[0] is coupling and last[1] is world and last[2] is trials:
        return last[3]
    from sim.tasks.clap_light import ClapLight

    c, w, t = coupling or Coupling(), world or WorldConfig(), trials or TaskConfig()
    key = (c, w, t)
    try:
        task = _TASKS.get(key)
    except TypeError:  # (an unhashable configuration: a task of its own)
        return ClapLight(world=w, trials=t, coupling=c)
    if task is None:
        if len(_TASKS) >= _MAX_TASKS:
            _TASKS.clear()
        task = _TASKS[key] = ClapLight(world=w, trials=t, coupling=c)
    _LAST[0] = (coupling, world, trials, task)
    return task


def record_steps(kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, step_reads: np.ndarray | None = None):
    """``(sums, record)``: every trial of ``batch`` recorded by the kernel (a :class:`sim._kernels.composed.CRecord`);
    ``step_reads`` (T + 1, N, 2**Kmax) uint64, under an update scheme: filled with each step's reads (the stored
    trajectories of :mod:`sim.incremental`)."""
    sums, _, _, _, rec, _ = paper_task(coupling, world)._kernel_call(kn, batch, record=True, track=step_reads is not None, bound=None,
                                                                     step_reads=step_reads)
    return sums, rec


def simulate(
    net: BooleanNetwork,
    specs: Sequence[TrialSpec] | TrialBatch,
    *,
    coupling: Coupling | None = None,
    world: WorldConfig | None = None,
    task: TaskConfig | None = None,
    update=None,
) -> Trace:
    """Run every trial with the compiled kernel and record everything (same result as :func:`sim.reference.run_reference`).

    ``update`` (a :class:`sim.update.UpdateScheme`, default synchronous) applies to a list of specs;
    a :class:`TrialBatch` carries its own (``batch.draws``).
    """
    return paper_task(coupling, world, task).simulate(net, specs, update=update)


def evaluate(
    kn: KernelNetwork,
    batch: TrialBatch,
    coupling: Coupling,
    world: WorldConfig,
    *,
    track_reads: bool = False,
    bound: float | None = None,
    trials: np.ndarray | None = None,
    known_lb: float = 0.0,
) -> Evaluation:
    """Phase score sums (and errors) of ``batch`` under the network ``kn``.

    Parameters
    ----------
    kn : KernelNetwork
        From :func:`kernel_network`; its ``tables``/``regs`` may be edited in place between calls.
    track_reads : bool, default=False
        Also return, per trial, which truth-table entries it read.
    bound : float, optional
        Stop as soon as a lower bound of the *mean* error over the batch exceeds ``bound``
        (+ :data:`BOUND_MARGIN`); the result then has ``rejected=True`` and ``errors=None``.  A
        network whose exact mean error is ``<= bound`` is never rejected.
    trials : ndarray of int, optional
        Simulate only these trials (the rows of ``sums``/``reads`` of the others are zero and
        ``errors`` is None); the caller knows the others' results.
    known_lb : float, default=0.0
        With ``bound`` and ``trials``: the sum of the errors of the trials not simulated, so the
        bound covers the whole batch.

    A batch with update draws (``batch.draws``, see :mod:`sim.update`) is updated by :func:`sim._kernels.update_kernel.scheme_update`.
    """
    return paper_task(coupling, world).evaluate(kn, batch, track_reads=track_reads, bound=bound, trials=trials, known_lb=known_lb)

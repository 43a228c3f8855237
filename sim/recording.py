"""Record trials of a network to an MCAP run file (simulate with the kernel, write with :mod:`logs`).

The recording holds everything needed to re-run and analyse it: the network, the world, task and
coupling configurations, every trial spec, the seed and the package version in ``/meta``, and
every step of every trial.  :func:`rerun_recording` rebuilds the trials from a recording alone.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from logs.errors import ParameterError
from logs.logfile import package_version
from logs.run import RunWriter, read_run, step_rows
from sim.coupling import Coupling
from sim.network import BooleanNetwork
from sim.network_io import network_from_dict, network_to_dict
from sim.task import TaskConfig
from sim.trace import Trace
from sim.trials import TrialSpec
from sim.update import UpdateScheme
from sim.world import WorldConfig

__all__ = ["record_run", "trial_summary", "config_from_meta", "update_from_meta", "rerun_recording"]


def trial_summary(trace: Trace, specs: Sequence[TrialSpec]) -> list[dict[str, Any]]:
    """Per trial: E, and the shares of moves towards the light before and away from it after the first clap."""
    out = []
    for j, spec in enumerate(specs):
        s = trace.score[j].astype(float)
        c = spec.claps[0] if spec.claps else trace.steps
        before = s[:c].mean() if c > 0 else float("nan")
        after = s[c:].mean() if c < trace.steps else float("nan")
        out.append({"trial": j, "error": float(trace.errors[j]), "phototaxis": float(before), "antiphototaxis": float(after)})
    return out


REFERENCE_STEPS = 20_000
"""Up to this many robot-steps (trials x steps), :func:`record_run` runs the readable reference runner
(:func:`sim.reference.run_reference`), which agrees with the compiled kernel bit for bit: a short
recording then costs less than loading the compiled kernel (numba's start-up takes seconds, and
minutes on a cold cache)."""


def _simulate(net, specs, *, coupling, world, task, update, reference: bool) -> Trace:
    if reference:
        from sim.reference import run_reference

        return run_reference(net, specs, coupling=coupling, world=world, task=task, update=update)
    from sim.kernel import simulate

    return simulate(net, specs, coupling=coupling, world=world, task=task, update=update)


def record_run(
    net: BooleanNetwork,
    specs: Sequence[TrialSpec],
    path: str | os.PathLike,
    *,
    coupling: Coupling | None = None,
    world: WorldConfig | None = None,
    task: TaskConfig | None = None,
    seed: int | None = None,
    extra_meta: dict | None = None,
    overwrite: bool = False,
    progress: Callable[[int], None] | None = None,
    trials_per_block: int = 16,
    playback: bool | None = None,
    update: UpdateScheme | None = None,
    runner: str = "auto",
) -> tuple[Path, list[dict[str, Any]]]:
    """Simulate ``specs`` with the kernel and record every step to ``path``.

    ``playback`` is the :class:`logs.run.RunWriter` switch of the per-step Foxglove channels
    (``None``: on for the trials within the first ``logs.run.PLAYBACK_AUTO_STEPS`` steps; ``True``:
    every trial; ``False``: none).

    ``runner`` is ``'kernel'`` (the compiled kernel), ``'reference'`` (the readable runner, identical
    results) or ``'auto'``: the reference up to :data:`REFERENCE_STEPS` robot-steps, else the kernel.

    Returns
    -------
    path : Path
    summary : list of dict
        One per trial (see :func:`trial_summary`).
    """
    coupling = coupling or Coupling()
    world = world or WorldConfig()
    task = task or TaskConfig()
    coupling.check(net.n)
    if runner not in ("auto", "kernel", "reference"):
        raise ParameterError(f"The 'runner' parameter must be 'auto', 'kernel' or 'reference'; got {runner!r}.")
    reference = runner == "reference" or (runner == "auto" and len(specs) * task.steps <= REFERENCE_STEPS)
    meta = {
        "kind": "bnrobotics.run",
        "package_version": package_version(),
        "seed": seed,
        "world": world.to_dict(),
        "task": task.to_dict(),
        "coupling": coupling.to_dict(),
        "update": (update or UpdateScheme()).to_dict(),
        "n_trials": len(specs),
        "steps": task.steps,
        "specs": [s.to_dict() for s in specs],
        **(extra_meta or {}),
    }
    summary: list[dict[str, Any]] = []
    with RunWriter(
        path, meta=meta, network=network_to_dict(net), n_nodes=net.n, dt=world.dt, overwrite=overwrite,
        arena=(0.0, 0.0, world.arena_size, world.arena_size), light=(world.light_x, world.light_y), playback=playback,
    ) as w:
        for b0 in range(0, len(specs), trials_per_block):
            chunk = list(specs[b0 : b0 + trials_per_block])
            tr = _simulate(net, chunk, coupling=coupling, world=world, task=task, update=update, reference=reference)
            ids = np.arange(b0, b0 + len(chunk))
            w.write_steps(step_rows(tr.states, tr.pose, tr.sector, tr.sound, tr.left, tr.right, tr.score, trials=ids))
            for j, (spec, row) in enumerate(zip(chunk, trial_summary(tr, chunk))):
                w.write_trial(
                    {
                        "trial": int(b0 + j),
                        "pos_x": spec.x,
                        "pos_y": spec.y,
                        "heading": spec.heading,
                        "clap_step": spec.claps[0] if spec.claps else None,
                        "perturb_step": spec.perturb_step or None,
                        "perturb_angle": spec.perturb_angle if spec.perturb_step else None,
                        "error": row["error"],
                        "claps": list(spec.claps),
                        "phototaxis": row["phototaxis"],
                        "antiphototaxis": row["antiphototaxis"],
                        "noise_seed": spec.noise_seed,
                        "final_x": float(tr.final_pose[j, 0]),
                        "final_y": float(tr.final_pose[j, 1]),
                        "final_heading": float(tr.final_pose[j, 2]),
                    }
                )
                summary.append({**row, "trial": int(b0 + j)})
            if progress is not None:
                progress(len(chunk))
    return Path(path), summary


def config_from_meta(meta: dict) -> tuple[WorldConfig, TaskConfig, Coupling, list[TrialSpec]]:
    """The configuration and trial specs stored in a recording's ``/meta``."""
    return (
        WorldConfig.from_dict(meta["world"]),
        TaskConfig.from_dict(meta["task"]),
        Coupling.from_dict(meta["coupling"]),
        [TrialSpec.from_dict(s) for s in meta["specs"]],
    )


def update_from_meta(meta: dict) -> UpdateScheme:
    """The update scheme stored in a recording's ``/meta`` (synchronous when absent: older recordings)."""
    return UpdateScheme.from_dict(meta.get("update"))


def rerun_recording(path: str | os.PathLike) -> tuple[BooleanNetwork, Trace]:
    """Re-simulate a recording from what it stores (network, configuration, specs)."""
    run = read_run(path)
    net = network_from_dict(run.network)
    world, task, coupling, specs = config_from_meta(run.meta)
    from sim.kernel import simulate

    return net, simulate(net, specs, coupling=coupling, world=world, task=task, update=update_from_meta(run.meta))

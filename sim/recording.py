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

from logs.logfile import package_version
from logs.run import RunWriter, read_run, step_rows
from sim.coupling import Coupling, resolve_coupling
from sim.kernel import simulate
from sim.network import BooleanNetwork
from sim.network_io import network_from_dict, network_to_dict
from sim.task import TaskConfig
from sim.trace import Trace
from sim.trials import TrialSpec
from sim.world import WorldConfig

__all__ = ["record_run", "trial_summary", "config_from_meta", "rerun_recording"]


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
) -> tuple[Path, list[dict[str, Any]]]:
    """Simulate ``specs`` with the kernel and record every step to ``path``.

    Returns
    -------
    path : Path
    summary : list of dict
        One per trial (see :func:`trial_summary`).
    """
    coupling = coupling if coupling is not None else resolve_coupling(net)
    world = world or WorldConfig()
    task = task or TaskConfig()
    coupling.check(net.n)
    meta = {
        "kind": "bnrobotics.run",
        "package_version": package_version(),
        "seed": seed,
        "world": world.to_dict(),
        "task": task.to_dict(),
        "coupling": coupling.to_dict(),
        "roles": {role: list(names) for role, names in coupling.node_names(net.names).items()},
        "n_trials": len(specs),
        "steps": task.steps,
        "specs": [s.to_dict() for s in specs],
        **(extra_meta or {}),
    }
    summary: list[dict[str, Any]] = []
    with RunWriter(
        path, meta=meta, network=network_to_dict(net), n_nodes=net.n, dt=world.dt, overwrite=overwrite,
        arena=(0.0, 0.0, world.arena_size, world.arena_size), light=(world.light_x, world.light_y),
    ) as w:
        for b0 in range(0, len(specs), trials_per_block):
            chunk = list(specs[b0 : b0 + trials_per_block])
            tr = simulate(net, chunk, coupling=coupling, world=world, task=task)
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


def rerun_recording(path: str | os.PathLike) -> tuple[BooleanNetwork, Trace]:
    """Re-simulate a recording from what it stores (network, configuration, specs)."""
    run = read_run(path)
    net = network_from_dict(run.network)
    world, task, coupling, specs = config_from_meta(run.meta)
    return net, simulate(net, specs, coupling=coupling, world=world, task=task)

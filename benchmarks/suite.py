"""``bnrobot bench``: every speed target of the toolkit measured in one run.

Ratios measured in one run are more trustworthy than absolute times on a busy machine.  Figures
go in ``docs/performance.md``.
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["run_bench", "bench_runners", "bench_design"]


def _best(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


SCHEME_ROWS = (("random_order", "random-order"), ("random_node", "random-node"), ("count_5", "count:5"), ("noisy", "noisy:0.01"))
"""The update schemes whose kernel rate :func:`bench_runners` measures beside the synchronous one."""


def bench_runners(*, ref_trials: int = 3, trials: int = 30, steps: int = 1000, repeat: int = 5) -> dict:
    """Robot-steps per second of the reference runner and of the kernel (one network, one core)."""
    from sim import Coupling, TaskConfig, WorldConfig, batch_of, evaluate, kernel_network, make_trials, random_network, run_reference, simulate

    from design.config import paper_clap_range

    c, w, task = Coupling(), WorldConfig(), TaskConfig(steps=steps, clap_range=paper_clap_range(steps))
    net = random_network(20, 3, rng=11).with_roles(inputs=c.input_nodes, outputs=c.output_nodes)
    specs = make_trials(trials, task, 20, 5)
    batch = batch_of(specs, steps, w)
    kn = kernel_network(net, c)
    evaluate(kn, batch, c, w)
    simulate(net, specs[:2], task=task)
    t_ref = _best(lambda: run_reference(net, specs[:ref_trials], task=task), 1)
    t_ker = _best(lambda: evaluate(kn, batch, c, w), repeat)
    t_rec = _best(lambda: simulate(net, specs, task=task), repeat)
    from sim.update import UpdateScheme

    scheme_rates = {}
    for label, text in SCHEME_ROWS:
        sb = batch_of(specs, steps, w, update=UpdateScheme.parse(text))  # sim._kernels.update_kernel's update in the same kernel
        evaluate(kn, sb, c, w)
        scheme_rates[label] = trials * steps / _best(lambda: evaluate(kn, sb, c, w), repeat)
    ref_rate = ref_trials * steps / t_ref
    ker_rate = trials * steps / t_ker
    return {
        **{f"scheme_{label}_steps_per_s": rate for label, rate in scheme_rates.items()},
        **{f"scheme_{label}_over_kernel": rate / ker_rate for label, rate in scheme_rates.items()},
        "reference_steps_per_s": ref_rate,
        "kernel_steps_per_s": ker_rate,
        "kernel_recording_steps_per_s": trials * steps / t_rec,
        "kernel_over_reference": ker_rate / ref_rate,
    }


def bench_design(iterations: tuple[int, int] = (5000, 20000)) -> dict:
    """One design run of the paper's length (30 training trials) on one core, with and without shortcuts' share."""
    from design.config import DesignConfig, paper_schedule
    from design.descent import run_descent

    cfg = DesignConfig(schedule=paper_schedule(iterations))
    run_descent(DesignConfig(schedule=paper_schedule((20, 20))), 1)  # compile
    t = time.perf_counter()
    res = run_descent(cfg, 1)
    secs = time.perf_counter() - t
    return {
        "iterations": sum(iterations),
        "design_seconds": secs,
        "saved_fraction": res.saved_fraction,
        "final_error": res.error,
        "campaign_projection_seconds_2_cores": 30 * secs / 2,
    }


SIZES = {
    "full": dict(runner_steps=1000, runner_trials=30, repeat=5, mcap_steps=1_000_000, playback_steps=200_000,
                 design=(5000, 20000), nb=dict(networks=3, n_train=30, steps=1000), landscape_large=True,
                 view=((1, 100_000), (100, 1000)), startup_repeat=3, cold=None, startup_nodes=20),
    "quick": dict(runner_steps=200, runner_trials=30, repeat=2, mcap_steps=100_000, playback_steps=20_000,
                  design=(500, 2000), nb=dict(networks=1, n_train=30, steps=200), landscape_large=False,
                  view=((1, 10_000), (10, 1000)), startup_repeat=1, cold=(), startup_nodes=20),
    "tiny": dict(runner_steps=40, runner_trials=4, repeat=1, mcap_steps=5_000, playback_steps=2_000,
                 design=(10, 20), nb=dict(networks=1, n_train=2, steps=40), landscape_large=False,
                 view=((2, 50),), startup_repeat=1, cold=(("--help",),), startup_nodes=10),
}
"""Problem sizes of ``bnrobot bench`` (full: the targets' sizes), ``--quick`` (a smoke run) and the tests' ``tiny``."""


def bench_view(cases=((1, 100_000), (100, 1000)), *, repeat: int = 3, tmpdir=None) -> dict:
    """Whole-process ``bnrobot view`` of recordings of ``trials x steps`` (target: 100 x 1000 in <= 5 s).

    With more than one trial the same recording is also viewed with ``--all-trials`` (every trial in
    full detail, what ``view`` did before the batched overview), once, in the same run.
    """
    from benchmarks.startup import _bnrobot, _env, whole_process
    from design.config import paper_clap_range
    from sim import Coupling, TaskConfig, make_trials, random_network
    from sim.recording import record_run

    out = {}
    c = Coupling()
    net = random_network(20, 3, rng=11).with_roles(inputs=c.input_nodes, outputs=c.output_nodes)
    with tempfile.TemporaryDirectory() as tmp:
        for trials, steps in cases:
            task = TaskConfig(steps=steps, clap_range=paper_clap_range(steps))
            path, _ = record_run(net, make_trials(trials, task, 20, 0), Path(tmp) / f"v{trials}x{steps}.mcap", task=task)
            cmd = _bnrobot("view", str(path), "--force", "-q", "--out", str(Path(tmp) / "v.rrd"))
            got = whole_process(cmd, repeat=repeat, env=_env())
            row = {"trials": trials, "steps": steps, "seconds": got["seconds"], "target_s": 5.0 if trials * steps >= 100_000 else None}
            if trials > 1:  # the same recording with every trial in full detail (as before the overview), in the same run
                full = whole_process(cmd + ["--all-trials"], repeat=1, env=_env())
                row |= {"all_trials_seconds": full["seconds"], "all_trials_over_default": full["seconds"] / max(got["seconds"], 1e-9)}
            out[f"{trials}x{steps}"] = row
    return out


def run_bench(*, quick: bool = False, out: str | os.PathLike | None = None, echo=print, size: str | None = None) -> dict:
    """Run every benchmark, print a table and return the figures.

    ``size`` is ``'full'`` (default), ``'quick'`` (``quick=True``) or ``'tiny'`` (every path at toy sizes,
    for the tests); see :data:`SIZES`.
    """
    from benchmarks.recording import measure_mcap, measure_playback

    size = size or ("quick" if quick else "full")
    S = SIZES[size]
    results: dict = {"machine": f"{platform.machine()} {os.cpu_count()} cpus, {platform.python_version()}", "size": size,
                     "quick": size != "full"}
    full = size == "full"
    echo(f"bnrobot bench on {results['machine']}{'' if full else f' ({size})'}")
    from sim.numba_setup import vector_target

    results["kernel_vector_width"] = str(vector_target())  # what numba compiles the kernels for (sim.numba_setup.configure)
    echo(f"  kernel vector width: {results['kernel_vector_width']}")
    r = bench_runners(steps=S["runner_steps"], trials=S["runner_trials"], ref_trials=min(3, S["runner_trials"]), repeat=S["repeat"])
    results["runners"] = r
    echo(f"  reference runner   {r['reference_steps_per_s'] / 1e3:10.1f} k robot-steps/s")
    echo(f"  kernel (evaluate)  {r['kernel_steps_per_s'] / 1e6:10.2f} M robot-steps/s   (target >= 20 M)")
    echo(f"  kernel (recording) {r['kernel_recording_steps_per_s'] / 1e6:10.2f} M robot-steps/s")
    echo(f"  kernel / reference {r['kernel_over_reference']:10.0f} x             (target >= 40 x)")
    echo("  update schemes (bit-sliced, sim._kernels.update_kernel), M robot-steps/s and x the synchronous kernel: " + ", ".join(
        f"{text} {r[f'scheme_{label}_steps_per_s'] / 1e6:.2f} M ({r[f'scheme_{label}_over_kernel']:.2f} x)" for label, text in SCHEME_ROWS))
    with tempfile.TemporaryDirectory() as tmp:
        m = measure_mcap(n_steps=S["mcap_steps"], tmpdir=tmp, repeats=S["repeat"] if full else 1)
    results["mcap"] = m
    echo(f"  MCAP write         {m['write_steps_per_s'] / 1e6:10.2f} M steps/s         (target >= 2 M)")
    echo(f"  MCAP read {m['n_steps'] / 1e6:.1f} M steps {m['read_seconds']:8.2f} s                 (target < 2 s for 1 M)")
    with tempfile.TemporaryDirectory() as tmp:
        pb = measure_playback(n_steps=S["playback_steps"], tmpdir=tmp, repeats=3 if full else 1)
    results["mcap_playback"] = pb
    echo(f"  MCAP write with Foxglove playback {pb['with_steps_per_s'] / 1e6:.2f} M steps/s, without {pb['without_steps_per_s'] / 1e6:.2f} M"
         f"  ({pb['slowdown']:.1f} x slower, {pb['with_bytes_per_step']:.0f} vs {pb['without_bytes_per_step']:.0f} B/step; "
         f"read {pb['with_read_seconds']:.2f} vs {pb['without_read_seconds']:.2f} s)")
    d = bench_design(S["design"])
    results["design"] = d
    echo(f"  design run ({d['iterations']} it.) {d['design_seconds']:6.1f} s, shortcuts saved {100 * d['saved_fraction']:.0f}% of trial-steps"
         + ("   (target <= 20 s)" if full else ""))
    echo(f"  campaign of 30 runs on 2 cores (projected) {d['campaign_projection_seconds_2_cores'] / 60:.1f} min" + ("   (target <= 5 min)" if full else ""))
    from benchmarks.composed import bench_composed

    cm = bench_composed(trials=S["runner_trials"], steps=S["runner_steps"], rounds=8 if full else 1, repeat=S["repeat"] * 2)
    results["composed"] = cm
    echo(f"  the paper's task in the composed kernel {cm['composed_steps_per_s'] / 1e6:.2f} M robot-steps/s = "
         f"{cm['composed_over_paper']:.3f} x its former kernel ({cm['paper_steps_per_s'] / 1e6:.2f} M)   (target >= 0.95 x); "
         f"obstacles {cm['obstacles_steps_per_s'] / 1e6:.2f} M, phototaxis-obstacles {cm['phototaxis-obstacles_steps_per_s'] / 1e6:.2f} M")
    from benchmarks.composed import bench_composed_design

    cd = bench_composed_design(S["design"], repeat=3 if full else 1)
    results["composed_design"] = cd
    echo(f"  the paper's design run ({cd['iterations']} it.) with its full evaluations in the composed kernel "
         f"{cd['composed_design_seconds']:.2f} s = {cd['composed_over_former']:.3f} x the speed with its former kernel "
         f"({cd['former_design_seconds']:.2f} s)   (target >= 0.95 x)")
    from benchmarks.composed import bench_task_shortcuts

    ts = bench_task_shortcuts(iterations=3000 if full else 300, repeat=2 if full else 1)
    results["task_shortcuts"] = ts
    echo(f"  a {ts['task']} design run ({ts['iterations']} it.) with partial re-simulation {ts['incremental_seconds']:.2f} s = "
         f"{ts['incremental_speedup']:.2f} x the speed with the read sets alone ({ts['read_sets_seconds']:.2f} s)")
    from benchmarks.yardstick import bench_yardstick

    results["yardstick"] = bench_yardstick(size, echo)  # ratios to the plain compiled loop
    from benchmarks.neighbourhood import bench_neighbourhood

    nb = bench_neighbourhood(repeat=S["repeat"], **S["nb"])
    results["neighbourhood"] = nb
    echo(f"  one-flip neighbourhood ({nb['entries']} x {nb['trials']} x {nb['steps']}) {nb['seconds']:.3f} s wall, "
         f"{nb['cpu_seconds']:.3f} s CPU   (target <= 1 s)")
    from benchmarks.landscape import bench_landscape

    L = bench_landscape(repeat=S["repeat"], large=S["landscape_large"])
    results["landscape"] = L
    for name, row in L.items():
        secs = row.get("seconds", row.get("best_seconds"))
        echo(f"  landscape {name:<24} {secs:8.3f} s" + (f"  peak {row['peak_bytes'] / 2**30:.2f} GiB" if row.get("peak_bytes") else ""))
    v = bench_view(S["view"], repeat=S["startup_repeat"])
    results["view"] = v
    for name, row in v.items():
        echo(f"  bnrobot view, {row['trials']} x {row['steps']} steps, whole process {row['seconds']:8.2f} s"
             + (f"   (target <= {row['target_s']:.0f} s)" if row["target_s"] else "")
             + (f"; --all-trials {row['all_trials_seconds']:.2f} s = {row['all_trials_over_default']:.1f} x" if "all_trials_seconds" in row else ""))
    from benchmarks.startup import bench_startup

    st = bench_startup(repeat=S["startup_repeat"], cold=S["cold"], nodes=S["startup_nodes"])
    results["startup"] = st
    echo("  start-up, whole process (best of the runs; ratio to the yardstick measured in the same run):")
    for name, row in st["rows"].items():
        if "skipped" in row:
            echo(f"    bnrobot {name:<8} {row['seconds']:7.2f} s   ({row['skipped']})")
        else:
            echo(f"    bnrobot {name:<8} {row['seconds']:7.2f} s = {row['ratio']:5.2f} x {row['yardstick']} ({row['yardstick_seconds']:.2f} s)"
                 f"   target <= {row['target']:g} x: {'met' if row['ok'] else 'NOT met'}")
    for name, row in st["cold"].items():
        echo(f"    cold numba cache: bnrobot {name:<14} {row['seconds']:7.1f} s ({row.get('compiled_functions', 0)} functions, "
             f"{row.get('specialisations', 0)} specialisations compiled)")
    if out:
        from logs.atomic import atomic_write_text

        atomic_write_text(Path(out), json.dumps(results, indent=1, default=float))
    return results

"""``bnrobot bench``: every speed target of the toolkit measured in one run.

Ratios measured in one run are more trustworthy than absolute times on a shared machine.  Figures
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


def bench_runners(*, ref_trials: int = 3, trials: int = 30, steps: int = 1000, repeat: int = 5) -> dict:
    """Robot-steps per second of the reference runner and of the kernel (one network, one core)."""
    from sim import Coupling, TaskConfig, WorldConfig, batch_of, evaluate, kernel_network, make_trials, random_network, run_reference, simulate

    c, w, task = Coupling(), WorldConfig(), TaskConfig(steps=steps)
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
    for label, scheme in (("random_order", UpdateScheme(mode="random_order")), ("noisy", UpdateScheme(flip=0.01))):
        sb = batch_of(specs, steps, w, update=scheme)  # the per-trial kernel of sim.update_kernel
        evaluate(kn, sb, c, w)
        scheme_rates[label] = trials * steps / _best(lambda: evaluate(kn, sb, c, w), repeat)
    ref_rate = ref_trials * steps / t_ref
    ker_rate = trials * steps / t_ker
    return {
        "scheme_random_order_steps_per_s": scheme_rates["random_order"],
        "scheme_noisy_steps_per_s": scheme_rates["noisy"],
        "scheme_random_order_over_kernel": scheme_rates["random_order"] / ker_rate,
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


def run_bench(*, quick: bool = False, out: str | os.PathLike | None = None, echo=print) -> dict:
    """Run every benchmark, print a table and return the figures."""
    from logs.bench import measure_mcap, measure_playback

    results: dict = {"machine": f"{platform.machine()} {os.cpu_count()} cpus, {platform.python_version()}", "quick": quick}
    echo(f"bnrobot bench on {results['machine']}{' (quick)' if quick else ''}")
    r = bench_runners(steps=200 if quick else 1000, repeat=2 if quick else 5)
    results["runners"] = r
    echo(f"  reference runner   {r['reference_steps_per_s'] / 1e3:10.1f} k robot-steps/s")
    echo(f"  kernel (evaluate)  {r['kernel_steps_per_s'] / 1e6:10.2f} M robot-steps/s   (target >= 20 M)")
    echo(f"  kernel (recording) {r['kernel_recording_steps_per_s'] / 1e6:10.2f} M robot-steps/s")
    echo(f"  kernel / reference {r['kernel_over_reference']:10.0f} x             (target >= 40 x)")
    echo(f"  random-order update (per-trial kernel) {r['scheme_random_order_steps_per_s'] / 1e6:.2f} M robot-steps/s, "
         f"noisy {r['scheme_noisy_steps_per_s'] / 1e6:.2f} M ({r['scheme_random_order_over_kernel']:.2f} x the bit-sliced kernel)")
    with tempfile.TemporaryDirectory() as tmp:
        m = measure_mcap(n_steps=100_000 if quick else 1_000_000, tmpdir=tmp, repeats=1 if quick else 3)
    results["mcap"] = m
    echo(f"  MCAP write         {m['write_steps_per_s'] / 1e6:10.2f} M steps/s         (target >= 2 M)")
    echo(f"  MCAP read {m['n_steps'] / 1e6:.1f} M steps {m['read_seconds']:8.2f} s                 (target < 2 s for 1 M)")
    with tempfile.TemporaryDirectory() as tmp:
        pb = measure_playback(n_steps=20_000 if quick else 200_000, tmpdir=tmp, repeats=1 if quick else 3)
    results["mcap_playback"] = pb
    echo(f"  MCAP write with Foxglove playback {pb['with_steps_per_s'] / 1e6:.2f} M steps/s, without {pb['without_steps_per_s'] / 1e6:.2f} M"
         f"  ({pb['slowdown']:.1f} x slower, {pb['with_bytes_per_step']:.0f} vs {pb['without_bytes_per_step']:.0f} B/step)")
    d = bench_design((500, 2000) if quick else (5000, 20000))
    results["design"] = d
    echo(f"  design run ({d['iterations']} it.) {d['design_seconds']:6.1f} s, shortcuts saved {100 * d['saved_fraction']:.0f}% of trial-steps"
         + ("" if quick else "   (target <= 20 s)"))
    echo(f"  campaign of 30 runs on 2 cores (projected) {d['campaign_projection_seconds_2_cores'] / 60:.1f} min" + ("" if quick else "   (target <= 5 min)"))
    from bnanalysis.studies.neighbourhood import bench_neighbourhood

    nb = bench_neighbourhood(repeat=2 if quick else 5, networks=1 if quick else 3, steps=200 if quick else 1000)
    results["neighbourhood"] = nb
    echo(f"  one-flip neighbourhood ({nb['entries']} x {nb['trials']} x {nb['steps']}) {nb['seconds']:.3f} s wall, "
         f"{nb['cpu_seconds']:.3f} s CPU   (target <= 1 s)")
    try:
        from bnanalysis.bench import bench_landscape

        L = bench_landscape(repeat=2 if quick else 5, large=not quick)
        results["landscape"] = L
        for name, row in L.items():
            secs = row.get("seconds", row.get("best_seconds"))
            echo(f"  landscape {name:<24} {secs:8.3f} s" + (f"  peak {row['peak_bytes'] / 2**30:.2f} GiB" if row.get("peak_bytes") else ""))
    except ImportError:
        pass
    if out:
        Path(out).write_text(json.dumps(results, indent=1, default=float))
    return results

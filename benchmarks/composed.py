"""The composed kernel (:mod:`sim._kernels.composed`) against the paper's former kernel of its own.

The registered ``clap-light`` (:class:`sim.tasks.ClapLight`, with its lane stages) runs in the composed kernel; the
paper's task's former kernel is kept frozen as the baseline (:mod:`benchmarks.former_kernel`).  Both evaluate the
same networks on the same batch, alternately, in one process, each through its compiled entry with its arguments
found once (the kernels alone; the Python of a call is timed in docs/performance.md): the row is the ratio of their
rates (target: the composed kernel at >= 95 % of the former).  Beside it, the rates of the two other composed tasks,
and (:func:`bench_composed_design`) the same design run with the evaluator's full evaluations in either kernel.
"""

from __future__ import annotations

import numpy as np

from benchmarks.suite import _best

__all__ = ["bench_composed", "bench_composed_design"]


def bench_composed(*, trials: int = 30, steps: int = 1000, rounds: int = 5, repeat: int = 10, seeds=(11, 12, 13)) -> dict:
    """Robot-steps per second of the paper's kernel and of the composed one on the paper's task (alternating rounds,
    best of each), and of the composed kernel on ``obstacles`` and ``phototaxis-obstacles``."""
    from design.config import paper_clap_range
    from sim.kernel import kernel_network
    from sim.network import random_network
    from sim.tasks import get_task
    from benchmarks.former_kernel import former_evaluator

    paper = get_task("clap-light")
    paper = paper.with_trials(paper.trials.replace(steps=steps, clap_range=paper_clap_range(steps)))
    specs = paper.make_trials(trials, 20, 5)
    batch = paper.batch(specs, 20)
    kns = [kernel_network(random_network(20, 3, rng=s), paper.coupling) for s in seeds]
    former = [former_evaluator(kn, batch, paper.coupling, paper.world) for kn in kns]
    for kn, call in zip(kns, former):  # compile or load, and the same errors
        if not np.array_equal(paper.evaluate(kn, batch).errors, call()[1]):
            raise AssertionError("the composed kernel's errors differ from the former kernel's")
    composed = [paper.compiled_evaluation(kn, batch) for kn in kns]  # (the kernels alone: no Python around either)
    runs = {"paper": lambda: [call() for call in former], "composed": lambda: [call() for call in composed]}
    best = {"paper": np.inf, "composed": np.inf}
    for _ in range(rounds):
        for name, run in runs.items():
            best[name] = min(best[name], _best(run, repeat))
    n = trials * steps * len(kns)
    out = {"paper_steps_per_s": n / best["paper"], "composed_steps_per_s": n / best["composed"],
           "composed_over_paper": best["paper"] / best["composed"]}
    for name in ("obstacles", "phototaxis-obstacles"):
        t = get_task(name)
        t = t.with_trials(t.trials.replace(steps=steps))
        sp = t.make_trials(trials, 20, 5)
        b = t.batch(sp, 20)
        ks = [t.kernel_network(random_network(20, 3, rng=s)) for s in seeds]
        t.evaluate(ks[0], b)
        out[f"{name}_steps_per_s"] = n / _best(lambda: [t.evaluate(kn, b) for kn in ks], max(2, repeat // 3))
    return out


def bench_composed_design(iterations: tuple[int, int] = (5000, 20000), *, seed: int = 1, repeat: int = 3) -> dict:
    """One design run of the paper's schedule with its full evaluations in the composed kernel and in the former one
    (:func:`benchmarks.former_kernel.former_evaluate` in place of :func:`sim.kernel.evaluate` in the evaluator),
    alternated, best of ``repeat`` each (this thread's CPU time); both runs must end at the same error."""
    import time
    from unittest import mock

    import design.evaluator
    from benchmarks.former_kernel import former_evaluate
    from design.config import DesignConfig, paper_schedule
    from design.descent import run_descent

    cfg = DesignConfig(schedule=paper_schedule(iterations))
    small = DesignConfig(schedule=paper_schedule((20, 20)))
    run_descent(small, seed)
    with mock.patch.object(design.evaluator, "evaluate", former_evaluate):
        run_descent(small, seed)  # (compile or load both)
    best = {"former": np.inf, "composed": np.inf}
    errors = {}
    for _ in range(max(1, repeat)):
        for name in ("former", "composed"):
            with mock.patch.object(design.evaluator, "evaluate", former_evaluate if name == "former" else design.evaluator.evaluate):
                t = time.thread_time()
                res = run_descent(cfg, seed)
                best[name] = min(best[name], time.thread_time() - t)
            errors[name] = float(res.error)
    if errors["former"] != errors["composed"]:
        raise AssertionError(f"the two design runs ended at different errors: {errors}")
    return {"iterations": sum(iterations), "former_design_seconds": best["former"], "composed_design_seconds": best["composed"],
            "composed_over_former": best["former"] / best["composed"], "final_error": errors["composed"]}


def bench_task_shortcuts(task: str = "phototaxis-obstacles", iterations: int = 3000, *, steps: int = 1000, seed: int = 3,
                         repeat: int = 2) -> dict:
    """One design run of a composed task (one phase of ``iterations``, its default 30 trials of ``steps``) with partial
    re-simulation (:mod:`sim.incremental.composed`) and with the read sets and early rejection alone, alternated, best
    of ``repeat`` each (this thread's CPU time); both must make the same search."""
    import time
    from unittest import mock

    from design.config import task_config
    from design.descent import run_descent
    from sim.tasks import ComposedTask

    cfg = task_config(task, iterations=iterations, steps=steps)
    small = task_config(task, iterations=20, steps=steps)
    for incremental in (True, False):  # (compile or load both)
        with mock.patch.object(ComposedTask, "INCREMENTAL", incremental):
            run_descent(small, seed)
    best = {True: np.inf, False: np.inf}
    errors = {}
    for _ in range(max(1, repeat)):
        for incremental in (True, False):
            with mock.patch.object(ComposedTask, "INCREMENTAL", incremental):
                t = time.thread_time()
                res = run_descent(cfg, seed)
                best[incremental] = min(best[incremental], time.thread_time() - t)
            errors[incremental] = float(res.error)
    if errors[True] != errors[False]:
        raise AssertionError(f"the two design runs ended at different errors: {errors}")
    return {"task": task, "iterations": iterations, "incremental_seconds": best[True], "read_sets_seconds": best[False],
            "incremental_speedup": best[False] / best[True], "final_error": errors[True]}

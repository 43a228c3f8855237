"""benchmarks.composed: the paper's task in the composed kernel and in its own, timed side by side."""

from benchmarks.composed import bench_composed, bench_composed_design, bench_task_shortcuts


def test_bench_composed_reports_rates_and_the_ratio():
    r = bench_composed(trials=4, steps=40, rounds=1, repeat=1, seeds=(1,))
    assert set(r) == {"paper_steps_per_s", "composed_steps_per_s", "composed_over_paper", "obstacles_steps_per_s",
                      "phototaxis-obstacles_steps_per_s"}
    assert abs(r["composed_over_paper"] - r["composed_steps_per_s"] / r["paper_steps_per_s"]) < 1e-9
    assert all(v > 0 for v in r.values())


def test_bench_composed_design_runs_the_same_search_in_both_kernels():
    r = bench_composed_design((10, 20), repeat=1)
    assert r["iterations"] == 30 and 0.0 <= r["final_error"] <= 1.0
    assert abs(r["composed_over_former"] - r["former_design_seconds"] / r["composed_design_seconds"]) < 1e-9


def test_bench_task_shortcuts_runs_the_same_search_with_and_without_partial_resimulation():
    from sim.tasks import ComposedTask

    r = bench_task_shortcuts(iterations=40, steps=60, repeat=1)
    assert r["task"] == "phototaxis-obstacles" and r["iterations"] == 40 and 0.0 <= r["final_error"] <= 1.0
    assert abs(r["incremental_speedup"] - r["read_sets_seconds"] / r["incremental_seconds"]) < 1e-9
    assert ComposedTask.INCREMENTAL is True  # (restored)

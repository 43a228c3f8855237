"""The benchmark runs and reports against the targets (timings are asserted only in the slow test)."""

from __future__ import annotations

import pytest

from bnanalysis.bench import TARGETS, bench_landscape


def test_bench_small_cases_report():
    r = bench_landscape(repeat=1, large=False)
    for name in ("words_20x5", "autonomous_2^20"):
        assert r[name]["states"] == 1 << 20 and r[name]["seconds"] > 0 and r[name]["target_s"] == TARGETS[name][1]
    assert "autonomous_2^25" not in r
    assert all("seconds" in row for row in r.values())  # bnrobot bench prints every row's seconds


@pytest.mark.slow
def test_bench_targets_met():
    r = bench_landscape(repeat=5, large=True)
    assert r["words_20x5"]["seconds"] <= 0.1
    assert r["autonomous_2^20"]["seconds"] <= 0.1
    assert r["autonomous_2^25"]["seconds"] <= 10 and r["autonomous_2^25"]["peak_bytes"] <= 4 * 2**30

"""``bnrobot bench``: measure the speed targets as ratios to yardsticks measured in the same run."""

from __future__ import annotations

from pathlib import Path

from bnanalysis.cli import options

__all__ = ["register", "cmd_bench"]


def register(sub) -> None:
    """Add ``bench`` to the subcommands."""
    b = options.command(sub, "bench", help="measure the speed targets (see docs/performance.md)")
    b.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    b.add_argument("--out", type=Path, help="also write the figures as JSON here")
    b.set_defaults(func=cmd_bench)


def cmd_bench(args) -> int:
    from bnanalysis.perf import run_bench

    run_bench(quick=args.quick, out=args.out)
    return 0

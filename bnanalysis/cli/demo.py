"""``bnrobot demo``: the main job in one command: design a BN robot, analyse it and show it."""

from __future__ import annotations

from pathlib import Path

from bnanalysis.cli import options
from bnanalysis.cli.design import DesignProgress

__all__ = ["register", "cmd_demo"]


def register(sub) -> None:
    """Add ``demo`` to the subcommands."""
    m = options.command(sub, "demo", help="the main job: design a BN robot briefly and record it",
                        description="Runs a short design (a few thousand iterations), records the result and says where its files are.")
    m.add_argument("--iterations", type=int, default=4000, help="total iterations (default 4000)")
    options.add_seed(m, 1)
    options.add_out(m, "demo-out", directory=True)
    m.set_defaults(func=cmd_demo)


def cmd_demo(args) -> int:
    from design.config import DesignConfig, paper_schedule
    from design.pipeline import design_run

    out = Path(args.out)
    cfg = DesignConfig(schedule=paper_schedule((args.iterations // 4, args.iterations - args.iterations // 4)), n_test=30)
    options.say(args, f"bnrobot demo: designing a 20-node BN robot ({cfg.total_iterations} iterations of the paper's descent) ...")
    cb = DesignProgress(args, cfg.total_iterations)
    res = design_run(cfg, args.seed, out, callbacks=[cb], overwrite=True)
    for i, (phase, e0, e1) in enumerate(zip(cfg.schedule, res["phase_start_errors"], res["phase_end_errors"])):
        what = "phototaxis, no clap" if phase.task.n_claps == 0 else "towards the light, away after the clap"
        options.say(args, f"  phase {i + 1} ({phase.iterations} iterations, T={phase.task.steps}, {what}): training error {e0:.3f} -> {e1:.3f}")
    options.say(args, f"final network: median training error {res['train_median']:.3f}, median test error {res['test_median']:.3f} "
          f"({res['seconds']:.1f} s; a paper-length design is 'bnrobot design', the 30-run campaign 'bnrobot campaign')")
    from bnanalysis.run_analysis import analyze, load_subject
    from bnanalysis.views import convert

    net, coupling, run = load_subject(out / "train.mcap")
    an = analyze(net, coupling, out / "analysis", run=run)
    st = an.reconstruction.steps
    options.say(args, f"landscape: {len(an.landscape.table())} attractors (all 32 input words and the autonomous network); the training run spends "
          f"{100 * st['on_attractor'].mean():.0f}% of its steps on an attractor ({len(an.reconstruction.changes)} attractor changes)")
    convert(out / "train.mcap", out / "train.rrd", analysis_dir=out / "analysis")
    convert(out / "design.mcap", out / "design.rrd")
    options.say(args, f"files in {out.resolve()}:")
    for name, what in (("network.json", "the designed network (lossless)"), ("network.bnet", "the same for BoolNet/PyBoolNet/mpbn"),
                       ("design.mcap", "the search, one row per iteration"), ("train.mcap", "the network's training trials, every step"),
                       ("test.mcap", "its test trials"), ("train.rrd", "the training trials in rerun: rerun train.rrd"),
                       ("design.rrd", "the search in rerun"), ("result.json", "errors, seeds, timing"),
                       ("analysis/", "attractors.csv, transitions.graphml, measures, reconstruction.parquet")):
        options.say(args, f"  {name:<13} {what}")
    options.say(args, "open the .mcap files in Foxglove Studio, or read them with logs.read_run(path)")
    return 0

"""The ``bnrobot`` command line: a thin layer over the library.

Every subcommand validates its options, calls the library and prints a short summary.  Errors of
the toolkit (:class:`logs.errors.BNRoboticsError`) print one line on stderr and exit with status 2;
Ctrl-C exits with status 130 after the library has kept what finished.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from logs.errors import BNRoboticsError, ParameterError

__all__ = ["main", "build_parser"]


# ----------------------------------------------------------------------------- shared options
def _add_seed(p, default=0, help="master seed (every random draw derives from it)"):
    p.add_argument("--seed", type=int, default=default, help=f"{help} (default {default})")


def _add_world(p):
    g = p.add_argument_group("world")
    g.add_argument("--sensor-noise", type=float, default=0.0, metavar="P", help="probability that the light sector is replaced by a neighbour (default 0)")
    g.add_argument("--actuator-noise", type=float, default=0.0, metavar="SIGMA", help="s.d. of the multiplicative Gaussian noise on wheel speed (default 0)")
    g.add_argument("--speed", type=float, default=0.025, help="wheel speed in m/s (default 0.025, assumed)")
    g.add_argument("--light-code", choices=["gray", "johnson"], default="gray", help="light sector code (default gray)")


def _world(args):
    from sim.world import WorldConfig

    return WorldConfig(sensor_noise=args.sensor_noise, actuator_noise=args.actuator_noise, speed=args.speed)


def _coupling(args):
    from sim.coupling import Coupling

    return Coupling(light_code=args.light_code)


def _add_design_options(p):
    g = p.add_argument_group("design (paper defaults)")
    g.add_argument("--config", type=Path, help="JSON or TOML file with DesignConfig fields (options below override it)")
    g.add_argument("--iterations", type=int, nargs=2, metavar=("PHASE1", "PHASE2"), help="iterations of the two phases (default 5000 20000)")
    g.add_argument("--phase-steps", type=int, nargs=2, metavar=("T1", "T2"), help="trial length of the two phases (default 500 1000)")
    g.add_argument("--train", type=int, help="training trials (default 30)")
    g.add_argument("--test", type=int, help="test trials (default 100)")
    g.add_argument("--set-seed", type=int, help="seed of the training and test sets (default 2010)")
    g.add_argument("--alpha", type=float, help="weight of the phototaxis phase in E (default 0.5)")
    g.add_argument("--claps", type=int, help="claps per trial in phase 2 (default 1; more = alternating behaviour)")
    g.add_argument("--method", choices=["descent", "restarts", "annealing", "ils"], help="search method (default descent, the paper's)")
    g.add_argument("--move", choices=["flip", "flip+rewire"], help="move set (default flip)")
    g.add_argument("--no-shortcuts", action="store_true", help="simulate every candidate in full (same result, slower)")
    _add_world(p)


def _design_config(args):
    from design.config import DesignConfig, load_config, paper_schedule

    cfg = load_config(args.config) if args.config else DesignConfig()
    changes = {}
    if args.iterations or args.phase_steps or args.alpha is not None or args.claps is not None:
        it = tuple(args.iterations) if args.iterations else tuple(p.iterations for p in cfg.schedule[:2])
        st = tuple(args.phase_steps) if args.phase_steps else tuple(p.task.steps for p in cfg.schedule[:2])
        if len(it) != 2 or len(st) != 2:
            raise ParameterError("The '--iterations'/'--phase-steps' options need a two-phase schedule in the config.")
        changes["schedule"] = paper_schedule(
            it, st, alpha=cfg.schedule[-1].task.alpha if args.alpha is None else args.alpha,
            n_claps=cfg.schedule[-1].task.n_claps if args.claps is None else args.claps,
        )
    for opt, field in (("train", "n_train"), ("test", "n_test"), ("set_seed", "set_seed"), ("method", "method"), ("move", "move")):
        if getattr(args, opt) is not None:
            changes[field] = getattr(args, opt)
    if args.no_shortcuts:
        changes["shortcuts"] = False
    changes["world"] = _world(args)
    changes["coupling"] = _coupling(args)
    return cfg.replace(**changes)


def _bar(total, desc, enabled=True):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="it", disable=not enabled or not sys.stderr.isatty(), leave=False, dynamic_ncols=True)


# ----------------------------------------------------------------------------- record
def cmd_record(args) -> int:
    from sim.coupling import Coupling
    from sim.network import random_network
    from sim.network_io import load_network
    from sim.recording import record_run
    from sim.task import TaskConfig
    from sim.trials import make_trials

    world = _world(args)
    coupling = Coupling(light_code=args.light_code)
    if args.network:
        net = load_network(args.network)
    else:
        net = random_network(args.nodes, args.k, rng=args.seed)
        net.metadata["seed"] = args.seed
    net = net.with_roles(inputs=coupling.input_nodes, outputs=coupling.output_nodes) if not net.inputs else net
    coupling.check(net.n)
    if args.clap is not None:
        clap_range, n_claps = (args.clap, args.clap), 1
    else:
        clap_range, n_claps = tuple(args.clap_range), (0 if args.no_clap else args.claps)
    task = TaskConfig(steps=args.steps, clap_range=clap_range, n_claps=n_claps, perturb=not args.no_perturb, start_state=args.start_state)
    specs = make_trials(args.trials, task, net.n, args.seed)
    bar = _bar(len(specs), "recording trials")
    path, summary = record_run(net, specs, args.out, coupling=coupling, world=world, task=task, seed=args.seed,
                               overwrite=args.force, progress=bar.update)
    bar.close()
    print(f"{'trial':>5} {'E':>7} {'photo':>7} {'anti':>7}")
    for r in summary:
        print(f"{r['trial']:>5} {r['error']:7.3f} {r['phototaxis']:7.3f} {r['antiphototaxis']:7.3f}")
    import numpy as np

    errs = np.array([r["error"] for r in summary])
    print(f"median E {np.median(errs):.3f} over {len(summary)} trials x {task.steps} steps -> {path}")
    return 0


# ----------------------------------------------------------------------------- design
class _ProgressCallback:
    """Progress bar with the current error (duck-types design.descent.Callback)."""

    def __init__(self, total):
        self.bar = _bar(total, "design")

    def on_start(self, *a):
        pass

    def on_phase(self, index, error):
        self.bar.set_postfix_str(f"phase {index + 1} E={error:.4f}")

    def on_iteration(self, rec):
        self.bar.update(1)
        if rec["iteration"] % 250 == 0:
            self.bar.set_postfix_str(f"phase {int(rec['phase']) + 1} E={rec['current_error']:.4f}")

    def on_end(self, result):
        self.bar.close()


def cmd_design(args) -> int:
    from design.pipeline import design_run
    from logs.atomic import check_writable

    cfg = _design_config(args)
    out = Path(args.out)
    if (out / "result.json").exists() and not args.force:
        check_writable(out / "result.json", False, name="out")
    cb = _ProgressCallback(cfg.total_iterations)
    res = design_run(cfg, args.seed, out, callbacks=[cb], overwrite=args.force)
    print(
        f"design seed {args.seed}: training error {res['train_error']:.4f} (median {res['train_median']:.4f}), "
        + (f"test median {res['test_median']:.4f}, " if res["test_median"] is not None else "")
        + f"{res['seconds']:.1f} s, shortcuts saved {100 * res['saved_fraction']:.0f}% of the simulation"
    )
    print(f"files in {out}: design.mcap network.json network.bnet train.mcap test.mcap result.json")
    return 0


def cmd_campaign(args) -> int:
    from design.campaign import run_campaign

    cfg = _design_config(args)
    bar = _bar(args.runs, "campaign")

    def progress(i, res):
        bar.update(1)
        if res is not None:
            bar.set_postfix_str(f"run {i}: train {res['train_median']:.3f}")

    try:
        result = run_campaign(cfg, args.out, runs=args.runs, seed=args.seed, workers=args.workers, scheduler=args.scheduler, progress=progress)
    finally:
        bar.close()
    print(result.summary)
    print(f"tables and Figure 4 in {args.out}")
    return 1 if result.failed else 0


# ----------------------------------------------------------------------------- bench & demo
def cmd_bench(args) -> int:
    from bnanalysis.perf import run_bench

    run_bench(quick=args.quick, out=args.out)
    return 0


def cmd_demo(args) -> int:
    from design.config import DesignConfig, paper_schedule
    from design.pipeline import design_run

    out = Path(args.out)
    cfg = DesignConfig(schedule=paper_schedule((args.iterations // 4, args.iterations - args.iterations // 4)), n_test=30)
    print(f"bnrobot demo: designing a 20-node BN robot ({cfg.total_iterations} iterations of the paper's descent) ...")
    cb = _ProgressCallback(cfg.total_iterations)
    res = design_run(cfg, args.seed, out, callbacks=[cb], overwrite=True)
    for i, (phase, e0, e1) in enumerate(zip(cfg.schedule, res["phase_start_errors"], res["phase_end_errors"])):
        what = "phototaxis, no clap" if phase.task.n_claps == 0 else "towards the light, away after the clap"
        print(f"  phase {i + 1} ({phase.iterations} iterations, T={phase.task.steps}, {what}): training error {e0:.3f} -> {e1:.3f}")
    print(f"final network: median training error {res['train_median']:.3f}, median test error {res['test_median']:.3f} "
          f"({res['seconds']:.1f} s; a paper-length design is 'bnrobot design', the 30-run campaign 'bnrobot campaign')")
    from bnanalysis.run_analysis import analyze, load_subject
    from bnanalysis.views import convert

    net, coupling, run = load_subject(out / "train.mcap")
    an = analyze(net, coupling, out / "analysis", run=run)
    st = an.reconstruction.steps
    print(f"landscape: {len(an.landscape.table())} attractors (all 32 input words and the autonomous network); the training run spends "
          f"{100 * st['on_attractor'].mean():.0f}% of its steps on an attractor ({len(an.reconstruction.changes)} attractor changes)")
    convert(out / "train.mcap", out / "train.rrd", analysis_dir=out / "analysis")
    convert(out / "design.mcap", out / "design.rrd")
    print(f"files in {out.resolve()}:")
    for name, what in (("network.json", "the designed network (lossless)"), ("network.bnet", "the same for BoolNet/PyBoolNet/mpbn"),
                       ("design.mcap", "the search, one row per iteration"), ("train.mcap", "the network's training trials, every step"),
                       ("test.mcap", "its test trials"), ("train.rrd", "the training trials in rerun: rerun train.rrd"),
                       ("design.rrd", "the search in rerun"), ("result.json", "errors, seeds, timing"),
                       ("analysis/", "attractors.csv, transitions.graphml, measures, reconstruction.parquet")):
        print(f"  {name:<13} {what}")
    print("open the .mcap files in Foxglove Studio, or read them with logs.read_run(path)")
    return 0


# ----------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bnrobot``."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("bnrobotics")
    except PackageNotFoundError:  # pragma: no cover
        ver = "unknown"
    p = argparse.ArgumentParser(
        prog="bnrobot",
        description="Boolean network robotics: simulate, record, design and analyse BN-controlled e-puck robots "
        "(after Roli, Manfroni, Pinciroli & Birattari, 'Boolean network robotics: a proof of concept').",
    )
    p.add_argument("--version", action="version", version=f"bnrobot {ver}")
    p.add_argument("-v", "--verbose", action="store_true", help="log diagnostics to stderr")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    r = sub.add_parser("record", help="record trials of a network to an MCAP file",
                       description="Simulate trials of a network (a JSON or .bnet file, or a seeded random network) "
                       "and record every step to MCAP (open it in Foxglove, or read it with logs.read_run).")
    r.add_argument("--network", type=Path, help="network file (.json or .bnet; nodes of a .bnet are x1, x2, ... in line order); default: a random network")
    r.add_argument("--nodes", type=int, default=20, help="random network: nodes (default 20)")
    r.add_argument("--k", type=int, default=3, help="random network: regulators per node (default 3)")
    r.add_argument("--trials", type=int, default=30, help="number of trials (default 30)")
    r.add_argument("--steps", type=int, default=1000, help="steps per trial T (default 1000)")
    r.add_argument("--clap", type=int, help="clap at this step in every trial")
    r.add_argument("--clap-range", type=int, nargs=2, default=(500, 650), metavar=("A", "B"), help="clap step uniform in A..B (default 500 650)")
    r.add_argument("--claps", type=int, default=1, help="claps per trial (default 1; more = alternating behaviour)")
    r.add_argument("--no-clap", action="store_true", help="no clap (phototaxis only)")
    r.add_argument("--no-perturb", action="store_true", help="no rotation perturbation")
    r.add_argument("--start-state", choices=["zeros", "random"], default="zeros", help="initial BN state (default zeros)")
    _add_world(r)
    _add_seed(r)
    r.add_argument("--out", type=Path, default=Path("run.mcap"), help="output MCAP file (default run.mcap)")
    r.add_argument("--force", action="store_true", help="replace an existing output file")
    r.set_defaults(func=cmd_record)

    d = sub.add_parser("design", help="design one network by stochastic descent (paper defaults)",
                       description="One design run: the paper's stochastic descent over truth-table flips "
                       "(5,000 iterations with T=500 and no clap, then 20,000 with T=1000 and the clap).")
    _add_design_options(d)
    _add_seed(d, 1, "seed of the run (initial network and moves)")
    d.add_argument("--out", type=Path, default=Path("design-out"), help="output directory (default design-out)")
    d.add_argument("--force", action="store_true", help="replace a finished run in --out")
    d.set_defaults(func=cmd_design)

    c = sub.add_parser("campaign", help="the paper's 30-run campaign on Dask, with testing and Figure 4",
                       description="Independent design runs (seeds spawned from --seed) on a Dask LocalCluster "
                       "or an existing scheduler, then every final network on the test set. Resumes in --out.")
    _add_design_options(c)
    _add_seed(c, 0, "campaign seed")
    c.add_argument("--runs", type=int, default=30, help="number of runs (default 30)")
    c.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2; 0 = no Dask, in this process)")
    c.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://host:8786")
    c.add_argument("--out", type=Path, default=Path("campaign-out"), help="output directory (default campaign-out)")
    c.set_defaults(func=cmd_campaign)

    b = sub.add_parser("bench", help="measure the speed targets (see docs/performance.md)")
    b.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    b.add_argument("--out", type=Path, help="also write the figures as JSON here")
    b.set_defaults(func=cmd_bench)

    m = sub.add_parser("demo", help="the main job: design a BN robot briefly and record it",
                       description="Runs a short design (a few thousand iterations), records the result and says where its files are.")
    m.add_argument("--iterations", type=int, default=4000, help="total iterations (default 4000)")
    _add_seed(m, 1)
    m.add_argument("--out", type=Path, default=Path("demo-out"), help="output directory (default demo-out)")
    m.set_defaults(func=cmd_demo)

    _add_analysis_commands(sub)
    return p


def _add_analysis_commands(sub) -> None:
    """Subcommands of the analysis layer (added when their modules exist)."""
    try:
        from bnanalysis import cli_analysis
    except ImportError:
        return
    cli_analysis.add_commands(sub)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``bnrobot`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except BNRoboticsError as exc:
        print(f"bnrobot {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"bnrobot {args.command}: error: file not found: {exc.filename}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bnrobot {args.command}: interrupted; finished work is kept", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""``bnrobot analyze`` and ``bnrobot view``: the attractor landscape of a network or a run, and rerun views."""

from __future__ import annotations

from pathlib import Path

from bnanalysis.cli import options

__all__ = ["register", "cmd_analyze", "cmd_view"]


def register(sub) -> None:
    """Add ``analyze`` and ``view`` to the subcommands."""
    a = options.command(
        sub, "analyze", help="attractor landscape, transitions and measures of a network or a recorded run",
        description="Exhaustive attractors and basins under every input word, the input-driven transition graph, "
        "clap transitions, Derrida curve and other measures; for a recording (.mcap) also every step mapped onto the landscape.",
    )
    a.add_argument("subject", type=Path, help="a network (.json, .bnet) or a recording (.mcap)")
    a.add_argument("--network", type=Path, help="with a recording: check that it was made with this network")
    a.add_argument("--out", type=Path, default=Path("analysis-out"), help="output directory (default analysis-out)")
    a.add_argument("--autonomous", action="store_true", help="analyse the network with no input clamped")
    a.add_argument("--async", dest="async_", action="store_true", help="also the asynchronous attractors (up to 2^16 states)")
    a.add_argument("--method", choices=["auto", "exhaustive", "sample"], default="auto", help="exhaustive up to 25 free nodes, else sampled (default auto)")
    a.add_argument("--all-words", action="store_true", help="print words the sensors cannot produce too")
    a.add_argument("--seed", type=int, default=0, help="seed of sampled estimates (default 0)")
    a.set_defaults(func=cmd_analyze)
    v = options.command(
        sub, "view", help="convert a recording, a design log or a campaign to a rerun .rrd (and open it)",
        description="Converts a run recording (with its attractor landscape when --analysis is given or computable), "
        "a design search log or a campaign directory into a rerun recording with a default blueprint.",
    )
    v.add_argument("input", type=Path, help="run .mcap, design.mcap, a design output directory or a campaign directory")
    v.add_argument("--analysis", type=Path, help="directory written by 'bnrobot analyze' for this recording")
    v.add_argument("--out", type=Path, help="output .rrd (default: the input with .rrd)")
    v.add_argument("--spawn", action="store_true", help="open the rerun viewer (needs a display; says so when there is none)")
    v.set_defaults(func=cmd_view)


def cmd_analyze(args) -> int:
    from bnanalysis.run_analysis import analyze, load_subject

    net, coupling, run = load_subject(args.subject, args.network)
    res = analyze(net, coupling, args.out, run=run, autonomous=args.autonomous, asynchronous=args.async_, method=args.method, seed=args.seed)
    options.say(args, res.landscape.summary(possible_only=not args.all_words))
    if res.clap is not None and len(res.clap):
        c = res.clap
        options.say(args, f"\nclap transitions: {int(c['switched'].sum())} of {len(c)} (attractor, phase-group) outcomes switch attractor; "
              f"behaviours after a clap: {', '.join(sorted(set(c['behaviour_after'].astype(str)))[:6])}")
    if res.measures is not None:
        cols = [col for col in ("word", "n_attractors", "basin_entropy", "mean_robustness", "average_sensitivity", "derrida_1") if col in res.measures]
        m = res.measures
        if "possible" in m and not args.all_words:
            m = m[m["possible"].fillna(True).astype(bool)]
        options.say(args, "\nmeasures:\n" + m[cols].to_string(index=False, max_rows=40))
    if res.reconstruction is not None:
        st = res.reconstruction.steps
        options.say(args, f"\nreconstruction: {len(st)} steps, {100 * st['on_attractor'].mean():.0f}% on an attractor, "
              f"{len(res.reconstruction.changes)} attractor changes")
    options.say(args, f"\nfiles in {args.out}: " + " ".join(p.name for p in res.files))
    return 0


def cmd_view(args) -> int:
    import logging
    import warnings

    logging.getLogger("bnanalysis.views").setLevel(logging.ERROR)  # the warning is printed once, below
    from bnanalysis.views import convert

    if args.out is not None:
        out = args.out
    elif args.input.is_dir():
        out = args.input / "view.rrd"
    else:
        out = args.input.with_suffix(".rrd")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        path = convert(args.input, out, analysis_dir=args.analysis, spawn=args.spawn)
    for w in caught:
        if "Viewer" in type(w.message).__name__ or args.spawn:
            options.warn(args, str(w.message))
    options.say(args, f"rerun recording written to {path} (open it with: rerun {path})")
    return 0

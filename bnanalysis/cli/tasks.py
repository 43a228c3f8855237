"""``bnrobot tasks``: every task (built-in, entry points, ``--task FILE.py:Class``) with its source, sensors,
actuators and roles (and its score with -v); ``--json`` for all of it as one JSON document."""

from __future__ import annotations

from bnanalysis.cli import options

__all__ = ["register", "cmd_tasks", "task_description"]


def register(sub) -> None:
    """Add ``tasks`` to the subcommands."""
    p = options.command(sub, "tasks", help="list the tasks (--task of record, design, campaign, analyze, view, ...)",
                        description="The tasks a robot can be recorded, designed and analysed on, the default first: the "
                        "built-in ones (sim.tasks), those of installed plug-ins (entry point group bnrobotics.tasks) and "
                        "those given with --task FILE.py:Class; each with where it comes from, its sensors (bits, roles, "
                        "encoding), actuators, coupling roles (width, input/output, default node names) and the exact "
                        "shortcuts its design runs use (read sets, early rejection, partial re-simulation); with -v also "
                        "its score.  A plug-in that fails its checks is one error line (exit 2).")
    p.add_argument("--task", action="append", default=[], metavar="NAME",
                   help="also load and list this task: a name, or FILE.py:Class, a sim.tasks.Task subclass of a Python "
                   "file (repeatable)")
    p.add_argument("--json", action="store_true", help="print every task as one JSON document instead")
    p.set_defaults(func=cmd_tasks)


def task_description(name: str) -> dict:
    """Everything ``bnrobot tasks`` says of the registered task ``name``, JSON-serialisable."""
    from sim.tasks import get_task
    from sim.tasks.plugins import task_origin

    t = get_task(name)
    defaults = t.coupling.default_names()
    return {
        "name": t.NAME,
        "description": t.DESCRIPTION,
        "source": task_origin(name),
        "coupling": type(t.coupling).__name__,
        "sensors": [{"name": s.name, "bits": s.bits, "roles": list(s.roles), "encoding": s.encoding} for s in t.sensors()],
        "actuators": [{"name": a.name, "role": a.role, "encoding": a.encoding} for a in t.actuators()],
        "roles": [{"role": r, "width": w, "kind": kind, "description": desc, "default_nodes": list(defaults[r])}
                  for r, w, kind, desc in t.COUPLING.ROLES],
        "score": t.score_doc(),
        "shortcuts": list(t.shortcuts()),
    }


def _lines(d: dict, verbose: bool) -> list[str]:
    pad = " " * 4
    out = [f"{d['name']}  {d['description']}", f"{pad}source    {d['source']}"]
    for s in d["sensors"]:
        out.append(f"{pad}sensor    {s['name']}: {s['bits']} bit{'s' if s['bits'] != 1 else ''} on {', '.join(s['roles'])}; "
                   f"{s['encoding']}")
    for a in d["actuators"]:
        out.append(f"{pad}actuator  {a['name']} on {a['role']}: {a['encoding']}")
    for r in d["roles"]:
        out.append(f"{pad}role      {r['role']} ({r['kind']}, {r['width']} wide): default nodes {' '.join(r['default_nodes'])}")
    out.append(f"{pad}shortcuts {', '.join(d['shortcuts'])} (exact, in design runs)")
    if verbose:
        out.append(f"{pad}score     {d['score']}")
    return out


def cmd_tasks(args) -> int:
    import json

    from sim.tasks import task_names

    for name in args.task:
        options.task_name(options.argparse.Namespace(task=name))  # loads and checks a file's task (one error line)
    described = [task_description(n) for n in task_names()]
    if args.json:
        print(json.dumps({"tasks": described}, indent=2))
        return 0
    for i, d in enumerate(described):
        if i:
            options.say(args, "")
        for line in _lines(d, args.verbose):
            options.say(args, line)
    return 0

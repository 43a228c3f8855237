"""A recorded run in rerun: every trial in a batched overview, and a few trials in full detail.

``/overview`` holds every trial at once, a few entities whatever the number of trials (static but for
``robots`` and ``running_error``): ``world`` and ``world/arena/...`` (as below), ``world/trails``
(LineStrips2D, one strip per trial: its poses and final pose, coloured by error), ``world/robots``
(Points2D, one row per step with every trial's pose at that step, one ``send_columns`` partitioned per
step), ``score/running_error`` (Scalars, one row per step with one scalar per trial) and ``trials``
(TextDocument: which trials are detailed, every trial's error).

The detailed trials (:func:`select_trials`: by default the first :data:`DETAIL_FIRST` and the best and
the worst by error) get one subtree each, ``/trial/<i>`` (``i`` = the recording's trial index):

=============================  ===============  ==============================================================
entity                         archetype        what (timelines ``step`` and ``time``; *static* = no time)
=============================  ===============  ==============================================================
``world``                      Transform3D      static: y mirrored, so that the arena is drawn with y up
``world/arena/walls``          LineStrips2D     static: the walls, and (dim) the bounds the robot's centre is clamped to
``world/arena/light``          Points2D         static: the light
``world/robot``                Points2D         the pose at which the sensors were read, coloured by phase
``world/heading``              Arrows2D         the heading at that pose
``world/trail``                LineStrips2D     the move of the step (pose_t to pose_t+1), coloured by phase
                                                (the blueprint shows every move up to the time cursor)
``bn``                         AnnotationContext static: the raster's classes (hover a pixel to see its class)
``bn/raster``                  Transform3D      static: stretches the rows (see :func:`raster_scale`)
``bn/raster/tile/<k>``         SegmentationImage static: the BN state, nodes (rows, x1 on top) x steps (columns),
                                                tiles of at most 4096 steps; input/output rows in their own colours
``bn/raster/roles``            Boxes2D          static: outlines of the input and output rows
``bn/raster/names``            Points2D         static: the node names (with their roles) left of the rows
``bn/raster/cursor``           LineStrips2D     the current step's column in the raster
``sensors/sector``,            Scalars          light sector 1..8, sound 0/1
``sensors/sound``
``wheels/left``, ``right``     Scalars          wheel commands 0/1
``score/step``                 Scalars          s_t of the move that followed
``score/running_error``        Scalars          ``1 - sum_{u<=t} c_p(u) s_u``: the error if no later move scored;
                                                non-increasing, equal to the trial's E at the last step
``events/clap``, ``events/     TextLog          a clap; a perturbation (heading turned by ...); the start of each
perturbation``, ``events/wall``                 wall contact (the pose at a clamp bound)
=============================  ===============  ==============================================================

With a landscape (:mod:`bnanalysis.views.landscape_view`) each detailed trial also gets ``landscape/...``
and ``events/attractor``.  Every per-step entity has exactly one row per logged step.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from logs.errors import ParameterError
from bnanalysis.views import palette
from bnanalysis.views.stream import step_indexes

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr

    from logs.run import Run
    from bnanalysis.views.landscape_data import RunLandscape

__all__ = [
    "RunLayout",
    "TrialData",
    "run_layout",
    "raster_scale",
    "trial_path",
    "trial_data",
    "running_error",
    "wall_contacts",
    "raster_classes",
    "node_roles",
    "node_names",
    "log_run",
    "RASTER_TILE",
    "DETAIL_FIRST",
    "OVERVIEW",
    "select_trials",
    "detail_text",
]

log = logging.getLogger(__name__)

RASTER_TILE = 4096
DETAIL_FIRST = 8
"""Trials in full detail by default: the first this many, plus the best and the worst by error."""
OVERVIEW = "/overview"
"""The entity subtree of every trial at once (batched: one entity per kind, whatever the number of trials)."""
"""Most steps (image columns) per raster tile: wide images exceed what GPUs can texture."""
WALL_EPS = 1e-9
NAME_MARGIN = 0.07
"""The node names sit this fraction of the trial's length left of the raster."""


def trial_path(trial: int) -> str:
    """The entity subtree of a trial: ``/trial/<trial>``."""
    return f"/trial/{int(trial)}"


@dataclass(frozen=True, eq=False)
class TrialData:
    """The arrays of one trial, as the views show them.

    Attributes
    ----------
    trial : int
    steps : ndarray of shape (T,), int64
    pos : ndarray of shape (T, 2), float64
    heading, sector, sound, left, right, score : ndarray of shape (T,)
    states : ndarray of shape (T, N), uint8
    claps : tuple of int
    perturb_step : int or None
    perturb_angle : float or None
    final_pos : ndarray of shape (2,) or None
    phase : ndarray of shape (T,), int64
        Task phase of each step (0 before the first clap, 1 after it, ...).
    running_error : ndarray of shape (T,), float64, or None
        None when the steps are not 1..T or the claps do not fit (see :func:`running_error`).
    error : float or None
        The trial's E as recorded.
    """

    trial: int
    steps: np.ndarray
    pos: np.ndarray
    heading: np.ndarray
    sector: np.ndarray
    sound: np.ndarray
    left: np.ndarray
    right: np.ndarray
    score: np.ndarray
    states: np.ndarray
    claps: tuple[int, ...]
    perturb_step: int | None
    perturb_angle: float | None
    final_pos: np.ndarray | None
    phase: np.ndarray
    running_error: np.ndarray | None
    error: float | None


@dataclass(frozen=True)
class RunLayout:
    """What :func:`log_run` logged, for the blueprint.

    Attributes
    ----------
    trials : tuple of int
        Trial indices, in order.
    n_nodes : int
    n_steps : dict of int to int
        Steps per trial.
    raster_scale : dict of int to float
        Vertical stretch of each trial's raster rows.
    landscape : bool
        Whether the landscape entities were logged.
    detailed : tuple of int
        The trials logged in full detail under ``/trial/<i>`` (every trial is in ``/overview``).
    """

    trials: tuple[int, ...]
    n_nodes: int
    n_steps: dict[int, int]
    raster_scale: dict[int, float]
    landscape: bool
    detailed: tuple[int, ...] = ()


def raster_scale(n_steps: int, n_nodes: int) -> float:
    """Vertical stretch of the raster rows, so that a trial's raster is about 3 times wider than high.

    Examples
    --------
    >>> raster_scale(1200, 20), raster_scale(10, 20)
    (20.0, 1.0)
    """
    return float(max(1.0, n_steps / (3.0 * max(n_nodes, 1))))


def _trial_errors(run: Run) -> dict[int, float]:
    rows = _trial_rows(run.trials)
    return {t: e for t, r in rows.items() if (e := _num(r.get("error"))) is not None}


def select_trials(
    trials: tuple[int, ...], errors: Mapping[int, float], requested: Any = None, *, first: int | None = None
) -> tuple[int, ...]:
    """The trials to log in full detail.

    Parameters
    ----------
    trials : tuple of int
        The recording's trials, in order.
    errors : mapping of int to float
        Each trial's error E (trials without one are never "best" or "worst").
    requested : None, ``"all"`` or iterable of int
        None: the first ``first`` trials (:data:`DETAIL_FIRST`) plus the best and the worst trial by error;
        ``"all"``: every trial; else these trials (``--trials``).

    Returns
    -------
    tuple of int, in the recording's order

    Raises
    ------
    ParameterError
        If a requested trial is not in the recording (the message names ``--trials``).

    Examples
    --------
    >>> select_trials(tuple(range(20)), {i: 1 / (i + 1) for i in range(20)})
    (0, 1, 2, 3, 4, 5, 6, 7, 19)
    >>> select_trials((0, 1, 2), {}, [2, 0])
    (0, 2)
    """
    first = DETAIL_FIRST if first is None else first
    if requested is None:
        chosen = set(trials[:first])
        known = [t for t in trials if t in errors]
        if known:
            chosen |= {min(known, key=lambda t: (errors[t], t)), max(known, key=lambda t: (errors[t], -t))}
    elif isinstance(requested, str) and requested == "all":
        chosen = set(trials)
    else:
        want = [int(t) for t in requested]
        have = set(trials)
        missing = sorted({t for t in want if t not in have})
        if missing:
            span = f"{trials[0]}..{trials[-1]}" if trials and list(trials) == list(range(trials[0], trials[-1] + 1)) else ", ".join(map(str, trials))
            raise ParameterError(
                f"The '--trials' option names trial{'s' if len(missing) > 1 else ''} {', '.join(map(str, missing))}, "
                f"but the recording holds {len(trials)} trial{'s' if len(trials) != 1 else ''} ({span or 'none'})."
            )
        chosen = set(want)
    return tuple(t for t in trials if t in chosen)


def run_layout(run: Run, *, landscape: bool = False, trials: Any = None) -> RunLayout:
    """What :func:`log_run` will log for ``run`` (trials, their lengths, the detailed ones), without logging.

    ``trials`` selects the detailed trials (see :func:`select_trials`).
    """
    tr = run.table["trial"]
    if not len(tr):
        return RunLayout(trials=(), n_nodes=run.n_nodes, n_steps={}, raster_scale={}, landscape=landscape)
    b = [0, *(np.flatnonzero(tr[1:] != tr[:-1]) + 1).tolist(), len(tr)]
    all_trials = tuple(int(tr[a]) for a in b[:-1])
    n_steps = {int(tr[a]): int(e - a) for a, e in zip(b[:-1], b[1:])}
    return RunLayout(
        trials=all_trials,
        n_nodes=run.n_nodes,
        n_steps=n_steps,
        raster_scale={t: raster_scale(n, run.n_nodes) for t, n in n_steps.items()},
        landscape=landscape,
        detailed=select_trials(all_trials, _trial_errors(run), trials),
    )


def _num(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _claps_of(row: Mapping[str, Any] | None) -> tuple[int, ...]:
    if row is None:
        return ()
    claps = row.get("claps")
    if isinstance(claps, (list, tuple, np.ndarray)):
        return tuple(sorted(int(c) for c in claps))
    c = _num(row.get("clap_step"))
    return () if c is None else (int(c),)


def running_error(steps: np.ndarray, score: np.ndarray, claps: tuple[int, ...], alpha: float) -> np.ndarray | None:
    """The running error of a trial: ``E_t = 1 - sum_{u <= t} c_{p(u)} s_u``.

    ``c_p = w_p / L_p`` are the phase coefficients of :mod:`sim.scoring`, so ``E_t`` starts near 1,
    never increases, and ``E_T`` is the trial's error E.

    Parameters
    ----------
    steps : ndarray of shape (T,), integer
        Must be exactly 1..T (otherwise None is returned).
    score : ndarray of shape (T,), {0, 1}
    claps : tuple of int
    alpha : float

    Returns
    -------
    ndarray of shape (T,), float64, or None

    Examples
    --------
    >>> running_error(np.arange(1, 5), np.array([1, 1, 0, 1]), (2,), 0.5).tolist()
    [0.75, 0.5, 0.5, 0.25]
    """
    from sim.scoring import phase_coefficients, phase_of_steps

    T = len(steps)
    if T == 0 or not np.array_equal(np.asarray(steps), np.arange(1, T + 1)):
        return None
    try:
        coef = phase_coefficients(claps, T, alpha)
    except ParameterError as exc:
        log.warning("no running error for claps %s in %d steps: %s", list(claps), T, exc)
        return None
    phase = phase_of_steps(claps, T)
    return 1.0 - np.cumsum(coef[phase] * np.asarray(score, dtype=np.float64))


def wall_contacts(pos: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, list[str]]:
    """Steps that start a wall contact (the centre at a clamp bound), and which walls.

    Parameters
    ----------
    pos : ndarray of shape (T, 2)
    lo, hi : float
        The clamp bounds of the centre (body radius, arena size minus body radius).

    Returns
    -------
    starts : ndarray of int64
        Row indices where a contact begins (in contact now, not at the previous step).
    walls : list of str
        For each start, the walls touched (``"left"``, ``"right"``, ``"bottom"``, ``"top"``, joined by ``" and "``).

    Examples
    --------
    >>> pos = np.array([[0.5, 0.5], [0.035, 0.5], [0.035, 0.965], [0.5, 0.5], [0.5, 0.965]])
    >>> s, w = wall_contacts(pos, 0.035, 0.965)
    >>> s.tolist(), w
    ([1, 4], ['left', 'top'])
    """
    x, y = pos[:, 0], pos[:, 1]
    sides = np.stack([x <= lo + WALL_EPS, x >= hi - WALL_EPS, y <= lo + WALL_EPS, y >= hi - WALL_EPS], axis=1)
    contact = sides.any(axis=1)
    prev = np.r_[False, contact[:-1]]
    starts = np.flatnonzero(contact & ~prev)
    names = ("left", "right", "bottom", "top")
    walls = [" and ".join(n for n, on in zip(names, sides[i]) if on) for i in starts]
    return starts.astype(np.int64), walls


def node_names(run: Run) -> list[str]:
    """The network's node names (``x1 .. xN`` unless the network names them)."""
    names = run.network.get("names") if isinstance(run.network, Mapping) else None
    if not isinstance(names, list) or len(names) != run.n_nodes:
        return [f"x{j + 1}" for j in range(run.n_nodes)]
    return [str(n) for n in names]


def node_roles(run: Run) -> dict[int, tuple[str, str]]:
    """The marked nodes of a run: node index -> (role, label), role ``"input"`` or ``"output"``.

    Taken from the recording's coupling (``/meta``), else from the network's roles.
    """
    coupling = run.meta.get("coupling") if isinstance(run.meta, Mapping) else None
    out: dict[int, tuple[str, str]] = {}
    names = node_names(run)
    if isinstance(coupling, Mapping):
        from sim.coupling import Coupling

        try:
            c = Coupling.from_dict(dict(coupling))
        except (ParameterError, TypeError) as exc:
            raise ParameterError(f"The recording's coupling in '/meta' is invalid: {exc}") from None
        if c.KIND == "light":
            out[c.sound] = ("input", f"{names[c.sound]} sound")
            for b, j in enumerate(c.light):
                out[j] = ("input", f"{names[j]} light bit {b + 1}")
        else:  # any other task: its input roles, bit by bit (e.g. prox1..prox8)
            for role, width, kind, _ in c.ROLES:
                if kind == "input":
                    for b, j in enumerate(c.role_nodes()[role]):
                        out[j] = ("input", f"{names[j]} {role}{b + 1}" if width > 1 else f"{names[j]} {role}")
        out[c.left] = ("output", f"{names[c.left]} left wheel")
        out[c.right] = ("output", f"{names[c.right]} right wheel")
    else:
        for j in run.network.get("inputs", []) or []:
            out[int(j)] = ("input", f"{names[int(j)]} input")
        for j in run.network.get("outputs", []) or []:
            out[int(j)] = ("output", f"{names[int(j)]} output")
    bad = [j for j in out if not 0 <= j < run.n_nodes]
    if bad:
        raise ParameterError(f"The recording's coupling names nodes {bad}, but its network has {run.n_nodes} nodes.")
    return out


def raster_classes(states: np.ndarray, roles: Mapping[int, tuple[str, str]]) -> np.ndarray:
    """The raster image of a trial: class ids of shape (N, T), uint8, ``2 * role + value``
    (role 0 free, 1 input, 2 output; see :data:`bnanalysis.views.palette.RASTER_CLASSES`).

    Examples
    --------
    >>> raster_classes(np.array([[1, 0, 1], [0, 1, 1]], np.uint8), {0: ("input", "x1"), 2: ("output", "x3")}).tolist()
    [[3, 2], [0, 1], [5, 5]]
    """
    code = np.zeros(states.shape[1], np.uint8)
    for j, (role, _) in roles.items():
        code[j] = 1 if role == "input" else 2
    return (2 * code[:, None] + states.T).astype(np.uint8)


def _trial_rows(trials: pd.DataFrame) -> dict[int, dict[str, Any]]:
    if trials is None or not len(trials):
        return {}
    return {int(r["trial"]): r for r in trials.to_dict("records") if _num(r.get("trial")) is not None}


def trial_data(run: Run) -> list[TrialData]:
    """Split a run into :class:`TrialData`, in trial order."""
    table = run.table
    if not len(table):
        return []
    states = run.states()
    tr = table["trial"]
    bounds = [0, *(np.flatnonzero(tr[1:] != tr[:-1]) + 1).tolist(), len(table)]
    rows = _trial_rows(run.trials)
    task = run.meta.get("task") if isinstance(run.meta, Mapping) else None
    alpha = float(task.get("alpha", 0.5)) if isinstance(task, Mapping) else 0.5
    out = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        t = table[a:b]
        trial = int(t["trial"][0])
        row = rows.get(trial)
        steps = t["step"].astype(np.int64)
        claps = _claps_of(row)
        score = t["score"]
        fx, fy = (_num(row.get("final_x")), _num(row.get("final_y"))) if row else (None, None)
        ps = _num(row.get("perturb_step")) if row else None
        pa = _num(row.get("perturb_angle")) if row else None
        out.append(
            TrialData(
                trial=trial,
                steps=steps,
                pos=np.stack([t["pos_x"], t["pos_y"]], axis=1),
                heading=t["heading"].astype(np.float64),
                sector=t["sector"],
                sound=t["sound"],
                left=t["left"],
                right=t["right"],
                score=score,
                states=states[a:b],
                claps=claps,
                perturb_step=None if ps is None else int(ps),
                perturb_angle=pa,
                final_pos=None if fx is None or fy is None else np.array([fx, fy]),
                phase=np.searchsorted(np.asarray(claps, np.int64), steps, side="left").astype(np.int64),
                running_error=running_error(steps, score, claps, alpha),
                error=_num(row.get("error")) if row else None,
            )
        )
    return out


def _world(meta: Mapping[str, Any]) -> Any:
    from sim.world import WorldConfig

    w = meta.get("world") if isinstance(meta, Mapping) else None
    if isinstance(w, Mapping):
        try:
            return WorldConfig.from_dict(dict(w))
        except ParameterError as exc:
            log.warning("the recording's world configuration is invalid (%s); drawing the default arena", exc)
    return WorldConfig()


def _ones(n: int) -> np.ndarray:
    return np.ones(n, dtype=np.int64)


def _strips(seg: np.ndarray) -> Any:
    """Strips of equal length, shape (n, k, 2), as rerun's LineStrip2D Arrow array, built without a Python
    loop over the strips (rerun's own conversion walks them one by one: 0.2 s per 100,000)."""
    import pyarrow as pa
    import rerun as rr

    dtype = rr.components.LineStrip2DBatch._ARROW_DATATYPE
    n, k = seg.shape[:2]
    offsets = pa.array(np.arange(0, n * k + 1, k, dtype=np.int32))
    flat = pa.array(np.ascontiguousarray(seg, dtype=np.float32).reshape(-1))
    inner = pa.FixedSizeListArray.from_arrays(flat, type=dtype.value_type)
    return pa.ListArray.from_arrays(offsets, inner, type=dtype)


def _series_style(rec: rr.RecordingStream, entity: str, name: str, color: tuple[int, int, int], *, points: bool = False) -> None:
    import rerun as rr

    if points:
        rec.log(entity, rr.SeriesPoints(names=name, colors=[color], marker_sizes=[2.0]), static=True)
    else:
        rec.log(entity, rr.SeriesLines(names=name, colors=[color], widths=[1.5]), static=True)


def _scalars(rec: rr.RecordingStream, entity: str, idx: list[Any], values: np.ndarray) -> None:
    import rerun as rr

    rec.send_columns(entity, indexes=idx, columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)))


def _text(rec: rr.RecordingStream, entity: str, steps: np.ndarray, dt: float, texts: list[str], level: str) -> None:
    import rerun as rr

    if not texts:
        return
    rec.send_columns(
        entity,
        indexes=step_indexes(np.asarray(steps, np.int64), dt),
        columns=rr.TextLog.columns(text=texts, level=[level] * len(texts)),
    )


def _log_arena(rec: rr.RecordingStream, p: str, world: Any) -> None:
    import rerun as rr

    s, lo, hi = world.arena_size, world.lo, world.hi
    rec.log(f"{p}/world", rr.Transform3D(translation=[0.0, s, 0.0], scale=[1.0, -1.0, 1.0]), static=True)
    rec.log(
        f"{p}/world/arena/walls",
        rr.LineStrips2D(
            [[[0, 0], [s, 0], [s, s], [0, s], [0, 0]], [[lo, lo], [hi, lo], [hi, hi], [lo, hi], [lo, lo]]],
            colors=[palette.WALL, (90, 90, 90)],
            radii=[-2.0, -0.75],
            labels=["walls", "clamp bounds of the centre"],
            show_labels=False,
        ),
        static=True,
    )
    rec.log(
        f"{p}/world/arena/light",
        rr.Points2D([[world.light_x, world.light_y]], radii=[0.025], colors=[palette.LIGHT], labels=["light"]),
        static=True,
    )


def _log_robot(rec: rr.RecordingStream, p: str, d: TrialData, idx: list[Any], world: Any) -> None:
    import rerun as rr

    n = len(d.steps)
    colors = palette.PHASE_COLORS[d.phase % 2]
    ones = _ones(n)
    rec.log(f"{p}/world/robot", rr.Points2D.from_fields(radii=[world.body_radius]), static=True)
    rec.send_columns(f"{p}/world/robot", indexes=idx, columns=rr.Points2D.columns(positions=d.pos, colors=colors).partition(ones))
    vec = 3.0 * world.body_radius * np.stack([np.cos(d.heading), np.sin(d.heading)], axis=1)
    rec.log(f"{p}/world/heading", rr.Arrows2D.from_fields(colors=[palette.HEADING], radii=[-2.0], draw_order=[40.0]), static=True)
    rec.send_columns(f"{p}/world/heading", indexes=idx, columns=rr.Arrows2D.columns(origins=d.pos, vectors=vec).partition(ones))
    end = np.empty_like(d.pos)
    end[:-1] = d.pos[1:]
    end[-1] = d.final_pos if d.final_pos is not None else d.pos[-1]
    seg = np.stack([d.pos, end], axis=1)
    rec.log(f"{p}/world/trail", rr.LineStrips2D.from_fields(radii=[-1.5]), static=True)
    rec.send_columns(f"{p}/world/trail", indexes=idx, columns=rr.LineStrips2D.columns(strips=_strips(seg), colors=colors).partition(ones))


def _log_raster(
    rec: rr.RecordingStream, p: str, d: TrialData, idx: list[Any], roles: Mapping[int, tuple[str, str]], names: list[str]
) -> None:
    import rerun as rr

    T, N = d.states.shape
    scale = raster_scale(T, N)
    rec.log(
        f"{p}/bn",
        rr.AnnotationContext([rr.ClassDescription(info=rr.AnnotationInfo(id=i, label=lab, color=col)) for i, lab, col in palette.RASTER_CLASSES]),
        static=True,
    )
    rec.log(f"{p}/bn/raster", rr.Transform3D(scale=[1.0, scale, 1.0]), static=True)
    img = raster_classes(d.states, roles)
    for k, a in enumerate(range(0, T, RASTER_TILE)):
        tile = np.ascontiguousarray(img[:, a : a + RASTER_TILE])
        ent = f"{p}/bn/raster/tile/{k}"
        rec.log(ent, rr.SegmentationImage(tile), rr.Transform3D(translation=[float(a), 0.0, 0.0]), static=True)
    if roles:
        js = sorted(roles)
        rec.log(
            f"{p}/bn/raster/roles",
            rr.Boxes2D(
                centers=[[T / 2.0, j + 0.5] for j in js],
                half_sizes=[[T / 2.0, 0.5] for _ in js],
                colors=[palette.ROLE_COLORS[roles[j][0]] for j in js],
                radii=[-0.75] * len(js),
            ),
            static=True,
        )
    rec.log(
        f"{p}/bn/raster/names",
        rr.Points2D(
            [[-NAME_MARGIN * T, j - 0.3] for j in range(N)],
            radii=[-0.5],
            colors=[palette.ROLE_COLORS[roles[j][0]] if j in roles else palette.ROLE_COLORS["free"] for j in range(N)],
            labels=[roles[j][1] if j in roles else names[j] for j in range(N)],
            show_labels=True,
        ),
        static=True,
    )
    x = np.arange(T, dtype=np.float64) + 0.5
    strips = np.stack([np.stack([x, np.full(T, -0.5)], axis=1), np.stack([x, np.full(T, N + 0.5)], axis=1)], axis=1)
    rec.log(f"{p}/bn/raster/cursor", rr.LineStrips2D.from_fields(colors=[palette.CURSOR], radii=[-1.5]), static=True)
    rec.send_columns(f"{p}/bn/raster/cursor", indexes=idx, columns=rr.LineStrips2D.columns(strips=_strips(strips)).partition(_ones(T)))


def _log_series(rec: rr.RecordingStream, p: str, d: TrialData, idx: list[Any]) -> None:
    for ent, name, key, values in (
        ("sensors/sector", "light sector (1..8)", "sector", d.sector),
        ("sensors/sound", "sound", "sound", d.sound),
        ("wheels/left", "left wheel", "left", d.left),
        ("wheels/right", "right wheel", "right", d.right),
        ("score/step", "score s_t", "score", d.score),
    ):
        _series_style(rec, f"{p}/{ent}", name, palette.SERIES[key])
        _scalars(rec, f"{p}/{ent}", idx, values)
    if d.running_error is not None:
        _series_style(rec, f"{p}/score/running_error", "running error", palette.SERIES["running_error"])
        _scalars(rec, f"{p}/score/running_error", idx, d.running_error)


def _log_events(rec: rr.RecordingStream, p: str, d: TrialData, dt: float, world: Any) -> None:
    claps = [c for c in d.claps if d.steps.size and d.steps[0] <= c <= d.steps[-1]]
    texts = []
    for k, c in enumerate(claps):
        goal = "away from" if (k + 1) % 2 else "towards"
        texts.append(f"clap {k + 1} at step {c} (sound on): from now on the robot should move {goal} the light")
    _text(rec, f"{p}/events/clap", np.array(claps, np.int64), dt, texts, "INFO")
    if d.perturb_step is not None and d.perturb_angle is not None and d.steps.size and d.steps[0] <= d.perturb_step <= d.steps[-1]:
        i = int(np.searchsorted(d.steps, d.perturb_step))
        after = math.degrees(float(d.heading[i])) if i < len(d.heading) and d.steps[i] == d.perturb_step else float("nan")
        _text(
            rec, f"{p}/events/perturbation", np.array([d.perturb_step]), dt,
            [f"perturbation at step {d.perturb_step}: heading turned by {math.degrees(d.perturb_angle):+.1f} deg (now {after:.1f} deg)"],
            "WARN",
        )
    starts, walls = wall_contacts(d.pos, world.lo, world.hi)
    _text(
        rec, f"{p}/events/wall", d.steps[starts], dt,
        [f"wall contact at step {int(d.steps[i])}: {w} wall (x = {d.pos[i, 0]:.3f}, y = {d.pos[i, 1]:.3f})" for i, w in zip(starts, walls)],
        "DEBUG",
    )


def error_color(e: float | None) -> tuple[int, int, int]:
    """A trail's colour in the overview: green for error 0, red for error 1, grey without an error.

    Examples
    --------
    >>> error_color(0.0), error_color(1.0), error_color(None)
    ((40, 220, 80), (240, 40, 80), (120, 120, 120))
    """
    if e is None:
        return (120, 120, 120)
    f = min(max(float(e), 0.0), 1.0)
    return (int(round(40 + 200 * f)), int(round(220 - 180 * f)), 80)


def detail_text(layout: RunLayout, errors: Mapping[int, float], requested: Any = None) -> str:
    """The overview's text document: which trials have a detailed tab, and every trial's error."""
    det = set(layout.detailed)
    why = "chosen with --trials" if requested not in (None, "all") else ("every trial (--all-trials)" if requested == "all" else
                                                                          f"the first {DETAIL_FIRST} trials and the best and the worst by error")
    lines = [
        f"# {len(layout.trials)} trials, {len(layout.detailed)} in detail",
        "",
        f"Detailed tabs (arena, BN raster, time series, events{', landscape' if layout.landscape else ''}): "
        f"trials {', '.join(map(str, layout.detailed)) or 'none'} ({why}).",
        "Every trial's trail, robot and running error are in the overview; "
        "`bnrobot view --trials I [I ...]` or `--all-trials` chooses the detailed trials.",
        "",
        "| trial | steps | error E | detailed |",
        "|---:|---:|---:|:---:|",
    ]
    for t in layout.trials:
        e = errors.get(t)
        lines.append(f"| {t} | {layout.n_steps[t]} | {'' if e is None else f'{e:.4f}'} | {'yes' if t in det else ''} |")
    return "\n".join(lines) + "\n"


def _log_overview(rec: rr.RecordingStream, trials: list[TrialData], dt: float, world: Any, text: str) -> None:
    """Every trial at once, in a few batched calls (see the module docstring, ``/overview``)."""
    import rerun as rr

    p = OVERVIEW
    _log_arena(rec, p, world)
    rec.log(f"{p}/trials", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    if not trials:
        return
    strips = [np.vstack([d.pos, d.final_pos[None, :]]) if d.final_pos is not None else d.pos for d in trials]
    rec.log(
        f"{p}/world/trails",
        rr.LineStrips2D(
            strips,
            colors=[error_color(d.error) for d in trials],
            radii=[-1.0],
            labels=[f"trial {d.trial}" + ("" if d.error is None else f": E = {d.error:.3f}") for d in trials],
            show_labels=False,
        ),
        static=True,
    )
    # the robots of all trials, one row per step (the trials that have that step, in trial order)
    steps = np.concatenate([d.steps for d in trials])
    order = np.argsort(steps, kind="stable")
    pos = np.concatenate([d.pos for d in trials])[order]
    colors = np.concatenate([palette.PHASE_COLORS[d.phase % 2] for d in trials])[order]
    uniq, lengths = np.unique(steps[order], return_counts=True)
    rec.log(f"{p}/world/robots", rr.Points2D.from_fields(radii=[world.body_radius]), static=True)
    rec.send_columns(
        f"{p}/world/robots", indexes=step_indexes(uniq, dt),
        columns=rr.Points2D.columns(positions=pos, colors=colors).partition(lengths.astype(np.int64)),
    )
    # every trial's running error: one batch of scalars per step (one series per trial)
    have = [d for d in trials if d.running_error is not None]
    if have and all(np.array_equal(d.steps, have[0].steps) for d in have):
        rec.log(
            f"{p}/score/running_error",
            rr.SeriesLines(names=[f"trial {d.trial}" for d in have], colors=[error_color(d.error) for d in have], widths=[1.0]),
            static=True,
        )
        vals = np.stack([d.running_error for d in have], axis=1)  # (T, n_trials)
        rec.send_columns(
            f"{p}/score/running_error", indexes=step_indexes(have[0].steps, dt),
            columns=rr.Scalars.columns(scalars=vals.reshape(-1)).partition(np.full(len(vals), len(have), np.int64)),
        )
    else:  # trials of different lengths: one series each
        for d in have:
            ent = f"{p}/score/running_error/{d.trial}"
            _series_style(rec, ent, f"trial {d.trial}", error_color(d.error))
            _scalars(rec, ent, step_indexes(d.steps, dt), d.running_error)


def log_run(rec: rr.RecordingStream, run: Run, *, landscape: RunLandscape | None = None, trials: Any = None) -> RunLayout:
    """Log a run recording to ``rec`` (see the module docstring for the entities).

    Parameters
    ----------
    rec : rerun.RecordingStream
    run : logs.run.Run
        From :func:`logs.run.read_run`.
    landscape : RunLandscape, optional
        The run mapped onto its attractor landscape (:func:`bnanalysis.views.landscape_data.run_landscape`).
    trials : None, ``"all"`` or iterable of int
        The trials logged in full detail (see :func:`select_trials`); every trial is in the overview.

    Returns
    -------
    RunLayout
    """
    world = _world(run.meta)
    layout = run_layout(run, landscape=landscape is not None, trials=trials)
    detailed = set(layout.detailed)
    roles = node_roles(run) if detailed else {}
    names = node_names(run)
    data = trial_data(run)
    errors = _trial_errors(run)
    _log_overview(rec, data, run.dt, world, detail_text(layout, errors, trials))
    lay_graph = None
    if landscape is not None and detailed:
        from bnanalysis.views.landscape_view import graph_arrays, observed

        words, changes = observed(landscape.steps, run.table["trial"])
        lay_graph = graph_arrays(landscape.graph, landscape.coupling, words=words, changes=changes)
    offset = 0
    for d in data:
        if d.trial in detailed:
            p = trial_path(d.trial)
            idx = step_indexes(d.steps, run.dt)
            _log_arena(rec, p, world)
            _log_robot(rec, p, d, idx, world)
            _log_raster(rec, p, d, idx, roles, names)
            _log_series(rec, p, d, idx)
            _log_events(rec, p, d, run.dt, world)
            if landscape is not None and lay_graph is not None:
                from bnanalysis.views.landscape_view import log_trial_landscape

                part = landscape.steps.iloc[offset : offset + len(d.steps)]
                log_trial_landscape(rec, p, d.steps, run.dt, part, lay_graph)
        offset += len(d.steps)
    return layout

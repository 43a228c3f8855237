"""The task API: a task is a definition, not a code path.

A :class:`Task` bundles what a BN-robotics experiment needs besides the network:

* its **world elements** (:meth:`Task.elements`: arena, light, obstacles, ground regions) and the
  robot's physics (:attr:`Task.world`, a :class:`sim.world.WorldConfig`);
* its **sensors** (:meth:`Task.sensors`: each a function of the pose and the world giving bits, with a
  documented encoding and the *roles* it clamps; the roles are played by nodes found by name, see
  :func:`sim.coupling.resolve_coupling`) and its **actuators** (:meth:`Task.actuators`);
* its **trial distribution** (:attr:`Task.trials`, a :class:`sim.task_config.TaskConfig`, and
  :meth:`Task.make_trials`);
* its **per-step score and error** (:meth:`Task.score_doc`; the error of a trial is
  ``1 - sum_p c_p S_p`` over its phases, :mod:`sim.scoring`).

Each task has a readable reference runner (:meth:`Task.reference`) and a compiled batch kernel
(:meth:`Task.simulate`, :meth:`Task.evaluate`) that share its physics functions and agree bit for bit.
A task is stored as ``{"name": ..., "params": {...}}`` (:meth:`Task.to_dict`) in every recording and
result, so a file alone re-runs it (:func:`task_from_dict`).  The registry (:func:`register`,
:func:`get_task`, :func:`task_names`) lists the tasks by name; ``clap-light`` (the paper's) is the default.
Besides the built-in tasks it holds the plug-ins (:mod:`sim.tasks.plugins`): a task class of a Python
file (``FILE.py:Class``; its dict also stores ``"source"``, so it loads again wherever the dict goes)
and the entry points of the group ``bnrobotics.tasks``, read the first time a name is not found.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from logs.errors import ParameterError
from sim.coupling import TASKS_OF_KIND, CouplingBase, RoleResolution, resolve_coupling, role_resolution
from sim.network import BooleanNetwork
from sim.task_config import TaskConfig
from sim.trace import Trace
from sim.trials import TrialBatch, TrialSpec
from sim.world import WorldConfig

if TYPE_CHECKING:  # the compiled kernel (numba) is imported only by the runners that need it
    from sim._kernels.kernel_types import Evaluation, KernelNetwork

__all__ = ["Sensor", "Actuator", "Task", "register", "get_task", "task_class", "task_names", "task_table", "task_from_dict",
           "task_name_of", "task_source", "DEFAULT_TASK"]

DEFAULT_TASK = "clap-light"


@dataclass(frozen=True)
class Sensor:
    """A sensor: the roles it clamps and how its reading becomes their bits."""

    name: str
    """Sensor name (also the log column(s) it fills)."""
    roles: tuple[str, ...]
    """Coupling roles whose nodes it clamps."""
    bits: int
    """Number of bits (nodes) it clamps."""
    encoding: str
    """What the bits mean."""


@dataclass(frozen=True)
class Actuator:
    """An actuator: the output role that drives it and what its bit does."""

    name: str
    role: str
    encoding: str


@dataclass(frozen=True, kw_only=True)
class Task:
    """Base class of the tasks (frozen; subclasses add their own world elements as fields).

    Subclasses set :attr:`NAME`, :attr:`DESCRIPTION`, :attr:`COUPLING` and implement the runners.
    """

    NAME: ClassVar[str] = ""
    DESCRIPTION: ClassVar[str] = ""
    COUPLING: ClassVar[type[CouplingBase]] = CouplingBase
    INCREMENTAL: ClassVar[bool] = False
    """Whether exact partial re-simulation (:mod:`sim.incremental`) holds for the task: its robot holds nothing beyond
    its pose and its network's state, so a trial back on its stored pose and state stays on its stored trajectory.
    True for every composed task (:class:`sim.tasks.ComposedTask`, whose parts are functions of the pose, the step
    and the trial's draws); a task of another kind that cannot promise it leaves it False, and the design then uses
    the read sets and early rejection alone."""
    SCORES_AT_MOST_ONE: ClassVar[bool] = True
    """Whether no step score exceeds 1 (every built-in score lies in [0, 1]): the assumption of early rejection, whose
    lower bound of a candidate's error counts each step still to come as a score of at most 1.  A task whose scores
    may exceed 1 sets it False, and the design then simulates its candidates to the end (the read-set shortcut holds
    for every task).  The readable runner checks it at every step."""
    SUCCESS_ERROR: ClassVar[float] = 0.5
    """A campaign's run is *successful* when its median training and test errors are both below this (*assumed*:
    0.5 unless the task says otherwise; the paper's ``clap-light`` 0.25)."""

    world: WorldConfig
    """The robot's physics (arena size, body, wheels, dt, noise)."""
    trials: TaskConfig
    """The trial distribution (T, claps, perturbation, start box and state) and the error weights."""
    coupling: CouplingBase
    """Which nodes play the sensor and motor roles (0-based indices for one network)."""

    def __post_init__(self) -> None:
        if not isinstance(self.coupling, self.COUPLING):
            raise ParameterError(
                f"The task {self.NAME!r} needs a {self.COUPLING.__name__} coupling; got {type(self.coupling).__name__}."
            )

    # ------------------------------------------------------------------ definition
    def sensors(self) -> tuple[Sensor, ...]:
        """The sensors, in input-word order."""
        raise NotImplementedError

    def actuators(self) -> tuple[Actuator, ...]:
        """The actuators (the wheels)."""
        return (
            Actuator("left", "left", "left wheel: 1 = on at speed v, 0 = stopped"),
            Actuator("right", "right", "right wheel: 1 = on at speed v, 0 = stopped"),
        )

    @property
    def score_dtype(self) -> str:
        """The dtype a recording stores the step scores in (:data:`logs.steps.SCORE_DTYPES`): ``"u1"`` for
        0/1 scores, ``"<f8"`` for a continuous objective."""
        return "u1"

    def elements(self) -> dict[str, Any]:
        """The world's elements: ``arena`` (x_min, y_min, x_max, y_max), ``light`` ((x, y) or None), ``obstacles``
        (``{"box": [x0, y0, x1, y1]}`` or ``{"cylinder": [x, y, r]}`` each) and ``ground``, the regions marked on the
        floor (``{"circle": [x, y, r]}`` or ``{"box": [x0, y0, x1, y1]}``, with ``"tone": "dark"`` or ``"light"``);
        the views draw them (:mod:`bnanalysis.views.trajectory_figure`)."""
        w = self.world
        return {"arena": (0.0, 0.0, w.arena_size, w.arena_size), "light": None, "obstacles": [], "ground": []}

    def score_doc(self) -> str:
        """The per-step score and the trial error, in words."""
        raise NotImplementedError

    def params(self) -> dict[str, Any]:
        """Everything that defines the task, JSON-serialisable (inverse: :meth:`from_params`)."""
        return {"world": self.world.to_dict(), "trials": self.trials.to_dict(), "coupling": self.coupling.to_dict()}

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> Task:
        """The task from :meth:`params` (missing parts take the task's defaults)."""
        from sim.coupling import coupling_from_dict

        base = cls.default()
        p = dict(params)
        unknown = sorted(set(p) - set(base.params()))
        if unknown:
            raise ParameterError(f"Unknown parameters {unknown} of task {cls.NAME!r}; expected some of {sorted(base.params())}.")
        kw = {
            "world": WorldConfig.from_dict(p["world"]) if "world" in p else base.world,
            "trials": TaskConfig.from_dict(p["trials"]) if "trials" in p else base.trials,
            "coupling": coupling_from_dict(p["coupling"]) if "coupling" in p else base.coupling,
        }
        kw.update(cls._extra_from_params(p, base))
        return cls(**kw)

    @classmethod
    def _extra_from_params(cls, params: Mapping[str, Any], base: Task) -> dict[str, Any]:
        return {}

    @classmethod
    def default(cls) -> Task:
        """The task with its documented defaults."""
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """``{"name": NAME, "params": params()}``: what recordings and results store; a task loaded from a
        file adds ``"source": "/absolute/path.py:Class"`` (:func:`task_from_dict` loads it again)."""
        source = task_source(self.NAME) if _REGISTRY.get(self.NAME) is type(self) else None
        return {"name": self.NAME, "params": self.params(), **({"source": source} if source else {})}

    def __reduce_ex__(self, protocol):
        # a task of a file pickles as its dict, so a process that has not loaded the file (a Dask worker) loads it
        d = self.to_dict()
        return (task_from_dict, (d,)) if "source" in d else super().__reduce_ex__(protocol)

    def replace(self, **changes) -> Task:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def with_trials(self, trials: TaskConfig) -> Task:
        """The same task with another trial distribution (a design phase)."""
        return replace(self, trials=trials)

    def for_network(self, net: BooleanNetwork, mapping: Mapping[str, Any] | None = None) -> Task:
        """The task with its roles played by ``net``'s nodes, found by name (:func:`sim.coupling.resolve_coupling`)."""
        return replace(self, coupling=resolve_coupling(net, self.coupling, mapping))

    def roles_of(self, net: BooleanNetwork, mapping: Mapping[str, Any] | None = None, *,
                 coupling: CouplingBase | None = None) -> RoleResolution:
        """Which of ``net``'s nodes play this task's roles, and by which rule (:func:`sim.coupling.role_resolution`)."""
        return role_resolution(net, self.coupling, mapping, coupling=coupling)

    # ------------------------------------------------------------------ trials and runners
    def make_trials(self, n: int, n_nodes: int, seed: int) -> list[TrialSpec]:
        """Draw ``n`` trial specs of this task from ``seed`` (see :func:`sim.trials.make_trials`)."""
        raise NotImplementedError

    def batch(self, specs: Sequence[TrialSpec], n_nodes: int | None = None, update=None) -> TrialBatch:
        """Pack specs for the kernel (T and the error weights of :attr:`trials`; ``update`` a
        :class:`sim.update.UpdateScheme`, default synchronous)."""
        from sim.trials import batch_of

        return batch_of(specs, self.trials.steps, self.world, self.trials.alpha, n_nodes, update=update)

    def kernel_network(self, net: BooleanNetwork) -> KernelNetwork:
        """``net`` in the kernel's form under this task's coupling (the clamped inputs are not free)."""
        from sim._kernels.kernel_types import kernel_network

        return kernel_network(net, self.coupling)

    def simulate(self, net: BooleanNetwork, specs: Sequence[TrialSpec] | TrialBatch, *, update=None) -> Trace:
        """Every trial with the compiled kernel, everything recorded (``update``: the network's update scheme)."""
        raise NotImplementedError

    def reference(self, net: BooleanNetwork, specs: Sequence[TrialSpec], *, update=None) -> Trace:
        """Every trial with the readable reference runner (bit for bit :meth:`simulate`)."""
        raise NotImplementedError

    def evaluate(
        self, kn: KernelNetwork, batch: TrialBatch, *, track_reads: bool = False, bound: float | None = None,
        trials: np.ndarray | None = None, known_lb: float = 0.0,
    ) -> Evaluation:
        """Phase score sums and errors (see :func:`sim.kernel.evaluate` for the parameters)."""
        raise NotImplementedError

    def shortcuts(self) -> tuple[str, ...]:
        """The exact shortcuts the design uses for this task: the read sets (always), early rejection (where
        :attr:`SCORES_AT_MOST_ONE`) and partial re-simulation (where :attr:`INCREMENTAL`)."""
        return (("read sets",) + (("early rejection",) if self.SCORES_AT_MOST_ONE else ())
                + (("partial re-simulation",) if self.INCREMENTAL else ()))

    def hand_made(self) -> dict[str, Callable[..., BooleanNetwork]]:
        """The task's own hand-made controllers by name, each a function of a coupling of the task (None: the
        default one) giving a network; the first is a campaign's baseline level.  None by default (``{}``)."""
        return {}

    def input_columns(self) -> tuple[str, ...]:
        """Names of the per-step sensor columns the task logs beyond the paper's ``sector``/``sound``."""
        return ()


_REGISTRY: dict[str, type[Task]] = {}
_SOURCES: dict[str, str] = {}
"""NAME -> ``"/absolute/path.py:Class"`` of every registered task loaded from a file."""
_PLUGINS: Any = None
"""The loader of the plug-ins (:mod:`sim.tasks.plugins`, which sets it when ``sim.tasks`` is imported; this
module does not import it, which imports this one)."""


def register(cls: type[Task], *, source: str | None = None) -> type[Task]:
    """Add a task class to the registry under its :attr:`Task.NAME` (a class decorator); ``source``: the
    ``"/absolute/path.py:Class"`` it was loaded from (:func:`sim.tasks.plugins.load_task_file` passes it)."""
    if not cls.NAME:
        raise ParameterError(f"A task class must set NAME; {cls.__name__} does not.")
    _REGISTRY[cls.NAME] = cls
    if source is not None:
        _SOURCES[cls.NAME] = source
    kind = TASKS_OF_KIND.setdefault(cls.COUPLING.KIND, [])
    if cls.NAME not in kind:
        kind.append(cls.NAME)
    return cls


def task_names() -> list[str]:
    """The registered task names (the entry points' included), the default first."""
    if _PLUGINS is not None:
        _PLUGINS.load_entry_points()
    return sorted(_REGISTRY, key=lambda n: (n != DEFAULT_TASK, n))


def task_source(name: str) -> str | None:
    """The ``"/absolute/path.py:Class"`` the task ``name`` was loaded from; None for the others."""
    return _SOURCES.get(name)


def task_class(name: str, source: str | None = None) -> type[Task]:
    """The class of the task ``name``: a registered one, else the one of ``source`` (a ``FILE.py:Class``
    stored beside the name), else an entry point of ``bnrobotics.tasks`` of that name; ``name`` may itself be
    ``FILE.py:Class`` (:mod:`sim.tasks.plugins`).

    Raises
    ------
    ParameterError
        If no task has that name (the message lists the known ones), or a plug-in fails its checks.
    """
    if name in _REGISTRY:
        return _REGISTRY[name]
    cls = _PLUGINS.find_task(name, source) if _PLUGINS is not None else None
    if cls is None:
        raise ParameterError(f"The 'task' parameter must be one of {task_names()} or FILE.py:Class; got {name!r}.")
    return cls


def get_task(name: str = DEFAULT_TASK, params: Mapping[str, Any] | None = None, *, source: str | None = None) -> Task:
    """The task ``name`` with its defaults, or with ``params`` (as :meth:`Task.params` writes them);
    ``source``: where a task of a file comes from when ``name`` is not registered (:func:`task_class`).

    Raises
    ------
    ParameterError
        If no task has that name (the message lists the known ones).
    """
    cls = task_class(name, source)
    return cls.default() if params is None else cls.from_params(params)


def task_from_dict(d: Mapping[str, Any]) -> Task:
    """The task stored as ``{"name": ..., "params": ..., "source": ...}`` by :meth:`Task.to_dict` (the
    source file is loaded when the name is not registered)."""
    if not isinstance(d, Mapping) or "name" not in d:
        raise ParameterError(f"A stored task must be an object with a 'name'; got {d!r}.")
    return get_task(d["name"], d.get("params") or {}, source=d.get("source"))


def task_name_of(net: BooleanNetwork | None, name: str | None = None) -> str:
    """The task of a network: ``name`` when given, else the one its file records (``metadata["task"]``,
    written by every design, adaptation and baseline; a task of a file also ``metadata["task_source"]``,
    loaded when the name is not registered), else the default task.  ``name`` may be ``FILE.py:Class``.

    Raises
    ------
    ParameterError
        If the name (given or recorded) is not a registered task and no source loads it.
    """
    meta = net.metadata if net is not None else {}
    recorded, source = meta.get("task"), meta.get("task_source")
    chosen = name or (recorded if isinstance(recorded, str) else None) or DEFAULT_TASK
    return task_class(chosen, source if chosen == recorded and isinstance(source, str) else None).NAME


def task_of_coupling(coupling: CouplingBase) -> str:
    """The name of the registered task whose coupling is of ``coupling``'s kind (e.g. ``"obstacles"`` for a
    :class:`sim.coupling.ProxCoupling`).

    >>> from sim.coupling import ProxCoupling
    >>> from sim.tasks import task_of_coupling
    >>> task_of_coupling(ProxCoupling())
    'obstacles'
    """
    for name in sorted(task_names(), key=lambda n: not _REGISTRY[n].__module__.startswith("sim.tasks.")):  # built-ins first
        if type(coupling) is _REGISTRY[name].COUPLING:
            return name
    raise ParameterError(f"The 'coupling' parameter must be the coupling of a registered task ({', '.join(task_names())}); "
                         f"got {type(coupling).__name__}.")


def task_table() -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every registered task, the default first (for ``bnrobot tasks``)."""
    return [(n, _REGISTRY[n].DESCRIPTION) for n in task_names()]



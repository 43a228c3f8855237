"""A task's parts: the plain functions one compiled kernel and the readable reference runner are built from.

A task written through :class:`sim.tasks.composed.ComposedTask` supplies four functions of one robot (one
*lane*) at one step, plain Python that numba can compile (floats, ints, booleans, ``math``, numpy arrays,
and calls of other such functions *by name*: :func:`compile_part` compiles those too).  The readable runner
(:func:`sim.tasks.runner.run_reference`) calls them as Python; the batch kernel
(:mod:`sim._kernels.composed`) inlines their compiled forms into its lane loops.  Both do the same
floating-point operations in the same order, so they agree bit for bit.

``sense(x, y, c, s, t, clap, E, values, bits) -> reading``
    The sensors at the pose ``(x, y)`` with heading vector ``(c, s) = (cos theta, sin theta)`` at step
    ``t`` (1-based; ``clap`` is True at a clap step of the trial).  Writes the input bits (uint8, one per input
    node, in the coupling's input order) into ``bits`` and any continuous readings it wants recorded into
    ``values`` (float64, :attr:`Parts.n_values` of them); returns one float the score may use (e.g. the
    largest proximity reading).
``actuate(outs, E) -> (v_left, v_right)``
    The wheel speeds (m/s) of the output bits ``outs`` (uint8, in the coupling's output order).  With
    actuator noise the kernel multiplies each by the trial's factor of the step.
``constrain(x, y, nx, ny, E) -> (x, y, blocked)``
    Where the centre ends when a move from ``(x, y)`` aims at ``(nx, ny)`` (walls, obstacles), and whether
    that changed the move.
``score(x, y, nx, ny, outs, reading, bits, blocked, phase, E) -> float``
    The step's score: ``(x, y)`` before the move, ``(nx, ny)`` after it, ``reading`` and ``bits`` from
    ``sense`` at this step, ``phase`` the trial's phase (0 before its first clap, 1 after it, ...).

One optional part, for a task whose sensors can be noisy (the world's ``sensor_noise`` > 0):

``noise(offset, values, bits, E) -> None``
    Called after ``sense`` in a noisy world with the trial's draw for the step, ``offset`` (-1, 0 or +1: with
    probability ``sensor_noise`` a reading replaced by its neighbour on the side drawn, else 0); it edits
    ``values`` and ``bits`` in place (the paper's task shifts the light sector, then encodes it again).  A task
    without it refuses a ``sensor_noise`` above 0.

The parts must keep no state: what each returns and writes depends only on its arguments (it does not edit ``E``
or keep anything between calls).  The kernel, the readable runner and the design's partial re-simulation
(:mod:`sim.incremental.composed`, which restarts a robot from its stored pose) all rely on it.

``E`` is the task's *elements* record (:meth:`sim.tasks.composed.ComposedTask.element_values`): a named tuple of
numbers and arrays, built once, that the parts read (``E.light_x``, ``E.boxes``, ...).
"""

from __future__ import annotations

import hashlib
import inspect
import types
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from logs.errors import ParameterError

__all__ = ["Parts", "PART_NAMES", "OPTIONAL_PARTS", "LANE_STAGES", "binary_wheels", "arena_walls", "compile_part", "part_digest"]

PART_NAMES: tuple[str, ...] = ("sense", "actuate", "constrain", "score")
"""The functions a composed task supplies, in the order a step calls them."""
OPTIONAL_PARTS: tuple[str, ...] = ("noise",)
"""The parts a task may leave out: ``noise`` (its sensors' noise; without it the world must be noiseless there)."""
LANE_STAGES: tuple[str, ...] = ("sense_lanes", "move_lanes")
"""The optional lane-level forms of the parts a task may give for speed (the kernel only; the reference runner
always calls the four parts)."""


@dataclass(frozen=True)
class Parts:
    """The four functions of a composed task (see the module docstring for their signatures)."""

    sense: Callable
    actuate: Callable
    constrain: Callable
    score: Callable
    n_values: int = 0
    """How many continuous readings ``sense`` writes into ``values`` per step (recorded with the bits)."""
    noise: Callable | None = None
    """Optional: the sensors' noise (see the module docstring); without it the task refuses a noisy sensor."""
    sense_lanes: Callable | None = None
    """Optional, for speed: ``sense`` (and ``noise``, in a noisy world) for all lanes of a 64-trial block at once (see
    :mod:`sim._kernels.composed`'s ``default_sense_lanes``, which the kernel uses without it).  It must give what
    ``sense`` gives, bit for bit."""
    move_lanes: Callable | None = None
    """Optional, for speed: ``actuate``, the move, ``constrain`` and ``score`` for all lanes at once in a noiseless
    world (``default_move_lanes`` otherwise).  It must give what the four parts give, bit for bit."""

    def __post_init__(self) -> None:
        for name in PART_NAMES + OPTIONAL_PARTS + LANE_STAGES:
            fn = getattr(self, name)
            if fn is None and name not in PART_NAMES:
                continue
            if not isinstance(fn, types.FunctionType):
                raise ParameterError(f"The task part {name!r} must be a plain Python function; got {type(fn).__name__}.")
        if not isinstance(self.n_values, int) or self.n_values < 0:
            raise ParameterError(f"The 'n_values' parameter must be a non-negative int; got {self.n_values!r}.")


# ----------------------------------------------------------------------------- parts most tasks share
def binary_wheels(outs, E):
    """Two binary wheels: output bit 0 drives the left wheel, bit 1 the right one, at ``E.speed`` when 1."""
    vl = E.speed if outs[0] else 0.0
    vr = E.speed if outs[1] else 0.0
    return vl, vr


def arena_walls(x, y, nx, ny, E):
    """The paper's walls: the centre clamped to ``[E.lo, E.hi]`` in x and y; a clamp is not a block."""
    if nx < E.lo:
        nx = E.lo
    elif nx > E.hi:
        nx = E.hi
    if ny < E.lo:
        ny = E.lo
    elif ny > E.hi:
        ny = E.hi
    return nx, ny, False


# ----------------------------------------------------------------------------- compiling plain functions
def _called_functions(fn: types.FunctionType) -> dict[str, types.FunctionType]:
    """The plain Python functions ``fn`` calls by name (its globals that are functions, in its code and nested code)."""
    names: set[str] = set()
    stack = [fn.__code__]
    while stack:
        code = stack.pop()
        names.update(code.co_names)
        stack.extend(c for c in code.co_consts if isinstance(c, types.CodeType))
    return {n: fn.__globals__[n] for n in sorted(names)
            if isinstance(fn.__globals__.get(n), types.FunctionType) and n != fn.__name__}


def compile_part(fn: types.FunctionType, _memo: dict | None = None):
    """``fn`` compiled by numba (inlined where it is called), the plain functions it calls by name compiled the same way.

    A function that is already a numba dispatcher is used as it is.  The source is not changed: the
    reference runner calls ``fn`` itself.
    """
    import numba

    memo = {} if _memo is None else _memo
    if not isinstance(fn, types.FunctionType):
        return fn
    key = id(fn)
    if key in memo:
        return memo[key]
    calls = {name: compile_part(f, memo) for name, f in _called_functions(fn).items()}
    clone = types.FunctionType(fn.__code__, {**fn.__globals__, **calls}, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__qualname__ = fn.__qualname__
    clone.__module__ = fn.__module__
    out = numba.njit(inline="always", nogil=True)(clone)
    memo[key] = out
    return out


def _code_bytes(code: types.CodeType) -> bytes:
    """The parts of a code object that define what it computes (not marshal's bytes, which depend on how the
    code was loaded: compiled from source or read from a ``.pyc``)."""
    out = [code.co_code, repr(code.co_names).encode(), repr(code.co_varnames).encode(), repr(code.co_freevars).encode(),
           repr((code.co_argcount, code.co_kwonlyargcount, code.co_flags)).encode()]
    for c in code.co_consts:
        out.append(_code_bytes(c) if isinstance(c, types.CodeType) else repr(c).encode())
    return b"\0".join(out)


def _global_values(f: types.FunctionType) -> bytes:
    """The values of the globals ``f`` reads that numba compiles in as constants (numbers, strings, tuples, arrays)."""
    out = []
    for name in sorted(set(f.__code__.co_names)):
        v = f.__globals__.get(name)
        if isinstance(v, np.ndarray):
            out.append(f"{name}={v.dtype.str}{v.shape}".encode() + v.tobytes())
        elif isinstance(v, (bool, int, float, str, tuple, np.generic)):
            out.append(f"{name}={v!r}".encode())
    return b"\0".join(out)


def part_digest(fns) -> str:
    """A digest of the code of ``fns`` and of every plain function they call (what a compiled kernel depends on)."""
    seen: dict[int, types.FunctionType] = {}
    stack = [f for f in fns if isinstance(f, types.FunctionType)]
    while stack:
        f = stack.pop()
        if id(f) in seen:
            continue
        seen[id(f)] = f
        stack.extend(_called_functions(f).values())
    # by name and code, not by module: the same code in two files (a copied task) is the same kernel; numba freezes a
    # function's global numbers, strings, tuples and arrays into its machine code, so their values count too
    entries = sorted((f.__qualname__.encode(), _code_bytes(f.__code__), _global_values(f)) for f in seen.values())
    h = hashlib.sha256()
    for entry in entries:
        h.update(b"\1".join(entry))
    return h.hexdigest()


def source_line(fn) -> str:
    """``file:line`` of a function (for messages)."""
    try:
        return f"{inspect.getsourcefile(fn)}:{inspect.getsourcelines(fn)[1]}"
    except (OSError, TypeError):
        return getattr(fn, "__qualname__", repr(fn))

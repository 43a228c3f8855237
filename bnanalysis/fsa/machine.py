"""Deterministic Mealy machines and their minimisation by partition refinement (Moore's algorithm).

A :class:`MealyMachine` has a finite set of states, one initial state, a finite input alphabet
and, for every state ``q`` and input ``a``, exactly one next state ``delta(q, a)`` and one output
``lambda(q, a)`` (complete and deterministic).  Two states are *equivalent* when every input
sequence produces the same output sequence from both.  :func:`minimise` keeps the states reachable
from the initial one and merges equivalent states with Moore's partition refinement:

1. start from the partition by output rows ``(lambda(q, a) for a in inputs)``;
2. split every block by the blocks of the successors ``(block(delta(q, a)) for a in inputs)``;
3. stop when no block splits (at most ``n - 1`` rounds).

The result is the unique minimal machine (up to renaming); its states are named ``q0`` (initial),
``q1``, ... in breadth-first order over the inputs in alphabet order, so two equivalent machines
minimise to *identical* objects.  Each state remembers the ``members`` (names of states of the
machine it came from, or whatever those stood for).

Examples
--------
A two-state toggle whose output is the state it enters, and a redundant copy of it:

>>> m = MealyMachine.from_table("a", {("a", "t"): ("b", "1"), ("b", "t"): ("c", "0"), ("c", "t"): ("b", "1")})
>>> mm = minimise(m)
>>> mm.states, mm.n_states, mm.run(["t", "t", "t"])
(('q0', 'q1'), 2, ['1', '0', '1'])
>>> mm.members
{'q0': ('a', 'c'), 'q1': ('b',)}
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from logs.errors import ParameterError

__all__ = ["MealyMachine", "minimise", "equivalence_classes"]


@dataclass(frozen=True, eq=False)
class MealyMachine:
    """A complete deterministic Mealy machine.

    Attributes
    ----------
    states : tuple of str
        State names; ``states[0]`` need not be the initial state.
    initial : str
    inputs : tuple of str
        The input alphabet, in the order used for naming and printing.
    delta : dict of (state, input) -> state
    output : dict of (state, input) -> str
    members : dict of state -> tuple of str
        What each state stands for (for a minimised machine: the states it merged).
    info : dict
        Free-form description (how the machine was built), kept in its files.
    """

    states: tuple[str, ...]
    initial: str
    inputs: tuple[str, ...]
    delta: dict[tuple[str, str], str]
    output: dict[tuple[str, str], str]
    members: dict[str, tuple[str, ...]] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        states = set(self.states)
        if len(states) != len(self.states):
            raise ParameterError(f"The 'states' of a machine must be distinct; got {list(self.states)}.")
        if self.initial not in states:
            raise ParameterError(f"The 'initial' state must be one of the states; got {self.initial!r}.")
        if len(set(self.inputs)) != len(self.inputs):
            raise ParameterError(f"The 'inputs' of a machine must be distinct; got {list(self.inputs)}.")
        for q in self.states:
            for a in self.inputs:
                if (q, a) not in self.delta or (q, a) not in self.output:
                    raise ParameterError(f"The machine must be complete: no transition from state {q!r} on input {a!r}.")
                if self.delta[q, a] not in states:
                    raise ParameterError(f"The transition from {q!r} on {a!r} leads to {self.delta[q, a]!r}, which is not a state.")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_table(cls, initial: str, table: Mapping[tuple[str, str], tuple[str, str]], **kwargs) -> MealyMachine:
        """A machine from ``{(state, input): (next state, output)}``; states and inputs in order of appearance."""
        states: dict[str, None] = {initial: None}
        inputs: dict[str, None] = {}
        for (q, a), (t, _) in table.items():
            states.setdefault(q)
            states.setdefault(t)
            inputs.setdefault(a)
        return cls(
            states=tuple(states), initial=initial, inputs=tuple(inputs),
            delta={k: v[0] for k, v in table.items()}, output={k: v[1] for k, v in table.items()}, **kwargs,
        )

    # ------------------------------------------------------------------ questions
    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def outputs(self) -> tuple[str, ...]:
        """The distinct outputs, sorted."""
        return tuple(sorted(set(self.output.values())))

    def step(self, state: str, a: str) -> tuple[str, str]:
        """(next state, output) of ``state`` on input ``a``.

        Raises
        ------
        ParameterError
            If ``a`` is not in the alphabet or ``state`` is not a state.
        """
        if (state, a) not in self.delta:
            if a not in self.inputs:
                raise ParameterError(f"The input {a!r} is not in the machine's alphabet {list(self.inputs)}.")
            raise ParameterError(f"The state {state!r} is not a state of the machine.")
        return self.delta[state, a], self.output[state, a]

    def run(self, inputs: Iterable[str], state: str | None = None) -> list[str]:
        """Outputs of the input sequence from ``state`` (default: the initial state)."""
        return [o for _, o in self.trace(inputs, state)]

    def trace(self, inputs: Iterable[str], state: str | None = None) -> list[tuple[str, str]]:
        """(state after, output) for each input of the sequence."""
        q = self.initial if state is None else state
        out = []
        for a in inputs:
            q, o = self.step(q, a)
            out.append((q, o))
        return out

    def reachable(self) -> list[str]:
        """States reachable from the initial state, breadth first over the inputs in alphabet order."""
        seen = {self.initial: None}
        queue = deque([self.initial])
        while queue:
            q = queue.popleft()
            for a in self.inputs:
                t = self.delta[q, a]
                if t not in seen:
                    seen[t] = None
                    queue.append(t)
        return list(seen)

    def transitions(self) -> list[dict[str, str]]:
        """Every transition as ``{"source", "target", "word", "output"}``, states in order, inputs in alphabet order."""
        return [{"source": q, "target": self.delta[q, a], "word": a, "output": self.output[q, a]}
                for q in self.states for a in self.inputs]

    def __repr__(self) -> str:
        return f"MealyMachine({self.n_states} states, {len(self.inputs)} inputs, {len(self.outputs)} outputs, initial={self.initial!r})"


def equivalence_classes(machine: MealyMachine, states: Sequence[str] | None = None) -> dict[str, int]:
    """Moore's partition refinement: block number of each state (equivalent states share a block).

    Parameters
    ----------
    machine : MealyMachine
    states : sequence of str, optional
        A set of states closed under the transitions (default: all).

    Returns
    -------
    dict of str -> int
        Blocks numbered in order of first appearance in ``states``.
    """
    qs = list(machine.states if states is None else states)
    ins = machine.inputs

    def renumber(sig: dict[str, Any]) -> dict[str, int]:
        ids: dict[Any, int] = {}
        return {q: ids.setdefault(sig[q], len(ids)) for q in qs}

    block = renumber({q: tuple(machine.output[q, a] for a in ins) for q in qs})
    while True:
        new = renumber({q: (block[q], tuple(block[machine.delta[q, a]] for a in ins)) for q in qs})
        if len(set(new.values())) == len(set(block.values())):
            return new
        block = new


def minimise(machine: MealyMachine, *, keep_unreachable: bool = False) -> MealyMachine:
    """The minimal machine equivalent to ``machine`` from its initial state (see the module docstring).

    With ``keep_unreachable`` every state is kept and merged with the states equivalent to it;
    classes not reachable from the initial state are named after the reachable ones.
    """
    qs = machine.reachable()
    if keep_unreachable:
        qs += [q for q in machine.states if q not in set(qs)]
    block = equivalence_classes(machine, qs)
    # canonical names: breadth first from the initial block over the inputs in alphabet order
    rep = {}
    for q in qs:
        rep.setdefault(block[q], q)
    order = {block[machine.initial]: 0}
    queue = deque([block[machine.initial]])
    while queue:
        b = queue.popleft()
        for a in machine.inputs:
            t = block[machine.delta[rep[b], a]]
            if t not in order:
                order[t] = len(order)
                queue.append(t)
        if not queue:  # unreachable classes (keep_unreachable): breadth first from the first one left
            left = [block[q] for q in qs if block[q] not in order]
            if left:
                order[left[0]] = len(order)
                queue.append(left[0])
    name = {b: f"q{i}" for b, i in order.items()}
    members: dict[str, list[str]] = {name[b]: [] for b in order}
    for q in qs:
        members[name[block[q]]].extend(machine.members.get(q, (q,)))
    states = tuple(name[b] for b in sorted(order, key=order.get))
    delta, output = {}, {}
    for b in order:
        for a in machine.inputs:
            delta[name[b], a] = name[block[machine.delta[rep[b], a]]]
            output[name[b], a] = machine.output[rep[b], a]
    return MealyMachine(
        states=states, initial="q0", inputs=machine.inputs, delta=delta, output=output,
        members={s: tuple(dict.fromkeys(members[s])) for s in states},
        info={**machine.info, "minimised_from": machine.n_states, "reachable": len(machine.reachable())},
    )

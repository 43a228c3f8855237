"""Which nodes an analysis clamps (inputs) and reads (outputs), and which input words can occur.

The roles come from a :class:`sim.coupling.Coupling` when one is given (inputs = sound then the
light bits, outputs = left then right wheel, and the 16 words the sensors can produce), else
from explicit ``inputs``/``outputs`` arguments, else from the network's own
:attr:`~sim.network.BooleanNetwork.inputs` and :attr:`~sim.network.BooleanNetwork.outputs`
(every word then counts as possible).  :func:`resolve_roles` validates them once, at the public
entry of every analysis.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from logs.errors import ParameterError
from sim.coupling import Coupling, CouplingBase
from sim.network import BooleanNetwork
from bnanalysis.state_space import MAX_NODES, all_words, parse_word

__all__ = ["Roles", "resolve_roles", "select_words"]


@dataclass(frozen=True, kw_only=True)
class Roles:
    """Validated roles of an analysis."""

    inputs: tuple[int, ...]
    """Clamped input nodes, in word order."""
    outputs: tuple[int, ...]
    """Output nodes (left, right wheel for the robot)."""
    possible: frozenset[tuple[int, ...]] | None
    """Words the sensors can produce; None when unknown (every word counts as possible)."""
    coupling: Coupling | None = None
    """The coupling the roles came from."""

    def is_possible(self, word: tuple[int, ...]) -> bool:
        """Whether the sensors can produce ``word`` (True when unknown)."""
        return self.possible is None or tuple(word) in self.possible

    @property
    def m(self) -> int:
        """Number of input nodes."""
        return len(self.inputs)


def _check_nodes(name: str, nodes: Sequence[int], n: int) -> tuple[int, ...]:
    try:
        out = tuple(int(j) for j in nodes)
    except (TypeError, ValueError):
        raise ParameterError(f"The '{name}' parameter must be a sequence of node indices; got {nodes!r}.") from None
    bad = [j for j in out if not 0 <= j < n]
    if bad:
        raise ParameterError(
            f"The '{name}' parameter must list node indices in [0, {n - 1}] (the network has {n} nodes); got {list(out)}."
        )
    if len(set(out)) != len(out):
        raise ParameterError(f"The '{name}' parameter must not repeat a node; got {list(out)}.")
    return out


def resolve_roles(
    net: BooleanNetwork,
    coupling: Coupling | None = None,
    *,
    inputs: Sequence[int] | None = None,
    outputs: Sequence[int] | None = None,
) -> Roles:
    """Validate and return the roles of an analysis of ``net``.

    Parameters
    ----------
    net : BooleanNetwork
    coupling : Coupling, optional
        The robot coupling; its nodes must exist in ``net``.
    inputs, outputs : sequence of int, optional
        Explicit roles (override the coupling's and the network's).

    Returns
    -------
    Roles

    Raises
    ------
    ParameterError
        If a coupled, input or output node is outside ``[0, N-1]``, or a node is repeated, or
        the network has more than 62 nodes.

    Examples
    --------
    >>> from sim.network import random_network
    >>> resolve_roles(random_network(4, 2, rng=0), Coupling())
    Traceback (most recent call last):
    ...
    logs.errors.ParameterError: The coupling names nodes [4, 5, 6] but the network has only 4 nodes (indices 0..3).
    """
    if not isinstance(net, BooleanNetwork):
        raise ParameterError(f"The 'net' parameter must be a BooleanNetwork; got {type(net).__name__}.")
    if net.n > MAX_NODES:
        raise ParameterError(f"The analysis supports networks of at most {MAX_NODES} nodes; got N={net.n}.")
    possible = None
    if coupling is not None:
        if not isinstance(coupling, CouplingBase):
            raise ParameterError(f"The 'coupling' parameter must be a Coupling; got {type(coupling).__name__}.")
        coupling.check(net.n)
        ins, outs = coupling.input_nodes, coupling.output_nodes
        possible = frozenset(coupling.possible_words())
    else:
        ins, outs = net.inputs, net.outputs
    ins = _check_nodes("inputs", ins if inputs is None else inputs, net.n)
    outs = _check_nodes("outputs", outs if outputs is None else outputs, net.n)
    if inputs is not None and coupling is not None and ins != coupling.input_nodes:
        possible = None
    return Roles(inputs=ins, outputs=outs, possible=possible, coupling=coupling)


def select_words(roles: Roles, words: str | Sequence | None) -> list[tuple[int, ...]]:
    """The words an analysis covers, in index order.

    Parameters
    ----------
    roles : Roles
    words : {"all", "possible"}, sequence of words, or None
        ``"all"``: the ``2**m`` words; ``"possible"``: those the sensors can produce; a sequence
        of words (bit strings, bit tuples or indices); None: no word.

    Raises
    ------
    ParameterError
        On an unknown keyword or a malformed word.
    """
    m = roles.m
    if words is None:
        return []
    if isinstance(words, str):
        if words == "all":
            return all_words(m)
        if words == "possible":
            return [w for w in all_words(m) if roles.is_possible(w)]
        raise ParameterError(f"The 'words' parameter must be 'all', 'possible', None or a sequence of words; got {words!r}.")
    out = sorted({parse_word(w, m) for w in words})
    return out

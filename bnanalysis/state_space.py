"""Integer encoding of network states and of input words.

Conventions used everywhere in :mod:`bnanalysis`:

* A **state** of an N-node network is an int whose bit ``i`` is node ``i`` (0-based), so node
  ``x1`` is the least significant bit.  Its **bit string** lists the nodes in order, ``x1``
  first: the state with only ``x3`` on is the int ``4`` and the string ``"001"``.
* An **input word** is a tuple of bits in the order of the input nodes (for the robot: sound,
  then the four light bits).  Its string is those bits in that order, and its **index** reads the
  first input node as the most significant bit, so indices sort like the strings.
* A **state space** is the set of states of the *free* nodes when some nodes are clamped.  A
  *local* state is an int of ``f`` bits, bit ``a`` = the ``a``-th free node (free nodes in
  increasing index order); :class:`StateSpace` converts local states to full states and back.
  Local order equals full order (the clamped bits are constant), so "the smallest state" means
  the same in both.

Examples
--------
>>> state_string(4, 3)
'001'
>>> parse_state("001")
4
>>> sp = StateSpace(n=3, clamped=(0,), values=(1,))
>>> sp.free, sp.n_states
((1, 2), 4)
>>> [state_string(s, 3) for s in sp.to_full(range(4))]
['100', '110', '101', '111']
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from logs.errors import ParameterError

__all__ = [
    "StateSpace",
    "state_to_int",
    "int_to_state",
    "states_to_ints",
    "ints_to_states",
    "state_string",
    "parse_state",
    "word_string",
    "parse_word",
    "word_index",
    "index_word",
    "all_words",
]

#: States are held in int64; the toolkit's integer state encoding stops at 62 nodes.
MAX_NODES = 62


def state_to_int(state: Sequence[int] | np.ndarray) -> int:
    """The int of a state given as N bits (bit ``i`` of the result = ``state[i]``).

    >>> state_to_int([0, 0, 1])
    4
    """
    s = np.asarray(state).astype(bool).reshape(-1)
    return int(sum(1 << i for i in np.flatnonzero(s)))


def int_to_state(code: int, n: int) -> np.ndarray:
    """The N bits of state ``code``: ndarray of shape (n,), dtype=uint8.

    >>> int_to_state(4, 3).tolist()
    [0, 0, 1]
    """
    code = int(code)
    return np.array([(code >> i) & 1 for i in range(n)], dtype=np.uint8)


def states_to_ints(states: np.ndarray) -> np.ndarray:
    """Encode many states.

    Parameters
    ----------
    states : array_like of shape (M, N), bool or {0, 1}
        One state per row, N <= 62.

    Returns
    -------
    ndarray of shape (M,), dtype=int64
    """
    a = np.asarray(states)
    if a.ndim != 2:
        raise ParameterError(f"The 'states' parameter must be a 2-d array (steps, nodes); got shape {a.shape}.")
    if a.shape[1] > MAX_NODES:
        raise ParameterError(f"The integer state encoding supports at most {MAX_NODES} nodes; got {a.shape[1]}.")
    weights = np.left_shift(np.int64(1), np.arange(a.shape[1], dtype=np.int64))
    return (a.astype(bool).astype(np.int64) * weights).sum(axis=1, dtype=np.int64)


def ints_to_states(codes: Iterable[int] | np.ndarray, n: int) -> np.ndarray:
    """Decode many states: ndarray of shape (M, n), dtype=uint8 (row ``j`` = bits of ``codes[j]``)."""
    c = np.asarray(list(codes) if not isinstance(codes, np.ndarray) else codes, dtype=np.int64).reshape(-1)
    return ((c[:, None] >> np.arange(n, dtype=np.int64)[None, :]) & 1).astype(np.uint8)


def state_string(code: int, n: int) -> str:
    """Bit string of state ``code`` with ``x1`` first (``state_string(4, 3) == '001'``)."""
    code = int(code)
    return "".join("1" if (code >> i) & 1 else "0" for i in range(n))


def parse_state(text: str) -> int:
    """Inverse of :func:`state_string` (a leading ``b``, as in the CSV files of :mod:`bnanalysis.tables`, is accepted).

    Raises
    ------
    ParameterError
        If ``text`` is not a string of 0s and 1s.
    """
    if isinstance(text, str) and len(text) > 1 and text[0] == "b":
        text = text[1:]
    if not isinstance(text, str) or not text or set(text) - {"0", "1"}:
        raise ParameterError(f"A state must be a non-empty string of 0 and 1 (x1 first); got {text!r}.")
    return sum(1 << i for i, ch in enumerate(text) if ch == "1")


def word_string(word: Sequence[int] | None) -> str:
    """Bit string of an input word, input nodes in coupling order; ``''`` for no word (autonomous)."""
    if word is None:
        return ""
    return "".join("1" if int(b) else "0" for b in word)


def parse_word(word: str | Sequence[int] | int, m: int) -> tuple[int, ...]:
    """Normalise an input word given as a bit string, a sequence of bits or an index to a tuple of bits.

    A bit string may carry the leading ``b`` of the CSV files (:mod:`bnanalysis.tables`).

    Raises
    ------
    ParameterError
        If the word does not have ``m`` bits of 0 and 1 (or the index is outside ``[0, 2**m)``).
    """
    if isinstance(word, (int, np.integer)) and not isinstance(word, bool):
        if not 0 <= int(word) < (1 << m):
            raise ParameterError(f"An input word index must be in [0, {(1 << m) - 1}]; got {int(word)}.")
        return index_word(int(word), m)
    if isinstance(word, str) and len(word) > m and word[:1] == "b":
        word = word[1:]
    bits = tuple(word)
    try:
        out = tuple(int(b) for b in bits)
    except (TypeError, ValueError):
        raise ParameterError(f"An input word must be {m} bits of 0 and 1; got {word!r}.") from None
    if len(out) != m or any(b not in (0, 1) for b in out):
        raise ParameterError(f"An input word must be {m} bits of 0 and 1; got {word!r}.")
    return out


def word_index(word: Sequence[int]) -> int:
    """Index of a word, first input node = most significant bit (``word_index((1, 0)) == 2``)."""
    r = 0
    for b in word:
        r = (r << 1) | int(b)
    return r


def index_word(index: int, m: int) -> tuple[int, ...]:
    """Inverse of :func:`word_index` for words of ``m`` bits."""
    return tuple((int(index) >> (m - 1 - j)) & 1 for j in range(m))


def all_words(m: int) -> list[tuple[int, ...]]:
    """The ``2**m`` words of ``m`` bits in index order."""
    return [index_word(i, m) for i in range(1 << m)]


@dataclass(frozen=True)
class StateSpace:
    """The states of the free nodes of an ``n``-node network when ``clamped`` nodes hold ``values``.

    Parameters
    ----------
    n : int
        Number of nodes of the network.
    clamped : tuple of int, default=()
        Clamped node indices (for the robot: the input nodes, in coupling order).
    values : tuple of {0, 1}, default=()
        The value of each clamped node (the input word).

    Attributes
    ----------
    free : tuple of int
        Free node indices in increasing order; local bit ``a`` is node ``free[a]``.
    base : int
        The full state with every free node 0 and the clamped nodes at their values.
    """

    n: int
    clamped: tuple[int, ...] = ()
    values: tuple[int, ...] = ()
    free: tuple[int, ...] = field(init=False)
    base: int = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "clamped", tuple(int(j) for j in self.clamped))
        object.__setattr__(self, "values", tuple(int(v) for v in self.values))
        if len(self.values) != len(self.clamped):
            raise ParameterError(
                f"The 'values' parameter must have one value per clamped node ({len(self.clamped)}); got {len(self.values)}."
            )
        cl = set(self.clamped)
        object.__setattr__(self, "free", tuple(i for i in range(self.n) if i not in cl))
        object.__setattr__(self, "base", sum(v << j for j, v in zip(self.clamped, self.values)))

    @property
    def n_free(self) -> int:
        """Number of free nodes f."""
        return len(self.free)

    @property
    def n_states(self) -> int:
        """Number of local states, ``2**f``."""
        return 1 << len(self.free)

    @property
    def word(self) -> tuple[int, ...]:
        """The clamped values (the input word)."""
        return self.values

    def to_full(self, local: int | Iterable[int] | np.ndarray) -> np.ndarray:
        """Full-state ints of local states: ndarray of int64, same shape as ``local`` (1-d for an iterable)."""
        x = np.asarray(local if isinstance(local, np.ndarray) else (list(local) if not np.isscalar(local) else local), dtype=np.int64)
        out = np.full(x.shape, self.base, dtype=np.int64)
        for a, node in enumerate(self.free):
            out |= ((x >> a) & 1) << node
        return out

    def to_local(self, full: int | Iterable[int] | np.ndarray) -> np.ndarray:
        """Local-state ints of full states (the clamped bits are dropped): ndarray of int64."""
        x = np.asarray(full if isinstance(full, np.ndarray) else (list(full) if not np.isscalar(full) else full), dtype=np.int64)
        out = np.zeros(x.shape, dtype=np.int64)
        for a, node in enumerate(self.free):
            out |= ((x >> node) & 1) << a
        return out

    def contains(self, full: int | np.ndarray) -> np.ndarray | bool:
        """Whether full states have the clamped nodes at their values."""
        mask = sum(1 << j for j in self.clamped)
        x = np.asarray(full, dtype=np.int64)
        r = (x & mask) == self.base
        return bool(r) if r.ndim == 0 else r

"""The coupling between the e-puck's sensors/actuators and the network's input/output nodes.

Paper default (nodes numbered from 1 in the paper, 0-based here): x1 (index 0) = sound,
x2..x5 (indices 1..4) = the 4-bit light code (most significant bit on x2), x6 (index 5) = left
wheel, x7 (index 6) = right wheel.

The light code maps sector k in 1..8 to 4 bits: the reflected Gray code ``k XOR (k >> 1)``
(paper: "a Gray code of four variables"; which one is assumed) or the cyclic 4-bit Johnson code.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from logs.errors import ParameterError

__all__ = ["Coupling", "LIGHT_CODES", "light_code_table"]

#: The light encodings: sector k (1..8) -> integer whose 4 bits (MSB first) are clamped on the light nodes.
LIGHT_CODES: dict[str, tuple[int, ...]] = {
    "gray": tuple(k ^ (k >> 1) for k in range(1, 9)),
    "johnson": (0b0000, 0b0001, 0b0011, 0b0111, 0b1111, 0b1110, 0b1100, 0b1000),
}


def light_code_table(code: str, n_bits: int = 4) -> np.ndarray:
    """Table of shape (9, n_bits), dtype=uint8: row k is the code of sector k (row 0 unused, zeros)."""
    if code not in LIGHT_CODES:
        raise ParameterError(f"The 'light_code' parameter must be one of {sorted(LIGHT_CODES)}; got {code!r}.")
    out = np.zeros((9, n_bits), dtype=np.uint8)
    for k, v in enumerate(LIGHT_CODES[code], start=1):
        out[k] = [(v >> (n_bits - 1 - b)) & 1 for b in range(n_bits)]
    return out


@dataclass(frozen=True, kw_only=True)
class Coupling:
    """Which network nodes the sensors clamp and which nodes drive the wheels (0-based indices)."""

    sound: int = 0
    """Node clamped to the sound sensor (1 only at a clap step). Paper: x1."""
    light: tuple[int, ...] = (1, 2, 3, 4)
    """Nodes clamped to the 4-bit light code, most significant bit first. Paper: x2..x5."""
    left: int = 5
    """Output node driving the left wheel (1 = on at speed v). Paper: x6."""
    right: int = 6
    """Output node driving the right wheel. Paper: x7."""
    light_code: str = "gray"
    """Encoding of the light sector: 'gray' (reflected Gray code, default) or 'johnson'."""
    _code: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "light", tuple(int(j) for j in self.light))
        if len(self.light) != 4:
            raise ParameterError(f"The 'light' parameter must list 4 nodes; got {list(self.light)}.")
        nodes = self.input_nodes + self.output_nodes
        if any(j < 0 for j in nodes):
            raise ParameterError(f"The coupling's node indices must be non-negative; got {list(nodes)}.")
        if len(set(nodes)) != len(nodes):
            raise ParameterError(f"The coupling's input and output nodes must be distinct; got {list(nodes)}.")
        object.__setattr__(self, "_code", light_code_table(self.light_code))

    @property
    def input_nodes(self) -> tuple[int, ...]:
        """Input nodes in coupling order: sound, then the light bits."""
        return (self.sound, *self.light)

    @property
    def output_nodes(self) -> tuple[int, ...]:
        """Output nodes: left wheel, right wheel."""
        return (self.left, self.right)

    @property
    def code_table(self) -> np.ndarray:
        """Light code table, shape (9, 4), uint8 (row k = sector k's bits, MSB first)."""
        return self._code

    def check(self, n_nodes: int) -> None:
        """Raise ParameterError unless every coupled node exists in an ``n_nodes`` network."""
        bad = [j for j in self.input_nodes + self.output_nodes if j >= n_nodes]
        if bad:
            raise ParameterError(
                f"The coupling names nodes {bad} but the network has only {n_nodes} nodes (indices 0..{n_nodes - 1})."
            )

    def word(self, sound: int, sector: int) -> tuple[int, ...]:
        """The input word (sound bit, light bits) for a sensor reading."""
        return (int(sound), *(int(b) for b in self._code[sector]))

    def possible_words(self) -> list[tuple[int, ...]]:
        """The input words the sensors can produce (2 sound values x 8 sectors = 16), sound-major."""
        return [self.word(s, k) for s in (0, 1) for k in range(1, 9)]

    def to_dict(self) -> dict:
        """JSON-serialisable form."""
        return {"sound": self.sound, "light": list(self.light), "left": self.left, "right": self.right, "light_code": self.light_code}

    @classmethod
    def from_dict(cls, d: dict) -> Coupling:
        """Inverse of :meth:`to_dict`."""
        return cls(**{k: (tuple(v) if k == "light" else v) for k, v in d.items()})

"""Hand-built robot networks whose machines are known (x1 sound, x2..x5 light, x6/x7 wheels, as the default coupling).

The light bit they read is ``x4`` (node 3): in the Gray code of the sectors it is 1 for sectors 2..5
(light on the right-hand side) and 0 for the others, so both values occur.

* :func:`latch_network` -- a node ``x8`` set for ever by the clap; the wheels read the light bit
  XOR the latch, so the clap swaps the robot's rule: **2 states**.  With ``follow_latch=False``
  the wheels read only the light bit: the latch still exists but is invisible: **1 state**.
* :func:`counter_network` -- claps counted mod ``n`` in binary in ``x8, x9, ...``; both wheels on
  exactly when the count is 0: **n states**.
* :func:`phase_network` -- an oscillator ``x8`` (period 2) and a node ``x9`` that copies it at the
  clap; the wheels read ``x9``: the outcome of a clap depends on the phase of the cycle.
"""

from __future__ import annotations

import math

from sim.network import BooleanNetwork

__all__ = ["latch_network", "counter_network", "phase_network", "LIGHT_BIT"]

#: Node read as the light bit (x4).
LIGHT_BIT = 3
_INPUTS = (0, 1, 2, 3, 4)
_OUTPUTS = (5, 6)


def _inputs() -> tuple[list, list]:
    return [() for _ in _INPUTS], [[0] for _ in _INPUTS]


def latch_network(follow_latch: bool = True) -> BooleanNetwork:
    """x8 = x8 OR x1 (the clap latch); wheels: left = x4 XOR x8, right = NOT left (or x4 and NOT x4 without the latch)."""
    regs, tabs = _inputs()
    if follow_latch:
        regs += [(LIGHT_BIT, 7), (LIGHT_BIT, 7)]
        tabs += [[0, 1, 1, 0], [1, 0, 0, 1]]
    else:
        regs += [(LIGHT_BIT,), (LIGHT_BIT,)]
        tabs += [[0, 1], [1, 0]]
    regs.append((7, 0))
    tabs.append([0, 1, 1, 1])
    return BooleanNetwork(regs, tabs, inputs=_INPUTS, outputs=_OUTPUTS)


def counter_network(n: int) -> BooleanNetwork:
    """Claps counted mod ``n`` (n >= 2) on ``ceil(log2 n)`` nodes from x8; both wheels on when the count is 0."""
    if n < 2:
        raise ValueError("n must be at least 2")
    b = max(1, math.ceil(math.log2(n)))
    counter = tuple(range(7, 7 + b))
    regs, tabs = _inputs()
    zero = [1 if r == 0 else 0 for r in range(1 << b)]  # row index: first counter node most significant
    regs += [counter, counter]
    tabs += [zero, zero]

    def count(r: int) -> int:  # counter value of a row over regulators counter (first = MSB = bit 0 of the count)
        return sum(((r >> (b - 1 - j)) & 1) << j for j in range(b))

    for j in range(b):
        table = []
        for r in range(1 << (b + 1)):
            sound, c = (r >> b) & 1, count(r & ((1 << b) - 1))
            nxt = ((c + 1) % n if c < n else 0) if sound else c
            table.append((nxt >> j) & 1)
        regs.append((0, *counter))
        tabs.append(table)
    return BooleanNetwork(regs, tabs, inputs=_INPUTS, outputs=_OUTPUTS)


def phase_network() -> BooleanNetwork:
    """x8 = NOT x8 (an oscillator), x9 = x1 ? x8 : x9 (copies the oscillator at the clap); both wheels = x9."""
    regs, tabs = _inputs()
    regs += [(8,), (8,)]
    tabs += [[0, 1], [0, 1]]
    regs += [(7,), (0, 7, 8)]
    # x9 row index: x1 (MSB), x8, x9
    tabs += [[1, 0], [0, 1, 0, 1, 0, 0, 1, 1]]
    return BooleanNetwork(regs, tabs, inputs=_INPUTS, outputs=_OUTPUTS)

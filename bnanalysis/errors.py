"""Errors specific to the analysis layer.

Every class derives from the toolkit's base :class:`logs.errors.BNRoboticsError` (through
:class:`logs.errors.ParameterError`, a ``ValueError``), so the command line turns it into one
line on stderr and exit status 2.
"""

from __future__ import annotations

from logs.errors import ParameterError

__all__ = ["LandscapeTooLargeError"]


class LandscapeTooLargeError(ParameterError):
    """A state space is too large for the exhaustive (or the graph-based) analysis asked for.

    The message names the number of free nodes, the number of states, the limit and the option
    to use instead (sampling from random initial states).
    """

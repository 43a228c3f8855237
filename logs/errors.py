"""The toolkit's exception hierarchy.

Every error the toolkit raises for bad input derives from :class:`BNRoboticsError`, so that the
command line can turn it into one line on stderr and exit status 2.  The specific classes also
derive from the built-in exception that fits (``ValueError``, ``OSError``), so callers that
catch those keep working.

It lives in ``logs`` because ``logs`` is the bottom layer: every other package may import it.
"""

from __future__ import annotations

__all__ = [
    "BNRoboticsError",
    "ParameterError",
    "NetworkFormatError",
    "RecordingError",
    "TruncatedRecordingWarning",
]


class BNRoboticsError(Exception):
    """Base class of every error raised by bnrobotics for bad input or a failed operation."""


class ParameterError(BNRoboticsError, ValueError):
    """A parameter is outside its allowed range or has the wrong shape or type.

    The message names the parameter, what was expected and what was given, e.g.
    ``"The 'alpha' parameter must be in [0, 1]; got 1.5."``
    """


class NetworkFormatError(BNRoboticsError, ValueError):
    """A network file (JSON or .bnet) cannot be parsed or describes an invalid network."""


class RecordingError(BNRoboticsError, OSError):
    """An MCAP file is unreadable, not MCAP, or not a bnrobotics recording."""


class TruncatedRecordingWarning(UserWarning):
    """A recording ended early (e.g. the writing process was killed); complete blocks were read."""


def check_range(name: str, value, lo=None, hi=None, *, lo_open: bool = False, hi_open: bool = False):
    """Raise :class:`ParameterError` unless ``lo <= value <= hi`` (bounds optional, open if asked).

    Returns the value, so it can be used inline.
    """
    ok = True
    if lo is not None:
        ok &= value > lo if lo_open else value >= lo
    if hi is not None:
        ok &= value < hi if hi_open else value <= hi
    if not ok:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else repr(lo)
        hi_s = "inf" if hi is None else repr(hi)
        raise ParameterError(f"The '{name}' parameter must be in {left}{lo_s}, {hi_s}{right}; got {value!r}.")
    return value

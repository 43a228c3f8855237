"""Memory and disk estimates of a job, checked before anything is allocated.

A job too large for the machine fails at once with the estimate in GiB and the option to change,
instead of after minutes of work (or by the kernel's OOM killer).  The figures are upper-bound
estimates from the job's size (trials x steps x nodes, runs for a campaign), measured on this
project's recordings: a recorded step takes about ``48 + N`` bytes on disk (lz4-compressed
``/steps`` rows and the Foxglove pose channel), a trial's spec and metadata about 2 KiB in memory.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from logs.errors import ParameterError

__all__ = ["GiB", "recording_bytes", "record_memory_bytes", "campaign_disk_bytes", "available_memory", "free_disk",
           "check_resources"]

GiB = float(1 << 30)
SPEC_BYTES = 2048
"""Memory of one trial's spec, its seed sequence and its entry in the recording's metadata."""
BLOCK_TRIALS = 16
"""Trials simulated at once by :func:`sim.recording.record_run` (its ``trials_per_block``)."""


def recording_bytes(trials: int, steps: int, nodes: int) -> float:
    """Disk bytes of a recording of ``trials`` x ``steps`` steps of an ``nodes``-node network."""
    return float(trials) * float(steps) * (48 + nodes)


def record_memory_bytes(trials: int, steps: int, nodes: int) -> float:
    """Peak memory of ``bnrobot record``: every trial's spec, and one block of trials simulated and packed."""
    block = min(trials, BLOCK_TRIALS) * float(steps) * (3 * nodes + 160)  # trace arrays, step rows, chunk buffers
    return float(trials) * SPEC_BYTES + block


def campaign_disk_bytes(runs: int, iterations: int, trials: int, steps: int, nodes: int, record: bool = True) -> float:
    """Disk bytes of a campaign: per run its search log and its training and test recordings."""
    per_run = 4096 + (iterations * 64.0 + recording_bytes(trials, steps, nodes) if record else 0.0)
    return float(runs) * per_run


def available_memory() -> float | None:
    """Bytes of memory available to a new job (``MemAvailable``), or None where unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def free_disk(path: str | os.PathLike) -> float | None:
    """Free bytes on the file system that will hold ``path`` (its nearest existing parent)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return float(shutil.disk_usage(p).free)
    except OSError:
        return None


def check_resources(what: str, *, memory: float = 0.0, disk: float = 0.0, path: str | os.PathLike | None = None,
                    change: str, available: float | None = None, free: float | None = None) -> None:
    """Raise :class:`ParameterError` if ``memory`` or ``disk`` (bytes) exceed what the machine has.

    ``change`` names the options that make the job smaller (e.g. ``"--trials or --steps"``).
    ``available``/``free`` override the measured memory and disk space (for tests).
    """
    avail = available_memory() if available is None else available
    if memory and avail is not None and memory > 0.8 * avail:
        raise ParameterError(f"{what} needs about {memory / GiB:.1f} GiB of memory; this machine has {avail / GiB:.1f} GiB "
                             f"available: use a smaller {change}.")
    if disk and path is not None:
        room = free_disk(path) if free is None else free
        if room is not None and disk > room:
            raise ParameterError(f"{what} needs about {disk / GiB:.1f} GiB of disk in '{path}'; it has {room / GiB:.1f} GiB "
                                 f"free: use a smaller {change}, or another --out.")

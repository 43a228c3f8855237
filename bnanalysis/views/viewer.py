"""The rerun viewer process: can one be opened here, open one on a file, take a screenshot.

The viewer is the ``rerun`` executable that ships with ``rerun-sdk``.  On Linux and other X11 or
Wayland systems it needs a display (``DISPLAY`` or ``WAYLAND_DISPLAY``); without one
:func:`check_spawn` says so and :func:`bnanalysis.views.convert.convert` warns instead of failing:
the ``.rrd`` file is saved either way and opens later with ``rerun FILE.rrd``.

:func:`screenshot` renders a file with the viewer's own ``--screenshot-to`` option; on a machine
without a GPU it works under Xvfb with Mesa's software Vulkan driver (``lavapipe``), which is how
the pictures in ``docs/viewing.md`` were made.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import shutil
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from logs.errors import BNRoboticsError

__all__ = ["ViewerCheck", "ViewerError", "ViewerUnavailableWarning", "check_spawn", "viewer_executable", "spawn_viewer", "screenshot"]

log = logging.getLogger(__name__)


class ViewerError(BNRoboticsError, OSError):
    """The rerun viewer could not be started or did not produce what was asked."""


class ViewerUnavailableWarning(UserWarning):
    """No viewer can be opened here (no display or no viewer executable); the file was still saved."""


@dataclass(frozen=True)
class ViewerCheck:
    """Whether a viewer window can be opened, and why not.

    Attributes
    ----------
    ok : bool
    message : str
        Empty when ``ok``; otherwise one sentence saying what is missing and what to do.
    executable : str or None
        The viewer executable found.
    """

    ok: bool
    message: str
    executable: str | None

    def __bool__(self) -> bool:
        return self.ok


def viewer_executable() -> str | None:
    """Path of the ``rerun`` viewer executable (the one bundled with rerun-sdk first), or None."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.submodule_search_locations:
        for loc in spec.submodule_search_locations:
            exe = Path(loc) / ("rerun.exe" if sys.platform == "win32" else "rerun")
            if exe.is_file() and os.access(exe, os.X_OK):
                return str(exe)
    return shutil.which("rerun")


def check_spawn(env: Mapping[str, str] | None = None) -> ViewerCheck:
    """Tell whether a rerun viewer window can be opened from this process.

    Parameters
    ----------
    env : mapping, optional
        The environment to judge (default ``os.environ``).

    Returns
    -------
    ViewerCheck
        ``ok`` False, with a message, when there is no viewer executable or (outside macOS and
        Windows) neither ``DISPLAY`` nor ``WAYLAND_DISPLAY`` is set.  Never raises.

    Examples
    --------
    >>> check_spawn({}).ok if sys.platform.startswith("linux") else False
    False
    """
    e = os.environ if env is None else env
    exe = viewer_executable()
    if exe is None:
        return ViewerCheck(False, "No rerun viewer is installed (pip install 'rerun-sdk==0.41.*' provides the 'rerun' executable).", None)
    if sys.platform in ("darwin", "win32"):
        return ViewerCheck(True, "", exe)
    if not (e.get("DISPLAY") or e.get("WAYLAND_DISPLAY")):
        return ViewerCheck(
            False,
            "No display: neither DISPLAY nor WAYLAND_DISPLAY is set, so the rerun viewer cannot open a window here; "
            "open the saved file where there is a display with 'rerun FILE.rrd'.",
            exe,
        )
    return ViewerCheck(True, "", exe)


def spawn_viewer(path: str | os.PathLike[str], *, check: ViewerCheck | None = None) -> subprocess.Popen[bytes]:
    """Open ``path`` (an ``.rrd`` file) in a detached viewer process.

    Raises
    ------
    ViewerError
        If no viewer can be opened (see :func:`check_spawn`) or it fails to start.
    """
    chk = check or check_spawn()
    if not chk.ok or chk.executable is None:
        raise ViewerError(chk.message)
    try:
        return subprocess.Popen(
            [chk.executable, str(path)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    except OSError as exc:
        raise ViewerError(f"The rerun viewer '{chk.executable}' could not be started: {exc}.") from None


def screenshot(
    rrd: str | os.PathLike[str],
    png: str | os.PathLike[str],
    *,
    blueprint: str | os.PathLike[str] | None = None,
    size: tuple[int, int] = (1600, 1000),
    timeout: float = 180.0,
) -> Path:
    """Render ``rrd`` with the viewer and save a screenshot (``rerun --screenshot-to``).

    Parameters
    ----------
    rrd : path-like
        The recording.
    png : path-like
        The picture to write.
    blueprint : path-like, optional
        An ``.rbl`` blueprint file to use instead of the recording's default.
    size : (int, int), default=(1600, 1000)
        Window size in logical points (the picture has twice as many pixels on a HiDPI scale).
    timeout : float, default=180
        Seconds before the viewer is given up on.

    Raises
    ------
    ViewerError
        Without a display or viewer, or when the viewer fails or times out.
    """
    chk = check_spawn()
    if not chk.ok or chk.executable is None:
        raise ViewerError(chk.message)
    out = Path(png)
    cmd = [chk.executable, str(rrd), *([str(blueprint)] if blueprint else []),
           "--screenshot-to", str(out), "--window-size", f"{int(size[0])}x{int(size[1])}"]
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", str(out.resolve().parent))
    env.setdefault("RUST_LOG", "error")  # keeps start-up warnings (software renderer, container) out of the picture
    try:
        proc = subprocess.run(cmd, capture_output=True, timeout=timeout, env=env, check=False)
    except subprocess.TimeoutExpired:
        raise ViewerError(f"The rerun viewer did not finish the screenshot of '{rrd}' within {timeout:g} s.") from None
    if proc.returncode != 0 or not out.is_file():
        tail = proc.stderr.decode(errors="replace").strip().splitlines()[-3:]
        raise ViewerError(f"The rerun viewer failed to render '{rrd}' (exit {proc.returncode}): {' '.join(tail)}")
    return out

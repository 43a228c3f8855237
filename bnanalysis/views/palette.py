"""The colours of the rerun views, in one place (RGB, uint8).

Phases of a trial follow the task: the robot is asked to approach the light before the (first)
clap and to flee it afterwards; with several claps the colours alternate with the phases.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "TOWARDS",
    "AWAY",
    "PHASE_COLORS",
    "LIGHT",
    "WALL",
    "HEADING",
    "CURSOR",
    "ROLE_COLORS",
    "RASTER_CLASSES",
    "BEHAVIOUR_COLORS",
    "HIGHLIGHT",
    "UNKNOWN",
    "SERIES",
    "behaviour_color",
    "run_colors",
]

TOWARDS = (66, 133, 244)
"""Blue: a phototaxis phase (before the clap)."""
AWAY = (244, 140, 36)
"""Orange: an antiphototaxis phase (after the clap)."""
PHASE_COLORS = np.array([TOWARDS, AWAY], dtype=np.uint8)
"""Row p % 2 is the colour of phase p."""
LIGHT = (255, 221, 0)
WALL = (200, 200, 200)
HEADING = (230, 230, 230)
CURSOR = (255, 64, 64)

ROLE_COLORS = {"free": (150, 150, 150), "input": (80, 200, 120), "output": (230, 90, 200)}
"""Colour of a node row in the BN raster and of its marker box, by role."""

# class id -> (label, colour): 2 * role + value, role 0 free, 1 input, 2 output
RASTER_CLASSES = (
    (0, "free node, 0", (25, 25, 25)),
    (1, "free node, 1", (215, 215, 215)),
    (2, "input node, 0", (20, 45, 30)),
    (3, "input node, 1", ROLE_COLORS["input"]),
    (4, "output node, 0", (45, 20, 40)),
    (5, "output node, 1", ROLE_COLORS["output"]),
)
"""The BN raster's classes: ``(class id, label, colour)``; id = 2 * role + node value."""

BEHAVIOUR_COLORS = {
    "forward": (80, 190, 90),
    "pivot left": (70, 130, 230),
    "pivot right": (160, 100, 230),
    "still": (130, 130, 130),
}
MIXED = (60, 170, 170)
UNKNOWN = (90, 90, 90)
HIGHLIGHT = (255, 60, 60)
"""The attractor the network is in at the current step."""

SERIES = {
    "sector": (66, 133, 244),
    "sound": (255, 221, 0),
    "left": (80, 190, 90),
    "right": (230, 90, 200),
    "score": (150, 150, 150),
    "running_error": (244, 67, 54),
    "on_attractor": (80, 190, 90),
    "distance": (244, 140, 36),
    "attractor": (66, 133, 244),
}


def behaviour_color(behaviour: str | None) -> tuple[int, int, int]:
    """Colour of an attractor node by its wheel behaviour (a mixed cycle is teal, unknown grey)."""
    if not behaviour or behaviour == "unknown":
        return UNKNOWN
    return BEHAVIOUR_COLORS.get(behaviour, MIXED)


def run_colors(n: int) -> np.ndarray:
    """``n`` distinct colours (one per campaign run), shape (n, 3), dtype=uint8, deterministic."""
    golden = 0.618033988749895
    h = (np.arange(n) * golden) % 1.0
    s, v = 0.65, 0.95
    i = np.floor(h * 6).astype(int) % 6
    f = h * 6 - np.floor(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    rgb = np.select(
        [i[:, None] == k for k in range(6)],
        [np.c_[np.full(n, v), t, np.full(n, p)], np.c_[q, np.full(n, v), np.full(n, p)],
         np.c_[np.full(n, p), np.full(n, v), t], np.c_[np.full(n, p), q, np.full(n, v)],
         np.c_[t, np.full(n, p), np.full(n, v)], np.c_[np.full(n, v), np.full(n, p), q]],
    )
    return np.round(rgb * 255).astype(np.uint8)

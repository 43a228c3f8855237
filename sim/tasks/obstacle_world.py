"""The obstacle world: walls, boxes and cylinders, the e-puck's 8 IR proximity sensors, collisions.

:class:`ObstacleArena` holds the elements of the ``obstacles`` task beyond :class:`sim.world.WorldConfig`
(which keeps the arena size, the body, the wheels, dt and the actuator noise).  As in :mod:`sim.world`
the physics is written once, as self-contained functions of floats and small float arrays
(:func:`ray_distance`, :func:`collides`, :func:`prox_bits`), which the readable reference calls as
plain Python and :mod:`sim.tasks.obstacles_kernel` compiles with numba: one physics, bit for bit.

Geometry (*assumed* where the papers are silent, see ``docs/model.md``):

* the arena is the square ``[0, size]^2`` with walls on all four sides;
* an obstacle is an axis-aligned box ``(x_min, y_min, x_max, y_max)`` or a cylinder ``(x, y, radius)``;
* the 8 sensors sit on the body's rim (``sensor_offset`` from the centre) at the angles of the real
  e-puck's ps0..ps7 (Webots' e-puck driver: -15, -45, -90, -150, 150, 90, 45, 15 degrees from the
  heading, counter-clockwise positive, so ps0..ps2 look right and ps5..ps7 left); they are logged
  and clamped as ``prox1..prox8`` (= ps0..ps7);
* a sensor reads the distance along its axis to the nearest wall or obstacle; its bit is 1 when
  that distance is at most ``prox_range`` (0.04 m, the range of Webots' e-puck IR model);
* a move whose end pose would overlap a wall or an obstacle is not made: the robot stays where it
  was (position and heading), and the step counts as blocked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from logs.errors import ParameterError, check_range

__all__ = [
    "ObstacleArena", "EPUCK_PROX_ANGLES_DEG", "ray_distance", "collides", "prox_bits", "DEFAULT_BOXES", "DEFAULT_CYLINDERS",
]

#: Angles of the e-puck's proximity sensors ps0..ps7 from the heading, degrees, counter-clockwise
#: positive (Cyberbotics' Webots e-puck driver, ``DISTANCE_SENSOR_ANGLE``).
EPUCK_PROX_ANGLES_DEG: tuple[float, ...] = (-15.0, -45.0, -90.0, -150.0, 150.0, 90.0, 45.0, 15.0)

#: The default layout (*assumed*): a square block in the middle, a wall piece, two cylinders.
DEFAULT_BOXES: tuple[tuple[float, float, float, float], ...] = ((0.40, 0.40, 0.60, 0.60), (0.75, 0.55, 0.80, 0.90))
DEFAULT_CYLINDERS: tuple[tuple[float, float, float], ...] = ((0.25, 0.75, 0.06), (0.75, 0.25, 0.06))


@dataclass(frozen=True, kw_only=True)
class ObstacleArena:
    """The obstacles and the proximity sensors of the ``obstacles`` task (the arena size is the world's)."""

    boxes: tuple[tuple[float, float, float, float], ...] = DEFAULT_BOXES
    """Axis-aligned boxes ``(x_min, y_min, x_max, y_max)`` in m. Default layout assumed."""
    cylinders: tuple[tuple[float, float, float], ...] = DEFAULT_CYLINDERS
    """Cylinders ``(x, y, radius)`` in m. Default layout assumed."""
    prox_angles: tuple[float, ...] = tuple(math.radians(a) for a in EPUCK_PROX_ANGLES_DEG)
    """Sensor axes ps0..ps7 relative to the heading (rad, counter-clockwise). Real e-puck (Webots model)."""
    sensor_offset: float = 0.035
    """Distance of the sensors from the body centre (m): on the rim of the e-puck's body."""
    prox_range: float = 0.04
    """A sensor's bit is 1 when an obstacle is at most this far along its axis (m). Webots' e-puck IR range."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "boxes", tuple(tuple(float(v) for v in b) for b in self.boxes))
        object.__setattr__(self, "cylinders", tuple(tuple(float(v) for v in c) for c in self.cylinders))
        object.__setattr__(self, "prox_angles", tuple(float(a) for a in self.prox_angles))
        for b in self.boxes:
            if len(b) != 4 or not (b[0] < b[2] and b[1] < b[3]):
                raise ParameterError(f"A box must be (x_min, y_min, x_max, y_max) with min < max; got {list(b)}.")
        for c in self.cylinders:
            if len(c) != 3 or not c[2] > 0:
                raise ParameterError(f"A cylinder must be (x, y, radius) with radius > 0; got {list(c)}.")
        if len(self.prox_angles) != 8:
            raise ParameterError(f"The 'prox_angles' parameter must list 8 angles (ps0..ps7); got {len(self.prox_angles)}.")
        check_range("sensor_offset", self.sensor_offset, 0.0)
        check_range("prox_range", self.prox_range, 0.0, lo_open=True)

    @property
    def box_array(self) -> np.ndarray:
        """Boxes, float64 array of shape (B, 4)."""
        return np.array(self.boxes, dtype=np.float64).reshape(-1, 4)

    @property
    def cylinder_array(self) -> np.ndarray:
        """Cylinders, float64 array of shape (C, 3)."""
        return np.array(self.cylinders, dtype=np.float64).reshape(-1, 3)

    @property
    def sensor_array(self) -> np.ndarray:
        """``(cos a, sin a)`` of every sensor axis, float64 array of shape (8, 2)."""
        return np.array([[math.cos(a), math.sin(a)] for a in self.prox_angles], dtype=np.float64)

    def to_dict(self) -> dict:
        """JSON-serialisable form."""
        return {
            "boxes": [list(b) for b in self.boxes], "cylinders": [list(c) for c in self.cylinders],
            "prox_angles": list(self.prox_angles), "sensor_offset": self.sensor_offset, "prox_range": self.prox_range,
        }

    @classmethod
    def from_dict(cls, d: dict) -> ObstacleArena:
        """Inverse of :meth:`to_dict` (unknown keys are an error)."""
        try:
            return cls(**d)
        except TypeError as exc:
            raise ParameterError(f"Invalid obstacle arena: {exc}.") from None


# ----------------------------------------------------------------------------- physics
# Compiled by numba in sim.tasks.obstacles_kernel: self-contained, `math` and float arithmetic only.


def ray_distance(px, py, dx, dy, size, boxes, cylinders, max_d):
    """Distance along the unit ray ``(px, py) + t (dx, dy)``, ``t >= 0``, to the nearest wall, box or
    cylinder, or ``max_d`` when nothing is nearer (a start inside an obstacle reads 0)."""
    best = max_d
    # walls: the inner faces x = 0, x = size, y = 0, y = size
    if dx > 0.0:
        t = (size - px) / dx
        if t < best:
            best = t
    elif dx < 0.0:
        t = -px / dx
        if t < best:
            best = t
    if dy > 0.0:
        t = (size - py) / dy
        if t < best:
            best = t
    elif dy < 0.0:
        t = -py / dy
        if t < best:
            best = t
    if best < 0.0:
        best = 0.0
    for i in range(cylinders.shape[0]):
        ox = px - cylinders[i, 0]
        oy = py - cylinders[i, 1]
        r = cylinders[i, 2]
        b = ox * dx + oy * dy
        cc = ox * ox + oy * oy - r * r
        if cc <= 0.0:
            return 0.0
        disc = b * b - cc
        if disc >= 0.0 and b < 0.0:
            t = -b - math.sqrt(disc)
            if t < best:
                best = t
    for i in range(boxes.shape[0]):
        x0 = boxes[i, 0]
        y0 = boxes[i, 1]
        x1 = boxes[i, 2]
        y1 = boxes[i, 3]
        tnear = -1.0e300
        tfar = 1.0e300
        if dx != 0.0:
            ta = (x0 - px) / dx
            tb = (x1 - px) / dx
            if ta > tb:
                ta, tb = tb, ta
            if ta > tnear:
                tnear = ta
            if tb < tfar:
                tfar = tb
        elif px < x0 or px > x1:
            continue
        if dy != 0.0:
            ta = (y0 - py) / dy
            tb = (y1 - py) / dy
            if ta > tb:
                ta, tb = tb, ta
            if ta > tnear:
                tnear = ta
            if tb < tfar:
                tfar = tb
        elif py < y0 or py > y1:
            continue
        if tnear <= tfar and tfar >= 0.0:
            t = tnear if tnear > 0.0 else 0.0
            if t < best:
                best = t
    return best


def collides(x, y, radius, size, boxes, cylinders):
    """Whether a disc of ``radius`` centred at (x, y) overlaps a wall, a box or a cylinder."""
    if x < radius or x > size - radius or y < radius or y > size - radius:
        return True
    r2 = radius * radius
    for i in range(cylinders.shape[0]):
        ox = x - cylinders[i, 0]
        oy = y - cylinders[i, 1]
        rr = radius + cylinders[i, 2]
        if ox * ox + oy * oy < rr * rr:
            return True
    for i in range(boxes.shape[0]):
        qx = x
        if qx < boxes[i, 0]:
            qx = boxes[i, 0]
        elif qx > boxes[i, 2]:
            qx = boxes[i, 2]
        qy = y
        if qy < boxes[i, 1]:
            qy = boxes[i, 1]
        elif qy > boxes[i, 3]:
            qy = boxes[i, 3]
        ox = x - qx
        oy = y - qy
        if ox * ox + oy * oy < r2:
            return True
    return False


def prox_bits(x, y, c, s, sensors, offset, prox_range, size, boxes, cylinders, out):
    """The 8 proximity bits at pose (x, y) with heading vector (c, s), written into ``out`` (uint8, (8,)).

    Sensor ``i`` sits at ``offset`` from the centre along its axis ``(cos a_i, sin a_i)`` turned by
    the heading; its bit is 1 when :func:`ray_distance` along that axis is ``<= prox_range``.
    Returns the number of bits set.
    """
    n = 0
    for i in range(sensors.shape[0]):
        dx = c * sensors[i, 0] - s * sensors[i, 1]
        dy = s * sensors[i, 0] + c * sensors[i, 1]
        d = ray_distance(x + offset * dx, y + offset * dy, dx, dy, size, boxes, cylinders, 2.0 * prox_range + 1.0)
        if d <= prox_range:
            out[i] = 1
            n += 1
        else:
            out[i] = 0
    return n

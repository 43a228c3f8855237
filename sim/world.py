"""The e-puck's world: arena, light, body, binary wheels, exact kinematics and sensors.

:class:`WorldConfig` holds every physical constant (defaults from ../shared/DESIGN.md, see
``docs/model.md`` for which the paper states).  The physics is written once, as small
self-contained functions of floats (:func:`move`, :func:`light_sector`, :func:`distance2`):
the readable reference runner calls them as plain Python, and :mod:`sim.kernel` compiles the very
same functions with numba, so both runners do the same floating-point operations and agree bit
for bit.

Conventions: positions in metres, the arena is ``[0, size] x [0, size]``; the heading ``theta``
is in radians counter-clockwise from +x, kept in ``[-pi, pi)``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from logs.errors import ParameterError, check_range

__all__ = ["WorldConfig", "move", "turn", "light_sector", "distance2", "sense_sector"]


@dataclass(frozen=True, kw_only=True)
class WorldConfig:
    """Physical parameters of the arena, the light and the e-puck."""

    arena_size: float = 1.0
    """Side of the square arena in m, walls on all sides. Paper: 1 m x 1 m."""
    light_x: float = 1.0
    """x of the point light source in m. Paper: a corner; which corner is assumed."""
    light_y: float = 1.0
    """y of the light in m."""
    body_radius: float = 0.035
    """e-puck body radius in m (the centre is kept at least this far from the walls)."""
    wheel_base: float = 0.053
    """Distance between the wheels in m (e-puck / ARGoS model)."""
    speed: float = 0.025
    """Speed of a wheel that is on, m/s (binary wheels: 0 or this). Assumed; see docs/model.md."""
    dt: float = 0.1
    """Control step in s. Assumed."""
    sensor_noise: float = 0.0
    """Probability that the light sector is replaced by a neighbour (each side equally likely). Default off."""
    actuator_noise: float = 0.0
    """Standard deviation of the multiplicative Gaussian noise on a running wheel's speed. Default off."""

    def __post_init__(self) -> None:
        check_range("arena_size", self.arena_size, 0.0, lo_open=True)
        check_range("body_radius", self.body_radius, 0.0, self.arena_size / 2, lo_open=True, hi_open=True)
        check_range("wheel_base", self.wheel_base, 0.0, lo_open=True)
        check_range("speed", self.speed, 0.0, lo_open=True)
        check_range("dt", self.dt, 0.0, lo_open=True)
        check_range("sensor_noise", self.sensor_noise, 0.0, 1.0)
        check_range("actuator_noise", self.actuator_noise, 0.0)
        for name in ("light_x", "light_y"):
            check_range(name, getattr(self, name), 0.0, self.arena_size)

    @property
    def lo(self) -> float:
        """Smallest coordinate the robot's centre can take (the body radius)."""
        return self.body_radius

    @property
    def hi(self) -> float:
        """Largest coordinate the robot's centre can take."""
        return self.arena_size - self.body_radius

    @property
    def pivot_angle(self) -> float:
        """Heading change in one step when exactly one wheel runs: v*dt/L (rad)."""
        return self.speed * self.dt / self.wheel_base

    @property
    def noisy(self) -> bool:
        """Whether any noise is switched on."""
        return self.sensor_noise > 0.0 or self.actuator_noise > 0.0

    def to_dict(self) -> dict:
        """JSON-serialisable form."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> WorldConfig:
        """Inverse of :meth:`to_dict` (unknown keys are an error)."""
        try:
            return cls(**d)
        except TypeError as exc:
            raise ParameterError(f"Invalid world configuration: {exc}.") from None


# ----------------------------------------------------------------------------- physics
# These functions are compiled by numba in sim.kernel: keep them self-contained (no calls to
# other Python functions) and use only `math` and float arithmetic.


def move(x: float, y: float, theta: float, v_left: float, v_right: float, dt: float, wheel_base: float, lo: float, hi: float):
    """Move a differential-drive robot for ``dt`` with constant wheel speeds (exact arc).

    Both wheels equal: straight line of length ``v*dt``.  Otherwise the body turns by
    ``(v_right - v_left)*dt/L`` about the instantaneous centre of rotation and the centre moves
    along the chord ``d * sin(a/2)/(a/2)`` in direction ``theta + a/2`` (``d`` the mean wheel
    travel); with one wheel stopped this is the pivot about that wheel.  Then the centre is clamped
    to ``[lo, hi]`` in x and y (walls; heading unchanged).

    Returns
    -------
    x, y, theta : float
        The new pose, theta wrapped to ``[-pi, pi)``.
    """
    if v_left == v_right:
        d = v_left * dt
        if d != 0.0:
            x = x + d * math.cos(theta)
            y = y + d * math.sin(theta)
    else:
        a = (v_right - v_left) * dt / wheel_base
        half = 0.5 * a
        chord = 0.5 * (v_left + v_right) * dt * (math.sin(half) / half)
        mid = theta + half
        x = x + chord * math.cos(mid)
        y = y + chord * math.sin(mid)
        theta = theta + a
        if theta >= math.pi:
            theta = theta - 2.0 * math.pi
        elif theta < -math.pi:
            theta = theta + 2.0 * math.pi
    if x < lo:
        x = lo
    elif x > hi:
        x = hi
    if y < lo:
        y = lo
    elif y > hi:
        y = hi
    return x, y, theta


def turn(theta: float, angle: float) -> float:
    """``theta + angle`` wrapped to ``[-pi, pi)`` (for ``|angle| <= pi``): the rotation perturbation."""
    theta = theta + angle
    if theta >= math.pi:
        theta = theta - 2.0 * math.pi
    elif theta < -math.pi:
        theta = theta + 2.0 * math.pi
    return theta


def light_sector(x: float, y: float, theta: float, light_x: float, light_y: float) -> int:
    """Sector 1..8 of the light's bearing relative to the heading.

    Each sector is pi/4 wide; sector 1 is centred straight ahead ("North") and they are numbered
    clockwise: 3 = light on the right, 5 = behind, 7 = on the left.
    """
    cw = theta - math.atan2(light_y - y, light_x - x)  # clockwise angle from heading to light
    k = int(math.floor((cw + math.pi / 8.0) / (math.pi / 4.0))) % 8
    return k + 1


def sense_sector(sector: int, offset: int) -> int:
    """The sector after sensor noise: shifted by ``offset`` in {-1, 0, +1}, cyclically in 1..8."""
    return (sector - 1 + offset) % 8 + 1


def distance2(x: float, y: float, light_x: float, light_y: float) -> float:
    """Squared distance from (x, y) to the light."""
    dx = light_x - x
    dy = light_y - y
    return dx * dx + dy * dy

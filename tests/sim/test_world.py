"""sim.world: kinematics against hand-computed poses, walls, heading wrap, light sector, sensor noise."""

import math

import numpy as np
import pytest

from logs.errors import BNRoboticsError, ParameterError
from sim.world import WorldConfig, distance2, light_sector, move, sense_sector, turn

W = WorldConfig()
V, DT, L, R = W.speed, W.dt, W.wheel_base, W.body_radius
A = V * DT / L  # pivot angle of one step with one wheel stopped


def step(x, y, th, left, right, world=W):
    """One move with binary wheels, as the runners call it."""
    return move(x, y, th, world.speed * left, world.speed * right, world.dt, world.wheel_base, world.lo, world.hi)


# ----------------------------------------------------------------------------- configuration
def test_defaults_are_the_design_values():
    assert (W.arena_size, W.light_x, W.light_y) == (1.0, 1.0, 1.0)
    assert (W.body_radius, W.wheel_base, W.speed, W.dt) == (0.035, 0.053, 0.025, 0.1)
    assert (W.sensor_noise, W.actuator_noise) == (0.0, 0.0)
    assert W.lo == 0.035 and W.hi == pytest.approx(0.965, abs=1e-15)
    assert W.pivot_angle == pytest.approx(0.025 * 0.1 / 0.053, rel=1e-15)
    assert not W.noisy
    assert WorldConfig(sensor_noise=0.1).noisy and WorldConfig(actuator_noise=0.1).noisy


def test_config_dict_round_trip():
    w = WorldConfig(speed=0.05, sensor_noise=0.2, light_x=0.0)
    assert WorldConfig.from_dict(w.to_dict()) == w
    with pytest.raises(ParameterError, match="Invalid world configuration"):
        WorldConfig.from_dict({"speeed": 1.0})


def test_config_is_frozen():
    with pytest.raises(AttributeError):
        W.speed = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"sensor_noise": 1.5}, r"The 'sensor_noise' parameter must be in \[0\.0, 1\.0\]; got 1\.5\."),
        ({"sensor_noise": -0.1}, r"'sensor_noise' parameter must be in \[0\.0, 1\.0\]; got -0\.1"),
        ({"actuator_noise": -1.0}, r"'actuator_noise' parameter must be in \[0\.0, inf\]; got -1\.0"),
        ({"speed": 0.0}, r"'speed' parameter must be in \(0\.0, inf\]; got 0\.0"),
        ({"dt": -0.1}, r"'dt' parameter must be in \(0\.0, inf\]; got -0\.1"),
        ({"wheel_base": 0.0}, r"'wheel_base' parameter"),
        ({"arena_size": 0.0}, r"'arena_size' parameter"),
        ({"body_radius": 0.5}, r"'body_radius' parameter must be in \(0\.0, 0\.5\); got 0\.5"),
        ({"light_x": 1.5}, r"'light_x' parameter must be in \[0\.0, 1\.0\]; got 1\.5"),
        ({"light_y": -0.5}, r"'light_y' parameter"),
    ],
)
def test_bad_world_parameters(kwargs, pattern):
    with pytest.raises(ParameterError, match=pattern) as info:
        WorldConfig(**kwargs)
    assert isinstance(info.value, ValueError) and isinstance(info.value, BNRoboticsError)


# ----------------------------------------------------------------------------- kinematics
@pytest.mark.parametrize("th", [0.0, 0.3, math.pi / 2, 2.0, -math.pi, -1.0, -math.pi / 2])
def test_straight_line_both_wheels_on(th):
    x, y, t = step(0.5, 0.4, th, 1, 1)
    assert x == pytest.approx(0.5 + V * DT * math.cos(th), abs=1e-15)
    assert y == pytest.approx(0.4 + V * DT * math.sin(th), abs=1e-15)
    assert t == th  # heading untouched, bit for bit
    assert math.hypot(x - 0.5, y - 0.4) == pytest.approx(V * DT, rel=1e-12)


@pytest.mark.parametrize("th", [0.0, 0.7, -2.5, math.pi / 2])
def test_standing_still(th):
    assert step(0.3, 0.6, th, 0, 0) == (0.3, 0.6, th)


@pytest.mark.parametrize("th", [0.0, 0.7, -2.5, math.pi / 2, 3.0])
def test_pivot_left_wheel_stopped_turns_counter_clockwise_about_the_left_wheel(th):
    x0, y0 = 0.5, 0.5
    x, y, t = step(x0, y0, th, 0, 1)
    expected_t = math.remainder(th + A, 2 * math.pi)
    assert t == pytest.approx(expected_t, abs=1e-14)
    chord = L * math.sin(A / 2)
    assert x == pytest.approx(x0 + chord * math.cos(th + A / 2), abs=1e-15)
    assert y == pytest.approx(y0 + chord * math.sin(th + A / 2), abs=1e-15)
    # the stopped (left) wheel, at L/2 to the left of the centre, has not moved
    lw0 = (x0 - L / 2 * math.sin(th), y0 + L / 2 * math.cos(th))
    lw1 = (x - L / 2 * math.sin(t), y + L / 2 * math.cos(t))
    assert lw1 == pytest.approx(lw0, abs=1e-15)


@pytest.mark.parametrize("th", [0.0, 0.7, -2.5, math.pi / 2, -3.0])
def test_pivot_right_wheel_stopped_turns_clockwise_about_the_right_wheel(th):
    x0, y0 = 0.5, 0.5
    x, y, t = step(x0, y0, th, 1, 0)
    assert t == pytest.approx(math.remainder(th - A, 2 * math.pi), abs=1e-14)
    chord = L * math.sin(A / 2)
    assert x == pytest.approx(x0 + chord * math.cos(th - A / 2), abs=1e-15)
    assert y == pytest.approx(y0 + chord * math.sin(th - A / 2), abs=1e-15)
    rw0 = (x0 + L / 2 * math.sin(th), y0 - L / 2 * math.cos(th))
    rw1 = (x + L / 2 * math.sin(t), y - L / 2 * math.cos(t))
    assert rw1 == pytest.approx(rw0, abs=1e-15)


def test_pivot_full_circle_returns_home():
    """Repeated pivots on the left wheel: after n steps the heading is th + n*a (mod 2 pi)."""
    x, y, th = 0.5, 0.5, 0.1
    n = 50
    for _ in range(n):
        x, y, th = step(x, y, th, 0, 1)
    assert th == pytest.approx(math.remainder(0.1 + n * A, 2 * math.pi), abs=1e-12)
    # centre stays on the circle of radius L/2 about the fixed left wheel
    lw = (0.5 - L / 2 * math.sin(0.1), 0.5 + L / 2 * math.cos(0.1))
    assert math.hypot(x - lw[0], y - lw[1]) == pytest.approx(L / 2, rel=1e-12)


def test_unequal_speeds_follow_the_arc_about_the_instantaneous_centre():
    vl, vr, th, x0, y0 = 0.01, 0.03, 0.4, 0.5, 0.5
    x, y, t = move(x0, y0, th, vl, vr, DT, L, W.lo, W.hi)
    a = (vr - vl) * DT / L
    rad = L / 2 * (vr + vl) / (vr - vl)
    icr = (x0 - rad * math.sin(th), y0 + rad * math.cos(th))
    assert t == pytest.approx(th + a, abs=1e-15)
    assert x == pytest.approx(icr[0] + rad * math.sin(th + a), abs=1e-14)
    assert y == pytest.approx(icr[1] - rad * math.cos(th + a), abs=1e-14)


@pytest.mark.parametrize(
    "x0, y0, th, expected",
    [
        (R + 0.001, 0.5, math.pi, (R, None)),  # west wall
        (1 - R - 0.001, 0.5, 0.0, (1 - R, None)),  # east wall
        (0.5, R + 0.001, -math.pi / 2, (None, R)),  # south wall
        (0.5, 1 - R - 0.001, math.pi / 2, (None, 1 - R)),  # north wall
    ],
)
def test_wall_clamp_keeps_heading(x0, y0, th, expected):
    x, y, t = step(x0, y0, th, 1, 1)
    ex, ey = expected
    if ex is not None:
        assert x == ex
        assert y == pytest.approx(y0 + V * DT * math.sin(th), abs=1e-15)
    if ey is not None:
        assert y == ey
        assert x == pytest.approx(x0 + V * DT * math.cos(th), abs=1e-15)
    assert t == th


def test_wall_clamp_in_a_corner_and_when_pushing_into_the_wall():
    th = -3 * math.pi / 4
    x, y, t = (R, R, th)
    for _ in range(10):
        x, y, t = step(x, y, t, 1, 1)
    assert (x, y, t) == (R, R, th)
    x, y, t = step(1 - R, 1 - R, math.pi / 4, 1, 1)
    assert (x, y, t) == (1 - R, 1 - R, math.pi / 4)
    # a pivot into the wall turns (heading changes as usual) but the centre stays inside
    x, y, t = step(R, 0.5, math.pi, 0, 1)
    assert x == R and t == pytest.approx(-math.pi + A, abs=1e-15)


def test_heading_wraps_to_minus_pi_pi():
    th = math.pi - 0.01
    _, _, t = step(0.5, 0.5, th, 0, 1)  # counter-clockwise across +pi
    assert -math.pi <= t < math.pi
    assert t == pytest.approx(th + A - 2 * math.pi, abs=1e-14)
    th = -math.pi + 0.01
    _, _, t = step(0.5, 0.5, th, 1, 0)  # clockwise across -pi
    assert -math.pi <= t < math.pi
    assert t == pytest.approx(th - A + 2 * math.pi, abs=1e-14)


@pytest.mark.parametrize(
    "th, angle, expected",
    [
        (0.5, 1.0, 1.5),
        (3.0, 1.0, 4.0 - 2 * math.pi),
        (-3.0, -1.0, -4.0 + 2 * math.pi),
        (0.0, math.pi, -math.pi),  # +pi is mapped to -pi: the interval is [-pi, pi)
        (0.0, -math.pi, -math.pi),
    ],
)
def test_turn_perturbation_wraps(th, angle, expected):
    t = turn(th, angle)
    assert t == pytest.approx(expected, abs=1e-15)
    assert -math.pi <= t < math.pi


def test_distance2():
    assert distance2(0.2, 0.5, 1.0, 1.0) == pytest.approx(0.8**2 + 0.5**2, abs=1e-15)
    assert distance2(1.0, 1.0, 1.0, 1.0) == 0.0


# ----------------------------------------------------------------------------- light sector
def light_at(x, y, th, sector, offset=0.0, dist=0.3):
    """Light position at the centre of ``sector`` (1 = ahead, clockwise), shifted by ``offset`` rad clockwise."""
    bearing = th - (sector - 1) * math.pi / 4 - offset
    return x + dist * math.cos(bearing), y + dist * math.sin(bearing)


@pytest.mark.parametrize(
    "sector, where",
    [(1, "ahead"), (2, "right-front"), (3, "right"), (4, "right-back"), (5, "behind"), (6, "left-back"), (7, "left"), (8, "left-front")],
)
@pytest.mark.parametrize("th", [0.0, math.pi / 2, -math.pi, 2.5, -0.3])
def test_light_sector_for_all_eight_sectors(sector, where, th):
    x, y = 0.5, 0.5
    lx, ly = light_at(x, y, th, sector)
    assert light_sector(x, y, th, lx, ly) == sector, where
    # anywhere strictly inside the sector's pi/4 span
    for off in (-0.38, -0.2, 0.2, 0.38):
        lx, ly = light_at(x, y, th, sector, off)
        assert light_sector(x, y, th, lx, ly) == sector


def test_light_sector_hand_cases():
    # facing +x: light straight ahead, to the right (south), behind, to the left (north)
    assert light_sector(0.5, 0.5, 0.0, 0.9, 0.5) == 1
    assert light_sector(0.5, 0.5, 0.0, 0.5, 0.1) == 3
    assert light_sector(0.5, 0.5, 0.0, 0.1, 0.5) == 5
    assert light_sector(0.5, 0.5, 0.0, 0.5, 0.9) == 7
    assert light_sector(0.5, 0.5, 0.0, 0.9, 0.1) == 2
    assert light_sector(0.5, 0.5, 0.0, 0.9, 0.9) == 8
    # the paper's start: near (0, 0) facing the light at (1, 1)
    assert light_sector(0.1, 0.1, math.pi / 4, 1.0, 1.0) == 1
    assert light_sector(0.1, 0.1, -3 * math.pi / 4, 1.0, 1.0) == 5


@pytest.mark.parametrize(
    "sector, offset, expected",
    [(8, 1, 1), (1, -1, 8), (1, 1, 2), (8, -1, 7), (4, 0, 4), (5, 1, 6), (5, -1, 4)],
)
def test_sensor_noise_shift_wraps(sector, offset, expected):
    assert sense_sector(sector, offset) == expected


def test_sensor_noise_shift_all_sectors():
    for k in range(1, 9):
        assert sense_sector(k, 0) == k
        assert sense_sector(k, 1) == k % 8 + 1
        assert sense_sector(k, -1) == (k - 2) % 8 + 1


def test_move_is_deterministic_float_function():
    g = np.random.default_rng(0)
    for _ in range(200):
        x, y = g.uniform(0.0, 1.0, 2)
        th = g.uniform(-math.pi, math.pi)
        l, r = g.integers(0, 2, 2)
        a = step(x, y, th, l, r)
        assert a == step(x, y, th, l, r)
        assert W.lo <= a[0] <= W.hi and W.lo <= a[1] <= W.hi and -math.pi <= a[2] < math.pi

"""Kinematics against ground truth: a fine RK4 integration of the unicycle ODE."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlnav_edu.kinematics import (
    A4WD1,
    WheeledRobot,
    diff_drive_euler,
    diff_drive_exact,
    sinc,
    skid_steer,
    twist_to_wheels,
    wheels_to_twist,
    wrap_angle,
)


def rk4_body(pose, v_x, v_y, omega, dt, n_steps=2000):
    """Integrate x' = v_x cos θ − v_y sin θ, y' = v_x sin θ + v_y cos θ, θ' = ω by RK4 (vectorised)."""
    state = np.array(pose, dtype=float)
    v_x, v_y, omega, dt = (np.asarray(a, dtype=float) for a in (v_x, v_y, omega, dt))
    h = dt / n_steps

    def f(s):
        theta = s[..., 2]
        return np.stack([v_x * np.cos(theta) - v_y * np.sin(theta),
                         v_x * np.sin(theta) + v_y * np.cos(theta),
                         np.broadcast_to(omega, theta.shape)], axis=-1)

    for _ in range(n_steps):
        k1 = f(state)
        k2 = f(state + 0.5 * h[..., None] * k1)
        k3 = f(state + 0.5 * h[..., None] * k2)
        k4 = f(state + h[..., None] * k3)
        state = state + (h[..., None] / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return state


def pose_error(a, b):
    """Max abs difference of positions [m] and of wrapped headings [rad]."""
    position = np.abs(a[..., :2] - b[..., :2]).max()
    heading = np.abs(wrap_angle(a[..., 2] - b[..., 2])).max()
    return max(position, heading)


@pytest.fixture
def cases():
    rng = np.random.default_rng(3)
    n = 200
    pose = np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-math.pi, math.pi, n)])
    v = rng.uniform(-1.5, 1.5, n)
    omega = rng.uniform(-3.0, 3.0, n)
    dt = rng.uniform(0.01, 1.0, n)
    dt[:10] = 1.0                      # the longest step the contract covers
    omega[10:20] = rng.uniform(-1e-6, 1e-6, 10)
    omega[20] = 0.0
    v[21] = 0.0
    return pose, v, omega, dt


# ----------------------------------------------------------- twist/wheels
def test_wheels_to_twist_hand_computed():
    v, omega = wheels_to_twist(0.2, 0.4, 0.5)
    assert v == pytest.approx(0.3, abs=1e-15)
    assert omega == pytest.approx(0.4, abs=1e-15)  # (0.4 − 0.2)/0.5, counter-clockwise
    assert twist_to_wheels(0.3, 0.4, 0.5) == (pytest.approx(0.2), pytest.approx(0.4))


@settings(max_examples=200, deadline=None)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(0.05, 2.0))
def test_wheels_twist_round_trip(v_left, v_right, track):
    v, omega = wheels_to_twist(v_left, v_right, track)
    back = twist_to_wheels(v, omega, track)
    assert back[0] == pytest.approx(v_left, abs=1e-12)
    assert back[1] == pytest.approx(v_right, abs=1e-12)


def test_bad_track_width_is_value_error():
    with pytest.raises(ValueError, match="track_width"):
        wheels_to_twist(0.1, 0.2, 0.0)
    with pytest.raises(ValueError, match="pose must have shape"):
        diff_drive_exact([1.0, 2.0], 1.0, 0.0, 0.1)


# --------------------------------------------------------------- exact arc
def test_exact_arc_matches_fine_rk4(cases):
    pose, v, omega, dt = cases
    exact = diff_drive_exact(pose, v, omega, dt)
    reference = rk4_body(pose, v, 0.0, omega, dt)
    assert pose_error(exact, reference) < 1e-9


def test_exact_arc_is_the_corrected_s4_closed_form():
    # S4 eq. 5 with the y sign corrected, R = v/ω, counter-clockwise heading.
    pose = np.array([0.4, -1.0, 2.5])
    v, omega, dt = 0.7, -1.3, 0.8
    radius = v / omega
    x, y, theta = pose
    expected = [x + radius * (math.sin(theta + omega * dt) - math.sin(theta)),
                y - radius * (math.cos(theta + omega * dt) - math.cos(theta)),
                wrap_angle(theta + omega * dt)]
    np.testing.assert_allclose(diff_drive_exact(pose, v, omega, dt), expected, atol=1e-14)
    # Turning left from θ = 0 must move up; the paper's printed '+R(cos..)' would move down.
    assert diff_drive_exact([0.0, 0.0, 0.0], 1.0, 1.0, 0.5)[1] > 0


def test_quarter_circle_hand_computed():
    # v = 1 m/s, ω = π/2 rad/s, 1 s: a quarter circle of radius 2/π from heading 0.
    end = diff_drive_exact([0.0, 0.0, 0.0], 1.0, math.pi / 2, 1.0)
    radius = 2.0 / math.pi
    np.testing.assert_allclose(end, [radius, radius, math.pi / 2], atol=1e-15)


@pytest.mark.parametrize("omega", [1e-12, 1e-8, 0.0, -1e-8, -1e-12])
def test_small_omega_limit_is_continuous(omega):
    pose = np.array([1.0, 2.0, 0.7])
    v, dt = 1.3, 1.0
    end = diff_drive_exact(pose, v, omega, dt)
    straight = pose + np.array([v * dt * math.cos(0.7), v * dt * math.sin(0.7), omega * dt])
    assert np.all(np.isfinite(end))
    # The arc deviates from the chord by about v dt² |ω| / 2.
    assert np.abs(end - straight).max() <= v * dt * dt * abs(omega) + 1e-15
    # ... and agrees with the RK4 reference.
    assert pose_error(end, rk4_body(pose, v, 0.0, omega, dt, n_steps=200)) < 1e-12


def test_series_branch_meets_the_closed_form():
    u = np.array([0.999e-3, 1.001e-3, 1e-4, 1e-6, 0.0])
    closed = np.where(u == 0, 1.0, np.sin(u) / np.where(u == 0, 1.0, u))
    np.testing.assert_allclose(sinc(u), closed, rtol=1e-15, atol=0)


def test_pure_rotation():
    pose = np.array([[0.5, -0.25, 3.0], [1.0, 1.0, -3.0]])
    end = diff_drive_exact(pose, 0.0, 2.0, 0.5)
    np.testing.assert_array_equal(end[:, :2], pose[:, :2])
    np.testing.assert_allclose(end[:, 2], wrap_angle(pose[:, 2] + 1.0), atol=1e-15)
    assert np.all((end[:, 2] > -math.pi) & (end[:, 2] <= math.pi))


def test_broadcasting_over_poses_and_commands(cases):
    pose, v, omega, dt = cases
    batch = diff_drive_exact(pose, v, omega, dt)
    assert batch.shape == (len(pose), 3)
    one_by_one = np.array([diff_drive_exact(p, float(a), float(b), float(c))
                           for p, a, b, c in zip(pose, v, omega, dt)])
    np.testing.assert_allclose(batch, one_by_one, rtol=0, atol=1e-15)
    # One pose, many commands; a grid of poses x commands; many times along one arc.
    assert diff_drive_exact(pose[0], v, omega, 0.1).shape == (len(v), 3)
    grid = diff_drive_exact(pose[:5, None, :], v[None, :7], omega[None, :7], 0.2)
    assert grid.shape == (5, 7, 3)
    np.testing.assert_allclose(grid[3, 4], diff_drive_exact(pose[3], v[4], omega[4], 0.2), atol=1e-15)
    times = np.linspace(0.0, 1.0, 11)
    along = diff_drive_exact(pose[0], 1.0, 0.5, times)
    assert along.shape == (11, 3)
    np.testing.assert_array_equal(along[0], pose[0])


def test_composing_steps_equals_one_long_step():
    pose = np.array([0.0, 0.0, 0.3])
    one = diff_drive_exact(pose, 0.8, 0.9, 1.0)
    many = pose
    for _ in range(10):
        many = diff_drive_exact(many, 0.8, 0.9, 0.1)
    assert pose_error(one, many) < 1e-14


# ------------------------------------------------------------------ wrap
def test_wrap_angle():
    values = np.array([math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.1, 7.0, -7.0, 0.0])
    wrapped = wrap_angle(values)
    assert np.all((wrapped > -math.pi) & (wrapped <= math.pi))
    np.testing.assert_allclose(wrapped, [math.pi, math.pi, math.pi, math.pi, 0.1, 7.0 - 2 * math.pi,
                                         -7.0 + 2 * math.pi, 0.0], atol=1e-14)
    assert wrap_angle(0.1) == 0.1  # in-range values are untouched, bit for bit
    assert isinstance(wrap_angle(4.0), float)


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e4, 1e4))
def test_wrap_angle_property(theta):
    wrapped = wrap_angle(theta)
    assert -math.pi < wrapped <= math.pi
    turns = (theta - wrapped) / (2 * math.pi)
    assert abs(turns - round(turns)) < 1e-9


# ---------------------------------------------------------------- Euler
def test_euler_single_step_hand_computed():
    end = diff_drive_euler([1.0, 2.0, 0.0], 0.5, 0.2, 2.0)
    np.testing.assert_allclose(end, [2.0, 2.0, 0.4], atol=1e-15)


def test_euler_error_grows_with_dt():
    pose = np.array([0.0, 0.0, 0.0])
    v, omega, horizon = 1.0, 1.0, 4.0
    truth = diff_drive_exact(pose, v, omega, horizon)
    errors = []
    for dt in (0.01, 0.05, 0.1, 0.5, 1.0):
        euler = pose
        for _ in range(round(horizon / dt)):
            euler = diff_drive_euler(euler, v, omega, dt)
        errors.append(np.hypot(*(euler[:2] - truth[:2])))
    assert all(a < b for a, b in itertools.pairwise(errors))
    assert errors[0] < 0.05 < errors[-1]
    # First order: halving dt about halves the error at small dt.
    assert 4.0 < errors[1] / errors[0] < 6.0
    # Exact steps compose with no error at all.
    exact = pose
    for _ in range(4):
        exact = diff_drive_exact(exact, v, omega, 1.0)
    assert pose_error(exact, truth) < 1e-13


# ----------------------------------------------------------- skid steer
def test_skid_steer_reduces_exactly_to_diff_drive(cases):
    pose, v, omega, dt = cases
    track = 0.3556
    v_left, v_right = twist_to_wheels(v, omega, track)
    skid = skid_steer(pose, v_left, v_right, dt, track)
    diff = diff_drive_exact(pose, *wheels_to_twist(v_left, v_right, track), dt)
    np.testing.assert_array_equal(skid, diff)
    np.testing.assert_array_equal(skid_steer(pose[0], 0.1, 0.3, 0.25, track),
                                  diff_drive_exact(pose[0], *wheels_to_twist(0.1, 0.3, track), 0.25))


def test_skid_steer_chi_turns_slower():
    pose = np.zeros(3)
    ideal = skid_steer(pose, 0.2, 0.4, 1.0, 0.3556)
    slipping = skid_steer(pose, 0.2, 0.4, 1.0, 0.3556, chi=1.5)
    assert 0 < slipping[2] < ideal[2]
    assert slipping[2] == pytest.approx(ideal[2] / 1.5, rel=1e-12)
    with pytest.raises(ValueError, match="chi"):
        skid_steer(pose, 0.2, 0.4, 1.0, 0.3556, chi=0.9)


def test_skid_steer_with_icr_offset_matches_rk4():
    rng = np.random.default_rng(7)
    n = 50
    pose = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)])
    v_left, v_right = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    dt, track, chi, x_icr = 1.0, 0.3556, 1.4, 0.05
    end = skid_steer(pose, v_left, v_right, dt, track, chi=chi, x_icr=x_icr)
    omega = (v_right - v_left) / (chi * track)
    reference = rk4_body(pose, 0.5 * (v_left + v_right), -x_icr * omega, omega, np.full(n, dt))
    assert pose_error(end, reference) < 1e-9


def test_icr_offset_point_follows_the_diff_drive_arc():
    # The body point (x_icr, 0) has no lateral velocity: it moves like a differential drive.
    pose = np.array([1.0, -0.5, 0.4])
    x_icr, track, dt = 0.08, 0.3556, 0.9
    end = skid_steer(pose, 0.1, 0.5, dt, track, chi=1.2, x_icr=x_icr)
    v = 0.3
    omega = 0.4 / (1.2 * track)
    point = pose + np.array([x_icr * math.cos(0.4), x_icr * math.sin(0.4), 0.0])
    point_end = diff_drive_exact(point, v, omega, dt)
    end_point = end[:2] + x_icr * np.array([math.cos(end[2]), math.sin(end[2])])
    np.testing.assert_allclose(end_point, point_end[:2], atol=1e-14)
    # A left turn with the ICR ahead swings the centre to the right of the diff-drive path.
    plain = skid_steer(pose, 0.1, 0.5, dt, track, chi=1.2)
    heading = np.array([math.cos(0.4), math.sin(0.4)])
    left = np.array([-heading[1], heading[0]])
    assert (end[:2] - plain[:2]) @ left < 0


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(-10, 10), st.floats(-3, 3),
       st.floats(-10, 10), st.floats(0, 2), st.floats(1.0, 3.0), st.floats(-0.5, 0.5))
def test_poses_stay_finite(x, y, theta, v_left, v_right, dt, chi, x_icr):
    for end in (skid_steer([x, y, theta], v_left, v_right, dt, 0.3556, chi=chi, x_icr=x_icr),
                diff_drive_exact([x, y, theta], v_left, v_right, dt),
                diff_drive_euler([x, y, theta], v_left, v_right, dt)):
        assert np.all(np.isfinite(end))
        assert -math.pi < end[2] <= math.pi
    # Distance travelled never exceeds |v| dt (the chord is shorter than the arc).
    end = diff_drive_exact([x, y, theta], v_left, v_right, dt)
    assert math.hypot(end[0] - x, end[1] - y) <= abs(v_left) * dt * (1 + 1e-12) + 1e-9


# ---------------------------------------------------------------- A4WD1
def test_a4wd1_preset():
    assert A4WD1.wheel_radius == 0.060325
    assert A4WD1.track_width == 0.3556
    assert (A4WD1.chassis_length, A4WD1.chassis_width) == (0.24765, 0.23495)
    assert A4WD1.model_track_width == pytest.approx(0.295275)
    with pytest.raises(Exception):  # frozen dataclass  # noqa: B017
        A4WD1.wheel_radius = 0.1
    v_left, v_right = A4WD1.wheel_speeds(10.0, 12.0)
    assert (v_left, v_right) == (pytest.approx(0.60325), pytest.approx(0.7239))
    v, omega = A4WD1.twist(10.0, 12.0)
    assert v == pytest.approx(0.060325 * 11.0)
    assert omega == pytest.approx(0.060325 * 2.0 / 0.3556)
    back = A4WD1.wheel_angular_speeds(v, omega)
    assert back == (pytest.approx(10.0), pytest.approx(12.0))
    with pytest.raises(ValueError, match="wheel_radius"):
        WheeledRobot("bad", 0.0, 0.3, 0.2, 0.2)


@settings(max_examples=500, deadline=None)
@given(st.floats(-1e6, 1e6) | st.sampled_from([math.pi, -math.pi, np.nextafter(math.pi, 4.0),
                                                np.nextafter(-math.pi, -4.0), 3 * math.pi, -3 * math.pi]))
def test_float_wrap_equals_the_array_wrap_bit_for_bit(theta):
    from rlnav_edu.kinematics import wrap_angle_float

    wrapped = wrap_angle_float(float(theta))
    assert wrapped == float(wrap_angle(theta))
    assert -math.pi < wrapped <= math.pi


def test_skid_steer_is_the_body_arc_of_its_twist_bit_for_bit():
    from rlnav_edu.kinematics import body_arc, skid_steer_twist

    rng = np.random.default_rng(3)
    for _ in range(50):
        pose = rng.uniform(-3, 3, 3)
        v_left, v_right = rng.uniform(-0.5, 0.5, 2).tolist()
        chi, x_icr, dt = 1.0 + rng.uniform(0, 1), rng.uniform(-0.1, 0.1), rng.uniform(0.01, 1)
        twist = skid_steer_twist(v_left, v_right, 0.3556, chi, x_icr)
        expected = skid_steer(pose, v_left, v_right, dt, 0.3556, chi=chi, x_icr=x_icr)
        assert np.array_equal(body_arc(pose, *twist, dt), expected)
    # the twist is S1's ICR model: v_x the mean wheel speed, ω = (v_r − v_l) / (χ L), v_y = −x_ICR ω
    assert skid_steer_twist(0.1, 0.3, 0.4, 2.0, 0.05) == pytest.approx((0.2, -0.0125, 0.25))


def test_body_arc_at_a_few_times_equals_its_numpy_form_bit_for_bit():
    """One pose at up to 32 times (the swept test's samples) loops over the scalar formulas;
    more times, or a batch of poses, take the numpy form. Both give the same bits."""
    from rlnav_edu.kinematics import body_arc

    rng = np.random.default_rng(11)
    for k in (0, 1, 6, 32):
        pose = rng.uniform(-3, 3, 3)
        v_x, v_y, omega = (rng.uniform(-1, 1, 3) * [1.0, 0.1, rng.choice([0.0, 1e-5, 2.0])]).tolist()
        times = np.sort(rng.uniform(0, 1, k))
        looped = body_arc(pose, v_x, v_y, omega, times)
        batched = body_arc(np.tile(pose, (k, 1)), v_x, v_y, omega, times)  # (k, 3) poses: numpy
        assert looped.shape == batched.shape == (k, 3)
        assert np.array_equal(looped, batched)
    # math.sin of an infinite angle raises; the loop leaves such times to numpy (nan, as before)
    with np.errstate(invalid="ignore"):
        odd = body_arc(np.zeros(3), 1.0, 0.0, 1.0, np.array([np.inf, 1.0]))
    assert np.isnan(odd[0]).all() and np.array_equal(odd[1], body_arc(np.zeros(3), 1.0, 0.0, 1.0, 1.0))

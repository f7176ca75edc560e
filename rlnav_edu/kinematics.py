"""Wheeled-robot motion: pure, vectorised functions on poses.

A pose is an array ``[..., 3] = (x, y, theta)``: position [m] in the world frame
(x right, y up) and heading [rad], counter-clockwise from the x axis, kept in
(−π, π]. Every function broadcasts: ``pose`` may hold many robots, and ``v``,
``omega`` and ``dt`` may be scalars or arrays that broadcast against
``pose[..., 0]``, so one call advances a whole batch (or one robot to many times).

Three motion models, all for a command held constant over ``dt``:

* :func:`diff_drive_exact` — the exact circular arc of a differential drive
  (seed S4 eqs. 1–6, with the paper's sign slip corrected);
* :func:`diff_drive_euler` — the Euler odometry of seed S2 eqs. 5–7, kept to show
  its error;
* :func:`skid_steer` — the instantaneous-centre-of-rotation (ICR) model of a
  four-wheel skid-steer rover (seed S1 eqs. 1–9, after Kozłowski & Pazderski 2004),
  with the S1 rover as the preset :data:`A4WD1`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "A4WD1",
    "WheeledRobot",
    "body_arc",
    "diff_drive_euler",
    "diff_drive_exact",
    "sinc",
    "skid_steer",
    "skid_steer_twist",
    "twist_to_wheels",
    "wheels_to_twist",
    "wrap_angle",
    "wrap_angle_float",
]

_SERIES_BELOW = 1e-3  # |u| below which sin(u)/u is evaluated by its Taylor series


def wrap_angle(theta):
    """Wrap angles to the interval (−π, π] [rad].

    .. math:: \\operatorname{wrap}(\\theta) = \\pi - \\big((\\pi - \\theta) \\bmod 2\\pi\\big)

    Angles already in (−π, π] are returned unchanged (bit for bit), so wrapping
    never costs precision; ``−π`` maps to ``π``.

    Parameters
    ----------
    theta : float or array_like
        Angles [rad], any shape.

    Returns
    -------
    numpy.ndarray or numpy.float64
        Same shape as ``theta``, values in (−π, π] [rad].
    """
    theta = np.asarray(theta, dtype=float)
    outside = (theta > math.pi) | (theta <= -math.pi)
    wrapped = math.pi - np.mod(math.pi - theta, 2.0 * math.pi)
    wrapped = np.where(wrapped <= -math.pi, wrapped + 2.0 * math.pi, wrapped)
    result = np.where(outside, wrapped, theta)
    return result[()] if result.ndim == 0 else result


def wrap_angle_float(theta: float) -> float:
    """:func:`wrap_angle` for one Python float [rad], with the ``math`` module.

    The same formula and the same result bit for bit, without numpy's per-call
    cost (environments wrap a heading on every step).
    """
    if -math.pi < theta <= math.pi:
        return theta
    wrapped = math.pi - (math.pi - theta) % (2.0 * math.pi)
    return wrapped + 2.0 * math.pi if wrapped <= -math.pi else wrapped


def sinc(u):
    """The unnormalised sinc function ``sin(u)/u`` (1 at u = 0), stable near 0.

    .. math:: \\operatorname{sinc}(u) = \\frac{\\sin u}{u}
              = 1 - \\frac{u^2}{6} + \\frac{u^4}{120} - \\dots

    For ``|u| < 1e-3`` the three-term series is used (its truncation error is
    below ``u^6/5040 < 2e-22``), so nothing is ever divided by a tiny number.

    Parameters
    ----------
    u : float or array_like
        Argument [rad], any shape.

    Returns
    -------
    numpy.ndarray or numpy.float64
        ``sin(u)/u``, same shape as ``u``.
    """
    u = np.asarray(u, dtype=float)
    small = np.abs(u) < _SERIES_BELOW
    safe = np.where(small, 1.0, u)
    u2 = u * u
    result = np.where(small, 1.0 - (u2 / 6.0) * (1.0 - u2 / 20.0), np.sin(safe) / safe)
    return result[()] if result.ndim == 0 else result


# ------------------------------------------------------------------- wheels
def wheels_to_twist(v_left, v_right, track_width):
    """Wheel linear speeds to the body twist of a differential drive.

    .. math:: v = \\frac{v_l + v_r}{2}, \\qquad \\omega = \\frac{v_r - v_l}{L}

    (seed S4 eq. 1; eq. 2 of S4 writes ``(v_l - v_r)/L``, i.e. a clockwise
    heading — here ω is counter-clockwise positive, as in S2 and ROS).

    Parameters
    ----------
    v_left, v_right : float or array_like
        Linear speeds of the left and right wheels [m/s] (broadcast together).
    track_width : float or array_like
        Distance L between the wheels [m], > 0.

    Returns
    -------
    v : numpy.ndarray or numpy.float64
        Forward speed [m/s].
    omega : numpy.ndarray or numpy.float64
        Yaw rate [rad/s], counter-clockwise positive.
    """
    if _all_scalars(v_left, v_right, track_width) and track_width > 0 and math.isfinite(track_width):
        v_left, v_right = float(v_left), float(v_right)
        return 0.5 * (v_left + v_right), (v_right - v_left) / float(track_width)
    v_left = np.asarray(v_left, dtype=float)
    v_right = np.asarray(v_right, dtype=float)
    track_width = _positive(track_width, "track_width")
    v = 0.5 * (v_left + v_right)
    omega = (v_right - v_left) / track_width
    return _unwrap0(v), _unwrap0(omega)


def twist_to_wheels(v, omega, track_width):
    """Body twist to wheel linear speeds: the inverse of :func:`wheels_to_twist`.

    .. math:: v_l = v - \\frac{\\omega L}{2}, \\qquad v_r = v + \\frac{\\omega L}{2}

    (the ``diff_drive_controller`` equations quoted in seed S1, section 10.7.1).

    Parameters
    ----------
    v : float or array_like
        Forward speed [m/s].
    omega : float or array_like
        Yaw rate [rad/s], counter-clockwise positive.
    track_width : float or array_like
        Distance L between the wheels [m], > 0.

    Returns
    -------
    v_left, v_right : numpy.ndarray or numpy.float64
        Wheel linear speeds [m/s].
    """
    if _all_scalars(v, omega, track_width) and track_width > 0 and math.isfinite(track_width):
        v, half = float(v), 0.5 * float(omega) * float(track_width)
        return v - half, v + half
    v = np.asarray(v, dtype=float)
    omega = np.asarray(omega, dtype=float)
    track_width = _positive(track_width, "track_width")
    half = 0.5 * omega * track_width
    return _unwrap0(v - half), _unwrap0(v + half)


# ------------------------------------------------------------------- motion
def _split_pose(pose):
    pose = np.asarray(pose, dtype=float)
    if pose.ndim == 0 or pose.shape[-1] != 3:
        raise ValueError(f"pose must have shape [..., 3] = (x [m], y [m], theta [rad]); got shape "
                         f"{pose.shape}")
    return pose[..., 0], pose[..., 1], pose[..., 2]


def body_arc(pose, v_x, v_y, omega, dt):
    """Exact motion under a constant body velocity ``(v_x, v_y)`` [m/s] and yaw rate ``omega`` [rad/s].

    The body velocity is constant in the body frame, so the world velocity turns
    at rate ω and integrates to

    .. math:: \\Delta\\mathbf{p} = \\int_0^{\\Delta t} R(\\theta + \\omega t)\\,dt
              \\begin{bmatrix} v_x \\\\ v_y \\end{bmatrix}
              = \\Delta t\\,\\operatorname{sinc}\\!\\left(\\tfrac{\\omega\\Delta t}{2}\\right)
              R\\!\\left(\\theta + \\tfrac{\\omega\\Delta t}{2}\\right)
              \\begin{bmatrix} v_x \\\\ v_y \\end{bmatrix}

    (R is the 2-D rotation matrix): a chord of the arc, at the mean heading. The common
    core of :func:`diff_drive_exact` (``v_y = 0``) and :func:`skid_steer`, without their
    argument checks: ``pose`` (3,) or (..., 3), the rest scalars or arrays broadcasting with
    it, ``dt`` [s]. Returns the new poses, θ wrapped to (−π, π].
    """
    if np.shape(pose) == (3,) and _all_scalars(v_x, v_y, omega):
        if _all_scalars(dt):
            return _arc_scalar(pose, float(v_x), float(v_y), float(omega), float(dt))
        if isinstance(dt, np.ndarray) and dt.ndim == 1 and dt.shape[0] <= _ROWS_UP_TO:
            # A few times along one command (the swept test's samples): a loop of the scalar
            # formulas beats numpy's per-call cost, with the same result bit for bit.
            x, y, theta = (float(value) for value in pose)
            v_x, v_y, omega = float(v_x), float(v_y), float(omega)
            try:
                rows = [_arc_tuple(x, y, theta, v_x, v_y, omega, tau) for tau in dt.tolist()]
            except ValueError:  # math.sin of an infinite angle: numpy's form below gives nan
                pass
            else:
                return np.array(rows, dtype=float).reshape(-1, 3)
    x, y, theta = _split_pose(pose)
    v_x = np.asarray(v_x, dtype=float)
    v_y = np.asarray(v_y, dtype=float)
    omega = np.asarray(omega, dtype=float)
    dt = np.asarray(dt, dtype=float)
    phi = omega * dt                                # heading change [rad]
    scale = dt * sinc(0.5 * phi)                    # chord length per unit speed [s]
    alpha = theta + 0.5 * phi                       # mean heading over the step [rad]
    cos_a, sin_a = np.cos(alpha), np.sin(alpha)
    x_new = x + scale * (v_x * cos_a - v_y * sin_a)
    y_new = y + scale * (v_x * sin_a + v_y * cos_a)
    theta_new = wrap_angle(theta + phi)
    x_new, y_new, theta_new = np.broadcast_arrays(x_new, y_new, theta_new)
    return np.stack([x_new, y_new, theta_new], axis=-1)


_ROWS_UP_TO = 32  # body_arc loops over at most this many times of one pose (numpy beyond)


def _arc_scalar(pose, v_x, v_y, omega, dt):
    """:func:`body_arc` for one pose and scalar commands, with the ``math`` module (≈ 10x faster
    than numpy on one pose; the same formulas, operation for operation)."""
    x, y, theta = (float(value) for value in pose)
    return np.array(_arc_tuple(x, y, theta, v_x, v_y, omega, dt))


def _arc_tuple(x, y, theta, v_x, v_y, omega, dt):
    """The new pose ``(x, y, θ)`` of :func:`_arc_scalar` from Python floats, as a tuple."""
    phi = omega * dt
    half = 0.5 * phi
    if abs(half) < _SERIES_BELOW:
        half2 = half * half
        scale = dt * (1.0 - (half2 / 6.0) * (1.0 - half2 / 20.0))
    else:
        scale = dt * (math.sin(half) / half)
    alpha = theta + half
    cos_a, sin_a = math.cos(alpha), math.sin(alpha)
    return (x + scale * (v_x * cos_a - v_y * sin_a), y + scale * (v_x * sin_a + v_y * cos_a),
            wrap_angle_float(theta + phi))


def _all_scalars(*values):
    return all(isinstance(value, (int, float, np.floating, np.integer)) for value in values)


def diff_drive_exact(pose, v, omega, dt):
    """Advance a differential-drive robot along its exact circular arc.

    With the command ``(v, ω)`` held for ``Δt`` the robot turns about a fixed
    centre at radius ``R = v/ω`` (seed S4 eqs. 1–6). With a counter-clockwise
    heading the arc is

    .. math::
        x' &= x + R\\,\\big(\\sin(\\theta + \\omega\\Delta t) - \\sin\\theta\\big)\\\\
        y' &= y - R\\,\\big(\\cos(\\theta + \\omega\\Delta t) - \\cos\\theta\\big)\\\\
        \\theta' &= \\theta + \\omega\\Delta t

    **Correction of the paper.** S4's eq. 5 prints the y line with ``+ R(cos(θ+ωΔt) − cos θ)``;
    that sign is only right for a clockwise heading, which is also what S4's
    eq. 2 ``ω = (v_l − v_r)/L`` assumes, while its eq. 6 substitutes
    ``R = L(v_r + v_l)/(2(v_r − v_l))`` (that is ``−v/ω`` of its own eq. 2). For the
    usual counter-clockwise heading with ``ω = (v_r − v_l)/L`` the y line needs
    the minus sign above (check: starting at θ = 0 and turning left, y must grow).

    **Computation.** ``R`` is never formed (it is infinite when ω = 0). By the
    sum-to-product identities the arc equals the chord

    .. math::
        x' = x + v\\Delta t\\,\\operatorname{sinc}\\!\\left(\\tfrac{\\omega\\Delta t}{2}\\right)
             \\cos\\!\\left(\\theta + \\tfrac{\\omega\\Delta t}{2}\\right),\\quad
        y' = y + v\\Delta t\\,\\operatorname{sinc}\\!\\left(\\tfrac{\\omega\\Delta t}{2}\\right)
             \\sin\\!\\left(\\theta + \\tfrac{\\omega\\Delta t}{2}\\right)

    with ``sinc(u) = sin(u)/u`` evaluated by its series near 0 (:func:`sinc`), so the
    result is smooth through ω = 0 (the straight line) and exact for v = 0 (turning
    on the spot).

    Parameters
    ----------
    pose : array_like, shape (..., 3)
        ``(x [m], y [m], theta [rad])``.
    v : float or array_like
        Forward speed [m/s], broadcast against ``pose[..., 0]``.
    omega : float or array_like
        Yaw rate [rad/s], counter-clockwise positive, broadcast likewise.
    dt : float or array_like
        Duration [s] the command is held (an array gives the pose at many times).

    Returns
    -------
    numpy.ndarray, shape (broadcast shape, 3)
        The new poses, θ wrapped to (−π, π].
    """
    return body_arc(pose, v, 0.0, omega, dt)


def diff_drive_euler(pose, v, omega, dt):
    """One explicit-Euler odometry step (seed S2 eqs. 5–7).

    .. math::
        x' = x + v\\cos\\theta\\,\\Delta t,\\quad
        y' = y + v\\sin\\theta\\,\\Delta t,\\quad
        \\theta' = \\theta + \\omega\\Delta t

    The position moves along the *old* heading for the whole step, so when
    turning it cuts the arc short on one side: the position error of one step
    is :math:`\\approx v\\,\\omega\\,\\Delta t^2 / 2` [m] (first order in Δt over
    a fixed time). Kept to teach that error; the worlds use
    :func:`diff_drive_exact`.

    Parameters
    ----------
    pose : array_like, shape (..., 3)
        ``(x [m], y [m], theta [rad])``.
    v : float or array_like
        Forward speed [m/s].
    omega : float or array_like
        Yaw rate [rad/s], counter-clockwise positive.
    dt : float or array_like
        Step [s].

    Returns
    -------
    numpy.ndarray, shape (broadcast shape, 3)
        The new poses, θ wrapped to (−π, π].
    """
    x, y, theta = _split_pose(pose)
    v = np.asarray(v, dtype=float)
    omega = np.asarray(omega, dtype=float)
    dt = np.asarray(dt, dtype=float)
    x_new = x + v * np.cos(theta) * dt
    y_new = y + v * np.sin(theta) * dt
    theta_new = wrap_angle(theta + omega * dt)
    x_new, y_new, theta_new = np.broadcast_arrays(x_new, y_new, theta_new)
    return np.stack([x_new, y_new, theta_new], axis=-1)


def skid_steer(pose, v_left, v_right, dt, track_width, chi=1.0, x_icr=0.0):
    """Advance a skid-steer robot with the ICR kinematic model (seed S1 eqs. 1–9).

    A skid-steer rover turns by sliding its wheels, so it turns more slowly than
    a differential drive with the same wheel speeds. Kozłowski & Pazderski (2004),
    used by S1, describe it by the instantaneous centre of rotation
    ``(x_ICR, y_ICR)`` in the body frame. With the left and right wheel linear
    speeds ``v_l, v_r`` [m/s] (``v = r ω_wheel``, S1 eqs. 2, 8):

    .. math::
        v_x = \\frac{v_l + v_r}{2}, \\qquad
        \\omega = \\frac{v_r - v_l}{\\chi L}, \\qquad
        v_y = -x_{ICR}\\,\\omega

    * ``χ ≥ 1`` is the ICR expansion factor (Mandow et al. 2007): the wheel-side
      ICRs lie ``χ L`` apart instead of ``L``, so the same wheel-speed difference
      gives a slower turn. S1's eq. 9 writes ``ω = r(ω_R − ω_L)/c`` where ``c`` is
      *half* the track (the missing factor 2 noted in SEEDS.md); χ = 1 with the full
      track L is the ideal differential drive.
    * ``x_icr`` [m] is the longitudinal ICR coordinate, positive ahead of the
      body centre. S1 eq. 4 gives ``v_y / x_ICR = −ω``: while turning, the centre
      slides sideways at ``v_y = −x_icr ω``. Equivalently, the body point
      ``(x_icr, 0)`` has no lateral velocity: *that* point follows the
      differential-drive arc, and the centre (the pose) swings around it. With
      ``x_icr > 0`` a left turn pushes the centre (the rear) to the right.
    * The world velocity is S1 eq. 1, ``[Ẋ, Ẏ] = R(θ) [v_x, v_y]``, ``θ̇ = ω``,
      integrated exactly over ``Δt`` (a constant body twist moves the body along
      a circle about the ICR):

    .. math::
        \\begin{bmatrix} x' \\\\ y' \\end{bmatrix} =
        \\begin{bmatrix} x \\\\ y \\end{bmatrix} +
        \\Delta t\\,\\operatorname{sinc}\\!\\left(\\tfrac{\\omega\\Delta t}{2}\\right)
        R\\!\\left(\\theta + \\tfrac{\\omega\\Delta t}{2}\\right)
        \\begin{bmatrix} v_x \\\\ v_y \\end{bmatrix},\\qquad
        \\theta' = \\theta + \\omega\\Delta t

    With ``chi=1`` and ``x_icr=0`` this is bit-for-bit
    ``diff_drive_exact(pose, *wheels_to_twist(v_left, v_right, track_width), dt)``.

    Parameters
    ----------
    pose : array_like, shape (..., 3)
        ``(x [m], y [m], theta [rad])``.
    v_left, v_right : float or array_like
        Wheel linear speeds [m/s] (for angular speeds see :meth:`WheeledRobot.wheel_speeds`).
    dt : float or array_like
        Duration [s] the wheel speeds are held.
    track_width : float
        Distance L between the left and right wheels [m], > 0.
    chi : float, default 1.0
        ICR expansion factor [-], ≥ 1.
    x_icr : float, default 0.0
        Longitudinal ICR offset [m], positive ahead of the body centre.

    Returns
    -------
    numpy.ndarray, shape (broadcast shape, 3)
        The new poses, θ wrapped to (−π, π].
    """
    if _all_scalars(v_left, v_right, chi, x_icr, dt, track_width):
        # Plain floats, so one pose takes the same (scalar) path as diff_drive_exact.
        if not chi >= 1.0:
            raise ValueError(f"skid_steer: chi (ICR expansion factor) must be >= 1, got {chi}")
        if not (math.isfinite(track_width) and track_width > 0):
            raise ValueError(f"track_width must be a positive length in m, got {track_width!r}")
        return body_arc(pose, *skid_steer_twist(v_left, v_right, track_width, chi, x_icr), float(dt))
    chi_array = np.asarray(chi, dtype=float)
    if not np.all(chi_array >= 1.0):
        raise ValueError(f"skid_steer: chi (ICR expansion factor) must be >= 1, got {chi}")
    track_width = _positive(track_width, "track_width")
    v_left = np.asarray(v_left, dtype=float)
    v_right = np.asarray(v_right, dtype=float)
    v = 0.5 * (v_left + v_right)
    omega = (v_right - v_left) / (chi_array * track_width)
    v_y = -np.asarray(x_icr, dtype=float) * omega
    return body_arc(pose, v, v_y, omega, dt)


def skid_steer_twist(v_left: float, v_right: float, track_width: float, chi: float = 1.0,
                     x_icr: float = 0.0) -> tuple[float, float, float]:
    r"""The body twist ``(v_x [m/s], v_y [m/s], ω [rad/s])`` of :func:`skid_steer` for scalar wheel speeds.

    .. math:: v_x = \frac{v_l + v_r}{2}, \qquad \omega = \frac{v_r - v_l}{\chi L}, \qquad
              v_y = -x_{ICR}\,\omega

    (S1 eqs. 1-9, the ICR model). ``body_arc(pose, *skid_steer_twist(...), dt)`` is
    ``skid_steer(pose, v_left, v_right, dt, ...)`` bit for bit: a world that drives the same
    commands over and over works the twist out once and calls :func:`body_arc`. Arguments are
    not checked (:func:`skid_steer` checks them).
    """
    v_left, v_right = float(v_left), float(v_right)
    omega = (v_right - v_left) / (float(chi) * float(track_width))
    return 0.5 * (v_left + v_right), -float(x_icr) * omega, omega


# ------------------------------------------------------------------- robots
@dataclass(frozen=True)
class WheeledRobot:
    """Geometry of a wheeled robot (all lengths [m]).

    Parameters
    ----------
    name : str
        A label.
    wheel_radius : float
        Wheel radius r [m].
    track_width : float
        Wheel separation L used by the drive controller [m].
    chassis_length, chassis_width : float
        Chassis box, along and across the heading [m].
    wheel_width : float
        Tyre width [m] (0 if unknown).
    """

    name: str
    wheel_radius: float
    track_width: float
    chassis_length: float
    chassis_width: float
    wheel_width: float = 0.0

    def __post_init__(self) -> None:
        for label in ("wheel_radius", "track_width", "chassis_length", "chassis_width"):
            value = getattr(self, label)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"WheeledRobot {self.name!r}: {label} must be a positive length in m, "
                                 f"got {value!r}")

    @property
    def footprint_radius(self) -> float:
        """Radius of the disk circumscribing the chassis box [m]: ``hypot(length, width)/2``."""
        return 0.5 * math.hypot(self.chassis_length, self.chassis_width)

    @property
    def model_track_width(self) -> float:
        """Distance between the wheel centre planes in the robot's model [m].

        For the S1 URDF this is ``chassis_width + wheel_width`` ≈ 0.2953 m, while its
        drive controller uses ``track_width`` = 0.3556 m (a slip noted in SEEDS.md).
        """
        return self.chassis_width + self.wheel_width

    def wheel_speeds(self, w_left, w_right):
        """Wheel angular speeds [rad/s] to wheel linear speeds [m/s]: ``v = r ω`` (S1 eq. 2).

        Returns
        -------
        v_left, v_right : numpy.ndarray or numpy.float64
            Wheel linear speeds [m/s].
        """
        r = self.wheel_radius
        return _unwrap0(r * np.asarray(w_left, dtype=float)), _unwrap0(r * np.asarray(w_right, dtype=float))

    def twist(self, w_left, w_right):
        """Wheel angular speeds [rad/s] to the body twist ``(v [m/s], ω [rad/s])``.

        .. math:: v = r\\,\\frac{\\omega_L + \\omega_R}{2}, \\qquad
                  \\omega = r\\,\\frac{\\omega_R - \\omega_L}{L}

        (S1 eq. 9 with its half-track ``c`` replaced by the full track ``L = 2c``).
        """
        return wheels_to_twist(*self.wheel_speeds(w_left, w_right), self.track_width)

    def wheel_angular_speeds(self, v, omega):
        """Body twist ``(v [m/s], ω [rad/s])`` to wheel angular speeds ``(ω_L, ω_R)`` [rad/s]."""
        v_left, v_right = twist_to_wheels(v, omega, self.track_width)
        return v_left / self.wheel_radius, v_right / self.wheel_radius


A4WD1 = WheeledRobot(name="A4WD1", wheel_radius=0.060325, track_width=0.3556,
                     chassis_length=0.24765, chassis_width=0.23495, wheel_width=0.060325)
"""The S1 greenhouse rover (Lynxmotion A4WD1): the values of S1 section 10 (URDF and
``diff_drive_controller``): wheel radius 0.060325 m, wheel separation 0.3556 m,
chassis 0.24765 x 0.23495 m, tyre width 0.060325 m."""


# ------------------------------------------------------------------ helpers
def _positive(value, label):
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array) & (array > 0)):
        raise ValueError(f"{label} must be a positive length in m, got {value!r}")
    return array


def _unwrap0(array):
    return array[()] if np.ndim(array) == 0 else array

"""Thrust-vector gimbal and roll reaction wheel, paper eqs. 21-24 (the "Fifth Model", §4.5).

Gimbal (eqs. 21-23, with the saturation-consistent moment instead of eq. 24 for u_x, u_y):

* The moment command ``u = [u_x, u_y, u_z]`` (N m, body axes) of tick ``k`` is held (ZOH) over
  ``[t_k, t_k+1)``. The gimbal applies ``u(round(t - delay, sample))`` (eq. 21, round half up). With the
  defaults (delay 0.07 s, sample 0.02 s = tick) ``t - 0.07`` for ``t`` in ``[t_k, t_k + 0.02)`` lies in
  ``[t_k - 0.07, t_k - 0.05)`` which rounds to ``t_k - 0.06``: during tick ``k`` the gimbal applies the
  fixed command of tick ``k - 3``. A step commanded at ``t_c`` therefore appears at ``t_c + 0.06``; as the
  command itself is a ZOH (its mean instant is ``t_c + 0.01``) the mean delay is the paper's 0.07 s.
  :class:`ActuatorTiming` does this with integer tick indices; switch instants that fall inside a tick
  (other delays) are returned as breakpoints so the physics sub-steps end on them.
* Desired lateral force ``f = [-u_y, u_x] / max(l, MIN_LEVER_ARM_M)`` with ``l = cg - pivot`` the signed
  distance from the gimbal pivot (centre of thrust, COT) to the *current* centre of mass along +z body (the
  floor only avoids a division by zero), saturated at ``|f| <= T sin(limit)`` (eq. 22), thrust
  ``[f_x, f_y, sqrt(T^2 - |f|^2)]`` in body axes (eq. 23), ``T`` the total thrust of both motors (they
  share the gimbal mount).
* Moment = ``r_cot x F`` about the CG with the *signed* ``r_cot = [0, 0, -l]`` (CG to pivot):
  ``[l f_y, -l f_x, 0]``; unsaturated this is exactly ``[u_x, u_y, 0]`` (eq. 24), saturated it is the
  moment the deflected thrust really produces (eq. 24 as written keeps ``u`` even when the force is
  clipped — deviation noted in docs/physics.md). With ``T = 0`` there is no force and no moment. A pivot
  at or above the CG cannot steer (``l <= 0``: the moment vanishes or reverses); the plant rejects such a
  configuration at construction.

Reaction wheel: ``u_z(t - wheel_delay)`` (continuous delay of the ZOH command), clipped to
``+-max_torque``; a torque that would drive the wheel speed (relative to the body) beyond ``max_speed`` is
not applied. ``u_z`` is the torque *on the body*; the wheel receives ``-u_z``.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["gimbal_force", "gimbal_angles", "wheel_torque", "ActuatorTiming", "MIN_LEVER_ARM_M"]

#: floor of the COT-to-COM lever arm in the division of eq. 21 only (the moment uses the signed arm).
MIN_LEVER_ARM_M = 1e-3

#: tolerance, in units of a period, under which a time counts as on a grid instant.
GRID_EPS = 1e-9


@njit(cache=True)
def gimbal_force(u_x: float, u_y: float, thrust_n: float, cot_to_com_m: float, limit_rad: float):
    """Thrust force and its moment about the CG for a commanded moment, eqs. 21-23 (+ corrected 24).

    Parameters
    ----------
    u_x, u_y : float
        Commanded moment about body x and y (already delayed per eq. 21), N m.
    thrust_n : float
        Total thrust magnitude, N (>= 0).
    cot_to_com_m : float
        Signed distance from the gimbal pivot (COT) to the current centre of mass along +z body,
        ``cg - pivot``, m (positive for a pivot aft of the CG).
    limit_rad : float
        Maximum deflection of the thrust vector from the centre line, rad.

    Returns
    -------
    f_x, f_y, f_z : float
        Thrust force, N, body axes.
    m_x, m_y, m_z : float
        Moment of that force about the CG, N m, body axes.
    """
    if thrust_n <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    lever_div = max(cot_to_com_m, MIN_LEVER_ARM_M)  # only to avoid dividing by zero
    fx = -u_y / lever_div
    fy = u_x / lever_div
    fmag = math.sqrt(fx * fx + fy * fy)
    fmax = thrust_n * math.sin(limit_rad)
    if fmag > fmax:
        s = fmax / fmag
        fx *= s
        fy *= s
        fmag = fmax
    fz = math.sqrt(max(thrust_n * thrust_n - fmag * fmag, 0.0))
    # r_cot x F with the signed r_cot = (0, 0, -l) from the CG to the pivot
    lever = cot_to_com_m
    return fx, fy, fz, lever * fy, -lever * fx, 0.0


@njit(cache=True)
def gimbal_angles(f_x: float, f_y: float, f_z: float):
    """Deflection of the thrust vector as rotations of the body z axis, rad.

    Returns ``(theta_x, theta_y)``: the thrust direction is ``R_x(theta_x) R_y(theta_y)``-like applied to
    ``z``; precisely ``theta_x = atan2(-f_y, f_z)`` (rotation about body x) and ``theta_y = atan2(f_x, f_z)``
    (rotation about body y). Both 0 when there is no thrust.
    """
    if f_z <= 0.0:
        return 0.0, 0.0
    return math.atan2(-f_y, f_z), math.atan2(f_x, f_z)


@njit(cache=True)
def wheel_torque(u_z: float, wheel_speed_rad_s: float, max_torque_nm: float, max_speed_rad_s: float) -> float:
    """Reaction-wheel torque on the body, N m, body z.

    Parameters
    ----------
    u_z : float
        Delayed roll-moment command, N m (torque wanted on the body).
    wheel_speed_rad_s : float
        Wheel speed relative to the body, rad/s (the wheel accelerates at about ``-u_z / J``).
    max_torque_nm, max_speed_rad_s : float
        Limits of the wheel motor.
    """
    u = min(max_torque_nm, max(-max_torque_nm, u_z))
    if wheel_speed_rad_s >= max_speed_rad_s and u < 0.0:
        return 0.0
    if wheel_speed_rad_s <= -max_speed_rad_s and u > 0.0:
        return 0.0
    return u


class ActuatorTiming:
    """Which tick's command each actuator applies at a time, and where that switches (integer ticks).

    Commands are indexed by tick: command ``k`` is the one given at ``t_k = k * tick_s`` and held over
    ``[t_k, t_k+1)``. Indices before 0 mean "no command yet" (zero moment).

    Parameters
    ----------
    tick_s : float
        Lockstep tick, s.
    gimbal_delay_s, gimbal_sample_s : float
        Eq. 21's 0.07 and 0.02, s (``sample`` a whole multiple of the tick).
    wheel_delay_s : float
        Continuous delay of u_z, s.
    """

    def __init__(self, tick_s: float, gimbal_delay_s: float, gimbal_sample_s: float, wheel_delay_s: float):
        self.tick_s = float(tick_s)
        self.sample_ticks = round(gimbal_sample_s / tick_s)
        if abs(self.sample_ticks * tick_s - gimbal_sample_s) > 1e-9 * gimbal_sample_s or self.sample_ticks < 1:
            raise ValueError("gimbal sample_s must be a whole multiple of tick_s")
        # eq. 21 in tick units: j = round((tau - D) / M) (half up), command index j * M, tau = t / tick.
        self._gd = gimbal_delay_s / tick_s
        self._wd = wheel_delay_s / tick_s

    def gimbal_source(self, t_s: float) -> int:
        """Tick index of the command the gimbal applies at ``t_s`` (eq. 21; -1 or less: none yet)."""
        tau = t_s / self.tick_s
        m = self.sample_ticks
        j = math.floor((tau - self._gd) / m + 0.5 + GRID_EPS)
        return min(j * m, math.floor(tau + GRID_EPS))  # never a command from the future

    def wheel_source(self, t_s: float) -> int:
        """Tick index of the command the wheel applies at ``t_s`` (delay ``wheel_delay_s``)."""
        tau = t_s / self.tick_s
        return min(math.floor(tau - self._wd + GRID_EPS), math.floor(tau + GRID_EPS))

    def switch_times(self, k: int) -> list[float]:
        """Instants strictly inside tick ``k``, ``(t_k, t_k+1)``, where either actuator's source changes, s."""
        out = []
        m = self.sample_ticks
        # gimbal switches where (tau - D)/m + 1/2 is an integer: tau = (n - 1/2) m + D
        n = math.floor((k - self._gd) / m + 0.5 + GRID_EPS) + 1
        while True:
            tau = (n - 0.5) * m + self._gd
            if tau >= k + 1 - GRID_EPS:
                break
            if tau > k + GRID_EPS:
                out.append(tau * self.tick_s)
            n += 1
        # wheel switches at tau = n + D_w
        frac = self._wd - math.floor(self._wd + GRID_EPS)
        if frac > GRID_EPS and frac < 1.0 - GRID_EPS:
            out.append((k + frac) * self.tick_s)
        return out

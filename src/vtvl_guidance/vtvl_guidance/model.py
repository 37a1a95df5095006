"""The vehicle as guidance sees it: a point mass with the real thrust curve, mass flow and aerodynamics.

Built from the vehicle configuration and its motors with the shared vehicle model (:mod:`vtvl_common.vehicle`:
``.eng`` curves, mass properties, the plant's own aerodynamics), never from the paper's constants. Guidance works
on the centre of mass in the n frame (ENU at the pad, DESIGN.md §4); the ground contact is the feet
(``legs.*``): standing upright, the CG is ``cg_from_tail + legs.tip_below_tail_m`` above the ground.

The landing motor may deliver more or less than its curve (motors differ by several %); every thrust figure
here takes a ``scale`` (the delivered impulse over the nominal one) that the thrust estimator provides once the
motor burns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from vtvl_common.atmosphere import isa
from vtvl_common.earth import G0_M_S2
from vtvl_common.vehicle.aero import aero_forces_moments, aero_params
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_common.vehicle.massprops import mass_properties, massprops_params
from vtvl_common.vehicle.motor import EngMotor, impulse_at, load_motors, thrust_at

__all__ = ["GuidanceModel", "G", "TurnAuthority"]

G = G0_M_S2
_UP = np.array([0.0, 0.0, 1.0])


@njit(cache=True)
def turn_authority_at(tau_s, scale, time_s, thrust_n, cum_impulse_ns, ascent_impulse_ns, mp, gimbal_sin, pivot_m):
    """The gimbal's angular-acceleration bound on the body axis (rad/s²) ``tau_s`` after landing ignition: the
    landing thrust (its curve times ``scale``) at the gimbal limit, across the arm from the pivot to the CG, over the
    transverse inertia; 0 while the motor does not burn. Scalar and compiled: the swing prediction bounds every tick
    with it (:meth:`GuidanceModel.turn_authority`)."""
    thrust = scale * thrust_at(tau_s, time_s, thrust_n)
    if thrust <= 0.0:
        return 0.0
    imp = impulse_at(max(tau_s, 0.0), time_s, thrust_n, cum_impulse_ns)
    _m, cg, it, _ia = mass_properties(ascent_impulse_ns, imp, mp)
    return thrust * gimbal_sin * max(cg - pivot_m, 0.0) / it


@dataclass(frozen=True)
class TurnAuthority:
    """``factor`` times the model's turn authority at ``t - t_ignition_s`` for an impulse ``scale``
    (:meth:`GuidanceModel.turn_authority_law`), or a ``constant`` (``model`` None): the angular-acceleration bound
    the swing prediction's attitude loop works under, in a form its compiled loop evaluates."""

    factor: float = 1.0
    t_ignition_s: float = 0.0
    scale: float = 1.0
    model: GuidanceModel | None = None
    constant: float = 0.0

    def __call__(self, t_s: float) -> float:
        if self.model is None:
            return self.constant
        return self.factor * self.model.turn_authority(t_s - self.t_ignition_s, self.scale)

    def kernel_args(self) -> tuple:
        """``(mode, factor, t_ig, scale, time_s, thrust_n, cum_impulse_ns, ascent_impulse_ns, mp, gimbal_sin,
        pivot_m, constant)`` for the compiled prediction (mode 0: the constant, 1: the motor's law)."""
        m = self.model
        if m is None or m.landing is None:
            z = np.zeros(2)
            return (0, 0.0, 0.0, 1.0, z, z, z, 0.0, m._mp if m is not None else z, 0.0, 0.0, self.constant)
        return (
            1,
            float(self.factor),
            float(self.t_ignition_s),
            float(self.scale),
            m.landing.time_s,
            m.landing.thrust_n,
            m.landing.cum_impulse_ns,
            m.ascent_impulse_ns,
            m._mp,
            m._gimbal_sin,
            m._pivot_from_tail_m,
            0.0,
        )


@njit(cache=True)
def _still_air_wrench_n(vx, vy, vz, zx, zy, zz, wx, wy, wz, h_msl_m, p_sl_pa, t_sl_k, cg_from_tail_m, params):
    """The plant's aerodynamic force (N) and moment about the CG (N m), n frame, ``(6,)``, on a body whose z axis is
    ``(zx, zy, zz)``, turning at ``w`` (n frame), moving at ``v`` through still air (see
    :meth:`GuidanceModel.aero_force_n`); scalar, compiled: guidance calls it thousands of times per replan."""
    out = np.zeros(6)
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    if speed < 1e-6:
        return out
    nz = math.sqrt(zx * zx + zy * zy + zz * zz)
    zx, zy, zz = zx / nz, zy / nz, zz / nz
    # body x: the component of the velocity across the axis (any perpendicular when aligned)
    d = vx * zx + vy * zy + vz * zz
    cx, cy, cz = vx - d * zx, vy - d * zy, vz - d * zz
    n = math.sqrt(cx * cx + cy * cy + cz * cz)
    if n < 1e-9:
        cx, cy, cz = 0.0, zz, -zy  # z x e_x
        if math.sqrt(cx * cx + cy * cy + cz * cz) < 1e-6:
            cx, cy, cz = -zz, 0.0, zx  # z x e_y
        n = math.sqrt(cx * cx + cy * cy + cz * cz)
    xx, xy, xz = cx / n, cy / n, cz / n
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx  # z x x
    v_b = np.empty(3)
    v_b[0] = xx * vx + xy * vy + xz * vz
    v_b[1] = yx * vx + yy * vy + yz * vz
    v_b[2] = d
    w_b = np.empty(3)
    w_b[0] = xx * wx + xy * wy + xz * wz
    w_b[1] = yx * wx + yy * wy + yz * wz
    w_b[2] = zx * wx + zy * wy + zz * wz
    _t, _p, rho, a_snd, mu = isa(h_msl_m, p_sl_pa, t_sl_k)
    f_b, m_b = aero_forces_moments(v_b, w_b, rho, a_snd, mu, cg_from_tail_m, params)
    for j in range(2):
        b = f_b if j == 0 else m_b
        out[3 * j + 0] = xx * b[0] + yx * b[1] + zx * b[2]
        out[3 * j + 1] = xy * b[0] + yy * b[1] + zy * b[2]
        out[3 * j + 2] = xz * b[0] + yz * b[1] + zz * b[2]
    return out


@dataclass
class GuidanceModel:
    """Point-mass model of the vehicle for guidance (see the module docstring)."""

    vehicle: VehicleConfig
    ascent: EngMotor
    landing: EngMotor | None

    def __post_init__(self) -> None:
        v = self.vehicle
        self._mp = massprops_params(
            v.airframe,
            self.ascent,
            v.ascent_motor.aft_end_from_tail_m,
            self.landing,
            v.landing_motor.aft_end_from_tail_m,
        )
        self._aero = np.ascontiguousarray(aero_params(v.airframe), dtype=np.float64)
        self.t_ascent_ignition_s = float(v.integration.pad_hold_s)
        self.ignition_delay_s = float(v.landing_motor.ignition_delay_s)
        self.tick_s = float(v.integration.tick_s)
        self.aero_on = bool(v.aero_enabled)
        self.feet_below_tail_m = float(v.legs.tip_below_tail_m) if v.legs.count > 0 else 0.0
        self.feet_radius_m = float(v.legs.tip_radius_m) if v.legs.count > 0 else 0.5 * v.airframe.body_diameter_m
        self.ascent_impulse_ns = float(self.ascent.total_impulse_ns)
        self.landing_burn_s = float(self.landing.burn_time_s) if self.landing is not None else 0.0
        self._gimbal_sin = math.sin(float(v.gimbal.limit_rad))
        self._pivot_from_tail_m = float(v.gimbal.pivot_from_tail_m)

    @classmethod
    def from_config(cls, vehicle: VehicleConfig, config_dir: str | Path) -> GuidanceModel:
        """Load the motors (paths relative to ``config_dir``)."""
        ascent, landing = load_motors(vehicle, config_dir)
        return cls(vehicle, ascent, landing)

    # -- mass and thrust ---------------------------------------------------------------------------------
    def mass_cg(self, landing_impulse_ns: float = 0.0, ascent_burnt: bool = True) -> tuple[float, float]:
        """``(mass kg, CG m from the tail)`` with the ascent motor spent (or full) and ``landing_impulse_ns``
        of the landing motor delivered."""
        imp_a = self.ascent_impulse_ns if ascent_burnt else 0.0
        m, cg, _it, _ia = mass_properties(imp_a, float(landing_impulse_ns), self._mp)
        return float(m), float(cg)

    def ascent_mass_cg(self, tau_s: float) -> tuple[float, float]:
        """``(mass kg, CG m from the tail)`` ``tau_s`` after the ascent ignition, the landing motor full: the
        propellant burns in proportion to the nominal curve's impulse (as :meth:`landing_mass`)."""
        imp = float(self.ascent.impulse(max(float(tau_s), 0.0)))
        m, cg, _it, _ia = mass_properties(imp, 0.0, self._mp)
        return float(m), float(cg)

    @property
    def ascent_drag_coefficient(self) -> float:
        """``c`` of the nose-first ascent's drag ``c v²`` (N s²/m²): the plant's aerodynamics at 15 m/s straight up,
        10 m above the pad, the motors full (0 with the aerodynamics off)."""
        if not hasattr(self, "_c_drag_ascent"):
            cg = self.ascent_mass_cg(0.0)[1]
            fz = float(self.aero_force_n(np.array([0.0, 0.0, 15.0]), _UP, 10.0, cg)[2])
            self._c_drag_ascent = max(-fz / 15.0**2, 0.0)
        return self._c_drag_ascent

    def transverse_inertia(self, landing_impulse_ns: float = 0.0) -> float:
        """``I_t`` about the CG (kg m²), the ascent motor spent and ``landing_impulse_ns`` delivered."""
        return float(mass_properties(self.ascent_impulse_ns, float(landing_impulse_ns), self._mp)[2])

    def turn_authority(self, tau_s: float, scale: float = 1.0) -> float:
        """The largest angular acceleration (rad/s²) the gimbal gives the body axis ``tau_s`` after landing ignition:
        the thrust at the gimbal limit, across the arm from the pivot to the CG, over the transverse inertia (0 while
        the motor does not burn: the axis then turns freely)."""
        if self.landing is None:
            return 0.0
        return float(
            turn_authority_at(
                float(tau_s),
                float(scale),
                self.landing.time_s,
                self.landing.thrust_n,
                self.landing.cum_impulse_ns,
                self.ascent_impulse_ns,
                self._mp,
                self._gimbal_sin,
                self._pivot_from_tail_m,
            )
        )

    def turn_authority_law(self, t_ignition_s: float, scale: float = 1.0, factor: float = 1.0) -> TurnAuthority:
        """:meth:`turn_authority` over absolute time for a motor lit at ``t_ignition_s``, times ``factor``."""
        return TurnAuthority(float(factor), float(t_ignition_s), float(scale), self)

    def landing_thrust(self, tau_s: float | np.ndarray, scale: float = 1.0) -> np.ndarray:
        """Landing-motor thrust ``tau_s`` after its ignition, N (0 before ignition and after burnout)."""
        tau = np.asarray(tau_s, dtype=float)
        if self.landing is None:
            return np.zeros_like(tau)
        return scale * np.asarray(self.landing.thrust(tau), dtype=float)

    def landing_impulse(self, tau_s: float | np.ndarray, scale: float = 1.0) -> np.ndarray:
        """Landing-motor impulse delivered ``tau_s`` after ignition, N s."""
        tau = np.asarray(tau_s, dtype=float)
        if self.landing is None:
            return np.zeros_like(tau)
        return scale * np.asarray(self.landing.impulse(tau), dtype=float)  # the exact integral of the curve

    def landing_mass(self, tau_s: float | np.ndarray, scale: float = 1.0) -> np.ndarray:
        """Vehicle mass ``tau_s`` after landing ignition (ascent spent), kg: the propellant burns in proportion to
        the delivered impulse (a strong motor does not carry more propellant: ``scale`` raises the exhaust
        velocity, as :meth:`vtvl_common.vehicle.motor.EngMotor.scaled`)."""
        tau = np.atleast_1d(np.asarray(tau_s, dtype=float))
        imp = self.landing_impulse(tau, 1.0)
        out = np.array([self.mass_cg(float(i))[0] for i in imp])
        return out if np.ndim(tau_s) else out[0]

    # -- geometry ----------------------------------------------------------------------------------------
    def standing_cg_height(self, cg_from_tail_m: float) -> float:
        """Height of the CG above the ground when standing upright on unloaded feet, m."""
        return cg_from_tail_m + self.feet_below_tail_m

    def feet_height(self, z_cg_m: float, tilt_rad: float, cg_from_tail_m: float) -> float:
        """Height of the feet's centre above the ground (the foot circle's centre; ignores its radius), m."""
        return z_cg_m - self.standing_cg_height(cg_from_tail_m) * math.cos(tilt_rad)

    # -- aerodynamics ------------------------------------------------------------------------------------
    def aero_force_n(self, v_n: np.ndarray, axis_n: np.ndarray, altitude_m: float, cg_from_tail_m: float) -> np.ndarray:
        """Aerodynamic force (N, n frame) on a vehicle whose body z axis points along ``axis_n`` moving at ``v_n``
        in still air (no rotation). The airframe is axisymmetric, so the roll about the axis does not matter: the
        body frame is built with x in the plane of the axis and the airflow."""
        if not self.aero_on:
            return np.zeros(3)
        return self.aero_wrench_n(v_n, axis_n, (0.0, 0.0, 0.0), altitude_m, cg_from_tail_m)[:3]

    def aero_wrench_n(self, v_n, axis_n, omega_n, altitude_m: float, cg_from_tail_m: float) -> np.ndarray:
        """``(6,)``: the aerodynamic force (N) and moment about the CG (N m), n frame, of the body with z along
        ``axis_n`` turning at ``omega_n`` (n frame) and moving at ``v_n`` through still air."""
        if not self.aero_on:
            return np.zeros(6)
        v, z, w = v_n, axis_n, omega_n
        at = self.vehicle.atmosphere
        return _still_air_wrench_n(
            float(v[0]),
            float(v[1]),
            float(v[2]),
            float(z[0]),
            float(z[1]),
            float(z[2]),
            float(w[0]),
            float(w[1]),
            float(w[2]),
            at.pad_altitude_m + float(altitude_m),
            at.sea_level_pressure_pa,
            at.sea_level_temperature_k,
            float(cg_from_tail_m),
            self._aero,
        )

    def aero_tilt_model(self, v_n: np.ndarray, altitude_m: float, cg_from_tail_m: float, tilt_rad: float = 0.25):
        """``(f0 (3,), kappa N, lam N)``: the aerodynamic force of a vehicle descending at ``v_n`` with its thrust
        axis tilted by θ from vertical, ``f0 + kappa (1 - cos θ) e_z - lam sin θ e_tilt`` (secant fit at
        ``tilt_rad`` of the plant's aerodynamics, for the vertical component of the velocity; the small horizontal
        airspeed only shifts ``f0``)."""
        v = np.asarray(v_n, dtype=float)
        f0 = self.aero_force_n(v, _UP, altitude_m, cg_from_tail_m)
        vz = np.array([0.0, 0.0, float(v[2])])
        fz0 = self.aero_force_n(vz, _UP, altitude_m, cg_from_tail_m)
        axis = np.array([math.sin(tilt_rad), 0.0, math.cos(tilt_rad)])
        ft = self.aero_force_n(vz, axis, altitude_m, cg_from_tail_m)
        kappa = float(ft[2] - fz0[2]) / (1.0 - math.cos(tilt_rad))
        lam = -float(ft[0]) / math.sin(tilt_rad)
        return f0, kappa, lam

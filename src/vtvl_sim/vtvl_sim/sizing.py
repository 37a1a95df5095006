"""1-D vertical sizing of a solid-motor VTVL vehicle, and rigid-body mass properties from simple parts.

Used by ``docs/vehicle.md`` to choose the reference vehicle (``config/vehicle.yaml``) and by the tests to
check that the documented margins hold. ROS-free; nothing here is on the sim's hot path.

Vertical model (paper eq. 49 with an optional drag term)::

    dh/dt = v,   dv/dt = k * F(t_m) / m(t_m) - g + F_aero(v, h) / m

``h`` is height above the pad (m), ``v`` vertical velocity (m/s, up positive), ``F`` the motor thrust
(linear interpolation of the ``.eng`` curve), ``m`` the vehicle mass with the motor's propellant burning in
proportion to delivered impulse (as :mod:`vtvl_common.vehicle.massprops`), and ``k = cos(tilt)`` the fraction of thrust
that points up (1: vertical). ``F_aero`` is the vertical aerodynamic force (up positive), one of:

* ``None`` / ``0.0``: vacuum;
* :class:`AeroDrag`: the plant's own aerodynamics, :func:`vtvl_common.vehicle.aero.aero_forces_moments` called with a
  purely axial airspeed ``(0, 0, v)`` (the vehicle stays nose-up: ``alpha = 0`` going up, ``alpha = 180 deg``
  tail-first coming down) and the ISA state (:func:`vtvl_common.atmosphere.isa`) at the current altitude,
  so ``C_A`` follows the Reynolds and Mach numbers exactly as in the 6-DOF plant. This is what the sizing
  report and the documented margins use;
* a float ``CdA`` (m^2) or :class:`QuadraticDrag`: ``-0.5 rho CdA v |v|`` with constant ``rho``, which has
  closed-form fall solutions (kept for checks and quick trades).

Landing (paper §5.1): a solid motor's burn changes the velocity by a fixed amount, so for a vertical burn
there is exactly one ignition state (height, downward speed) from which the burn ends at zero speed on the
ground at burnout. The vehicle falling from apogee reaches that state only when its apogee equals the
*required apogee* ``h_req``. An apogee below ``h_req`` leaves a surplus of Δv, which can be shed by tilting
the thrust (§5.2; here: an equivalent constant tilt, its azimuth reversed half-way through the horizontal
impulse so the horizontal velocity ends at zero). An apogee above ``h_req`` is a shortfall: the vehicle
meets the ground faster than the burn can cancel, whatever the attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from vtvl_common.atmosphere import isa
from vtvl_common.vehicle.aero import aero_forces_moments, aero_params
from vtvl_common.vehicle.config import AirframeConfig, AtmosphereConfig, VehicleConfig
from vtvl_common.vehicle.massprops import mass_properties, massprops_params
from vtvl_common.vehicle.motor import EngMotor, impulse_at, thrust_at

__all__ = [
    "G0",
    "RHO0",
    "QuadraticDrag",
    "AeroDrag",
    "AscentResult",
    "BurnResult",
    "LandingSolution",
    "Feasibility",
    "ascent",
    "landing_burn",
    "landing_ignition",
    "fall_height_for_speed",
    "fall_to_height",
    "feasibility",
    "Part",
    "thin_tube",
    "solid_cylinder",
    "ring",
    "thin_ogive_shell",
    "point",
    "combine",
    "reference_dry_parts",
    "motor_part",
    "fall_speed_at",
    "fall_top_for_state",
    "scaled_motor",
    "TRADE_DRY_MASSES_KG",
    "report",
]

G0 = 9.80665
"""Standard gravity, m/s^2 (DESIGN.md §4)."""
RHO0 = 1.225
"""ISA sea-level air density, kg/m^3."""

_RTOL = 1e-10
_ATOL = 1e-10


def _motor_mass(motor: EngMotor, t_m: float) -> float:
    imp = impulse_at(t_m, motor.time_s, motor.thrust_n, motor.cum_impulse_ns)
    return motor.loaded_mass_kg - motor.propellant_mass_kg * imp / motor.total_impulse_ns


@dataclass(frozen=True)
class QuadraticDrag:
    """Constant-coefficient drag ``F = -0.5 rho CdA v |v|`` at constant density (closed-form falls).

    Attributes
    ----------
    cd_area_m2 : float
        Drag coefficient times reference area, m^2.
    rho_kg_m3 : float
        Air density, kg/m^3.
    """

    cd_area_m2: float
    rho_kg_m3: float = RHO0

    def force_n(self, v_m_s: float, h_m: float) -> float:
        """Vertical aerodynamic force, N (up positive), at vertical velocity ``v_m_s`` (up positive)."""
        return -0.5 * self.rho_kg_m3 * self.cd_area_m2 * v_m_s * abs(v_m_s)


@njit(cache=True)
def _aero_vertical_force(v_m_s, altitude_m, p0_pa, t0_k, cg_from_tail_m, params, v_air_b, omega_b):
    """Body-z aerodynamic force (N) of a nose-up vehicle in vertical flight at ``v_m_s`` (up positive)."""
    _t, _p, rho, a_sound, mu = isa(altitude_m, p0_pa, t0_k)
    v_air_b[0] = 0.0
    v_air_b[1] = 0.0
    v_air_b[2] = v_m_s
    f_b, _m_b = aero_forces_moments(v_air_b, omega_b, rho, a_sound, mu, cg_from_tail_m, params)
    return f_b[2]


class AeroDrag:
    """Vertical aerodynamic force of the plant's aero model (:mod:`vtvl_common.vehicle.aero`) on a nose-up vehicle.

    ``force_n(v, h)`` is the body-z force of :func:`vtvl_common.vehicle.aero.aero_forces_moments` for the airspeed
    ``v_air_b = (0, 0, v)`` (no wind, no rotation; nose up, so body z is vertical): ``alpha = 0`` for
    ``v > 0`` (nose-first ascent) and ``alpha = 180 deg`` for ``v < 0`` (tail-first descent), with the ISA
    density, speed of sound and viscosity at ``pad_altitude_m + altitude_offset_m + h``. With a purely axial
    airspeed the lateral forces and all moments vanish and the axial force does not depend on the centre of
    mass, so this is exactly the 6-DOF plant's aerodynamic force in perfectly vertical flight.

    Parameters
    ----------
    airframe : AirframeConfig
        Geometry and roughness (:func:`vtvl_common.vehicle.aero.aero_params`).
    atmosphere : AtmosphereConfig
        Pad altitude and ISA sea-level state.
    altitude_offset_m : float
        Height of the sizing's ``h = 0`` point above the pad, m. The plant's position is the centre of mass,
        which sits ``cg_from_tail`` above the pad before liftoff; :meth:`from_config` uses that.
    cg_from_tail_m : float
        Passed to the aero call (moment reference only; it does not change the axial force), m from tail.
    """

    def __init__(
        self,
        airframe: AirframeConfig,
        atmosphere: AtmosphereConfig | None = None,
        altitude_offset_m: float = 0.0,
        cg_from_tail_m: float | None = None,
    ):
        atm = atmosphere if atmosphere is not None else AtmosphereConfig()
        self.params = np.ascontiguousarray(aero_params(airframe), dtype=np.float64)
        self.a_ref_m2 = math.pi * airframe.body_diameter_m**2 / 4
        self.p0_pa = float(atm.sea_level_pressure_pa)
        self.t0_k = float(atm.sea_level_temperature_k)
        self.base_altitude_m = float(atm.pad_altitude_m) + float(altitude_offset_m)
        self.cg_from_tail_m = float(airframe.dry_cg_from_tail_m if cg_from_tail_m is None else cg_from_tail_m)
        self._v = np.zeros(3)
        self._w = np.zeros(3)

    @classmethod
    def from_config(cls, cfg: VehicleConfig, ascent: EngMotor, landing: EngMotor | None) -> AeroDrag:
        """Aero drag of a vehicle file, ``h = 0`` at the liftoff centre of mass
        (:mod:`vtvl_common.vehicle.massprops`)."""
        mp = massprops_params(
            cfg.airframe, ascent, cfg.ascent_motor.aft_end_from_tail_m, landing, cfg.landing_motor.aft_end_from_tail_m
        )
        cg0 = float(mass_properties(0.0, 0.0, mp)[1])
        return cls(cfg.airframe, cfg.atmosphere, altitude_offset_m=cg0, cg_from_tail_m=cg0)

    def force_n(self, v_m_s: float, h_m: float) -> float:
        """Vertical aerodynamic force, N (up positive), at vertical velocity ``v_m_s`` and height ``h_m``."""
        return float(
            _aero_vertical_force(
                float(v_m_s),
                self.base_altitude_m + float(h_m),
                self.p0_pa,
                self.t0_k,
                self.cg_from_tail_m,
                self.params,
                self._v,
                self._w,
            )
        )

    def axial_coefficient(self, v_m_s: float, h_m: float) -> float:
        """``|F| / (q A_ref)``: the drag coefficient seen by the 1-D model (C_A at 0 or 180 deg)."""
        rho = isa(self.base_altitude_m + h_m, self.p0_pa, self.t0_k)[2]
        return abs(self.force_n(v_m_s, h_m)) / (0.5 * rho * v_m_s * v_m_s * self.a_ref_m2)


def _as_drag(drag, rho_kg_m3: float):
    """None (vacuum), or an object with ``force_n(v, h)``; a float is a constant CdA (m^2)."""
    if drag is None:
        return None
    if isinstance(drag, (int, float)):
        return None if drag == 0.0 else QuadraticDrag(float(drag), rho_kg_m3)
    return drag


def _drag_acc(v: float, h: float, mass: float, drag) -> float:
    return 0.0 if drag is None else drag.force_n(v, h) / mass


@dataclass(frozen=True)
class AscentResult:
    """Vertical ascent from the pad (all heights above the pad, m; times since ignition, s)."""

    liftoff_time_s: float
    """First time thrust exceeds weight (the pad carries the vehicle before)."""
    liftoff_mass_kg: float
    burnout_time_s: float
    burnout_height_m: float
    burnout_velocity_m_s: float
    burnout_mass_kg: float
    apogee_time_s: float
    apogee_m: float


def ascent(
    other_mass_kg: float,
    motor: EngMotor,
    drag=None,
    rho_kg_m3: float = RHO0,
    g: float = G0,
) -> AscentResult:
    """Vertical ascent on one motor to apogee.

    Parameters
    ----------
    other_mass_kg : float
        Everything except the burning motor (dry airframe + any unlit motor), kg.
    motor : EngMotor
        Ascent motor, ignites at t = 0.
    drag : None, float, QuadraticDrag or AeroDrag
        Aerodynamic model (module docstring): None / 0 vacuum, a float is a nose-first CdA in m^2.
    rho_kg_m3 : float
        Air density of a float ``drag``, kg/m^3.
    g : float
        Gravity, m/s^2.
    """
    drag = _as_drag(drag, rho_kg_m3)
    m0 = other_mass_kg + motor.loaded_mass_kg
    tb = motor.burn_time_s

    # liftoff: first t with F(t) > m(t) g; the pad carries the vehicle before. Within a curve segment the
    # thrust is linear and the mass decreasing, so the first sign change of the excess is bracketed by points.
    def excess(t: float) -> float:
        return thrust_at(t, motor.time_s, motor.thrust_n) - (other_mass_kg + _motor_mass(motor, t)) * g

    ex = [excess(t) for t in motor.time_s]
    k = next((i for i, e in enumerate(ex) if e > 0.0), None)
    if k is None:
        raise ValueError("thrust never exceeds weight: the vehicle does not lift off")
    t_lo = brentq(excess, motor.time_s[k - 1], motor.time_s[k], xtol=1e-14) if k > 0 else 0.0

    def rhs(t, y):
        m = other_mass_kg + _motor_mass(motor, t)
        a = thrust_at(t, motor.time_s, motor.thrust_n) / m - g + _drag_acc(y[1], y[0], m, drag)
        return [y[1], a]

    bps = [t for t in motor.time_s if t_lo < t < tb]
    y = np.array([0.0, 0.0])
    t_prev = t_lo
    for t_next in [*bps, tb]:  # integrate segment by segment: the curve has kinks at its points
        sol = solve_ivp(rhs, (t_prev, t_next), y, method="DOP853", rtol=_RTOL, atol=_ATOL)
        y = sol.y[:, -1]
        t_prev = t_next
    h_bo, v_bo = float(y[0]), float(y[1])
    m_bo = other_mass_kg + motor.casing_mass_kg

    def coast(t, y):
        return [y[1], -g + _drag_acc(y[1], y[0], m_bo, drag)]

    def top(t, y):
        return y[1]

    top.terminal = True
    top.direction = -1
    sol = solve_ivp(coast, (tb, tb + 1000.0), [h_bo, v_bo], method="DOP853", rtol=_RTOL, atol=_ATOL, events=top)
    t_ap = float(sol.t_events[0][0])
    h_ap = float(sol.y_events[0][0][0])
    return AscentResult(t_lo, m0, tb, h_bo, v_bo, m_bo, t_ap, h_ap)


@dataclass(frozen=True)
class BurnResult:
    """Outcome of a landing burn started at a given state."""

    height_change_m: float
    """Height at burnout minus height at ignition, m (negative: the vehicle went down)."""
    final_velocity_m_s: float
    """Vertical velocity at burnout, m/s (up positive)."""
    min_velocity_m_s: float
    """Most negative (fastest downward) velocity during the burn, m/s."""


def landing_burn(
    other_mass_kg: float,
    motor: EngMotor,
    v0_m_s: float,
    drag=None,
    rho_kg_m3: float = RHO0,
    k: float = 1.0,
    g: float = G0,
    h0_m: float = 0.0,
) -> BurnResult:
    """Integrate a landing burn from ignition (motor time 0) to burnout.

    Parameters
    ----------
    other_mass_kg : float
        Everything except the landing motor (dry airframe + spent ascent casing), kg.
    motor : EngMotor
        Landing motor.
    v0_m_s : float
        Vertical velocity at ignition (first thrust), m/s, up positive (a falling vehicle has v0 < 0).
    drag : None, float, QuadraticDrag or AeroDrag
        Aerodynamic model; a float is the tail-first CdA, m^2.
    rho_kg_m3 : float
        Air density of a float ``drag``, kg/m^3.
    k : float
        Fraction of thrust pointing up (cos of the thrust's tilt), 0 < k <= 1.
    h0_m : float
        Height above the pad at ignition, m (only a height-dependent ``drag`` uses it).
    """
    drag = _as_drag(drag, rho_kg_m3)

    def rhs(t, y):
        m = other_mass_kg + _motor_mass(motor, t)
        a = k * thrust_at(t, motor.time_s, motor.thrust_n) / m - g + _drag_acc(y[1], h0_m + y[0], m, drag)
        return [y[1], a]

    y = np.array([0.0, v0_m_s])
    vmin = v0_m_s
    t_prev = 0.0
    for t_next in motor.time_s[1:]:
        sol = solve_ivp(rhs, (t_prev, t_next), y, method="DOP853", rtol=_RTOL, atol=_ATOL, dense_output=False)
        y = sol.y[:, -1]
        vmin = min(vmin, float(np.min(sol.y[1])))
        t_prev = t_next
    return BurnResult(float(y[0]), float(y[1]), vmin)


@dataclass(frozen=True)
class LandingSolution:
    """Ignition state from which a burn ends at zero speed on the ground at burnout."""

    ignition_height_m: float
    """Height of first thrust above the ground, m."""
    ignition_speed_m_s: float
    """Downward speed at first thrust, m/s."""
    delta_v_m_s: float
    """Net velocity change of the burn in vacuum: k * c * ln(m0/m1) - g * t_b, m/s."""


def landing_ignition(
    other_mass_kg: float,
    motor: EngMotor,
    drag=None,
    rho_kg_m3: float = RHO0,
    k: float = 1.0,
    g: float = G0,
) -> LandingSolution:
    """Ignition height and speed for a burn of constant up-fraction ``k`` that ends at rest on the ground.

    In vacuum the ignition speed is the burn's Δv and the ignition height the height lost during the burn.
    With drag the burn is integrated backward in time from rest on the ground at burnout to first thrust
    (a unique trajectory, so no root search). Parameters as :func:`landing_burn`.
    """
    drag = _as_drag(drag, rho_kg_m3)
    m0 = other_mass_kg + motor.loaded_mass_kg
    m1 = other_mass_kg + motor.casing_mass_kg
    c = motor.total_impulse_ns / motor.propellant_mass_kg
    dv = k * c * math.log(m0 / m1) - g * motor.burn_time_s
    if dv <= 0.0:
        raise ValueError(f"the landing burn cannot stop a fall: net delta-v {dv:.3g} m/s <= 0")
    if drag is None:
        res = landing_burn(other_mass_kg, motor, -dv, None, rho_kg_m3, k, g)
        return LandingSolution(-res.height_change_m, dv, dv)

    def rhs(t, y):
        m = other_mass_kg + _motor_mass(motor, t)
        a = k * thrust_at(t, motor.time_s, motor.thrust_n) / m - g + _drag_acc(y[1], y[0], m, drag)
        return [y[1], a]

    y = np.array([0.0, 0.0])
    pts = list(motor.time_s)
    for t_hi, t_lo in zip(pts[:0:-1], pts[-2::-1]):  # segment by segment, from burnout back to ignition
        sol = solve_ivp(rhs, (t_hi, t_lo), y, method="DOP853", rtol=_RTOL, atol=_ATOL)
        y = sol.y[:, -1]
    return LandingSolution(float(y[0]), float(-y[1]), dv)


def fall_height_for_speed(
    mass_kg: float, speed_m_s: float, cd_area_m2: float = 0.0, rho_kg_m3: float = RHO0, g: float = G0
) -> float:
    """Height a body must fall from rest to reach ``speed_m_s`` (m), with quadratic drag (closed form).

    With drag the speed approaches the terminal speed ``vt = sqrt(2 m g / (rho CdA))`` and the fall height is
    ``vt^2 / (2 g) * ln(1 / (1 - (v / vt)^2))``; ``inf`` when ``speed >= vt``.
    """
    if cd_area_m2 == 0.0:
        return speed_m_s**2 / (2.0 * g)
    vt2 = 2.0 * mass_kg * g / (rho_kg_m3 * cd_area_m2)
    r = speed_m_s**2 / vt2
    if r >= 1.0:
        return math.inf
    return vt2 / (2.0 * g) * -math.log1p(-r)


def fall_to_height(
    mass_kg: float, drop_m: float, cd_area_m2: float = 0.0, rho_kg_m3: float = RHO0, g: float = G0
) -> float:
    """Speed after falling ``drop_m`` (m) from rest, m/s (inverse of :func:`fall_height_for_speed`)."""
    if drop_m <= 0.0:
        return 0.0
    if cd_area_m2 == 0.0:
        return math.sqrt(2.0 * g * drop_m)
    vt2 = 2.0 * mass_kg * g / (rho_kg_m3 * cd_area_m2)
    return math.sqrt(vt2 * -math.expm1(-2.0 * g * drop_m / vt2))


def _closed_form_cda(drag) -> tuple[float, float] | None:
    """(CdA, rho) when the fall has a closed form (vacuum: CdA 0), else None."""
    if drag is None:
        return 0.0, RHO0
    if isinstance(drag, QuadraticDrag):
        return drag.cd_area_m2, drag.rho_kg_m3
    return None


def fall_speed_at(mass_kg: float, top_m: float, h_m: float, drag=None, rho_kg_m3: float = RHO0, g: float = G0) -> float:
    """Downward speed (m/s) at height ``h_m`` of a body falling (tail-first) from rest at height ``top_m``.

    Closed form (:func:`fall_to_height`) for vacuum and constant CdA; otherwise the energy equation
    ``d(v^2/2)/d(drop) = g - F_aero(v, h) / m`` is integrated over the drop.
    """
    drag = _as_drag(drag, rho_kg_m3)
    cf = _closed_form_cda(drag)
    if cf is not None:
        return fall_to_height(mass_kg, top_m - h_m, cf[0], cf[1], g)
    if top_m <= h_m:
        return 0.0

    def rhs(s, y):
        v = math.sqrt(2.0 * max(y[0], 0.0))
        return [g - drag.force_n(-v, top_m - s) / mass_kg]

    sol = solve_ivp(rhs, (0.0, top_m - h_m), [0.0], method="DOP853", rtol=_RTOL, atol=_ATOL)
    return math.sqrt(2.0 * max(float(sol.y[0, -1]), 0.0))


def fall_top_for_state(
    mass_kg: float, h_m: float, speed_m_s: float, drag=None, rho_kg_m3: float = RHO0, g: float = G0
) -> float:
    """Height (m) of the rest point of a free fall that passes height ``h_m`` at downward ``speed_m_s``.

    The inverse of :func:`fall_speed_at`: ``h_m + fall_height_for_speed`` in closed form, otherwise the
    energy equation integrated upward from ``h_m`` until the speed vanishes; ``inf`` if the speed is not
    below the terminal speed within 20 km.
    """
    drag = _as_drag(drag, rho_kg_m3)
    cf = _closed_form_cda(drag)
    if cf is not None:
        return h_m + fall_height_for_speed(mass_kg, speed_m_s, cf[0], cf[1], g)

    def rhs(h, y):
        v = math.sqrt(2.0 * max(y[0], 0.0))
        return [-(g - drag.force_n(-v, h) / mass_kg)]

    def rest(h, y):
        return y[0]

    rest.terminal = True
    rest.direction = -1
    sol = solve_ivp(rhs, (h_m, h_m + 2.0e4), [0.5 * speed_m_s**2], method="DOP853", rtol=_RTOL, atol=_ATOL, events=rest)
    return float(sol.t_events[0][0]) if sol.t_events[0].size else math.inf


def _fall_command_state(
    mass_kg: float, top_m: float, h_ign_m: float, delay_s: float, drag, g: float
) -> tuple[float, float]:
    """(height, downward speed) ``delay_s`` before a free fall from rest at ``top_m`` reaches ``h_ign_m``."""
    cf = _closed_form_cda(drag)
    if cf is not None:
        t_fall = _fall_time(mass_kg, top_m - h_ign_m, cf[0], cf[1], g)
        drop, v = _fall_state(mass_kg, max(t_fall - delay_s, 0.0), cf[0], cf[1], g)
        return top_m - drop, v
    if top_m <= h_ign_m:
        return top_m, 0.0

    def rhs(t, y):
        return [y[1], -g + drag.force_n(y[1], y[0]) / mass_kg]

    def reach(t, y):
        return y[0] - h_ign_m

    reach.terminal = True
    reach.direction = -1
    sol = solve_ivp(
        rhs, (0.0, 1000.0), [top_m, 0.0], method="DOP853", rtol=_RTOL, atol=_ATOL, events=reach, dense_output=True
    )
    t_cmd = max(float(sol.t_events[0][0]) - delay_s, 0.0)
    h, v = sol.sol(t_cmd)
    return float(h), float(-v)


@dataclass(frozen=True)
class Feasibility:
    """Whether the fall from the ascent's apogee and the landing burn can meet at rest on the ground."""

    ascent: AscentResult
    vertical: LandingSolution
    """Ignition state for a vertical (k = 1) burn."""
    required_apogee_m: float
    """Apogee from which the fall reaches the vertical burn's ignition state, m."""
    feasible: bool
    """True when apogee <= required apogee (surplus or exact); False: shortfall."""
    apogee_margin_m: float
    """required_apogee - apogee, m (how much higher the apogee may be before the landing fails)."""
    up_fraction: float
    """k = cos(tilt) of the equivalent constant-tilt burn that lands from the actual apogee (nan if not feasible)."""
    tilt_rad: float
    """arccos(up_fraction), rad."""
    delta_v_surplus_m_s: float
    """(1 - k) * c * ln(m0/m1): vertical Δv the tilt has to shed, m/s (negative: shortfall estimate)."""
    ignition_height_m: float
    """Ignition height of the constant-tilt solution, m."""
    ignition_speed_m_s: float
    """Downward speed at ignition of the constant-tilt solution, m/s."""
    command_height_m: float
    """Height at which the fire command is given, ``ignition_delay_s`` before first thrust, m."""
    command_speed_m_s: float
    """Downward speed when the fire command is given, m/s."""
    landing_mass_kg: float
    """Vehicle mass at landing-motor ignition (dry + spent ascent casing + loaded landing motor), kg."""
    touchdown_mass_kg: float
    """Vehicle mass at touchdown, kg."""


def feasibility(
    dry_mass_kg: float,
    ascent_motor: EngMotor,
    landing_motor: EngMotor,
    ignition_delay_s: float = 0.0,
    drag_up=None,
    drag_down=None,
    rho_kg_m3: float = RHO0,
    g: float = G0,
) -> Feasibility:
    """Complete 1-D mission check: vertical ascent, fall from apogee, landing burn.

    Parameters
    ----------
    dry_mass_kg : float
        Airframe without motors, kg.
    ascent_motor, landing_motor : EngMotor
        The landing motor is carried (unlit, full) through the ascent; the spent ascent casing is carried
        through the landing.
    ignition_delay_s : float
        Fire command to first thrust, s (``landing_motor.ignition_delay_s``); the command is given that long
        before the ignition state, on the free fall.
    drag_up, drag_down : None, float, QuadraticDrag or AeroDrag
        Aerodynamics of the ascent and of the descent (fall and landing burn). One :class:`AeroDrag` serves
        both (it switches to the tail-first coefficient when ``v < 0``); floats are the nose-first and
        tail-first CdA, m^2; None / 0 for vacuum.
    rho_kg_m3 : float
        Air density of float drags, kg/m^3.
    """
    up = _as_drag(drag_up, rho_kg_m3)
    down = _as_drag(drag_down, rho_kg_m3)
    asc = ascent(dry_mass_kg + landing_motor.loaded_mass_kg, ascent_motor, up, rho_kg_m3, g)
    other_land = dry_mass_kg + ascent_motor.casing_mass_kg
    m_fall = other_land + landing_motor.loaded_mass_kg
    vert = landing_ignition(other_land, landing_motor, down, rho_kg_m3, 1.0, g)

    def req_apogee(sol: LandingSolution) -> float:
        return fall_top_for_state(m_fall, sol.ignition_height_m, sol.ignition_speed_m_s, down, rho_kg_m3, g)

    h_req = req_apogee(vert)
    feasible = asc.apogee_m <= h_req
    m0 = other_land + landing_motor.loaded_mass_kg
    m1 = other_land + landing_motor.casing_mass_kg
    ideal = landing_motor.total_impulse_ns / landing_motor.propellant_mass_kg * math.log(m0 / m1)
    if feasible:
        k_min = g * landing_motor.burn_time_s / ideal * (1.0 + 1e-9)

        def resid(k: float) -> float:
            try:
                return req_apogee(landing_ignition(other_land, landing_motor, down, rho_kg_m3, k, g)) - asc.apogee_m
            except ValueError:
                return -asc.apogee_m

        k = 1.0 if h_req == asc.apogee_m else brentq(resid, k_min * 1.000001, 1.0, xtol=1e-12)
        sol = landing_ignition(other_land, landing_motor, down, rho_kg_m3, k, g)
        surplus = (1.0 - k) * ideal
    else:
        k = math.nan
        sol = vert
        # speed the vertical burn cannot cancel: fall speed at the vertical ignition height minus its speed
        v_arr = fall_speed_at(m_fall, asc.apogee_m, vert.ignition_height_m, down, rho_kg_m3, g)
        surplus = vert.ignition_speed_m_s - v_arr
    # fire command: ignition_delay_s earlier on the free fall from apogee
    h_cmd, v_cmd = _fall_command_state(m_fall, asc.apogee_m, sol.ignition_height_m, ignition_delay_s, down, g)
    return Feasibility(
        ascent=asc,
        vertical=vert,
        required_apogee_m=h_req,
        feasible=feasible,
        apogee_margin_m=h_req - asc.apogee_m,
        up_fraction=k,
        tilt_rad=math.acos(min(k, 1.0)) if feasible else math.nan,
        delta_v_surplus_m_s=surplus,
        ignition_height_m=sol.ignition_height_m,
        ignition_speed_m_s=sol.ignition_speed_m_s,
        command_height_m=h_cmd,
        command_speed_m_s=v_cmd,
        landing_mass_kg=m0,
        touchdown_mass_kg=m1,
    )


def _fall_state(mass: float, t: float, cd_area: float, rho: float, g: float) -> tuple[float, float]:
    """(distance fallen, downward speed) after falling from rest for t seconds (closed form with drag)."""
    if cd_area == 0.0:
        return 0.5 * g * t * t, g * t
    vt = math.sqrt(2.0 * mass * g / (rho * cd_area))
    return vt * vt / g * math.log(math.cosh(g * t / vt)), vt * math.tanh(g * t / vt)


def _fall_time(mass: float, drop: float, cd_area: float, rho: float, g: float) -> float:
    if drop <= 0.0:
        return 0.0
    if cd_area == 0.0:
        return math.sqrt(2.0 * drop / g)
    vt = math.sqrt(2.0 * mass * g / (rho * cd_area))
    return vt / g * math.acosh(math.exp(drop * g / (vt * vt)))


# --------------------------------------------------------------------------------------------------------
# Mass properties of a vehicle built from simple parts (z along the centre line, from the tail)


@dataclass(frozen=True)
class Part:
    """A rigid, axially symmetric part.

    Attributes
    ----------
    name : str
    mass_kg : float
    cg_from_tail_m : float
        Centre of mass on the centre line, m from the tail.
    inertia_transverse_kg_m2 : float
        About a transverse axis through the part's own CG, kg*m^2.
    inertia_axial_kg_m2 : float
        About the centre line, kg*m^2.
    """

    name: str
    mass_kg: float
    cg_from_tail_m: float
    inertia_transverse_kg_m2: float
    inertia_axial_kg_m2: float


def thin_tube(name: str, mass_kg: float, z0_m: float, length_m: float, radius_m: float) -> Part:
    """Thin-walled cylindrical shell from ``z0_m`` to ``z0_m + length_m``: I_t = m (r^2/2 + L^2/12), I_a = m r^2."""
    return Part(
        name, mass_kg, z0_m + 0.5 * length_m, mass_kg * (radius_m**2 / 2 + length_m**2 / 12), mass_kg * radius_m**2
    )


def solid_cylinder(name: str, mass_kg: float, z0_m: float, length_m: float, radius_m: float) -> Part:
    """Uniform solid cylinder: I_t = m (r^2/4 + L^2/12), I_a = m r^2 / 2."""
    return Part(
        name, mass_kg, z0_m + 0.5 * length_m, mass_kg * (radius_m**2 / 4 + length_m**2 / 12), mass_kg * radius_m**2 / 2
    )


def ring(name: str, mass_kg: float, z_m: float, r_in_m: float, r_out_m: float, length_m: float = 0.0) -> Part:
    """Annular cylinder (wheel rim, centring ring): I_a = m (ri^2 + ro^2) / 2, I_t = m ((ri^2 + ro^2)/4 + L^2/12)."""
    r2 = r_in_m**2 + r_out_m**2
    return Part(name, mass_kg, z_m, mass_kg * (r2 / 4 + length_m**2 / 12), mass_kg * r2 / 2)


def point(name: str, mass_kg: float, z_m: float) -> Part:
    """Point mass on the centre line."""
    return Part(name, mass_kg, z_m, 0.0, 0.0)


def thin_ogive_shell(
    name: str, mass_kg: float, z_base_m: float, length_m: float, radius_m: float, n: int = 4001
) -> Part:
    """Tangent-ogive thin shell (uniform areal density), base at ``z_base_m``, tip at ``z_base_m + length_m``.

    Integrated numerically over the surface: dA = 2 pi r(s) sqrt(1 + r'(s)^2) ds.
    """
    L, R = length_m, radius_m
    rho_o = (R * R + L * L) / (2 * R)  # ogive radius
    s = np.linspace(0.0, L, n)  # distance from the base toward the tip
    r = np.sqrt(np.maximum(rho_o**2 - s**2, 0.0)) + R - rho_o
    r = np.maximum(r, 0.0)
    drds = np.gradient(r, s)
    w = 2 * np.pi * r * np.sqrt(1 + drds**2)
    area = np.trapezoid(w, s)
    sig = mass_kg / area
    zc = np.trapezoid(w * s, s) / area
    ia = sig * np.trapezoid(w * r**2, s)
    # thin ring of radius r at s: about a transverse axis through the shell CG: r^2/2 + (s - zc)^2
    it = sig * np.trapezoid(w * (r**2 / 2 + (s - zc) ** 2), s)
    return Part(name, mass_kg, z_base_m + zc, float(it), float(ia))


def combine(parts: list[Part], name: str = "total") -> Part:
    """Total mass, CG and inertias (about the combined CG; parallel-axis theorem) of coaxial parts."""
    m = sum(p.mass_kg for p in parts)
    zc = sum(p.mass_kg * p.cg_from_tail_m for p in parts) / m
    it = sum(p.inertia_transverse_kg_m2 + p.mass_kg * (p.cg_from_tail_m - zc) ** 2 for p in parts)
    ia = sum(p.inertia_axial_kg_m2 for p in parts)
    return Part(name, float(m), float(zc), float(it), float(ia))


#: aft end of the landing ballast: its centre on the CG of the other dry parts (0.2548 m), so the ballast adds
#: mass without moving the dry CG
_BALLAST_Z0_M = 0.22865


def reference_dry_parts() -> list[Part]:
    """Parts of the reference vehicle's dry airframe (``docs/vehicle.md``, table "dry mass breakdown").

    76 mm x 0.60 m body tube, 0.18 m tangent-ogive nose (paper A.1 geometry), legs, twin-motor TVC gimbal,
    roll reaction wheel, avionics, landing ballast. ``combine(reference_dry_parts())`` gives the ``airframe.dry_*``
    values.
    """
    return [
        thin_tube("body tube (kraft-phenolic, 76 mm x 0.60 m, ~1 mm wall)", 0.110, 0.0, 0.60, 0.0375),
        thin_ogive_shell("nose cone (tangent ogive, plastic shell)", 0.045, 0.60, 0.18, 0.038),
        ring("landing legs + tail ring", 0.060, 0.02, 0.035, 0.045, 0.04),
        solid_cylinder("TVC gimbal: 2 servos, gimbal rings, twin motor mount", 0.075, 0.0, 0.13, 0.030),
        solid_cylinder("thrust bulkhead + centring rings", 0.035, 0.13, 0.02, 0.037),
        solid_cylinder("reaction-wheel motor, ESC, mount", 0.045, 0.20, 0.04, 0.020),
        ring("reaction-wheel rotor (brass rim)", 0.040, 0.22, 0.018, 0.028, 0.010),
        solid_cylinder("avionics bay: FC/IMU/baro/radio, 2S LiPo, sled", 0.090, 0.30, 0.12, 0.030),
        thin_tube("wiring, fasteners, adhesive, paint", 0.050, 0.0, 0.60, 0.035),
        # the landing trade (docs/vehicle.md, "Landing trade"): ballast so the landing motor's impulse about
        # cancels the fall from apogee (a Δv surplus the coning can shed), centred on the unballasted dry CG
        solid_cylinder(
            "landing ballast: lead slug, 30 mm x 52 mm, on the centre line", 0.420, _BALLAST_Z0_M, 0.0524, 0.015
        ),
    ]


def motor_part(name: str, motor: EngMotor, aft_end_from_tail_m: float, propellant_kg: float) -> Part:
    """A motor as a uniform solid cylinder (casing + remaining propellant), for the mass-property tables."""
    m = motor.casing_mass_kg + propellant_kg
    return solid_cylinder(name, m, aft_end_from_tail_m, motor.length_m, 0.5 * motor.diameter_m)


def scaled_motor(motor: EngMotor, factor: float) -> EngMotor:
    """The motor with its whole thrust curve (and impulse) scaled by ``factor`` (impulse dispersion)."""
    import dataclasses

    from vtvl_common.vehicle.motor import cumulative_impulse

    f = np.asarray(motor.thrust_n, dtype=float) * factor
    return dataclasses.replace(motor, thrust_n=f, cum_impulse_ns=cumulative_impulse(motor.time_s, f))


TRADE_DRY_MASSES_KG = (0.40, 0.45, 0.50, 0.55, 0.60, 0.65, 0.70, 0.80, 0.85, 0.88, 0.92, 0.95, 0.97, 1.00)
"""Dry masses of the trade table of ``docs/vehicle.md``, kg."""


def report(vehicle_yaml: str) -> str:
    """Text report of the 1-D sizing of a vehicle file (``python -m vtvl_sim.sizing config/vehicle.yaml``).

    Vacuum and the plant's aerodynamics (:class:`AeroDrag`), the dry-mass trade and the motor-dispersion
    table of ``docs/vehicle.md``.
    """
    from pathlib import Path

    from vtvl_common.params import load_config
    from vtvl_common.vehicle.motor import load_eng

    cfg = load_config(VehicleConfig, [vehicle_yaml], "vtvl_sim")
    base = Path(vehicle_yaml).parent
    asc_m = load_eng(base / cfg.ascent_motor.eng_file)
    lan_m = load_eng(base / cfg.landing_motor.eng_file)
    aero = AeroDrag.from_config(cfg, asc_m, lan_m)
    md = cfg.airframe.dry_mass_kg
    delay = cfg.landing_motor.ignition_delay_s
    lines = [
        f"dry mass {md:.3f} kg; ascent {asc_m.name}, landing {lan_m.name}; A_ref {aero.a_ref_m2:.4e} m^2;"
        f" aero h=0 at {aero.base_altitude_m:.3f} m altitude (liftoff CG)",
        "aero C_A (vtvl_common.vehicle.aero, ISA): nose-first "
        + ", ".join(f"{v:g} m/s {aero.axial_coefficient(v, 0.0):.4f}" for v in (5.0, 15.0, 30.0, 40.0))
        + "; tail-first "
        + ", ".join(f"{v:g} m/s {aero.axial_coefficient(-v, 0.0):.4f}" for v in (5.0, 15.0, 30.0, 40.0)),
    ]
    for label, drag in [("vacuum", None), ("aero", aero)]:
        f = feasibility(md, asc_m, lan_m, delay, drag, drag)
        a = f.ascent
        lines += [
            f"[{label}] liftoff mass {a.liftoff_mass_kg:.3f} kg at t={a.liftoff_time_s:.3f} s; burnout"
            f" h={a.burnout_height_m:.1f} m v={a.burnout_velocity_m_s:.1f} m/s; apogee {a.apogee_m:.2f} m"
            f" at {a.apogee_time_s:.3f} s",
            f"  vertical burn: ignition {f.vertical.ignition_height_m:.1f} m at {f.vertical.ignition_speed_m_s:.1f}"
            f" m/s, dv {f.vertical.delta_v_m_s:.2f} m/s; required apogee {f.required_apogee_m:.1f} m;"
            f" margin {f.apogee_margin_m:.1f} m; feasible {f.feasible}",
            f"  from the actual apogee: k={f.up_fraction:.4f} tilt={math.degrees(f.tilt_rad):.1f} deg surplus"
            f" {f.delta_v_surplus_m_s:.2f} m/s; ignition {f.ignition_height_m:.1f} m at {f.ignition_speed_m_s:.1f}"
            f" m/s; fire command {f.command_height_m:.1f} m at {f.command_speed_m_s:.1f} m/s",
        ]
    lines.append(
        f"dry-mass trade (delay {delay:.2f} s): m_dry liftoff | vacuum: apogee h_req surplus tilt |"
        " aero: apogee surplus tilt"
    )
    for m in TRADE_DRY_MASSES_KG:
        v = feasibility(m, asc_m, lan_m, delay)
        d = feasibility(m, asc_m, lan_m, delay, aero, aero)
        lines.append(
            f"  {m:.2f} {v.ascent.liftoff_time_s:.3f} | {v.ascent.apogee_m:.1f} {v.required_apogee_m:.1f}"
            f" {v.delta_v_surplus_m_s:.2f} {math.degrees(v.tilt_rad):.1f} | {d.ascent.apogee_m:.1f}"
            f" {d.delta_v_surplus_m_s:.2f} {math.degrees(d.tilt_rad):.1f}"
        )
    lines.append("motor dispersion (ascent hot, landing weak):")
    rows = [(md, None, "vacuum"), (md, aero, "aero"), (0.55, aero, "aero"), (0.60, aero, "aero"), (0.65, aero, "aero")]
    for m, drag, label in rows:
        cells = []
        for s in (0.05, 0.10):
            f = feasibility(m, scaled_motor(asc_m, 1 + s), scaled_motor(lan_m, 1 - s), delay, drag, drag)
            tilt = f" tilt {math.degrees(f.tilt_rad):.0f} deg" if f.feasible else ""
            word = "feasible, surplus" if f.feasible else "shortfall"
            cells.append(f"+/-{100 * s:.0f} %: {word} {f.delta_v_surplus_m_s:.1f} m/s{tilt}")
        lines.append(f"  {m:.2f} {label}: " + "; ".join(cells))
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    import sys

    print(report(sys.argv[1]))

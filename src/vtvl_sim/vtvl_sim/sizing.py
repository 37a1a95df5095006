"""1-D vertical sizing of a solid-motor VTVL vehicle, and rigid-body mass properties from simple parts.

Used by ``docs/vehicle.md`` to choose the reference vehicle (``config/vehicle.yaml``) and by the tests to
check that the documented margins hold. ROS-free; nothing here is on the sim's hot path.

Vertical model (paper eq. 49 with an optional drag term)::

    dh/dt = v,   dv/dt = k * F(t_m) / m(t_m) - g - D(v) / m,   D(v) = 0.5 * rho * CdA * v * |v|

``h`` is height above the pad (m), ``v`` vertical velocity (m/s, up positive), ``F`` the motor thrust
(linear interpolation of the ``.eng`` curve), ``m`` the vehicle mass with the motor's propellant burning in
proportion to delivered impulse, and ``k = cos(tilt)`` the fraction of thrust that points up (1: vertical).
Density ``rho`` is constant (the flight stays below ~200 m, where ISA density changes by < 2 %).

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
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from vtvl_sim.motor import EngMotor, impulse_at, thrust_at

__all__ = [
    "G0",
    "RHO0",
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


def _drag_acc(v: float, mass: float, cd_area_m2: float, rho: float) -> float:
    return -0.5 * rho * cd_area_m2 * v * abs(v) / mass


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
    cd_area_m2: float = 0.0,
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
    cd_area_m2 : float
        Drag coefficient times reference area for nose-first flight, m^2 (0: vacuum).
    rho_kg_m3 : float
        Air density, kg/m^3.
    g : float
        Gravity, m/s^2.
    """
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
        a = thrust_at(t, motor.time_s, motor.thrust_n) / m - g + _drag_acc(y[1], m, cd_area_m2, rho_kg_m3)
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
        return [y[1], -g + _drag_acc(y[1], m_bo, cd_area_m2, rho_kg_m3)]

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
    cd_area_m2: float = 0.0,
    rho_kg_m3: float = RHO0,
    k: float = 1.0,
    g: float = G0,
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
    cd_area_m2 : float
        Drag coefficient times reference area for the tail-first descent, m^2.
    k : float
        Fraction of thrust pointing up (cos of the thrust's tilt), 0 < k <= 1.
    """

    def rhs(t, y):
        m = other_mass_kg + _motor_mass(motor, t)
        a = k * thrust_at(t, motor.time_s, motor.thrust_n) / m - g + _drag_acc(y[1], m, cd_area_m2, rho_kg_m3)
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
    cd_area_m2: float = 0.0,
    rho_kg_m3: float = RHO0,
    k: float = 1.0,
    g: float = G0,
) -> LandingSolution:
    """Ignition height and speed for a burn of constant up-fraction ``k`` that ends at rest on the ground.

    The burn is solved for the downward ignition speed that gives zero velocity at burnout; the height lost
    during that burn is the ignition height. Parameters as :func:`landing_burn`.
    """
    m0 = other_mass_kg + motor.loaded_mass_kg
    m1 = other_mass_kg + motor.casing_mass_kg
    c = motor.total_impulse_ns / motor.propellant_mass_kg
    dv = k * c * math.log(m0 / m1) - g * motor.burn_time_s
    if dv <= 0.0:
        raise ValueError(f"the landing burn cannot stop a fall: net delta-v {dv:.3g} m/s <= 0")
    if cd_area_m2 == 0.0:
        v0 = -dv
    else:

        def resid(v0: float) -> float:
            return landing_burn(other_mass_kg, motor, v0, cd_area_m2, rho_kg_m3, k, g).final_velocity_m_s

        # drag helps the burn (it also decelerates the fall), so the ignition speed exceeds dv
        lo = -dv
        while resid(lo) > 0.0:
            lo *= 1.25
            if lo < -20.0 * dv:
                raise ValueError("no ignition speed ends at rest: drag dominates the burn")
        v0 = brentq(resid, lo, -dv, xtol=1e-10)
    res = landing_burn(other_mass_kg, motor, v0, cd_area_m2, rho_kg_m3, k, g)
    return LandingSolution(-res.height_change_m, -v0, dv)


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
    cd_area_up_m2: float = 0.0,
    cd_area_down_m2: float = 0.0,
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
    cd_area_up_m2, cd_area_down_m2 : float
        CdA nose-first (ascent) and tail-first (descent), m^2; 0 for vacuum.
    """
    asc = ascent(dry_mass_kg + landing_motor.loaded_mass_kg, ascent_motor, cd_area_up_m2, rho_kg_m3, g)
    other_land = dry_mass_kg + ascent_motor.casing_mass_kg
    m_fall = other_land + landing_motor.loaded_mass_kg
    vert = landing_ignition(other_land, landing_motor, cd_area_down_m2, rho_kg_m3, 1.0, g)

    def req_apogee(sol: LandingSolution) -> float:
        return sol.ignition_height_m + fall_height_for_speed(
            m_fall, sol.ignition_speed_m_s, cd_area_down_m2, rho_kg_m3, g
        )

    h_req = req_apogee(vert)
    feasible = asc.apogee_m <= h_req
    m0 = other_land + landing_motor.loaded_mass_kg
    m1 = other_land + landing_motor.casing_mass_kg
    ideal = landing_motor.total_impulse_ns / landing_motor.propellant_mass_kg * math.log(m0 / m1)
    if feasible:
        k_min = g * landing_motor.burn_time_s / ideal * (1.0 + 1e-9)

        def resid(k: float) -> float:
            try:
                return req_apogee(landing_ignition(other_land, landing_motor, cd_area_down_m2, rho_kg_m3, k, g)) - (
                    asc.apogee_m
                )
            except ValueError:
                return -asc.apogee_m

        k = 1.0 if h_req == asc.apogee_m else brentq(resid, k_min * 1.000001, 1.0, xtol=1e-12)
        sol = landing_ignition(other_land, landing_motor, cd_area_down_m2, rho_kg_m3, k, g)
        surplus = (1.0 - k) * ideal
    else:
        k = math.nan
        sol = vert
        # speed the vertical burn cannot cancel: fall speed at the vertical ignition height minus its speed
        v_arr = fall_to_height(m_fall, asc.apogee_m - vert.ignition_height_m, cd_area_down_m2, rho_kg_m3, g)
        surplus = vert.ignition_speed_m_s - v_arr
    # fire command: ignition_delay_s earlier on the free fall from apogee
    drop_ign = asc.apogee_m - sol.ignition_height_m
    t_fall = _fall_time(m_fall, drop_ign, cd_area_down_m2, rho_kg_m3, g)
    t_cmd = max(t_fall - ignition_delay_s, 0.0)
    h_cmd, v_cmd = _fall_state(m_fall, t_cmd, cd_area_down_m2, rho_kg_m3, g)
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
        command_height_m=asc.apogee_m - h_cmd,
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


def reference_dry_parts() -> list[Part]:
    """Parts of the reference vehicle's dry airframe (``docs/vehicle.md``, table "dry mass breakdown").

    76 mm x 0.60 m body tube, 0.18 m tangent-ogive nose (paper A.1 geometry), legs, twin-motor TVC gimbal,
    roll reaction wheel, avionics. ``combine(reference_dry_parts())`` gives the ``airframe.dry_*`` values.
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
    ]


def motor_part(name: str, motor: EngMotor, aft_end_from_tail_m: float, propellant_kg: float) -> Part:
    """A motor as a uniform solid cylinder (casing + remaining propellant), for the mass-property tables."""
    m = motor.casing_mass_kg + propellant_kg
    return solid_cylinder(name, m, aft_end_from_tail_m, motor.length_m, 0.5 * motor.diameter_m)


# Drag assumptions of the sizing (docs/vehicle.md): CdA = Cd * pi d^2 / 4 with d = body diameter.
CD_ASCENT = 0.5
"""Nose-first drag coefficient assumed for the sizing (finless, subsonic, skin friction + base + legs)."""
CD_DESCENT = 0.9
"""Tail-first drag coefficient assumed for the sizing (blunt base and legs leading)."""


def report(vehicle_yaml: str) -> str:
    """Text report of the 1-D sizing of a vehicle file (``python -m vtvl_sim.sizing config/vehicle.yaml``)."""
    from pathlib import Path

    from vtvl_common.params import load_config
    from vtvl_sim.config import VehicleConfig
    from vtvl_sim.motor import load_eng

    cfg = load_config(VehicleConfig, [vehicle_yaml], "vtvl_sim")
    base = Path(vehicle_yaml).parent
    asc_m = load_eng(base / cfg.ascent_motor.eng_file)
    lan_m = load_eng(base / cfg.landing_motor.eng_file)
    area = math.pi * cfg.airframe.body_diameter_m**2 / 4
    md = cfg.airframe.dry_mass_kg
    lines = [f"dry mass {md:.3f} kg; ascent {asc_m.name}, landing {lan_m.name}; A_ref {area:.4e} m^2"]
    for label, cu, cd in [("vacuum", 0.0, 0.0), (f"drag Cd {CD_ASCENT}/{CD_DESCENT}", CD_ASCENT, CD_DESCENT)]:
        f = feasibility(md, asc_m, lan_m, cfg.landing_motor.ignition_delay_s, cu * area, cd * area)
        a = f.ascent
        lines += [
            f"[{label}] liftoff mass {a.liftoff_mass_kg:.3f} kg at t={a.liftoff_time_s:.3f} s; burnout"
            f" h={a.burnout_height_m:.1f} m v={a.burnout_velocity_m_s:.1f} m/s; apogee {a.apogee_m:.1f} m"
            f" at {a.apogee_time_s:.2f} s",
            f"  vertical burn: ignition {f.vertical.ignition_height_m:.1f} m at {f.vertical.ignition_speed_m_s:.1f}"
            f" m/s, dv {f.vertical.delta_v_m_s:.2f} m/s; required apogee {f.required_apogee_m:.1f} m;"
            f" margin {f.apogee_margin_m:.1f} m; feasible {f.feasible}",
            f"  from the actual apogee: k={f.up_fraction:.4f} tilt={math.degrees(f.tilt_rad):.1f} deg surplus"
            f" {f.delta_v_surplus_m_s:.2f} m/s; ignition {f.ignition_height_m:.1f} m at {f.ignition_speed_m_s:.1f}"
            f" m/s; fire command {f.command_height_m:.1f} m at {f.command_speed_m_s:.1f} m/s",
        ]
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    import sys

    print(report(sys.argv[1]))

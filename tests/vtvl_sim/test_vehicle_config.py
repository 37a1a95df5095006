"""The reference vehicle file (config/vehicle.yaml), its validation, and the 1-D sizing (vtvl_sim.sizing)."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import quad, solve_ivp

from vtvl_common.params import ConfigError, describe, flatten, load_config
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_common.vehicle.motor import cumulative_impulse, load_eng
from vtvl_sim import sizing

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "src" / "vtvl_bringup" / "config"
VEHICLE = CONFIG / "vehicle.yaml"
G = sizing.G0


@pytest.fixture(scope="module")
def cfg() -> VehicleConfig:
    return load_config(VehicleConfig, [VEHICLE], "vtvl_sim")


@pytest.fixture(scope="module")
def f15():
    return load_eng(CONFIG / "motors" / "Estes_F15.eng")


def _area(cfg):
    return math.pi * cfg.airframe.body_diameter_m**2 / 4


@pytest.fixture(scope="module")
def aero(cfg, f15) -> sizing.AeroDrag:
    """The plant's aerodynamics as the sizing uses it (docs/vehicle.md: all documented margins)."""
    return sizing.AeroDrag.from_config(cfg, f15, f15)


CD_CHECK = 0.5
"""A constant drag coefficient for the closed-form checks of the integrators (not a vehicle figure)."""


# ---------------------------------------------------------------- the file


def test_vehicle_yaml_equals_schema_defaults(cfg):
    assert cfg == VehicleConfig()


def test_vehicle_yaml_lists_every_key_with_unit_comment():
    doc = yaml.safe_load(VEHICLE.read_text())
    params = doc["vtvl_sim"]["ros__parameters"]

    def flat(d, pre=""):
        out = {}
        for k, v in d.items():
            out.update(flat(v, f"{pre}{k}.") if isinstance(v, dict) else {f"{pre}{k}": v})
        return out

    assert set(flat(params)) == set(flatten(VehicleConfig()))
    # each leaf's comment carries the schema's unit and meaning (so the file cannot drift from config.py)
    lines, group = {}, ""
    for ln in VEHICLE.read_text().splitlines():
        m = re.match(r"^(\s+)(\w+):\s*(\S?)", ln)
        if not m or ln.lstrip().startswith("#"):
            continue
        if m.group(3) == "" and len(m.group(1)) == 4:
            group = m.group(2) + "."
        elif m.group(3):
            lines[(group if len(m.group(1)) == 6 else "") + m.group(2)] = ln
    for key, _default, ps in describe(VehicleConfig):
        line = lines.get(key, "")
        assert f"[{ps.unit or '-'}]" in line and ps.doc in line, f"stale or missing comment for {key}"
    for line in VEHICLE.read_text().splitlines():
        if re.match(r"^\s+\w+: \S", line):  # a leaf
            assert re.search(r"# \[[^\]]+\][ :]", line), f"no '# [unit] range: meaning' comment: {line!r}"


def test_motor_files_referenced_by_vehicle_exist(cfg):
    for m in (cfg.ascent_motor, cfg.landing_motor):
        assert load_eng(CONFIG / m.eng_file).name == "F15"


def _write(tmp_path, text):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p


def test_refuses_negative_mass(tmp_path):
    p = _write(tmp_path, "vtvl_sim:\n  ros__parameters:\n    airframe:\n      dry_mass_kg: -0.2\n")
    with pytest.raises(ConfigError) as ei:
        load_config(VehicleConfig, [p], "vtvl_sim")
    e = ei.value
    assert e.source == str(p) and e.key == "airframe.dry_mass_kg"
    assert str(p) in str(e) and "airframe.dry_mass_kg" in str(e) and "below the valid range" in str(e)


def test_refuses_unknown_key(tmp_path):
    p = _write(tmp_path, "vtvl_sim:\n  ros__parameters:\n    airframe:\n      dry_mas_kg: 0.5\n")
    with pytest.raises(ConfigError) as ei:
        load_config(VehicleConfig, [VEHICLE, p], "vtvl_sim")
    assert ei.value.source == str(p) and ei.value.key == "airframe.dry_mas_kg"
    assert "unknown key" in str(ei.value) and "airframe.dry_mass_kg" in str(ei.value)


def test_refuses_missing_and_malformed_files(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as ei:
        load_config(VehicleConfig, [missing], "vtvl_sim")
    assert str(missing) in str(ei.value) and "not found" in str(ei.value)
    bad = _write(tmp_path, "vtvl_sim:\n  ros__parameters:\n    airframe: {dry_mass_kg: 0.5\n")
    with pytest.raises(ConfigError) as ei:
        load_config(VehicleConfig, [bad], "vtvl_sim")
    assert str(bad) in str(ei.value) and "malformed YAML" in str(ei.value)


def test_refuses_wrong_type(tmp_path):
    p = _write(tmp_path, "vtvl_sim:\n  ros__parameters:\n    wheel:\n      inertia_kg_m2: heavy\n")
    with pytest.raises(ConfigError) as ei:
        load_config(VehicleConfig, [p], "vtvl_sim")
    assert ei.value.key == "wheel.inertia_kg_m2" and "must be a number" in str(ei.value)


# ---------------------------------------------------------------- mass properties


def test_dry_mass_properties_match_documented_parts(cfg):
    tot = sizing.combine(sizing.reference_dry_parts())
    a = cfg.airframe
    assert tot.mass_kg == pytest.approx(a.dry_mass_kg, rel=1e-12)
    assert tot.cg_from_tail_m == pytest.approx(a.dry_cg_from_tail_m, abs=1e-3)
    assert tot.inertia_transverse_kg_m2 == pytest.approx(a.dry_inertia_transverse_kg_m2, rel=0.01)
    assert tot.inertia_axial_kg_m2 == pytest.approx(a.dry_inertia_axial_kg_m2, rel=0.01)
    rotor = next(p for p in sizing.reference_dry_parts() if "rotor" in p.name)
    assert rotor.inertia_axial_kg_m2 == pytest.approx(cfg.wheel.inertia_kg_m2, rel=0.02)


def test_combine_parallel_axis_two_halves_make_one_tube():
    whole = sizing.thin_tube("w", 2.0, 0.0, 1.0, 0.1)
    halves = sizing.combine([sizing.thin_tube("a", 1.0, 0.0, 0.5, 0.1), sizing.thin_tube("b", 1.0, 0.5, 0.5, 0.1)])
    assert halves.cg_from_tail_m == pytest.approx(whole.cg_from_tail_m)
    assert halves.inertia_transverse_kg_m2 == pytest.approx(whole.inertia_transverse_kg_m2, rel=1e-12)
    assert halves.inertia_axial_kg_m2 == pytest.approx(whole.inertia_axial_kg_m2, rel=1e-12)


def test_ogive_shell_against_cone_like_bounds():
    # a tangent ogive shell's CG lies between a cone shell's (L/3 from base) and the base; axial inertia < m R^2
    L, R, m = 0.18, 0.038, 1.0
    o = sizing.thin_ogive_shell("o", m, 0.0, L, R)
    assert L / 3 * 0.8 < o.cg_from_tail_m < L / 2
    assert 0.5 * m * R**2 < o.inertia_axial_kg_m2 < m * R**2


# ---------------------------------------------------------------- 1-D sizing against independent references


def _vacuum_closed_form(other, motor, t_lo):
    """Rocket equation after liftoff: v(t) = c ln(m_lo / m(t)) - g (t - t_lo), m burning with impulse."""
    c = motor.total_impulse_ns / motor.propellant_mass_kg

    def mass(t):
        return other + motor.loaded_mass_kg - motor.propellant_mass_kg * motor.impulse(t) / motor.total_impulse_ns

    m_lo = mass(t_lo)

    def v(t):
        return c * math.log(m_lo / mass(t)) - G * (t - t_lo)

    return v, mass


def test_vacuum_ascent_matches_rocket_equation(cfg, f15):
    other = cfg.airframe.dry_mass_kg + f15.loaded_mass_kg
    a = sizing.ascent(other, f15)
    # liftoff where thrust equals weight
    assert f15.thrust(a.liftoff_time_s) == pytest.approx((other + f15.mass_kg(a.liftoff_time_s)) * G, rel=1e-9)
    v, _ = _vacuum_closed_form(other, f15, a.liftoff_time_s)
    tb = f15.burn_time_s
    assert a.burnout_velocity_m_s == pytest.approx(v(tb), rel=1e-8)
    pts = [t for t in f15.time_s if a.liftoff_time_s < t < tb]
    h_bo = quad(v, a.liftoff_time_s, tb, points=pts, limit=200, epsabs=1e-10)[0]
    assert a.burnout_height_m == pytest.approx(h_bo, rel=1e-7)
    assert a.apogee_m == pytest.approx(h_bo + v(tb) ** 2 / (2 * G), rel=1e-7)
    assert a.apogee_time_s == pytest.approx(tb + v(tb) / G, rel=1e-8)


def test_drag_coast_matches_closed_form(cfg, f15):
    other = cfg.airframe.dry_mass_kg + f15.loaded_mass_kg
    cda = CD_CHECK * _area(cfg)
    a = sizing.ascent(other, f15, cda)
    vac = sizing.ascent(other, f15)
    assert a.apogee_m < vac.apogee_m and a.burnout_velocity_m_s < vac.burnout_velocity_m_s
    m = a.burnout_mass_kg
    vt2 = 2 * m * G / (sizing.RHO0 * cda)
    coast = vt2 / (2 * G) * math.log1p(a.burnout_velocity_m_s**2 / vt2)
    assert a.apogee_m - a.burnout_height_m == pytest.approx(coast, rel=1e-7)


def test_drag_ascent_burn_against_independent_rk4(cfg, f15):
    other = cfg.airframe.dry_mass_kg + f15.loaded_mass_kg
    cda = CD_CHECK * _area(cfg)
    a = sizing.ascent(other, f15, cda)
    dt = 1e-4
    t, h, v = a.liftoff_time_s, 0.0, 0.0

    def acc(t, v):
        m = other + f15.mass_kg(t)
        return f15.thrust(t) / m - G - 0.5 * sizing.RHO0 * cda * v * abs(v) / m

    while t < f15.burn_time_s - 1e-12:
        s = min(dt, f15.burn_time_s - t)
        k1v, k1h = acc(t, v), v
        k2v, k2h = acc(t + s / 2, v + s / 2 * k1v), v + s / 2 * k1v
        k3v, k3h = acc(t + s / 2, v + s / 2 * k2v), v + s / 2 * k2v
        k4v, k4h = acc(t + s, v + s * k3v), v + s * k3v
        v += s / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        h += s / 6 * (k1h + 2 * k2h + 2 * k3h + k4h)
        t += s
    assert a.burnout_velocity_m_s == pytest.approx(v, rel=1e-5)
    assert a.burnout_height_m == pytest.approx(h, rel=1e-5)


def test_vacuum_landing_burn_against_rocket_equation(cfg, f15):
    other = cfg.airframe.dry_mass_kg + f15.casing_mass_kg
    sol = sizing.landing_ignition(other, f15)
    c = f15.total_impulse_ns / f15.propellant_mass_kg
    m0, m1 = other + f15.loaded_mass_kg, other + f15.casing_mass_kg
    dv = c * math.log(m0 / m1) - G * f15.burn_time_s
    assert sol.delta_v_m_s == pytest.approx(dv, rel=1e-12)
    assert sol.ignition_speed_m_s == pytest.approx(dv, rel=1e-12)

    def v_down(t):  # downward speed during the burn, from -dv at ignition
        return dv - (c * math.log(m0 / (other + f15.mass_kg(t))) - G * t)

    d = quad(v_down, 0.0, f15.burn_time_s, points=list(f15.time_s[1:-1]), limit=200, epsabs=1e-10)[0]
    assert sol.ignition_height_m == pytest.approx(d, rel=1e-7)
    r = sizing.landing_burn(other, f15, -dv)
    assert r.final_velocity_m_s == pytest.approx(0.0, abs=1e-7)


def test_drag_landing_ignition_ends_at_rest(cfg, f15):
    other = cfg.airframe.dry_mass_kg + f15.casing_mass_kg
    cda = 0.9 * _area(cfg)
    sol = sizing.landing_ignition(other, f15, cda, k=0.85)
    # the ignition state comes from a backward integration; the forward burn from it must end at rest on the
    # ground (both DOP853 at rtol 1e-10, so they agree to ~1e-10 m)
    r = sizing.landing_burn(other, f15, -sol.ignition_speed_m_s, cda, k=0.85)
    assert r.final_velocity_m_s == pytest.approx(0.0, abs=1e-6)
    assert -r.height_change_m == pytest.approx(sol.ignition_height_m, abs=1e-7)


@pytest.mark.parametrize("cda", [0.0, 0.004])
def test_fall_closed_forms_against_solve_ivp(cda):
    m = 0.7
    sol = solve_ivp(
        lambda t, y: [-y[1], G - 0.5 * sizing.RHO0 * cda * y[1] ** 2 / m],
        (0.0, 4.0),
        [0.0, 0.0],
        rtol=1e-11,
        atol=1e-11,
        dense_output=True,
    )
    for t in (1.0, 2.5, 4.0):
        drop, speed = -sol.sol(t)[0], sol.sol(t)[1]
        assert sizing.fall_to_height(m, drop, cda) == pytest.approx(speed, rel=1e-7)
        assert sizing.fall_height_for_speed(m, speed, cda) == pytest.approx(drop, rel=1e-7)


# ---------------------------------------------------------------- documented margins (docs/vehicle.md)


def test_reference_vehicle_lifts_off_cleanly(cfg, f15):
    # the ballasted vehicle (docs/vehicle.md, "Landing trade") is slow off the pad, but clean: the second trade
    # point (0.97 kg) leaves an average thrust of 1.26 x the liftoff weight and 1.17 x the weight on the last of
    # the sustain
    m0 = cfg.airframe.dry_mass_kg + 2 * f15.loaded_mass_kg
    a = sizing.ascent(cfg.airframe.dry_mass_kg + f15.loaded_mass_kg, f15)
    assert a.liftoff_mass_kg == pytest.approx(m0)
    assert a.liftoff_time_s < 0.20  # inside the initial ramp, before 2 % of the impulse
    assert f15.impulse(a.liftoff_time_s) < 0.02 * f15.total_impulse_ns
    assert f15.average_thrust_n / (m0 * G) > 1.25
    # thrust stays above weight from liftoff to the final tail-off, and above 1.15 x weight after the ramp
    ts = np.linspace(a.liftoff_time_s + 1e-3, 3.35, 500)
    w = (cfg.airframe.dry_mass_kg + f15.loaded_mass_kg + f15.mass_kg(ts)) * G
    assert np.all(f15.thrust(ts) > w)
    late = ts > 0.3
    assert np.all(f15.thrust(ts[late]) > 1.15 * w[late])


def test_reference_vehicle_landing_burn_about_cancels_the_fall(cfg, f15, aero):
    # the landing trade: the ballast makes the landing burn about cancel the fall from the 1-D apogee. The reference
    # sits a little on the shortfall side in 1-D (-0.5 m/s with drag): the campaign lands most where the 1-D surplus
    # is -1.5 to 0 m/s, because the 3-D coast tumbles and falls with more drag than the 1-D tail-first model
    # (docs/guidance.md, "What decides a landing")
    d = cfg.landing_motor.ignition_delay_s
    vac = sizing.feasibility(cfg.airframe.dry_mass_kg, f15, f15, d)
    drag = sizing.feasibility(cfg.airframe.dry_mass_kg, f15, f15, d, aero, aero)
    assert not vac.feasible and vac.delta_v_surplus_m_s < drag.delta_v_surplus_m_s
    assert not drag.feasible and -1.0 < drag.delta_v_surplus_m_s < 0.0
    assert -2.0 < drag.apogee_margin_m < 0.0 and 25.0 < drag.ascent.apogee_m < 35.0
    # the vertical solution really lands: a forward burn from its ignition state ends at rest on the ground
    other = cfg.airframe.dry_mass_kg + f15.casing_mass_kg
    vert = drag.vertical
    r = sizing.landing_burn(other, f15, -vert.ignition_speed_m_s, aero, k=1.0, h0_m=vert.ignition_height_m)
    assert r.final_velocity_m_s == pytest.approx(0.0, abs=1e-5)
    assert vert.ignition_height_m + r.height_change_m == pytest.approx(0.0, abs=1e-4)
    # the shortfall is the fall's speed at that height beyond the vertical burn's ignition speed
    v_arr = sizing.fall_speed_at(drag.landing_mass_kg, drag.ascent.apogee_m, vert.ignition_height_m, aero)
    assert v_arr - vert.ignition_speed_m_s == pytest.approx(-drag.delta_v_surplus_m_s, rel=1e-9)
    # with drag: falling on from the command state for the delay reaches the ignition height at the fall's speed
    m = drag.landing_mass_kg
    sol = solve_ivp(
        lambda t, y: [y[1], -G + aero.force_n(y[1], y[0]) / m],
        (0.0, d),
        [drag.command_height_m, -drag.command_speed_m_s],
        rtol=1e-11,
        atol=1e-11,
    )
    assert sol.y[0, -1] == pytest.approx(vert.ignition_height_m, abs=1e-6)
    assert -sol.y[1, -1] == pytest.approx(v_arr, abs=1e-6)
    assert drag.command_height_m < drag.ascent.apogee_m


def _scaled(motor, s):
    f = np.array(motor.thrust_n) * s
    return dataclasses.replace(motor, thrust_n=f, cum_impulse_ns=cumulative_impulse(motor.time_s, f))


def test_reference_vehicle_motor_dispersion_is_the_limit(cfg, f15, aero):
    # the documented limitation of the trade: in 1-D a 2 % weak landing motor is a larger shortfall, a 2 % strong
    # one a surplus to shed by coning (docs/vehicle.md); the fire instant must hedge between them
    d = cfg.landing_motor.ignition_delay_s
    md = cfg.airframe.dry_mass_kg
    weak = sizing.feasibility(md, f15, _scaled(f15, 0.98), d, aero, aero)
    assert not weak.feasible and weak.delta_v_surplus_m_s < 0.0
    strong = sizing.feasibility(md, f15, _scaled(f15, 1.02), d, aero, aero)
    assert strong.feasible and 0.0 < strong.delta_v_surplus_m_s < 1.0 and math.degrees(strong.tilt_rad) < 15.0
    nominal = sizing.feasibility(md, f15, f15, d, aero, aero)
    assert weak.delta_v_surplus_m_s < nominal.delta_v_surplus_m_s < strong.delta_v_surplus_m_s
    assert sizing.scaled_motor(f15, 1.1).total_impulse_ns == pytest.approx(
        _scaled(f15, 1.1).total_impulse_ns, rel=1e-12
    )
    # the unballasted vehicle of the first sizing (0.55 kg) tolerated a +/-10 % pair with drag
    hot, low = _scaled(f15, 1.10), _scaled(f15, 0.90)
    assert sizing.feasibility(0.55, hot, low, d, aero, aero).feasible


def test_heavier_vehicle_has_less_surplus(f15):
    s = [sizing.feasibility(m, f15, f15).delta_v_surplus_m_s for m in (0.45, 0.55, 0.65)]
    assert s[0] > s[1] > s[2] > 0.0


# ---------------------------------------------------------------- the sizing's drag is the plant's aerodynamics


def test_aero_drag_is_the_plants_axial_force(cfg, aero):
    from vtvl_common.atmosphere import isa
    from vtvl_common.vehicle.aero import AP_L_TOTAL, aero_forces_moments, axial_force_coefficient

    atm = cfg.atmosphere
    assert aero.base_altitude_m == pytest.approx(
        atm.pad_altitude_m + 0.2215, abs=1e-4
    )  # CG on the pad (docs/vehicle.md)
    for v, h in [(30.0, 0.0), (12.0, 80.0), (-25.0, 60.0), (-45.0, 5.0)]:
        alt = aero.base_altitude_m + h  # pad altitude + CG on the pad + height
        _t, _p, rho, a_snd, mu = isa(alt, atm.sea_level_pressure_pa, atm.sea_level_temperature_k)
        # drag opposes the motion: down while climbing, up while falling (tail-first, alpha = 180 deg)
        f = aero.force_n(v, h)
        assert math.copysign(1.0, f) == -math.copysign(1.0, v)
        alpha = 0.0 if v > 0 else math.pi
        ca = axial_force_coefficient(alpha, abs(v) / a_snd, rho * abs(v) * aero.params[AP_L_TOTAL] / mu, aero.params)
        assert f == pytest.approx(-0.5 * rho * v * abs(v) * _area(cfg) * abs(ca), rel=1e-12)
        # the 6-DOF call with the vehicle's CG anywhere gives the same axial force and no lateral force
        for cg in (0.1, 0.3):
            fb, _mb = aero_forces_moments(np.array([0.0, 0.0, v]), np.zeros(3), rho, a_snd, mu, cg, aero.params)
            assert fb[2] == pytest.approx(f, rel=1e-14) and fb[0] == 0.0 and fb[1] == 0.0
    # the figures of docs/aero.md: ~0.31 nose-first at 30 m/s, ~1.05 tail-first
    assert aero.axial_coefficient(30.0, 0.0) == pytest.approx(0.314, abs=0.005)
    assert aero.axial_coefficient(-30.0, 0.0) == pytest.approx(1.05, abs=0.01)


class _PlainQuadratic:
    """Constant-CdA drag that is not a QuadraticDrag, so the sizing takes its numerical (general) paths."""

    def __init__(self, cda, rho=sizing.RHO0):
        self.cda, self.rho = cda, rho

    def force_n(self, v, h):
        return -0.5 * self.rho * self.cda * v * abs(v)


def test_numerical_fall_and_burn_paths_match_closed_forms(cfg, f15):
    cda = 0.9 * _area(cfg)
    num, closed = _PlainQuadratic(cda), sizing.QuadraticDrag(cda)
    m = 0.694
    for top, h in [(116.0, 48.0), (80.0, 0.0), (30.0, 29.0)]:
        v_c = sizing.fall_to_height(m, top - h, cda)
        assert sizing.fall_speed_at(m, top, h, closed) == pytest.approx(v_c, rel=1e-12)
        assert sizing.fall_speed_at(m, top, h, num) == pytest.approx(v_c, rel=1e-8)
        assert sizing.fall_top_for_state(m, h, v_c, num) == pytest.approx(top, abs=1e-6)
    vt = math.sqrt(2 * m * G / (sizing.RHO0 * cda))
    assert sizing.fall_top_for_state(m, 40.0, 1.01 * vt, num) == math.inf
    other = cfg.airframe.dry_mass_kg + f15.casing_mass_kg
    a = sizing.landing_ignition(other, f15, num, k=0.85)
    b = sizing.landing_ignition(other, f15, cda, k=0.85)
    assert a == b  # a float CdA and any constant-CdA object take the same (backward-integration) path
    # a vehicle with a surplus, so both paths solve for the tilt
    fa = sizing.feasibility(0.85, f15, f15, 0.1, _PlainQuadratic(0.5 * _area(cfg)), num)
    fb = sizing.feasibility(0.85, f15, f15, 0.1, 0.5 * _area(cfg), cda)
    assert fa.feasible and fb.feasible
    assert fa.up_fraction == pytest.approx(fb.up_fraction, rel=1e-7)
    assert fa.required_apogee_m == pytest.approx(fb.required_apogee_m, rel=1e-7)
    assert fa.command_height_m == pytest.approx(fb.command_height_m, abs=1e-5)
    assert fa.command_speed_m_s == pytest.approx(fb.command_speed_m_s, abs=1e-5)


def test_aero_landing_ignition_ends_at_rest_on_the_ground(cfg, f15, aero):
    other = cfg.airframe.dry_mass_kg + f15.casing_mass_kg
    for k in (1.0, 0.85):
        sol = sizing.landing_ignition(other, f15, aero, k=k)
        assert sol.ignition_speed_m_s > sol.delta_v_m_s  # drag helps the burn
        r = sizing.landing_burn(other, f15, -sol.ignition_speed_m_s, aero, k=k, h0_m=sol.ignition_height_m)
        assert r.final_velocity_m_s == pytest.approx(0.0, abs=1e-6)
        assert sol.ignition_height_m + r.height_change_m == pytest.approx(0.0, abs=1e-6)


def _plant_ballistic_flight(cfg):
    """Fly the 6-DOF plant with no commands and no landing burn: (liftoff t, apogee event, descent samples)."""
    from vtvl_sim.plant import Plant

    plant = Plant.from_config(cfg, CONFIG, seed=0)
    events, down = {}, []
    while True:
        out = plant.step(np.zeros(3), False)
        for e in out.events:
            events[e.name] = e
        tr = out.truth
        assert np.all(tr.p_n[:2] == 0.0) and abs(tr.q_nb[0]) == 1.0  # perfectly vertical, no rotation
        if "apogee" in events and not out.done:
            down.append((tr.p_n[2], -tr.v_n[2]))
        if out.done:
            return events, np.array(down)


@pytest.mark.parametrize("aero_on", [True, False])
def test_sizing_matches_6dof_plant_in_vertical_flight(cfg, f15, aero, aero_on):
    """The 1-D sizing and the 6-DOF plant agree on a vertical flight (no wind, no commands, no landing burn).

    In perfectly vertical flight the plant has no lateral force, no moment and no rotation; its mass and
    thrust are those of the sizing (massprops: propellant in proportion to impulse), its aero force is
    AeroDrag's. The plant's position is the centre of mass, which sits on the pad at ``cg(t)`` until liftoff
    (the CG climbs ~0.1 mm inside the airframe while the motor burns on the pad), so the sizing's height is
    the plant's CG height minus the CG height at liftoff. What remains is the plant's fixed-step RK4
    (2 ms) against DOP853 at 1e-10: measured 4e-5 m on the apogee (3.5e-7), 6e-7 s on its time, and it
    vanishes (< 1e-8 m) at a 1 ms step. The tolerances (1 mm, 0.1 ms, 1e-5 on the fall speed) are well
    above that and far below what a model difference would give: 1 % on C_A moves the apogee by ~0.12 m.
    """
    from vtvl_common.vehicle.massprops import mass_properties, massprops_params

    c = dataclasses.replace(cfg, aero_enabled=aero_on)
    assert c.wind.speed_m_s == 0.0
    drag = aero if aero_on else None
    other = c.airframe.dry_mass_kg + f15.loaded_mass_kg
    a = sizing.ascent(other, f15, drag)
    events, down = _plant_ballistic_flight(c)
    hold = c.integration.pad_hold_s
    assert events["liftoff"].t_s - hold == pytest.approx(a.liftoff_time_s, abs=1e-7)
    mp = massprops_params(c.airframe, f15, c.ascent_motor.aft_end_from_tail_m, f15, c.landing_motor.aft_end_from_tail_m)
    cg_lo = mass_properties(f15.impulse(a.liftoff_time_s), 0.0, mp)[1]
    assert cg_lo - mass_properties(0.0, 0.0, mp)[1] == pytest.approx(1.44e-4, rel=0.2)  # the on-pad CG climb
    z_lo = cg_lo + c.legs.tip_below_tail_m  # the CG height at liftoff: the feet on the pad
    h_ap = events["apogee"].values["altitude_m"] - z_lo
    assert h_ap == pytest.approx(a.apogee_m, abs=1e-3)
    assert events["apogee"].t_s - hold == pytest.approx(a.apogee_time_s, abs=1e-4)
    assert events["ascent_burnout"].values["vertical_speed_m_s"] == pytest.approx(a.burnout_velocity_m_s, rel=1e-5)
    # fall speed at the descent's ticks, from the sizing's apogee (>= 10 m below it: near the top
    # dv/v = dh_apogee / (2 drop) magnifies the ~4e-5 m apogee residual)
    m_fall = c.airframe.dry_mass_kg + f15.casing_mass_kg + f15.loaded_mass_kg
    sel = down[(down[:, 0] - z_lo > 1.0) & (a.apogee_m - (down[:, 0] - z_lo) > 10.0)]
    assert len(sel) > 40  # the descent ticks from 1 m above the pad to 10 m below the 34 m apogee
    for z, v in sel[::10]:
        assert v == pytest.approx(sizing.fall_speed_at(m_fall, a.apogee_m, z - z_lo, drag), rel=1e-5)
    if aero_on:  # the old sizing assumption (Cd 0.5 / 0.9) is 0.2 m off the plant at this 34 m apogee (100x the
        # tolerance above; 5 m at the unballasted vehicle's 116 m)
        assert sizing.ascent(other, f15, CD_CHECK * _area(cfg)).apogee_m < h_ap - 0.1

"""The plant end to end: powered ascent vs an independent 1-D integration, pad/liftoff, motors, sensors."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vtvl_common.vehicle.config import IntegrationConfig, VehicleConfig
from vtvl_sim.plant import G0, Plant

#: these checks start the motor at t = 0 (no pad hold), as their references do
IGNITE_AT_ZERO = IntegrationConfig(pad_hold_s=0.0)

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"
ENG = CONFIG_DIR / "motors" / "Estes_F15.eng"


def _read_eng(path: Path):
    """Independent minimal RASP reader: (propellant kg, total kg, times s, thrusts N)."""
    rows = [ln.split(";")[0].strip() for ln in path.read_text().splitlines()]
    rows = [r for r in rows if r]
    head = rows[0].split()
    pts = np.array([[float(v) for v in r.split()] for r in rows[1:]])
    t, f = pts[:, 0], pts[:, 1]
    if t[0] > 0.0:
        t, f = np.r_[0.0, t], np.r_[0.0, f]
    return float(head[4]), float(head[5]), t, f


def _vacuum_cfg(landing: bool = False, **integ) -> VehicleConfig:
    cfg = VehicleConfig(aero_enabled=False, integration=IGNITE_AT_ZERO)
    return replace(
        cfg,
        landing_motor=replace(cfg.landing_motor, enabled=landing),
        integration=replace(cfg.integration, **integ),
    )


def _fly(plant: Plant, fire_at_s: float | None = None):
    outs = []
    while not plant.done:
        t = plant.time_s
        outs.append(plant.step(np.zeros(3), fire_at_s is not None and t >= fire_at_s - 1e-9))
    return outs


def test_vertical_ascent_matches_independent_1d_integration():
    cfg = _vacuum_cfg()
    plant = Plant.from_config(cfg, CONFIG_DIR, seed=0)
    z0 = plant.initial_output().truth.p_n[2]
    outs = _fly(plant)
    events = {e.name: e for o in outs for e in o.events}

    m_prop, m_loaded, t_c, f_c = _read_eng(ENG)
    total = np.trapezoid(f_c, t_c)
    m_dry = cfg.airframe.dry_mass_kg + (m_loaded - m_prop)

    def thrust(t):
        return np.interp(t, t_c, f_c, left=0.0, right=0.0)

    def mass(imp):
        return m_dry + m_prop * (1.0 - imp / total)

    # phase 1: on the pad until thrust = weight
    def pad(t, y):
        return [thrust(t)]

    def lift(t, y):
        return thrust(t) - mass(y[0]) * G0

    lift.terminal, lift.direction = True, 1
    r1 = solve_ivp(pad, (0.0, 1.0), [0.0], events=lift, rtol=1e-12, atol=1e-12, max_step=1e-3)
    t_lift = r1.t_events[0][0]
    imp_lift = r1.y_events[0][0][0]

    # phase 2: vertical flight to apogee
    def fly(t, y):
        _z, v, imp = y
        f = thrust(t)
        return [v, f / mass(imp) - G0, f]

    def apogee(t, y):
        return y[1]

    apogee.terminal, apogee.direction = True, -1
    r2 = solve_ivp(fly, (t_lift, 30.0), [0.0, 0.0, imp_lift], events=apogee, rtol=1e-11, atol=1e-11, max_step=2e-3)
    t_ap, z_ap = r2.t_events[0][0], r2.y_events[0][0][0]

    assert events["liftoff"].t_s == pytest.approx(t_lift, abs=1e-5)
    # observed agreement ~1e-6 (RK4 at 2 ms with the curve's interior kinks inside steps)
    assert events["apogee"].values["altitude_m"] - z0 == pytest.approx(z_ap, rel=1e-5)
    assert events["apogee"].t_s == pytest.approx(t_ap, rel=1e-5)
    # delivered impulse after burnout = trapezoid integral of the curve (exact by construction)
    after = next(o for o in outs if o.t_s > t_c[-1] + 0.05)
    assert after.actuators.impulse_ascent_ns == pytest.approx(total, rel=1e-12)
    assert after.truth.mass_kg == pytest.approx(m_dry, rel=1e-12)
    assert events["ascent_burnout"].t_s == pytest.approx(t_c[-1], abs=1e-12)
    # in flight the accelerometer's truth is thrust/mass along body z
    for o in outs[20:150:13]:
        t = o.truth.t_s
        assert o.truth.specific_force_b[2] * o.truth.mass_kg == pytest.approx(thrust(t), rel=1e-9)


def test_pad_until_thrust_exceeds_weight():
    cfg = _vacuum_cfg()
    plant = Plant.from_config(cfg, CONFIG_DIR, seed=0)
    outs = _fly(plant)
    t_lift = next(e.t_s for o in outs for e in o.events if e.name == "liftoff")
    assert sum(e.name == "liftoff" for o in outs for e in o.events) == 1
    lift = next(e for o in outs for e in o.events if e.name == "liftoff")
    assert lift.values["thrust_n"] == pytest.approx(lift.values["weight_n"], rel=1e-6)  # located crossing
    for o in outs:
        if o.truth.t_s <= t_lift:
            assert o.truth.on_pad
            np.testing.assert_array_equal(o.truth.v_n, 0.0)
            np.testing.assert_allclose(o.truth.specific_force_b, [0.0, 0.0, G0], atol=1e-12)
            # thrust below weight on the pad
            assert o.actuators.thrust_ascent_n <= o.truth.mass_kg * G0 + 1e-9
        else:
            assert not o.truth.on_pad


def test_too_heavy_never_lifts_off_and_times_out():
    cfg = _vacuum_cfg(max_time_s=5.0)
    cfg = replace(cfg, airframe=replace(cfg.airframe, dry_mass_kg=3.0))  # 26.75 N peak < 3.04 kg * g
    plant = Plant.from_config(cfg, CONFIG_DIR, seed=0)
    outs = _fly(plant)
    names = [e.name for o in outs for e in o.events]
    assert "liftoff" not in names
    assert names[-1] == "flight_end" and outs[-1].events[-1].values["reason"] == "timeout"
    assert outs[-1].events[-1].values["verdict"] == "timeout"
    assert plant.time_s == pytest.approx(5.0)
    # the feet stay on the ground while the CG moves up as the propellant burns
    for o in outs:
        assert o.truth.p_n[2] == pytest.approx(o.truth.cg_from_tail_m + cfg.legs.tip_below_tail_m, abs=1e-12)
    assert outs[-1].truth.cg_from_tail_m > outs[0].truth.cg_from_tail_m
    np.testing.assert_array_equal(outs[-1].truth.v_n, 0.0)


def test_landing_motor_fires_after_delay_and_latches():
    cfg = _vacuum_cfg(landing=True)
    plant = Plant.from_config(cfg, CONFIG_DIR, seed=0)
    outs = []
    for _k in range(300):
        t = plant.time_s
        outs.append(plant.step(np.zeros(3), 2.0 - 1e-9 <= t))  # fire from t = 2.0 s on, every tick
    ev = [e for o in outs for e in o.events]
    fire = [e for e in ev if e.name == "landing_fire_command"]
    ign = [e for e in ev if e.name == "landing_ignition"]
    assert len(fire) == 1 and fire[0].t_s == pytest.approx(2.0)
    assert len(ign) == 1 and ign[0].t_s == pytest.approx(2.0 + cfg.landing_motor.ignition_delay_s)
    by_t = {round(o.t_s, 6): o for o in outs}
    assert by_t[2.1].actuators.thrust_landing_n == 0.0
    _, _, t_c, f_c = _read_eng(ENG)
    assert by_t[2.12].actuators.thrust_landing_n == pytest.approx(np.interp(0.02, t_c, f_c), rel=1e-12)
    burn = [e for e in ev if e.name == "landing_burnout"]
    assert len(burn) == 1 and burn[0].t_s == pytest.approx(2.1 + t_c[-1])


def test_sensor_sample_instants_and_pad_accelerometer():
    cfg = VehicleConfig()
    cfg = replace(cfg, integration=replace(cfg.integration, pad_hold_s=10.0))
    plant = Plant.from_config(cfg, CONFIG_DIR, seed=3)
    imu, baro = [], []
    for _ in range(100):
        o = plant.step(np.zeros(3), False)
        imu += o.imu
        baro += o.baro
    np.testing.assert_allclose([s.t_s for s in imu], np.arange(1, 401) / 200.0, atol=1e-12)
    np.testing.assert_allclose([s.t_s for s in baro], np.arange(1, 101) / 50.0, atol=1e-12)
    acc = np.array([s.accel_m_s2 for s in imu])
    sd = cfg.imu.accel_noise_std_m_s2
    expect = np.array([0.0, 0.0, G0]) + plant.imu_model.accel_bias_b  # fixed + this run's turn-on bias
    assert np.all(np.abs(acc.mean(axis=0) - expect) < 5 * sd / np.sqrt(len(acc)))


def test_reproducible_from_seed():
    def run(seed):
        plant = Plant.from_config(VehicleConfig(), CONFIG_DIR, seed=seed)
        return [o for o in (plant.step(np.array([0.01, -0.005, 0.001]), False) for _ in range(100))]

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a[-1].truth.p_n, b[-1].truth.p_n)
    np.testing.assert_array_equal(
        np.array([s.accel_m_s2 for s in a[-1].imu]), np.array([s.accel_m_s2 for s in b[-1].imu])
    )
    assert not np.array_equal(np.array([s.accel_m_s2 for s in a[-1].imu]), np.array([s.accel_m_s2 for s in c[-1].imu]))


def test_ballistic_default_flight_touches_down():
    plant = Plant.from_config(VehicleConfig(), CONFIG_DIR, seed=1)
    outs = _fly(plant)
    names = [e.name for o in outs for e in o.events]
    assert names[-1] == "flight_end"
    end = outs[-1].events[-1]
    assert end.values["verdict"] == "crashed" and end.values["reason"] == "strike"
    td = next(e for o in outs for e in o.events if e.name == "touchdown")
    assert td.values["speed_m_s"] > 20.0
    # drag: lower apogee than in vacuum
    vac = _fly(Plant.from_config(_vacuum_cfg(landing=True), CONFIG_DIR, seed=1))
    ap = next(e.values["altitude_m"] for o in outs for e in o.events if e.name == "apogee")
    ap_vac = next(e.values["altitude_m"] for o in vac for e in o.events if e.name == "apogee")
    assert ap < ap_vac


def test_landing_fire_instant_inside_the_tick():
    """A fire command with an offset fires the igniter at t_k + offset; the ignition delay runs from there (the
    instant is not rounded to the 20 ms grid)."""
    cfg = _vacuum_cfg(landing=True)
    plant = Plant.from_config(cfg, CONFIG_DIR, seed=0)
    events = []
    for k in range(200):
        fire = k >= 100
        events += plant.step(np.zeros(3), fire, 0.0137 if fire else 0.0).events
    fire_ev = next(e for e in events if e.name == "landing_fire_command")
    ign = next(e for e in events if e.name == "landing_ignition")
    assert fire_ev.t_s == pytest.approx(2.0137, abs=1e-12)
    assert ign.t_s == pytest.approx(2.0137 + cfg.landing_motor.ignition_delay_s, abs=1e-12)

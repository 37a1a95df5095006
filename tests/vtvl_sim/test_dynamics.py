"""Rigid-body dynamics and mass properties, against conservation laws and analytic solutions."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from vtvl_common.quaternion import from_axis_angle, to_rotmat
from vtvl_common.vehicle.config import IntegrationConfig, VehicleConfig
from vtvl_common.vehicle.massprops import mass_properties, massprops_params
from vtvl_sim import dynamics as dyn
from vtvl_sim.plant import G0, Plant

#: these checks start the motor at t = 0 (no pad hold), as their references do
IGNITE_AT_ZERO = IntegrationConfig(pad_hold_s=0.0)


def _vacuum_cfg(**integ) -> VehicleConfig:
    """Vacuum, no legs: the airframe alone meets the ground (its contact geometry is what the touchdown checks
    here test; the legs are tested in test_contact.py)."""
    cfg = VehicleConfig(aero_enabled=False, integration=IGNITE_AT_ZERO)
    return replace(cfg, integration=replace(cfg.integration, **integ), legs=replace(cfg.legs, count=0))


def _angular_momentum_n(plant: Plant) -> np.ndarray:
    x = plant.state
    t = plant.initial_output().truth  # current truth (mass properties at the current time)
    it, _, ia = t.inertia_b_kg_m2
    j = plant.cfg.wheel.inertia_kg_m2
    w = x[dyn.SL_W]
    h_b = np.array([it * w[0], it * w[1], ia * w[2] + j * x[dyn.IX_WS]])
    return to_rotmat(x[dyn.SL_Q]) @ h_b


def _rot_energy(plant: Plant) -> float:
    x = plant.state
    it, _, ia = plant.initial_output().truth.inertia_b_kg_m2
    j = plant.cfg.wheel.inertia_kg_m2
    w = x[dyn.SL_W]
    ws = x[dyn.IX_WS]
    # platform (inertia without the rotor's axial part) + rotor
    return 0.5 * (it * (w[0] ** 2 + w[1] ** 2) + (ia - j) * w[2] ** 2) + 0.5 * j * (w[2] + ws) ** 2


@pytest.mark.parametrize("wheel_speed", [0.0, 400.0])
def test_torque_free_tumbling_conserves_momentum_and_energy(wheel_speed):
    plant = Plant(_vacuum_cfg(max_time_s=20.0), None, None, seed=0, gravity_m_s2=0.0)
    q0 = from_axis_angle(np.array([0.3, -0.5, 0.8]), 0.7)
    plant.set_state([0, 0, 100.0], [0, 0, 0], q0, [2.0, -1.5, 4.0], wheel_speed_rad_s=wheel_speed)
    h0 = _angular_momentum_n(plant)
    e0 = _rot_energy(plant)
    max_qerr = 0.0
    while plant.time_s < 10.0 - 1e-9:
        out = plant.step(np.zeros(3), False)
        max_qerr = max(max_qerr, abs(np.linalg.norm(out.truth.q_nb) - 1.0))
    assert plant.time_s == pytest.approx(10.0)
    h1 = _angular_momentum_n(plant)
    assert np.linalg.norm(h1 - h0) <= 1e-6 * np.linalg.norm(h0)
    assert abs(_rot_energy(plant) - e0) <= 1e-6 * e0
    assert max_qerr < 1e-12
    # the body really tumbled (the test is not trivially satisfied)
    assert abs(plant.state[dyn.IX_W] - 2.0) > 0.1


def test_wheel_torque_is_internal_momentum_conserved():
    """A wheel torque moves momentum between wheel and body; the total in n is unchanged.

    Axisymmetric body, no external torque: ``(omega x H)_z = 0``, so ``(I_a - J) omega_dot_z = u`` and
    ``Omega_dot = -u/J - omega_dot_z = -(u/J) (1 + J/(I_a - J))``, both constant while the torque acts.
    The command of tick 0 reaches the wheel after ``wheel.delay_s``, so over 100 ticks (2 s) it acts for
    ``2 - delay`` s: with u = 0.002 N m, J = 2.2e-5 kg m^2 and I_a = 4.87e-4 kg m^2 (no motors) the wheel
    ends at about -190 rad/s and the body's roll rate rises from 1.0 to about 9.6 rad/s.
    """
    plant = Plant(_vacuum_cfg(max_time_s=20.0), None, None, seed=0, gravity_m_s2=0.0)
    w0 = np.array([0.5, 0.2, 1.0])
    plant.set_state([0, 0, 100.0], [0, 0, 0], from_axis_angle(np.array([1.0, 0, 0]), 0.4), w0)
    h0 = _angular_momentum_n(plant)
    u = 0.002
    for _ in range(100):
        plant.step(np.array([0.0, 0.0, u]), False)
    x = plant.state
    j = plant.cfg.wheel.inertia_kg_m2
    ia = plant.initial_output().truth.inertia_b_kg_m2[2]
    dt_on = 100 * plant.tick_s - plant.cfg.wheel.delay_s
    assert x[dyn.IX_WS] == pytest.approx(-(u / j) * dt_on * (1.0 + j / (ia - j)), rel=1e-9)
    assert x[dyn.IX_W + 2] == pytest.approx(w0[2] + u * dt_on / (ia - j), rel=1e-9)
    assert np.linalg.norm(_angular_momentum_n(plant) - h0) <= 1e-6 * np.linalg.norm(h0)


def _geometry():
    af = VehicleConfig().airframe
    return 0.5 * af.body_diameter_m, af.body_length_m, af.body_length_m + af.nose_length_m


@pytest.mark.parametrize("tilt", [0.0, 0.3, 0.5 * math.pi])
def test_free_fall_matches_analytic_and_touchdown_located(tilt):
    """Upright: the tail point touches; tilted: the lowest point of the tail rim; horizontal: the tube."""
    q0 = from_axis_angle(np.array([1.0, 1.0, 0.0]), tilt)
    p0 = np.array([1.0, -2.0, 30.0])
    v0 = np.array([0.5, -1.0, 4.0])
    plant = Plant(_vacuum_cfg(), None, None, seed=0)
    plant.set_state(p0, v0, q0, [0, 0, 0])
    cg = plant.initial_output().truth.cg_from_tail_m
    assert cg == pytest.approx(VehicleConfig().airframe.dry_cg_from_tail_m)
    while not plant.done:
        out = plant.step(np.zeros(3), False)
        if not out.done:
            t = out.truth.t_s
            expect_p = p0 + v0 * t + 0.5 * np.array([0, 0, -G0]) * t * t
            np.testing.assert_allclose(out.truth.p_n, expect_p, atol=1e-9)
            np.testing.assert_allclose(out.truth.v_n, v0 + np.array([0, 0, -G0]) * t, atol=1e-9)
            np.testing.assert_allclose(out.truth.specific_force_b, 0.0, atol=1e-12)
    td = [e for e in out.events if e.name == "touchdown"]
    assert len(td) == 1
    # lowest point of the tail rim: z(t) - cg cos(tilt) - R sin(tilt) = 0 (for tilt = 90 deg: z - R)
    radius, _lb, _lt = _geometry()
    zc = p0[2] - cg * math.cos(tilt) - radius * math.sin(tilt)
    t_star = (v0[2] + math.sqrt(v0[2] ** 2 + 2.0 * G0 * zc)) / G0
    assert abs(td[0].t_s - t_star) <= 1e-6
    assert out.truth.t_s == td[0].t_s
    assert td[0].values["vertical_speed_m_s"] == pytest.approx(v0[2] - G0 * t_star, abs=1e-5)
    # no rotation: the contact point moves with the CG
    assert td[0].values["contact_vertical_speed_m_s"] == pytest.approx(v0[2] - G0 * t_star, abs=1e-5)
    if tilt < 1.0:
        assert td[0].values["contact_from_tail_m"] == 0.0
    assert td[0].values["tilt_rad"] == pytest.approx(tilt, abs=1e-9)
    assert td[0].values["x_m"] == pytest.approx(p0[0] + v0[0] * t_star, abs=1e-6)


def test_inverted_drop_touches_down_on_the_nose_tip():
    """Nose down: the nose tip, ``L_b + L_n - cg`` below the CG, reaches the ground first."""
    plant = Plant(_vacuum_cfg(), None, None, seed=0)
    z0 = 5.0
    plant.set_state([0, 0, z0], [0, 0, 0], from_axis_angle(np.array([1.0, 0, 0]), math.pi), [0, 0, 0])
    cg = plant.initial_output().truth.cg_from_tail_m
    _r, _lb, lt = _geometry()
    events = []
    while not plant.done:
        events += plant.step(np.zeros(3), False).events
    td = [e for e in events if e.name == "touchdown"]
    assert len(td) == 1
    t_star = math.sqrt(2.0 * (z0 - (lt - cg)) / G0)
    assert abs(td[0].t_s - t_star) <= 1e-6
    assert td[0].values["contact_from_tail_m"] == pytest.approx(lt, abs=1e-12)
    assert td[0].values["contact_vertical_speed_m_s"] == pytest.approx(-G0 * t_star, abs=1e-5)


def test_touchdown_of_the_tail_while_the_cg_rises():
    """Rotating back upright near the ground with the CG rising: the tail rim still hits (gravity 0).

    Attitude = rotation about n x by ``theta(t) = theta0 + w t``; the tail rim's lowest point is at
    ``h(t) = z0 + v t - cg cos(theta) - R sin(theta)`` (theta > 0), velocity
    ``v + w (cg sin(theta) - R cos(theta))``.
    """
    from scipy.optimize import brentq

    plant = Plant(_vacuum_cfg(max_time_s=1.0), None, None, seed=0, gravity_m_s2=0.0)
    cg = plant.initial_output().truth.cg_from_tail_m
    radius, _lb, _lt = _geometry()
    th0, w, v = 0.5, -8.0, 0.05
    z0 = 0.01 + cg * math.cos(th0) + radius * math.sin(th0)
    plant.set_state([0, 0, z0], [0, 0, v], from_axis_angle(np.array([1.0, 0, 0]), th0), [w, 0, 0])

    def h(t):
        th = th0 + w * t
        return z0 + v * t - cg * math.cos(th) - radius * math.sin(th)

    t_star = brentq(h, 0.0, 0.05, xtol=1e-14)
    events = []
    while not plant.done:
        events += plant.step(np.zeros(3), False).events
    td = [e for e in events if e.name == "touchdown"]
    assert len(td) == 1
    assert abs(td[0].t_s - t_star) <= 1e-6
    th = th0 + w * t_star
    assert td[0].values["vertical_speed_m_s"] == pytest.approx(v, abs=1e-12)  # the CG rises
    assert td[0].values["contact_vertical_speed_m_s"] == pytest.approx(
        v + w * (cg * math.sin(th) - radius * math.cos(th)), abs=1e-5
    )
    assert td[0].values["contact_vertical_speed_m_s"] < 0.0


@pytest.mark.parametrize("v0,expect", [(-1.0, "now"), (1.0, "later")])
def test_touchdown_starting_below_ground_uses_the_contact_velocity(v0, expect):
    """Contact point 1 mm under the pad at the start: touchdown at once if it moves down, else at the crossing."""
    plant = Plant(_vacuum_cfg(), None, None, seed=0)
    cg = plant.initial_output().truth.cg_from_tail_m
    plant.set_state([0, 0, cg - 1e-3], [0, 0, v0])
    events = []
    while not plant.done:
        events += plant.step(np.zeros(3), False).events
    td = [e for e in events if e.name == "touchdown"]
    assert len(td) == 1
    if expect == "now":
        assert td[0].t_s == 0.0
    else:  # h(t) = -1e-3 + v0 t - g t^2 / 2 = 0, the later root (on the way down)
        t_star = (v0 + math.sqrt(v0 * v0 - 2.0 * G0 * 1e-3)) / G0
        assert abs(td[0].t_s - t_star) <= 1e-6


@pytest.mark.parametrize("v0", [-0.1, 0.5])
def test_touchdown_arming_after_liftoff(v0):
    """Not armed (just lifted off): a hop that never clears the 1 mm margin ends 1 mm under the pad; one that
    clears it ends at the ground."""
    plant = Plant(_vacuum_cfg(), None, None, seed=0)
    cg = plant.initial_output().truth.cg_from_tail_m
    h0 = 0.5e-3
    plant.set_state([0, 0, cg + h0], [0, 0, v0])
    plant._flags[dyn.FL_TOUCHDOWN_ARMED] = 0  # as right after liftoff
    plant._flags[dyn.FL_CONTACT_ARMED] = 0
    events = []
    while not plant.done:
        events += plant.step(np.zeros(3), False).events
    td = [e for e in events if e.name == "touchdown"]
    assert len(td) == 1
    h_td = -dyn.TOUCHDOWN_ARM_HEIGHT_M if v0 < 0 else 0.0
    # h0 + v0 t - g t^2 / 2 = h_td
    t_star = (v0 + math.sqrt(v0 * v0 + 2.0 * G0 * (h0 - h_td))) / G0
    assert abs(td[0].t_s - t_star) <= 1e-6


def test_apogee_located():
    plant = Plant(_vacuum_cfg(), None, None, seed=0)
    plant.set_state([0, 0, 10.0], [0, 0, 7.0])
    events = []
    while not plant.done:
        events += plant.step(np.zeros(3), False).events
    ap = [e for e in events if e.name == "apogee"]
    assert len(ap) == 1
    assert ap[0].t_s == pytest.approx(7.0 / G0, abs=1e-6)
    assert ap[0].values["altitude_m"] == pytest.approx(10.0 + 49.0 / (2 * G0), abs=1e-6)


def _cylinder_inertia_numeric(mass, radius, length, z_center, z_ref, n=60):
    """Transverse inertia of a solid cylinder about a transverse axis at z_ref, by midpoint quadrature."""
    # radial and axial quadrature of int (x^2 + (z - z_ref)^2) dm  (x^2 averaged over the disc: r^2/4 per ring)
    r = (np.arange(n) + 0.5) / n * radius
    z = z_center - 0.5 * length + (np.arange(n) + 0.5) / n * length
    rr, zz = np.meshgrid(r, z, indexing="ij")
    dm = rr  # ring area weight 2 pi r dr, normalised below
    x2 = 0.5 * rr**2  # mean of x^2 over a ring of radius r
    w = dm / dm.sum() * mass
    return float(np.sum(w * (x2 + (zz - z_ref) ** 2))), float(np.sum(w * rr**2))


def test_mass_properties_against_numeric_integration():
    class FakeMotor:
        diameter_m = 0.029
        length_m = 0.114
        casing_mass_kg = 0.042
        propellant_mass_kg = 0.060
        total_impulse_ns = 49.0

    af = VehicleConfig().airframe
    mp = massprops_params(af, FakeMotor, 0.0, FakeMotor, 0.2)
    for imp_a, imp_l in [(0.0, 0.0), (24.5, 0.0), (49.0, 10.0), (49.0, 49.0)]:
        m, cg, it, ia = mass_properties(imp_a, imp_l, mp)
        ma = 0.042 + 0.060 * (1 - imp_a / 49.0)
        ml = 0.042 + 0.060 * (1 - imp_l / 49.0)
        assert m == pytest.approx(af.dry_mass_kg + ma + ml, rel=1e-12)
        # centre of mass: zero first moment about it
        first = af.dry_mass_kg * (af.dry_cg_from_tail_m - cg) + ma * (0.057 - cg) + ml * (0.257 - cg)
        assert abs(first) < 1e-12
        ita, iaa = _cylinder_inertia_numeric(ma, 0.0145, 0.114, 0.057, cg)
        itl, ial = _cylinder_inertia_numeric(ml, 0.0145, 0.114, 0.257, cg)
        it_ref = af.dry_inertia_transverse_kg_m2 + af.dry_mass_kg * (af.dry_cg_from_tail_m - cg) ** 2 + ita + itl
        assert it == pytest.approx(it_ref, rel=1e-4)
        assert ia == pytest.approx(af.dry_inertia_axial_kg_m2 + iaa + ial, rel=1e-3)


def test_dynamics_derivative_matches_euler_equation_finite_difference():
    """xdot of the quaternion equals the finite-difference rate of q ⊗ exp(omega dt / 2)."""
    plant = Plant(_vacuum_cfg(), None, None, seed=0, gravity_m_s2=0.0)
    q = from_axis_angle(np.array([0.2, 0.9, -0.1]), 1.1)
    w = np.array([0.7, -0.3, 2.0])
    x = np.zeros(dyn.NX)
    x[dyn.SL_Q] = q
    x[dyn.SL_W] = w
    xdot = np.empty(dyn.NX)
    diag = np.empty(dyn.ND)
    dyn.evaluate(
        0.0, x, np.zeros(dyn.NU), np.zeros(3), False, plant._P, plant._MP, *plant._curves(), plant._aero_p, xdot, diag
    )
    h = 1e-6
    from vtvl_common.quaternion import exp_rotvec, mul

    fd = (mul(q, exp_rotvec(w * h)) - mul(q, exp_rotvec(-w * h))) / (2 * h)
    np.testing.assert_allclose(xdot[dyn.SL_Q], fd, atol=1e-8)
    # Euler's equation for an axisymmetric body (no wheel speed): wdot_z = 0, wdot_xy = (It - Ia)/It * ...
    it, ia = diag[dyn.DG_IT], diag[dyn.DG_IA]
    assert xdot[dyn.IX_W] == pytest.approx(-(ia - it) * w[1] * w[2] / it, rel=1e-12)
    assert xdot[dyn.IX_W + 1] == pytest.approx(-(it - ia) * w[2] * w[0] / it, rel=1e-12)
    assert xdot[dyn.IX_W + 2] == pytest.approx(0.0, abs=1e-15)

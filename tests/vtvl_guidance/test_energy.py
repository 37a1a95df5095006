"""The ascent's energy management: the apogee prediction, the ascent motor's estimate, the cap closing the loop."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from vtvl_guidance.config import AscentConfig
from vtvl_guidance.energy import AscentEnergy, predict_apogee
from vtvl_guidance.mission import ThrustEstimator
from vtvl_guidance.model import G, GuidanceModel

from vtvl_common.vehicle.config import VehicleConfig

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"
_UP = np.array([0.0, 0.0, 1.0])


def _model(aero: bool = True) -> GuidanceModel:
    return GuidanceModel.from_config(replace(VehicleConfig(), aero_enabled=aero), CONFIG_DIR)


def _reference_apogee(m: GuidanceModel, scale: float, k: float = 1.0, tau_keep: float = math.inf) -> float:
    """The same vertical flight from the pad by scipy's adaptive RK45 (a different integrator, the coast included in
    the ODE rather than in closed form): the prediction's integration and its pad and coast logic against it."""
    c = m.ascent_drag_coefficient
    z_pad = m.standing_cg_height(m.ascent_mass_cg(0.0)[1])
    burn = float(m.ascent.burn_time_s)

    def f(tau, y):
        z, v = y
        thrust = scale * float(m.ascent.thrust(tau)) if tau < burn else 0.0
        if tau < tau_keep:
            thrust *= k
        mass = m.ascent_mass_cg(min(tau, burn))[0]
        a = (thrust - c * v * abs(v)) / mass - G
        if z <= z_pad and v <= 0.0 and a < 0.0:
            a = 0.0
        return [v, a]

    top = lambda tau, y: y[1] if tau > 0.5 else 1.0  # noqa: E731  (apogee: the climb rate crosses zero)
    top.terminal, top.direction = True, -1
    sol = solve_ivp(f, (0.0, 30.0), [z_pad, 0.0], events=top, rtol=1e-9, atol=1e-9, max_step=0.005)
    return float(sol.y_events[0][0][0])


@pytest.mark.parametrize("scale,k", [(1.0, 1.0), (1.04, 1.0), (0.97, 1.0), (1.04, math.cos(math.radians(15.0)))])
def test_the_apogee_prediction_agrees_with_an_independent_integration(scale, k):
    m = _model()
    assert m.ascent_drag_coefficient > 0.0
    tau_keep = float(m.ascent.burn_time_s) - 0.5
    z_pad = m.standing_cg_height(m.ascent_mass_cg(0.0)[1])
    got = predict_apogee(m, z_pad, 0.0, 0.0, scale, k, tau_keep)
    assert got == pytest.approx(_reference_apogee(m, scale, k, tau_keep), abs=0.02)


def test_the_apogee_rises_with_the_impulse_and_falls_with_the_cone():
    """The signs the cap relies on: more impulse climbs higher, and a tilted (coned) thrust gives up height."""
    m = _model()
    z_pad = m.standing_cg_height(m.ascent_mass_cg(0.0)[1])
    scales = [0.96, 0.98, 1.0, 1.02, 1.04]
    ap = [predict_apogee(m, z_pad, 0.0, 0.0, s) for s in scales]
    assert np.all(np.diff(ap) > 0.5)  # a thrust-to-weight of ~1.3: 2 % of impulse is metres of apogee
    tilts = np.radians([0.0, 5.0, 10.0, 15.0, 20.0])
    ap_k = [predict_apogee(m, z_pad, 0.0, 0.0, 1.04, math.cos(t)) for t in tilts]
    assert np.all(np.diff(ap_k) < 0.0)
    # a hot motor coned at 20° until half a second before burnout ends lower than the nominal motor upright
    assert predict_apogee(m, z_pad, 0.0, 0.0, 1.04, math.cos(tilts[-1]), m.ascent.burn_time_s - 0.5) < ap[2]


def _pad_accel(m: GuidanceModel, scale: float, tau: float) -> float:
    """The accelerometer's axial specific force in vacuum: the pad's reaction reads 1 g until the thrust lifts the
    vehicle, then the thrust over the mass."""
    a = scale * float(m.ascent.thrust(tau)) / m.ascent_mass_cg(max(tau, 0.0))[0]
    return max(a, G)


@pytest.mark.parametrize("scale", [0.95, 1.0, 1.04])
def test_the_ascent_motor_is_estimated_from_the_accelerometer_through_the_pad_reaction(scale):
    """The estimator on the ascent motor: 1 g on the pad until liftoff (the reaction), then s T / m; it recovers the
    scale to 0.3 % and the ignition instant to 5 ms."""
    m = _model(aero=False)
    est = ThrustEstimator(m, onset_n=1.1 * m.ascent_mass_cg(0.0)[0] * G, motor="ascent")
    t_ig = m.t_ascent_ignition_s
    est.fired(t_ig)
    rng = np.random.default_rng(2)
    t = t_ig - 0.1
    while t < t_ig + 2.0:
        samples = []
        for _ in range(4):
            t += 0.005
            samples.append((t, np.array([0.0, 0.0, _pad_accel(m, scale, t - t_ig) + rng.normal(0, 0.05)])))
        est.update(samples, np.zeros(3), _UP, 1.0)
    assert est.ready
    assert est.t_ignition == pytest.approx(t_ig, abs=5e-3)
    assert est.scale == pytest.approx(scale, abs=0.003)


def test_the_motor_argument_is_checked():
    with pytest.raises(ValueError, match="motor must be"):
        ThrustEstimator(_model(), motor="sustainer")


def _fly(scale: float, cfg: AscentConfig) -> tuple[float, float, AscentEnergy]:
    """A vertical ascent in vacuum with the cap in the loop at 50 Hz: the thrust's vertical part is the fraction the
    cap asks for (the cone's mean), integrated at 1 ms; ``(apogee, least fraction asked, the cap)``."""
    m = _model(aero=False)
    energy = AscentEnergy(m, cfg)
    t_ig = m.t_ascent_ignition_s
    z_pad = m.standing_cg_height(m.ascent_mass_cg(0.0)[1])
    z, v, t, k, k_min = z_pad, 0.0, t_ig - 0.04, 1.0, 1.0
    while True:
        samples = []
        for _ in range(20):
            tau = t - t_ig
            thrust = scale * float(m.ascent.thrust(tau)) if tau >= 0.0 else 0.0
            mass = m.ascent_mass_cg(max(tau, 0.0))[0]
            a = k * thrust / mass - G
            if z <= z_pad and v <= 0.0 and a < 0.0:
                a = 0.0
            z += 0.001 * v + 0.5e-6 * a
            v += 0.001 * a
            t += 0.001
            if _ % 5 == 4:
                samples.append((t, np.array([0.0, 0.0, max(thrust / mass, G) if z <= z_pad + 1e-6 else thrust / mass])))
        if t > t_ig + m.ascent.burn_time_s and v <= 0.0:
            return z, k_min, energy
        k, _info = energy.step(t, z, v, samples, np.array([0.0, 0.0, v]), _UP)
        k_min = min(k_min, k)


def test_the_cap_takes_a_hot_motor_to_the_cap_and_leaves_a_weak_one_alone():
    cfg = AscentConfig()
    m = _model(aero=False)
    z_pad = m.standing_cg_height(m.ascent_mass_cg(0.0)[1])
    hot = predict_apogee(m, z_pad, 0.0, 0.0, 1.04)
    apogee, k_min, energy = _fly(1.04, cfg)
    assert energy.cap_m == pytest.approx(predict_apogee(m, z_pad, 0.0, 0.0, cfg.apogee_cap_scale))
    assert hot > energy.cap_m + 3.0  # uncapped, the hot motor would climb metres higher
    assert apogee == pytest.approx(energy.cap_m, abs=0.25)
    assert k_min < math.cos(math.radians(5.0))
    weak, k_weak, _e = _fly(0.97, cfg)
    assert k_weak == 1.0  # below the cap: nothing given up
    assert weak == pytest.approx(predict_apogee(m, z_pad, 0.0, 0.0, 0.97), abs=0.1)
    assert weak < energy.cap_m - 2.0


@pytest.mark.slow
def test_a_hot_ascent_motor_is_capped_in_the_whole_flight():
    """The mission in process (6-DOF plant, true state) with an ascent motor 4 % hot: guidance estimates it to 1 %
    and cones in the boost, and the plant's apogee comes to the cap (within the drag of the cone and the coast's
    tumble, which the vertical model leaves out) instead of the metres above it the motor would give upright."""
    from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process

    nom = VehicleConfig()
    plant = replace(nom, ascent_motor=replace(nom.ascent_motor, thrust_scale=1.04))
    cl = ClosedLoop(nom, "truth", "lqr_d_td", config_dir=CONFIG_DIR, guidance="trajectory")
    res = run_in_process(plant, 0, cl, config_dir=CONFIG_DIR)
    g = cl.guidance
    m = g.model
    z_pad = m.standing_cg_height(m.ascent_mass_cg(0.0)[1])
    assert g.energy.estimator.scale == pytest.approx(1.04, abs=0.01)
    cap = g.energy.cap_m
    apogee = float(np.max(res.p_n[:, 2]))
    assert predict_apogee(m, z_pad, 0.0, 0.0, 1.04) > cap + 3.0
    assert cap - 1.0 < apogee < cap + 0.3

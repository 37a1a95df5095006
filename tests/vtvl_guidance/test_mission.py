"""The mission core: phases from the IMU and the estimate, the thrust estimator, and a whole flight in process."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from vtvl_guidance.config import GuidanceConfig, PhaseConfig
from vtvl_guidance.mission import ThrustEstimator
from vtvl_guidance.model import G, GuidanceModel
from vtvl_guidance.phases import PHASES, PhaseMachine

from vtvl_common.vehicle.config import VehicleConfig

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"


def _vehicle(**airframe) -> VehicleConfig:
    v = VehicleConfig()
    return replace(v, airframe=replace(v.airframe, **airframe)) if airframe else v


def test_phase_sequence_from_accelerometer_and_velocity():
    pm = PhaseMachine(PhaseConfig())
    up = np.array([0.0, 0.0, 1.0])
    t = 0.0
    seq = []

    def tick(f_g, vz, n=4):
        nonlocal t
        t += 0.02
        seq.append(pm.step(t, [f_g * G * up] * n, np.array([0.0, 0.0, vz]), True, 10.0))

    for _ in range(10):
        tick(1.0, 0.0)  # on the pad: 1 g
    assert pm.phase == "PAD"
    for _ in range(50):
        tick(2.0, 5.0)  # thrust: 2 g
    assert pm.phase == "ASCENT"
    tick(0.1, 20.0)  # a single low sample tick after 1 s: burnout (4 samples)
    assert pm.phase == "COAST"
    tick(0.1, -0.1)
    assert pm.phase == "DESCENT"
    pm.fired = True
    tick(1.0, -15.0)
    assert pm.phase == "LANDING_BURN"
    assert [p for _t, p in pm.history] == ["PAD", "ASCENT", "COAST", "DESCENT", "LANDING_BURN"]
    assert set(seq) <= set(PHASES)


def test_no_burnout_during_the_first_half_second_and_abort_on_a_bad_estimate():
    pm = PhaseMachine(PhaseConfig())
    up = np.array([0.0, 0.0, 1.0])
    pm.step(0.02, [2.0 * G * up] * 4, np.zeros(3), True)
    assert pm.phase == "ASCENT"
    pm.step(0.04, [0.1 * G * up] * 4, np.zeros(3), True)  # a dropout right after liftoff is not burnout
    assert pm.phase == "ASCENT"
    t = 0.04
    while t < 0.7:
        t += 0.02
        pm.step(t, [], np.zeros(3), False)  # the estimate is invalid
    assert pm.phase == "ABORT"


def test_an_abort_guidance_called_for_a_dead_motor_is_undone_when_it_lights_and_an_invalid_estimate_s_is_not():
    """abort(): the landing motor fired and did not light; resume_burn(): it lit after all (late). The burn phase
    comes back, and TOUCHDOWN is detected again after it. An ABORT for an invalid estimate is not undone."""
    up = np.array([0.0, 0.0, 1.0])
    pm = PhaseMachine(PhaseConfig())
    pm.step(0.02, [2.0 * G * up] * 4, np.zeros(3), True)
    pm.fired = True
    pm.step(0.04, [1.0 * G * up] * 4, np.array([0.0, 0.0, -10.0]), True)
    assert pm.phase == "LANDING_BURN"
    pm.abort(0.06)
    assert pm.phase == "ABORT" and pm.step(0.08, [], np.zeros(3), True) == "ABORT"  # it stays
    assert pm.resume_burn(0.10) and pm.phase == "LANDING_BURN"
    assert not pm.resume_burn(0.12)  # nothing to undo
    pm.t_burnout_s = 0.2
    pm.step(0.3, [], np.zeros(3), True, feet_height_m=0.1)  # at rest on the ground after burnout
    assert pm.phase == "TOUCHDOWN"
    assert [p for _t, p in pm.history][-3:] == ["ABORT", "LANDING_BURN", "TOUCHDOWN"]
    bad = PhaseMachine(PhaseConfig())
    bad.step(0.02, [2.0 * G * up] * 4, np.zeros(3), True)
    bad.fired = True
    bad.abort(0.04)
    t = 0.04
    while t < 0.7:
        t += 0.02
        bad.step(t, [], np.zeros(3), False)  # then the estimate goes invalid: that ABORT stays
    assert bad.phase == "ABORT" and not bad.resume_burn(0.72) and bad.phase == "ABORT"


@pytest.mark.parametrize("scale", [0.95, 1.0, 1.04])
def test_thrust_estimator_recovers_the_motor_scale_and_the_ignition(scale):
    """Synthetic accelerometer of an upright burn in vacuum: f_z = s T(t - t_ig) / m(t); the estimate recovers s to
    0.3 % and the ignition instant to a millisecond, although the fire-to-ignition delay is 7 ms longer than the
    nominal one."""
    v = _vehicle()
    v = replace(v, aero_enabled=False)
    m = GuidanceModel.from_config(v, CONFIG_DIR)
    est = ThrustEstimator(m)
    t_fire = 10.0
    t_ig = t_fire + m.ignition_delay_s + 0.007
    est.fired(t_fire)
    rng = np.random.default_rng(1)
    t = t_fire
    while t < t_ig + 2.0:
        samples = []
        for _ in range(4):
            t += 0.005
            tau = t - t_ig
            f = scale * float(m.landing_thrust(tau)) / float(m.landing_mass(max(tau, 0.0)))
            samples.append((t, np.array([0.0, 0.0, f + rng.normal(0, 0.05)])))
        est.update(samples, np.zeros(3), np.array([0.0, 0.0, 1.0]), 20.0)
    assert est.detected
    assert est.t_ignition == pytest.approx(t_ig, abs=2e-3)
    assert est.scale == pytest.approx(scale, abs=0.003)


def _flipping_burn(read: str, share: float = 1.0) -> float:
    """The estimate of a nominal burn in vacuum whose thrust leaves the body axis by ±12°, flipping every 10 ms (a
    landing cone working the gimbal between its limits), on a body tilted 20° about n x, read ``read``, with the
    plans' predicted axial share ``share`` fed every tick."""
    from vtvl_common.quaternion import rotate

    v = replace(_vehicle(), aero_enabled=False)
    m = GuidanceModel.from_config(v, CONFIG_DIR)
    est = ThrustEstimator(m, read=read)
    t_fire = 10.0
    t_ig = t_fire + m.ignition_delay_s
    est.fired(t_fire)
    d = math.radians(12.0)
    tilt = math.radians(20.0)
    q = np.array([math.cos(0.5 * tilt), math.sin(0.5 * tilt), 0.0, 0.0])
    axis = rotate(q, np.array([0.0, 0.0, 1.0]))
    assert axis == pytest.approx([0.0, -math.sin(tilt), math.cos(tilt)])
    t, k = t_fire, 0
    while t < t_ig + 2.0:
        samples = []
        for _ in range(4):
            t += 0.005
            k += 1
            tau = t - t_ig
            a = float(m.landing_thrust(tau)) / float(m.landing_mass(max(tau, 0.0)))
            sd = d if (k // 2) % 2 == 0 else -d  # the deflection flips every 10 ms
            samples.append((t, np.array([a * math.sin(sd), 0.0, a * math.cos(sd)])))
        est.update(samples, np.zeros(3), axis, 20.0, q_nb=q, share=share)
    assert est.detected
    # the magnitude is kept whatever the read (the upright end's motor, trajectory.upright_read): the motor itself
    assert est.scale_magnitude == pytest.approx(1.0, abs=0.003)
    return est.scale


def test_thrust_estimator_reads_the_thrust_along_the_axis_with_the_gimbal_working():
    """The estimator reads the thrust's part along the body axis by default, T cos δ, which is what plans that fly
    the thrust along the axis can count on (the deflected part across it averages out): it must read cos 12° =
    0.978 of the nominal motor, to 0.3 %. (Read as the whole magnitude by such plans, they took the motor as
    stronger than it acts and 30 of 100 campaign runs landed against 61: docs/guidance.md.)"""
    assert _flipping_burn("axial") == pytest.approx(math.cos(math.radians(12.0)), abs=0.003)


def test_thrust_estimator_reads_the_whole_thrust_when_asked_for_its_magnitude():
    """The same burn read with ``read="magnitude"`` (for plans that model the gimbal's deflection themselves,
    ``trajectory.thrust_read``): the nominal motor, 1.000 to 0.3 %. An unknown read is refused by name, and the
    magnitude read without the attitude."""
    assert _flipping_burn("magnitude") == pytest.approx(1.0, abs=0.003)
    m = GuidanceModel.from_config(_vehicle(), CONFIG_DIR)
    with pytest.raises(ValueError, match="read must be"):
        ThrustEstimator(m, read="lateral")
    est = ThrustEstimator(m, read="magnitude")  # the magnitude needs the attitude: refused without it, not guessed
    with pytest.raises(ValueError, match="needs the attitude"):
        est.update([(1.0, np.array([0.0, 0.0, 9.8]))], np.zeros(3), np.array([0.0, 0.0, 1.0]), 20.0)


def test_the_net_axial_read_divides_out_the_predicted_turns_and_keeps_the_rest():
    """``read="axial_net"``: the axial read with the nominal impulse weighted by the axial share the plans predicted.
    Predicted exactly (cos 12°, the flips seen coming), the deflection is the plans' to count and the read is the
    motor, 1.000; predicted as cos 8°, what the plans did not see stays in the read, cos 12° / cos 8°; predicted as
    nothing (share 1) it is the axial read. The other reads ignore the share, and a share outside (0, 1] is refused."""
    c12, c8 = math.cos(math.radians(12.0)), math.cos(math.radians(8.0))
    assert _flipping_burn("axial_net", c12) == pytest.approx(1.0, abs=0.003)
    assert _flipping_burn("axial_net", c8) == pytest.approx(c12 / c8, abs=0.003)
    assert _flipping_burn("axial_net") == pytest.approx(_flipping_burn("axial"), abs=1e-12)
    assert _flipping_burn("axial", c12) == pytest.approx(_flipping_burn("axial"), abs=1e-12)
    m = GuidanceModel.from_config(_vehicle(), CONFIG_DIR)
    with pytest.raises(ValueError, match="predicted axial share"):
        ThrustEstimator(m, read="axial_net").update([], np.zeros(3), np.array([0.0, 0.0, 1.0]), 20.0, share=1.2)


@pytest.mark.slow
def test_the_replans_slew_model_takes_the_return_settings_once_the_axis_is_righted():
    """Before the axis has come onto the command after ignition the replans' follower is the righting's
    (``slew_*``), after it the cone's and its returns' (``return_*``): loop gains and authority both; by default the
    two are the same."""
    from vtvl_guidance.mission import Guidance, NavEstimate

    model = GuidanceModel.from_config(_vehicle(), CONFIG_DIR)
    nav = NavEstimate(9.0, np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.3, -0.2, 0.0]))
    axis = np.array([0.0, 0.0, 1.0])
    cfg = GuidanceConfig()
    cfg = replace(
        cfg,
        trajectory=replace(
            cfg.trajectory, return_natural_frequency_rad_s=30.0, return_damping=0.6, return_authority_factor=0.8
        ),
    )
    for c, righted, (wn, zeta, factor) in (
        (cfg, False, (11.0, 1.0, 2.0)),
        (cfg, True, (30.0, 0.6, 0.8)),
        (GuidanceConfig(), True, (11.0, 1.0, 2.0)),
    ):
        g = Guidance(model, c)
        g._righted = righted
        fol, auth = g._burn_slew(nav, axis, 7.6)
        assert (fol.kp, fol.kd) == pytest.approx((wn * wn, 2.0 * zeta * wn))
        assert auth.factor == factor and auth.t_ignition_s == 7.6
        assert np.allclose(fol.w, [0.3, -0.2, 0.0])  # the estimate's rate (identity attitude), across the axis
        assert auth(7.6 + 1.0) == pytest.approx(factor * model.turn_authority(1.0, 1.0))


def test_a_guided_flight_in_process_fires_once_and_follows_the_phases():
    """The whole mission with the true state (the in-process runner, as run_sil --guidance trajectory --nav truth):
    the ascent stays over the pad, guidance fires the landing motor exactly once while descending, the phases come in
    order, and the landing burn is planned at every tick (its time is the benchmark's: scripts/bench.py; a test does
    not assert wall-clock times)."""
    from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process

    v = _vehicle(dry_mass_kg=0.85)
    # the ascent's position loop alone: the energy management's boost cone (tests/vtvl_guidance/test_energy.py)
    # swings the vehicle about a metre off the pad by design, which the pad-hold assertion below is not about
    cl = ClosedLoop(
        v,
        "truth",
        "lqr_d_td",
        config_dir=CONFIG_DIR,
        guidance="trajectory",
        guidance_overrides={"ascent.energy_management": False},
    )
    g = cl.guidance
    shares = []  # the axial share the last replan predicted, as the estimator is given it each tick

    def update(samples, *args, _orig=g.thrust.update, **kw):
        shares.append((samples[-1][0] if samples else math.nan, args[5] if len(args) > 5 else kw.get("share", 1.0)))
        _orig(samples, *args, **kw)

    g.thrust.update = update
    res = run_in_process(v, 0, cl, config_dir=CONFIG_DIR, keep_outputs=True)
    s = res.summary
    names = [e["name"] for e in s["events"]]
    assert names.count("landing_fire_command") == 1
    phases = [p for _t, p in g.phases.history]
    assert phases[:5] == ["PAD", "ASCENT", "COAST", "DESCENT", "LANDING_BURN"]
    fire = next(e for e in s["events"] if e["name"] == "landing_fire_command")
    apogee = next(e for e in s["events"] if e["name"] == "apogee")
    assert fire["t_s"] > apogee["t_s"]
    # the fire instant is guidance's own, inside a tick (not necessarily on the 20 ms grid)
    assert fire["t_s"] == pytest.approx(g.t_fire, abs=1e-9)
    burn = [p for p in g.plan_log if p["ok"]]
    assert len(burn) >= 0.9 * (3.4 / 0.02)
    # the landing motor's real impulse is the nominal one here; the estimate reads what it delivers along the body
    # axis while the gimbal works (T cos δ, the truth's actuators), to 1 % before contact
    t_ig = g.thrust.t_ignition
    t_bo = t_ig + g.model.landing_burn_s
    ax, nom = 0.0, 0.0
    for o in res.outputs:
        tau = o.t_s - t_ig
        if 0.3 < tau < g.model.landing_burn_s - 0.15:
            a = o.actuators
            ax += a.thrust_landing_n * math.cos(a.gimbal_x_rad) * math.cos(a.gimbal_y_rad)
            nom += float(g.model.landing_thrust(tau))
    assert nom > 0.0 and t_bo > t_ig
    assert g.thrust.scale == pytest.approx(ax / nom, abs=0.01)
    assert ax / nom < 1.0  # the gimbal did work: the axial share is below the motor's
    # the replans' predicted turns reach the estimator (the axial_net read's input): a share for every tick from the
    # fire on, each in (0, 1], below 1 where the follower turns the axis, and none past the gimbal's limit
    assert shares and all(t >= g.t_fire for t, _sh in shares if math.isfinite(t))
    burn_sh = np.array([sh for t, sh in shares if t_ig < t < t_bo])
    assert np.all((burn_sh > 0.0) & (burn_sh <= 1.0))
    assert (burn_sh < 1.0).sum() > 10
    assert burn_sh.min() >= math.cos(v.gimbal.limit_rad) - 1e-12
    # a no-wind flight on the true state stays over the pad to within the legs' span
    apo_i = int(np.argmax(res.p_n[:, 2]))
    assert np.linalg.norm(res.p_n[apo_i, :2]) < 0.5
    assert math.isfinite(s["touchdown_speed_m_s"])


def test_the_fire_gate_waits_out_a_nose_down_fall_until_waiting_no_longer_helps():
    """The fire decision with the tumble models: from the same descent state, a vehicle falling nose down (150° of
    tilt, no rate) is not fired while an upright burn would still gain by waiting (the tilt it would light in, from
    the tumbling coast, is beyond the 60° limit); upright, the same state goes on to the expected-cost comparison.
    Past the upright optimum (waiting no longer helps) the nose-down vehicle is not held back."""
    from vtvl_guidance.config import GuidanceConfig
    from vtvl_guidance.mission import Guidance, NavEstimate

    from vtvl_common.quaternion import rotate

    m = GuidanceModel.from_config(_vehicle(), CONFIG_DIR)
    g = Guidance(m, GuidanceConfig())
    assert g.cfg.trajectory.slew_fire
    th = math.radians(150.0)
    down = np.array([math.cos(0.5 * th), 0.0, math.sin(0.5 * th), 0.0])
    up = np.array([1.0, 0.0, 0.0, 0.0])

    def decide(z, vz, q):
        nav = NavEstimate(7.5, np.array([0.0, 0.0, z]), np.array([0.0, 0.0, vz]), q, np.zeros(3))
        return g._decide_fire(nav, rotate(q, np.array([0.0, 0.0, 1.0])))

    # near the nominal flight's fire state: upright it goes on to the expected costs; nose down it waits (an upright
    # burn would still gain by waiting a tick, and the burn would light 147° off upright)
    _fire_up, _off, info_up = decide(21.7, -11.0, up)
    assert "expected_now" in info_up and info_up["tilt_at_ignition_rad"] < math.radians(5.0)
    fire, _off, info = decide(21.7, -11.0, down)
    assert info["cost_next"] < info["cost_now"]
    assert not fire and "expected_now" not in info
    assert info["tilt_at_ignition_rad"] > g.cfg.trajectory.max_fire_tilt_rad
    # past the optimum: waiting makes even an upright burn worse, so the gate does not hold the decision back
    _fire, _off, late = decide(18.0, -12.5, down)
    assert late["cost_next"] >= late["cost_now"] and "expected_now" in late


def test_a_tie_on_the_expected_cost_is_decided_by_the_nominal_motor():
    """Near its minimum the saturated expected cost is flat to a few hundredths over several ticks. Along the nominal
    flight's fall (upright, every 5 ms), a tie (firing now within ``expected_cost_tie`` of the best later tick, the
    nominal motor's cost still falling) waits, and the decision fires only once waiting is worse by more than the
    tie or the nominal cost stops falling; with the tie off, the same fall fires at the first instant the tie held."""
    from vtvl_guidance.config import GuidanceConfig
    from vtvl_guidance.mission import Guidance, NavEstimate

    m = GuidanceModel.from_config(_vehicle(), CONFIG_DIR)
    up = np.array([1.0, 0.0, 0.0, 0.0])

    def fall(g):
        t, z, vz, out = 7.60, 21.94, -10.82, []
        while t < 7.72:
            nav = NavEstimate(t, np.array([0.0, 0.0, z]), np.array([0.0, 0.0, vz]), up, np.zeros(3))
            fire, _off, info = g._decide_fire(nav, np.array([0.0, 0.0, 1.0]))
            out.append((t, fire, info))
            if fire:
                return out
            t, z, vz = t + 0.005, z + 0.005 * vz, vz - 9.5 * 0.005
        return out

    # this fall is flat near its minimum with the plans of the last stop's reference (no gimbal-loss model, the 4 cm
    # aim); the reference's plans put its minimum sharper here (the tie logic is what is tested, not where it bites)
    c = GuidanceConfig()
    c = replace(c, trajectory=replace(c.trajectory, gimbal_loss=False, aim_height_m=0.04))
    seq = fall(Guidance(m, c))
    ties = [(t, i) for t, f, i in seq if i.get("tie")]
    assert ties, "no tie along the fall"
    tie = c.trajectory.expected_cost_tie
    for _t, i in ties:
        assert i["expected_later"] <= i["expected_now"] + tie and i["cost_next"] < i["cost_now"]
    t_fire, fired, last = seq[-1]
    assert fired and t_fire > ties[0][0]
    assert last["expected_later"] > last["expected_now"] + tie or last["cost_next"] >= last["cost_now"]
    seq0 = fall(Guidance(m, replace(c, trajectory=replace(c.trajectory, expected_cost_tie=0.0))))
    assert seq0[-1][1] and seq0[-1][0] <= ties[0][0] + 1e-9


@pytest.mark.parametrize("centre", [1.0, 0.985])
def test_the_fire_decision_expects_the_motor_it_is_centred_on(centre):
    """``trajectory.fire_motor_scale``: the expected cost of a fire instant weighs the plans of motors at the centre
    times ``1 - sqrt(3) sigma``, ``1`` and ``1 + sqrt(3) sigma`` (Gauss-Hermite, weights 1/6, 2/3, 1/6), the
    centre 1 by default; what it returns is that weighted sum of each outcome's saturated cost."""
    from vtvl_guidance.mission import Guidance, NavEstimate, _saturated

    m = GuidanceModel.from_config(_vehicle(), CONFIG_DIR)
    c = GuidanceConfig()
    c = replace(c, trajectory=replace(c.trajectory, fire_motor_scale=centre, ignition_delay_scatter_s=0.0))
    g = Guidance(m, c)
    seen = []

    def cost(t_now, t_fire, nav, axis, scale, delay_error_s=0.0, slew=False):
        seen.append(scale)
        return 10.0 * (scale - 0.97) ** 2  # any cost of the motor

    g._cost = cost
    up = np.array([1.0, 0.0, 0.0, 0.0])
    nav = NavEstimate(7.6, np.array([0.0, 0.0, 21.0]), np.array([0.0, 0.0, -11.0]), up, np.zeros(3))
    e = g._expected_cost(7.6, 7.6, nav, np.array([0.0, 0.0, 1.0]))
    k = math.sqrt(3.0) * c.trajectory.motor_scatter_sigma
    expected = [centre * (1.0 - k), centre, centre * (1.0 + k)]
    np.testing.assert_allclose(seen, expected, rtol=1e-12)
    w = [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0]
    assert e == pytest.approx(sum(wi * _saturated(cost(0, 0, 0, 0, si), c.trajectory) for wi, si in zip(w, expected)))


def test_each_motor_outcome_of_the_fire_decision_saturates_at_a_failed_landing():
    """The expected cost's per-outcome loss: the plan's cost itself while small (a soft landing's td²), at most the
    cap past a failed landing however deep (a weak motor's ground penalty of thousands), and still increasing there
    so that a fall far from the window orders its fire instants."""
    from vtvl_guidance.mission import _saturated

    c = GuidanceConfig().trajectory
    cap = c.expected_cost_cap
    assert _saturated(0.0, c) == 0.0
    assert _saturated(0.05 * cap, c) == pytest.approx(0.05 * cap, rel=0.03)  # small against the cap: the cost
    js = [0.0, 1.0, 5.0, 15.0, 60.0, 889.0, 5000.0, 1e6]
    phi = [_saturated(j, c) for j in js]
    assert np.all(np.diff(phi) > 0.0)
    assert _saturated(5000.0, c) < cap + 1.0
    assert _saturated(math.inf, c) > _saturated(1e6, c)


def test_a_replan_that_predicts_a_failed_landing_tries_the_rescue_tilt():
    """``trajectory.rescue_tilt_rad``: off by default (one solve); on, a plan whose planned touchdown exceeds
    ``rescue_speed_m_s`` is solved again with the rescue bound, and the second plan is flown only if it lands softer;
    a plan within the limit, or a failed rescue solve, is never replaced."""
    from types import SimpleNamespace

    from vtvl_guidance.mission import Guidance

    m = GuidanceModel.from_config(_vehicle(), CONFIG_DIR)

    def plans(first, second):
        calls = []

        def solve(tilt):
            calls.append(tilt)
            td, ok = first if tilt is None else second
            return SimpleNamespace(ok=ok, touchdown_speed_m_s=td)

        return solve, calls

    off = Guidance(m, GuidanceConfig())
    assert off.cfg.trajectory.rescue_tilt_rad == 0.0
    solve, calls = plans((4.0, True), (1.0, True))
    plan, rescued = off._solve_rescued(solve)
    assert (calls, plan.touchdown_speed_m_s, rescued, off.rescues) == ([None], 4.0, False, 0)

    c = GuidanceConfig()
    on = Guidance(m, replace(c, trajectory=replace(c.trajectory, rescue_tilt_rad=math.radians(45.0))))
    solve, calls = plans((4.0, True), (1.2, True))
    plan, rescued = on._solve_rescued(solve)
    assert calls == [None, pytest.approx(math.radians(45.0))]
    assert (plan.touchdown_speed_m_s, rescued, on.rescues) == (1.2, True, 1)
    for first, second in (((4.0, True), (4.5, True)), ((4.0, True), (1.0, False)), ((1.4, True), (0.5, True))):
        solve, calls = plans(first, second)
        plan, rescued = on._solve_rescued(solve)
        assert plan.touchdown_speed_m_s == first[0] and not rescued
        assert len(calls) == (1 if first[0] <= on.cfg.trajectory.rescue_speed_m_s else 2)
    assert on.rescues == 1

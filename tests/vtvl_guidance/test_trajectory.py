"""Landing trajectory optimisation (§5.2 convexified): the plan against independent integrations and the
realisation of a relaxed (coning) mean thrust."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from vtvl_guidance.model import G, GuidanceModel
from vtvl_guidance.trajectory import ConingRealiser, LandingOptimizer, TrajectoryConfig

from vtvl_common.vehicle.config import VehicleConfig

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"


def _model(aero: bool = True, dry_mass_kg: float = 0.85) -> GuidanceModel:
    v = VehicleConfig(aero_enabled=aero)
    v = replace(v, airframe=replace(v.airframe, dry_mass_kg=dry_mass_kg))
    return GuidanceModel.from_config(v, CONFIG_DIR)


def _vertical_burn(model: GuidanceModel, z0: float, v0: float, t_end: float, scale: float = 1.0):
    """Independent reference: the 1-D burn z'' = s T(t)/m(t) - g (vacuum), integrated with scipy."""

    def rhs(t, y):
        m = model.landing_mass(t)
        return [y[1], scale * float(model.landing_thrust(t)) / m - G]

    sol = solve_ivp(rhs, (0.0, t_end), [z0, v0], rtol=1e-10, atol=1e-12, max_step=0.005, dense_output=True)
    return sol


def test_tight_vertical_plan_matches_the_1d_burn_in_vacuum():
    """With tilt forbidden (max tilt ~0) the plan can only burn straight up: its node states must equal the 1-D
    burn of the same motor (paper eq. 49), to the ZOH discretisation of the thrust (exact impulse per interval)."""
    m = _model(aero=False)
    opt = LandingOptimizer(m, TrajectoryConfig(nodes=40, max_tilt_rad=math.radians(0.5)))
    z0, v0 = 30.0, -17.0
    plan = opt.solve(0.0, 0.0, [0.0, 0.0, z0], [0.0, 0.0, v0], [0.0, 0.0, 1.0])
    assert plan.ok
    ref = _vertical_burn(m, z0, v0, m.landing_burn_s)
    z_ref, v_ref = ref.sol(plan.t_s)
    np.testing.assert_allclose(plan.v_n[:, 2], v_ref, atol=0.01)  # impulse exact per interval: velocity exact
    np.testing.assert_allclose(plan.p_n[:, 2], z_ref, atol=0.02)  # position: ZOH within an interval
    assert np.all(plan.tightness > 0.999)  # nothing to shed, nothing shed


def test_a_surplus_is_shed_and_the_burn_ends_at_the_aim_height():
    """From a state with a Δv surplus (the vertical burn stops high), the plan sheds it (|a| < A: coning) and ends
    near the aim height, slow; the planned trajectory is what the point-mass dynamics give for its own thrust."""
    m = _model(aero=False)
    cfg = TrajectoryConfig()
    opt = LandingOptimizer(m, cfg)
    z0, v0 = 29.5, -17.0
    z_bo, v_bo = _vertical_burn(m, z0, v0, m.landing_burn_s).sol(m.landing_burn_s)
    floor = m.standing_cg_height(m.mass_cg(m.landing.total_impulse_ns)[1])
    assert z_bo > floor + 1.0  # the straight burn would stop high and climb: a surplus
    td_vertical = math.sqrt(v_bo * v_bo + 2.0 * G * (z_bo - floor))  # ~8 m/s: the fall from where it stops
    plan = opt.solve(0.0, 0.0, [0.0, 0.0, z0], [0.0, 0.0, v0], [0.0, 0.0, 1.0])
    assert plan.ok
    assert plan.touchdown_speed_m_s < min(1.5, 0.2 * td_vertical)
    burning = plan.a_max > 1.0
    assert plan.tightness[burning].min() < 0.99  # something was shed
    assert plan.p_n[-1, 2] == pytest.approx(floor + cfg.aim_height_m, abs=0.05)
    # the plan's states follow from its own accelerations (double-integrator check, vacuum)
    dt = np.diff(plan.t_s)
    acc = plan.a_n + np.array([0.0, 0.0, -G])
    np.testing.assert_allclose(plan.v_n[1:], plan.v_n[:-1] + dt[:, None] * acc, atol=1e-5)
    # eq. 56 and the tilt bound hold for the mean direction
    d = plan.a_n / plan.a_max[:, None]
    assert np.all(d[:, 2] >= math.cos(cfg.max_tilt_rad) - 1e-6)
    turn = np.linalg.norm(np.diff(d, axis=0), axis=1)
    assert np.all(turn <= cfg.max_turn_rate_rad_s * dt[1:] + 1e-5)


def test_the_plan_aims_at_the_pad():
    """Starting 4 m east of the pad with a surplus to spend, the plan ends nearer the pad than it started."""
    m = _model(aero=False)
    opt = LandingOptimizer(m, TrajectoryConfig(pad_weight_1_s2=0.2))
    plan = opt.solve(0.0, 0.0, [4.0, 0.0, 31.0], [0.0, 0.0, -17.0], [0.0, 0.0, 1.0])
    assert plan.ok
    assert abs(plan.p_n[-1, 0]) < 2.0
    assert np.linalg.norm(plan.v_n[-1, :2]) < 0.5


def test_the_speed_limit_weight_keeps_the_pad_from_buying_a_hard_touchdown():
    """From a fall the motor only just stops (upright, it reaches the feet at ~1.7 m/s) 10 m off the pad, a heavy
    pad weight tilts the thrust toward the pad at the cost of the touchdown speed; the speed-limit weight stops that
    trade past the limit (the plan keeps the harder landing out and accepts the miss). Well inside the limit it
    changes nothing."""
    m = _model(aero=False)
    plans = {}
    for w in (0.0, 10.0):
        opt = LandingOptimizer(m, TrajectoryConfig(pad_weight_1_s2=0.2, speed_limit_m_s=1.1, speed_limit_weight=w))
        plans[w] = opt.solve(0.0, 0.0, [10.0, 0.0, 33.0], [0.0, 0.0, -19.0], [0.0, 0.0, 1.0])
        assert plans[w].ok
    free, limited = plans[0.0], plans[10.0]
    assert free.touchdown_speed_m_s > 2.0  # the pad bought with ~0.5 m/s of touchdown speed
    assert limited.touchdown_speed_m_s < free.touchdown_speed_m_s - 0.3
    assert limited.p_n[-1, 0] > free.p_n[-1, 0] + 1.0  # the miss it accepts instead
    # a surplus state that lands softly either way: the hinge is inactive
    soft = [
        LandingOptimizer(m, TrajectoryConfig(speed_limit_m_s=1.5, speed_limit_weight=w)).solve(
            0.0, 0.0, [2.0, 0.0, 29.5], [0.0, 0.0, -17.0], [0.0, 0.0, 1.0]
        )
        for w in (0.0, 10.0)
    ]
    assert soft[0].touchdown_speed_m_s < 1.4
    np.testing.assert_allclose(soft[1].a_n, soft[0].a_n, atol=1e-3)


def test_aero_tilt_model_matches_the_plant_aero_at_small_tilt():
    """f_aero(θ) ≈ f0 + κ (1 - cos θ) e_z - λ sin θ e_x (the affine model the optimiser uses): the vertical part, the
    one that decides the shedding, within 10 % at 10°; the lateral part grows faster than sin θ (secant at 14°:
    within 30 %)."""
    m = _model()
    cg = m.mass_cg(0.0)[1]
    for speed in (8.0, 15.0, 25.0):
        f0, kappa, lam = m.aero_tilt_model(np.array([0.0, 0.0, -speed]), 20.0, cg)
        assert kappa > 0.0 and lam > 0.0  # tilting brakes more (tail-first) and pushes back against the tilt
        th = math.radians(10.0)
        f = m.aero_force_n(np.array([0.0, 0.0, -speed]), np.array([math.sin(th), 0.0, math.cos(th)]), 20.0, cg)
        pred = f0 + np.array([-lam * math.sin(th), 0.0, kappa * (1.0 - math.cos(th))])
        assert abs(f[2] - pred[2]) < 0.1 * abs(f[2])
        assert abs(f[0] - pred[0]) < 0.3 * abs(f[0])


def test_the_guidance_aero_force_is_the_plants_in_any_roll():
    """The compiled point-mass aerodynamics equal the plant's own force for a body frame built independently
    (scipy rotation taking e_z to the axis, then any roll about it: the airframe is axisymmetric), including an
    airflow along the axis (no crossflow direction) and an axis along e_x (the first fallback perpendicular)."""
    from scipy.spatial.transform import Rotation

    from vtvl_common.atmosphere import isa
    from vtvl_common.vehicle.aero import aero_forces_moments

    m = _model()
    at = m.vehicle.atmosphere
    rng = np.random.default_rng(7)
    cases = [(rng.normal(size=3) * 12.0, rng.normal(size=3)) for _ in range(40)]
    cases += [(np.array([0.0, 0.0, -20.0]), np.array([0.0, 0.0, 1.0])), (np.array([3.0, 0, 0]), np.array([1.0, 0, 0]))]
    for v, axis in cases:
        z = axis / np.linalg.norm(axis)
        base, _ = Rotation.align_vectors([z], [[0.0, 0.0, 1.0]])
        _t, _p, rho, a_snd, mu = isa(at.pad_altitude_m + 15.0, at.sea_level_pressure_pa, at.sea_level_temperature_k)
        for roll in (0.0, 1.1, -2.5):
            r_bn = (base * Rotation.from_rotvec([0.0, 0.0, roll])).as_matrix()  # body -> n
            assert np.allclose(r_bn[:, 2], z)
            f_b, _m = aero_forces_moments(r_bn.T @ v, np.zeros(3), rho, a_snd, mu, 0.25, m._aero)
            np.testing.assert_allclose(m.aero_force_n(v, axis, 15.0, 0.25), r_bn @ f_b, rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize("rho", [0.0, 0.4, 0.8])
def test_coning_realises_the_mean_thrust(rho):
    """The realiser's instantaneous direction, averaged over its sweep, has the planned mean a / A: vertical
    component cos θ and horizontal mean of length ρ sin θ toward φ_0 (the convexification's realisability)."""
    tilt = math.radians(15.0)
    phi0 = 0.7
    A = 14.0
    a = A * np.array([rho * math.sin(tilt) * math.cos(phi0), rho * math.sin(tilt) * math.sin(phi0), math.cos(tilt)])
    r = ConingRealiser(3.0, tilt_rate_rad_s=100.0)
    dt = 1e-3
    axis = np.array([math.sin(tilt), 0.0, math.cos(tilt)])
    us = []
    for _ in range(40000):  # ~ 20 sweeps
        u, _ud, _t, _rho = r.direction(a, A, dt, axis)
        us.append(u)
        axis = u  # a perfect attitude loop
    mean = np.mean(us, axis=0)
    np.testing.assert_allclose(mean, a / A, atol=0.01)


def test_a_realiser_state_of_another_length_is_refused_by_name():
    """The compiled step indexes the state unchecked: a replayed or hand-made state of another length (the law's
    state grew from 6 to 8 entries, then 9) is an error naming it, before the kernel could write past its end."""
    r = ConingRealiser(2.0)
    a = 14.0 * np.array([0.0, 0.0, 1.0])
    r._st = np.zeros(6)
    with pytest.raises(ValueError, match=rf"ConingRealiser: its state .* shape \({ConingRealiser.state_size},\)"):
        r.direction(a, 14.0, 0.02, np.array([0.0, 0.0, 1.0]))
    r._st = np.zeros(ConingRealiser.state_size)
    u, _ud, _t, _rho = r.direction(a, 14.0, 0.02, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(u, [0.0, 0.0, 1.0], atol=1e-12)


def test_tight_mean_is_flown_as_a_plain_tilt():
    r = ConingRealiser(3.0)
    a = 14.0 * np.array([math.sin(0.2), 0.0, math.cos(0.2)])
    u, u_dot, tilt, rho = r.direction(a, 14.0, 0.02, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(u, a / 14.0, atol=1e-12)
    assert tilt == pytest.approx(0.2) and rho == 1.0 and np.all(u_dot == 0.0)


@pytest.mark.parametrize("hold", [0, 3])
def test_a_running_cone_holds_through_a_few_tight_ticks_only_when_asked(hold):
    """A cone is running when the plan turns tight (a plain tilt of 15 deg toward azimuth 2 rad): with
    ``hold_ticks`` 0 the command is that tilt at once; with 3 the sweep goes on for 3 ticks, its tilt the plan's
    and its azimuth sweeping on toward the mean's (rho -> 1: it slows where it nears it), and the 4th tight tick
    flies the tilt. A relaxed tick in between starts the count again."""
    A, dt, tilt = 14.0, 0.02, math.radians(15.0)
    cone = A * np.array([0.0, 0.0, math.cos(tilt)])
    phi0 = 2.0
    tight = A * np.array([math.sin(tilt) * math.cos(phi0), math.sin(tilt) * math.sin(phi0), math.cos(tilt)])

    def run(seq):
        r = ConingRealiser(2.0, tilt_rate_rad_s=100.0, hold_ticks=hold)
        axis = np.array([0.0, 0.0, 1.0])
        out = []
        for a in seq:
            u, _ud, tl, _rho = r.direction(a, A, dt, axis)
            out.append((u, r.active, tl))
            axis = u
        return out

    out = run([cone] * 10 + [tight] * 5)
    assert all(active for _u, active, _t in out[:10])
    gaps = []
    for k, (u, active, tl) in enumerate(out[10:]):
        assert tl == pytest.approx(tilt, abs=1e-9)
        if k < hold:
            assert active
            gaps.append(abs((math.atan2(u[1], u[0]) - phi0 + math.pi) % (2 * math.pi) - math.pi))
        else:
            assert not active
            np.testing.assert_allclose(u, tight / A, atol=1e-12)
    assert all(np.diff(gaps) < 0.0)  # toward the mean's azimuth, from behind it
    if hold:
        # two tight ticks, one relaxed, then three tight ones: still coning (the count restarted)
        out = run([cone] * 10 + [tight] * 2 + [cone] + [tight] * 3)
        assert all(active for _u, active, _t in out)
    with pytest.raises(ValueError, match="hold_ticks"):
        ConingRealiser(2.0, hold_ticks=-1)


def test_coning_tilt_grows_at_the_slew_rate_and_returns_at_once():
    """Into the cone the commanded tilt grows at the slew rate; from a tumbling start (the body far more tilted than
    the cone) it is the cone's tilt on the first tick, not a slow slew down from the body's tilt."""
    A, target, rate, dt = 14.0, math.radians(20.0), 1.0, 0.02
    a = A * np.array([0.0, 0.0, math.cos(target)])  # rho = 0: pure coning at 20 deg
    r = ConingRealiser(2.0, tilt_rate_rad_s=rate)
    tilts = [r.direction(a, A, dt, np.array([0.0, 0.0, 1.0]))[2] for _ in range(5)]
    np.testing.assert_allclose(tilts, [rate * dt * (k + 1) for k in range(5)], rtol=1e-12)
    r = ConingRealiser(2.0, tilt_rate_rad_s=rate)
    th0 = math.radians(60.0)
    _u, _ud, tilt, _rho = r.direction(a, A, dt, np.array([math.sin(th0), 0.0, math.cos(th0)]))
    assert tilt == pytest.approx(target, abs=1e-12)


@pytest.mark.parametrize("return_rate", [0.0, 1.0])
def test_the_return_to_upright_is_rate_limited_only_when_asked(return_rate):
    """From a 20 deg cone the plan turns upright (a tight vertical mean): with ``return_rate_rad_s`` the commanded
    tilt falls by that rate a tick, along the axis' azimuth, down to upright; with 0 it is upright on the first tick.
    A plain tilt that shrinks is limited the same way, and growing is never limited by it."""
    A, dt = 14.0, 0.02
    cone = A * np.array([0.0, 0.0, math.cos(math.radians(20.0))])
    r = ConingRealiser(2.0, tilt_rate_rad_s=100.0, return_rate_rad_s=return_rate)
    axis = np.array([0.0, 0.0, 1.0])
    for _ in range(30):
        u, _ud, tilt, _rho = r.direction(cone, A, dt, axis)
        axis = u
    assert tilt == pytest.approx(math.radians(20.0))
    up = np.array([0.0, 0.0, A])
    tilts = []
    for _ in range(25):
        u, _ud, tilt, rho = r.direction(up, A, dt, axis)
        assert rho == 1.0 and np.linalg.norm(u) == pytest.approx(1.0)
        assert math.acos(min(u[2], 1.0)) == pytest.approx(tilt, abs=1e-9)
        tilts.append(tilt)
        axis = u
    if return_rate == 0.0:
        np.testing.assert_allclose(tilts, 0.0, atol=1e-12)
    else:
        expected = np.maximum(math.radians(20.0) - return_rate * dt * np.arange(1, 26), 0.0)
        np.testing.assert_allclose(tilts, expected, atol=1e-9)
    # a plain tilt of 25 deg straight away (growing: not limited), then 5 deg (shrinking: limited)
    big = A * np.array([math.sin(math.radians(25.0)), 0.0, math.cos(math.radians(25.0))])
    small = A * np.array([math.sin(math.radians(5.0)), 0.0, math.cos(math.radians(5.0))])
    _u, _ud, t_big, _rho = r.direction(big, A, dt, axis)
    u, _ud, t_small, _rho = r.direction(small, A, dt, axis)
    assert t_big == pytest.approx(math.radians(25.0))
    want = math.radians(5.0) if return_rate == 0.0 else math.radians(25.0) - return_rate * dt
    assert t_small == pytest.approx(want) and u[1] == pytest.approx(0.0, abs=1e-12) and u[0] > 0.0


def test_the_landing_window_stops_the_nominal_motor_and_not_a_weak_one():
    """From the nominal motor's best ignition on an upright fall, its plan stops at the aim (the fall after burnout
    from ``aim_height`` is the whole touchdown speed) without touching the floor; a motor 10 % weak fired there
    cannot cancel the fall (its plan dips below the floor), and a 10 % strong one cannot shed it all."""
    from vtvl_guidance.trajectory import landing_window

    cfg = TrajectoryConfig(max_tilt_rad=math.radians(30.0), cone_rate_rad_s=2.0)
    w = landing_window(_model(dry_mass_kg=0.92), cfg, apogee_m=33.0, scales=(0.9, 1.0, 1.1), offsets=0)
    assert w.fire_heights_m.shape == (1,) and w.best == 0
    aim = math.sqrt(2.0 * G * cfg.aim_height_m)
    _weak, nominal, strong = w.touchdown_m_s[0]
    assert w.ground_violation_m[0, 1] < 0.005 and nominal < 1.1 * aim
    assert w.ground_violation_m[0, 0] > 0.5
    assert strong > 1.5 * aim
    assert 0.0 < w.fire_speeds_m_s[0] and 8.0 <= w.fire_heights_m[0] <= 33.0


def _constant_plan(a_n: np.ndarray, a_max: float, t_end: float):
    from vtvl_guidance.trajectory import BurnPlan

    n = 4
    t = np.linspace(0.0, t_end, n + 1)
    z = np.zeros((n + 1, 3))
    return BurnPlan(t, z, z, np.tile(a_n, (n, 1)), np.full(n, a_max), 0.0, 0.0, "optimal", 0.0)


def test_the_predicted_cone_swing_is_the_analytic_one():
    """A pure cone (ρ = 0) of tilt θ at rate Ω about the vertical: over half a turn the thrust swings the horizontal
    velocity by 2 A sin θ / Ω off the mean (zero), back to zero over the next half; while the tilt slews in at rate
    r it adds the vertical thrust A ∫ (cos(r t) - cos θ) dt = A (sin θ - θ cos θ) / r that the plan's mean lacks."""
    A, theta, omega, dt = 12.0, math.radians(20.0), 2.0, 0.002
    a = np.array([0.0, 0.0, A * math.cos(theta)])
    half = math.pi / omega
    plan = _constant_plan(a, A, 4.0 * half)
    r = ConingRealiser(omega, lead_s=0.0, tilt_rate_rad_s=1e6)
    sw = r.predict_swing(plan, 0.0, dt, np.array([0.0, half, 2.0 * half]), np.array([0.0, 0.0, 1.0]), 0.0)
    assert np.linalg.norm(sw[0, :2]) == pytest.approx(2.0 * A * math.sin(theta) / omega, rel=0.02)
    assert np.linalg.norm(sw[0, :2] + sw[1, :2]) < 0.02 * np.linalg.norm(sw[0, :2])
    assert abs(sw[0, 2]) < 1e-6 and abs(sw[1, 2]) < 1e-6
    assert not r.active  # the prediction leaves the realiser as it was
    rate = 1.0
    slow = ConingRealiser(omega, lead_s=0.0, tilt_rate_rad_s=rate)
    sw = slow.predict_swing(plan, 0.0, dt, np.array([0.0, 2.0 * half]), np.array([0.0, 0.0, 1.0]), 0.0)
    expect = A * (math.sin(theta) - theta * math.cos(theta)) / rate
    assert sw[0, 2] == pytest.approx(expect, rel=0.03)


def test_a_plan_nulls_the_swing_it_is_told_of():
    """The swing enters the dynamics: told of a horizontal velocity the thrust will add over the burn, the plan's
    means cancel it and still end at rest horizontally."""
    m = _model()
    opt = LandingOptimizer(m, TrajectoryConfig(max_tilt_rad=math.radians(30.0)))
    p0, v0 = np.array([0.0, 0.0, 20.0]), np.array([0.0, 0.0, -13.0])
    base = opt.solve(0.0, 0.0, p0, v0, np.array([0.0, 0.0, 1.0]))

    def swing(tn, _A):
        out = np.zeros((len(tn) - 1, 3))
        out[: len(out) // 2, 0] = 1.5 / (len(out) // 2)  # +1.5 m/s east over the first half of the burn
        return out

    told = opt.solve(0.0, 0.0, p0, v0, np.array([0.0, 0.0, 1.0]), swing=swing)
    assert base.ok and told.ok
    assert abs(told.v_n[-1, 0]) < 0.05
    dv_mean = float(np.sum(np.diff(told.t_s) * told.a_n[:, 0]) - np.sum(np.diff(base.t_s) * base.a_n[:, 0]))
    assert dv_mean == pytest.approx(-1.5, abs=0.15)


def test_the_follower_turns_freely_without_authority_and_never_beats_bang_bang():
    """Without thrust the axis turns at its rate, exactly (the angle grows as ω t); with an authority α the loop
    never turns faster than α allows (|Δω| ≤ α dt each tick), so it cannot reach upright from θ0 sooner than full
    acceleration from rest, sqrt(2 θ0 / α); it does right it, and stays there."""
    from vtvl_guidance.trajectory import AxisFollower

    f = AxisFollower([0.0, 0.0, 1.0], [0.0, 2.0, 0.0])  # turning about n y: the axis tips toward +x
    for _ in range(25):
        f.step((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, 0.02)
    assert math.acos(f.r[2]) == pytest.approx(1.0, abs=1e-9)  # 2 rad/s for 0.5 s
    assert f.r[0] > 0.0
    alpha, dt = 20.0, 0.01
    for th0 in (0.5, 1.5, 3.0):
        f = AxisFollower([math.sin(th0), 0.0, math.cos(th0)], [0.0, 0.0, 0.0])
        w_prev, t_right = np.zeros(3), None
        for k in range(300):
            r = f.step((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), alpha, dt)
            w = np.array(f.w)
            assert np.linalg.norm(w - w_prev) <= alpha * dt * (1 + 1e-9) + 1e-12
            w_prev = w
            if t_right is None and math.acos(min(1.0, r[2])) < math.radians(2.0):
                t_right = (k + 1) * dt
        assert t_right is not None and t_right >= math.sqrt(2.0 * (th0 - math.radians(2.0)) / alpha) - dt
        assert math.acos(min(1.0, f.r[2])) < math.radians(1.0)


def test_the_tumbling_coast_conserves_the_rate_in_vacuum_and_weathervanes_tail_first():
    """Aero off: the CG falls ballistically and the axis turns at a constant rate. Aero on: a tail-first fall
    (axis up, velocity down) tilted 30° turns back toward the airflow (the stable way the descent trims), so the
    tilt shrinks; the moment's sign in the n frame is what this checks."""
    from vtvl_guidance.trajectory import coast_tumble

    vac = _model(aero=False)
    p, v, r, w = coast_tumble(vac, [0.0, 0.0, 30.0], [1.0, 0.0, -5.0], [0.0, 0.0, 1.0], [0.0, 1.5, 0.0], 0.4)
    np.testing.assert_allclose(p, [0.4, 0.0, 30.0 - 2.0 - 0.5 * G * 0.16], atol=1e-9)
    np.testing.assert_allclose(v, [1.0, 0.0, -5.0 - G * 0.4], atol=1e-9)
    assert np.linalg.norm(w) == pytest.approx(1.5, abs=1e-6)
    assert math.acos(r[2]) == pytest.approx(0.6, abs=1e-3)
    air = _model(aero=True)
    th = math.radians(30.0)
    _p, _v, r, w = coast_tumble(
        air, [0.0, 0.0, 20.0], [0.0, 0.0, -15.0], [math.sin(th), 0, math.cos(th)], [0, 0, 0], 0.1
    )
    assert math.acos(r[2]) < th - math.radians(1.0)
    assert w[1] < 0.0  # turning about -y: the axis back from +x toward up


def test_the_turn_authority_is_the_gimbal_moment_over_the_inertia():
    """α = T sin(gimbal limit) (CG − pivot) / I_t, from the motor curve and the mass properties; 0 unlit."""
    from vtvl_common.vehicle.massprops import mass_properties

    m = _model()
    v = m.vehicle
    tau = 0.4
    imp = float(m.landing_impulse(tau))
    _mass, cg, it, _ia = mass_properties(m.ascent_impulse_ns, imp, m._mp)
    want = float(m.landing_thrust(tau)) * math.sin(v.gimbal.limit_rad) * (cg - v.gimbal.pivot_from_tail_m) / it
    assert m.turn_authority(tau) == pytest.approx(want, rel=1e-12)
    assert m.turn_authority(tau, 1.05) == pytest.approx(1.05 * want, rel=1e-12)
    assert m.turn_authority(-0.05) == 0.0 and m.turn_authority(m.landing_burn_s + 0.5) == 0.0


def test_a_burn_lit_off_upright_loses_vertical_thrust_until_the_loop_rights_it():
    """The upright plan's swing through the slew model: none from upright; from 60° and from nose-down a vertical
    loss (negative), larger from farther, and the loss is over within the first intervals (the loop rights it)."""
    from vtvl_guidance.model import TurnAuthority
    from vtvl_guidance.trajectory import AxisFollower, BurnPlan

    tn = np.linspace(0.0, 3.0, 16)
    A = np.full(15, 14.0)
    up = BurnPlan(tn, tn, tn, np.column_stack([np.zeros(15), np.zeros(15), A]), A, 0.0, 0.0, "optimal", 0.0)
    r = ConingRealiser(2.0, lead_s=0.1)
    losses = []
    for th0 in (0.0, math.radians(60.0), math.radians(160.0)):
        ax = np.array([math.sin(th0), 0.0, math.cos(th0)])
        sw = r.predict_swing(
            up, 0.0, 0.02, tn, ax, 0.0, AxisFollower(ax, [0.0, 0.0, 0.0]), TurnAuthority(constant=20.0)
        )
        losses.append(float(sw[:, 2].sum()))
        assert np.all(np.abs(sw[8:]) < 1e-9)  # righted within 1.6 s (bang-bang from 160°: 0.75 s)
    assert losses[0] == pytest.approx(0.0, abs=1e-12)
    assert losses[2] < losses[1] < -0.5


def test_the_gimbal_loss_leans_the_thrust_so_that_its_moment_turns_the_axis():
    """With ``gimbal_loss`` the predicted thrust of a return to upright from 40° is the deflected thrust whose moment
    about the CG drives the follower's angular acceleration: ``-l T (r x d) / I_t = α`` (the pivot ``l`` aft of the
    CG) while the gimbal is inside its limit, and ``α`` cut to the gimbal's authority at it. Checked tick by tick
    against an independent follower run on the same commands and the mass properties (a wrong sign of the lean, or
    the lean along the turn, fails it). The return costs vertical thrust (the thrust leans outward while the turn
    toward upright starts), and without ``gimbal_loss`` the prediction is the bare axis until the follower settles.
    The steps' axial shares the realiser keeps (``last_shares``, what the ``axial_net`` thrust read divides out) are
    the predicted thrust's component along the follower's axis, and 1 for the bare axis."""
    from vtvl_guidance.trajectory import AxisFollower, BurnPlan

    from vtvl_common.vehicle.massprops import mass_properties

    m = _model()
    dt, nt, t0 = 0.02, 40, 0.5  # ticks of the sustain, 0.5 s after ignition (t_ig = 0)
    tn = t0 + dt * np.arange(nt + 1)
    A = np.full(nt, 14.0)
    up = BurnPlan(tn, tn, tn, np.column_stack([np.zeros(nt), np.zeros(nt), A]), A, 0.0, 0.0, "optimal", 0.0)
    th0 = math.radians(40.0)
    ax = np.array([math.sin(th0), 0.0, math.cos(th0)])
    auth = m.turn_authority_law(0.0, 1.0, 2.0)
    r = ConingRealiser(2.0)
    bare = r.predict_swing(up, t0, dt, tn, ax, 0.0, AxisFollower(ax, [0.0, 0.0, 0.0]), auth)
    t_sh, bare_shares = r.last_shares
    assert t_sh == t0 and len(bare_shares) == nt and np.all(bare_shares == 1.0)  # nothing deflects the bare axis
    lean = r.predict_swing(up, t0, dt, tn, ax, 0.0, AxisFollower(ax, [0.0, 0.0, 0.0]), auth, gimbal_loss=True)
    shares = r.last_shares[1]
    ref = AxisFollower(ax, [0.0, 0.0, 0.0])
    sin_max = math.sin(m.vehicle.gimbal.limit_rad)
    saturated = inside = 0
    for k in range(nt):
        tau = t0 + k * dt
        settled = ref.settled  # without gimbal_loss the prediction drops the follower once it has settled
        rk = np.array(ref.step((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), auth(tau), dt))
        alpha = np.array(ref.alpha)
        bare_axis = np.array([0.0, 0.0, 1.0]) if settled else rk
        assert bare[k] / dt + up.a_n[k] == pytest.approx(A[k] * bare_axis, abs=1e-9)  # the bare axis
        d = (lean[k] / dt + up.a_n[k]) / A[k]  # the predicted thrust direction
        assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-9)
        assert shares[k] == pytest.approx(float(np.dot(d, rk)), abs=1e-9)  # the step's axial share, cos δ
        _mass, cg, it, _ia = mass_properties(m.ascent_impulse_ns, float(m.landing_impulse(tau)), m._mp)
        thrust, arm = float(m.landing_thrust(tau)), cg - m.vehicle.gimbal.pivot_from_tail_m
        moment = -arm * thrust * np.cross(rk, d) / it
        limit = thrust * arm * sin_max / it
        na = float(np.linalg.norm(alpha))
        want = alpha if na <= limit else alpha * limit / na
        saturated += na > 1.05 * limit
        inside += 0.05 * limit < na < 0.95 * limit
        assert moment == pytest.approx(want, abs=1e-6 * limit)
    assert saturated >= 2 and inside >= 2  # both regimes were checked
    assert lean[:, 2].sum() < bare[:, 2].sum() - 0.01  # the return costs vertical velocity
    # the loss is the turn's: it is over once the axis has come upright
    loss = bare[:, 2] - lean[:, 2]
    assert np.abs(loss[-5:]).max() < 0.01 * loss[:10].max()


def test_with_the_loop_lag_the_realised_tilt_follows_the_commanded_one_from_where_the_axis_points():
    """With ``lag_s`` the plan's realised vertical share is the first-order response to its commands from the axis
    now (interval means of ``z' = (c_z - z) / τ``, integrated here independently on a fine grid); without a lag the
    realised and commanded means are the same plan."""
    m = _model(aero=False)
    th = 0.5
    axis = [math.sin(th), 0.0, math.cos(th)]
    tau = 0.14
    plan = LandingOptimizer(m, TrajectoryConfig(lag_s=tau)).solve(
        0.0, 0.0, [0.0, 0.0, 33.0], [0.0, 0.0, -19.0], axis, lag=True
    )
    assert plan.ok and plan.c_n is not None
    cz = plan.c_n[:, 2] / plan.a_max
    z, zs_mean = math.cos(th), []
    for k in range(len(cz)):  # exact per interval on a fine grid (forward Euler, 2000 steps)
        h = (plan.t_s[k + 1] - plan.t_s[k]) / 2000
        acc = 0.0
        for _ in range(2000):
            acc += z * h
            z += h * (cz[k] - z) / tau
        zs_mean.append(acc / (plan.t_s[k + 1] - plan.t_s[k]))
    np.testing.assert_allclose(plan.a_n[:, 2] / plan.a_max, zs_mean, atol=2e-3)
    assert plan.a_n[0, 2] / plan.a_max[0] < cz[0] - 0.02  # the first interval still lags the command
    free = LandingOptimizer(m, TrajectoryConfig(lag_s=tau)).solve(0.0, 0.0, [0.0, 0.0, 33.0], [0.0, 0.0, -19.0], axis)
    assert free.c_n is None and free.a_n[0, 2] / free.a_max[0] > 0.999


def test_the_tilt_bound_tapers_to_upright_before_the_upright_end():
    """Late in a burn with Δv left to shed (2 s in, 3 m up), the plan tilts up to the upright end and then steps back;
    with ``taper_s`` its tilt stays under the ramp from θ_max down to upright over the last ``taper_s`` before the
    upright end. From the fire instant of a fall the straight burn would stop high from, it still sheds the surplus."""
    m = _model(aero=False)
    t_up = m.landing_burn_s - TrajectoryConfig().upright_s
    tilts = {}
    for taper in (0.0, 0.6):
        cfg = TrajectoryConfig(taper_s=taper)
        plan = LandingOptimizer(m, cfg).solve(2.0, 0.0, [0.0, 0.0, 3.0], [0.0, 0.0, -3.0], [0.0, 0.0, 1.0])
        assert plan.ok
        tilts[taper] = np.arccos(np.clip(plan.a_n[:, 2] / plan.a_max, -1.0, 1.0))  # the shed's tilt (coning too)
    ramp = cfg.max_tilt_rad * np.clip((t_up - plan.t_s[1:]) / cfg.taper_s, 0.0, 1.0)
    bound = np.maximum(ramp, cfg.upright_tilt_rad)
    assert np.all(tilts[0.6] <= bound + 1e-4)
    assert np.any(tilts[0.0] > bound + math.radians(5.0))  # without it: the step back at the upright end
    shed = LandingOptimizer(m, cfg).solve(0.0, 0.0, [0.0, 0.0, 29.5], [0.0, 0.0, -17.0], [0.0, 0.0, 1.0])
    assert shed.ok and shed.touchdown_speed_m_s < 1.5


def test_the_plain_tilt_path_runs_through_the_interval_means():
    """``direction_at`` (the path a plain tilt is flown along, with its rate fed forward): the unit mean at each
    interval's midpoint, the normalised linear blend between two midpoints, the end intervals' means beyond."""
    m = _model(aero=False)
    plan = LandingOptimizer(m, TrajectoryConfig()).solve(0.0, 0.0, [4.0, 0.0, 29.5], [0.0, 0.0, -17.0], [0.0, 0.0, 1.0])
    assert plan.ok
    unit = plan.a_n / np.linalg.norm(plan.a_n, axis=1)[:, None]
    tm = 0.5 * (plan.t_s[1:] + plan.t_s[:-1])
    for k in (0, 3, len(tm) - 1):
        np.testing.assert_allclose(plan.direction_at(tm[k]), unit[k], atol=1e-12)
    w = 0.3
    blend = (1 - w) * plan.a_n[2] + w * plan.a_n[3]
    np.testing.assert_allclose(plan.direction_at(tm[2] + w * (tm[3] - tm[2])), blend / np.linalg.norm(blend), atol=1e-9)
    np.testing.assert_allclose(plan.direction_at(plan.t_s[0]), unit[0], atol=1e-12)


def test_a_non_finite_state_is_a_failed_solve_and_a_misshapen_parameter_is_refused():
    """The parameters are set without cvxpy's per-assignment check: a NaN in the state must still come out as a
    failed plan (the guidance flies on its last good one), not an exception or a plan, and a value of the wrong
    shape must be refused by name."""
    from vtvl_guidance.trajectory import _assign

    opt = LandingOptimizer(_model(), TrajectoryConfig(nodes=20))
    plan = opt.solve(0.0, 0.0, [0.0, 0.0, float("nan")], [0.0, 0.0, -12.0], [0.0, 0.0, 1.0])
    assert not plan.ok and plan.status == "nonfinite_input" and math.isinf(plan.cost)
    good = opt.solve(0.0, 0.0, [0.0, 0.0, 20.0], [0.0, 0.0, -12.0], [0.0, 0.0, 1.0])
    assert good.ok and np.all(np.isfinite(good.p_n))  # the refused solve left nothing behind
    with pytest.raises(ValueError, match="x0"):
        _assign(opt.P["x0"], np.zeros(5))


def test_the_thrust_margin_takes_the_early_burn_weaker_and_leaves_the_rest_of_the_burn_as_it_is():
    """``margin`` lowers the thrust bound of the intervals in the first ``margin_s`` after ignition (and only
    those before the upright end) by exactly that share; the later intervals keep the motor's own bound. A plan
    from the same fall then sees less vertical thrust to spend, so it keeps more of it (sheds less) early on."""
    m = _model(dry_mass_kg=0.97)
    cfg = TrajectoryConfig(nodes=30)
    opt = LandingOptimizer(m, cfg)
    p0, v0 = [0.0, 0.0, 21.0], [0.0, 0.0, -13.5]
    base = opt.solve(0.0, 0.0, p0, v0, [0.0, 0.0, 1.0])
    eps, t_m = 0.02, 1.2
    marg = opt.solve(0.0, 0.0, p0, v0, [0.0, 0.0, 1.0], margin=eps, margin_s=t_m)
    assert base.ok and marg.ok
    mid = 0.5 * (base.t_s[1:] + base.t_s[:-1])
    early = mid < t_m
    assert early.any() and (~early).any()
    np.testing.assert_allclose(marg.a_max[early], (1.0 - eps) * base.a_max[early], rtol=1e-12)
    np.testing.assert_array_equal(marg.a_max[~early], base.a_max[~early])
    # the program itself bounds the early thrust by the lowered value (not only the reported bound): what the
    # real, stronger motor gives there is a reserve the later plans find as height and speed in hand
    assert np.all(np.linalg.norm(marg.a_n[early], axis=1) <= (1.0 - eps) * base.a_max[early] * (1.0 + 1e-6))
    assert np.linalg.norm(base.a_n[early], axis=1).max() > (1.0 - eps) * base.a_max[early].max()  # it would use it


def test_the_upright_gain_scales_the_motor_over_the_upright_end_only():
    """``upright_gain`` (the estimator's magnitude read over its axial read, ``trajectory.upright_read``): the plan's
    thrust bound over the upright end is that much larger, and the rest of the burn's is the one of ``scale``. A
    gain outside (0.5, 2) is refused by name."""
    m = _model(aero=False)
    cfg = TrajectoryConfig()
    args = (0.0, 0.0, [0.0, 0.0, 33.0], [0.0, 0.0, -19.0], [0.0, 0.0, 1.0])
    base = LandingOptimizer(m, cfg).solve(*args, scale=0.98)
    up = LandingOptimizer(m, cfg).solve(*args, scale=0.98, upright_gain=1.02)
    assert base.ok and up.ok
    upright = base.t_s[1:] > base.t_s[-1] - cfg.upright_s - 1e-9
    assert upright.sum() >= 2 and (~upright).sum() >= 2
    np.testing.assert_allclose(up.a_max[upright], 1.02 * base.a_max[upright], rtol=1e-12)
    np.testing.assert_allclose(up.a_max[~upright], base.a_max[~upright], rtol=1e-12)
    with pytest.raises(ValueError, match="upright_gain"):
        LandingOptimizer(m, cfg).solve(*args, upright_gain=3.0)


def test_a_solve_takes_its_own_tilt_bound_and_a_larger_one_sheds_more():
    """``max_tilt_rad`` of one solve (the rescue replan, ``trajectory.rescue_tilt_rad``): by default the config's;
    from a surplus that 10° cannot shed, a 30° bound lands softer and its mean directions stay inside 30°, some of
    them beyond 10°. A bound at or past 90° is refused by name."""
    m = _model(aero=False)
    cfg = TrajectoryConfig(max_tilt_rad=math.radians(10.0))
    args = (0.0, 0.0, [0.0, 0.0, 29.5], [0.0, 0.0, -17.0], [0.0, 0.0, 1.0])
    narrow = LandingOptimizer(m, cfg).solve(*args)
    same = LandingOptimizer(m, cfg).solve(*args, max_tilt_rad=cfg.max_tilt_rad)
    wide = LandingOptimizer(m, cfg).solve(*args, max_tilt_rad=math.radians(30.0))
    assert narrow.ok and same.ok and wide.ok
    assert same.cost == pytest.approx(narrow.cost, rel=1e-9)
    assert narrow.touchdown_speed_m_s > 1.5 > wide.touchdown_speed_m_s
    d = wide.a_n / wide.a_max[:, None]
    assert np.all(d[:, 2] >= math.cos(math.radians(30.0)) - 1e-6)
    assert np.any(d[:, 2] < math.cos(math.radians(10.0)) - 1e-3)
    with pytest.raises(ValueError, match="max_tilt_rad"):
        LandingOptimizer(m, cfg).solve(*args, max_tilt_rad=math.pi / 2)

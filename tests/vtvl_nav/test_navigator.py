"""Navigator around the RIEKF: alignment, ZUPT, liftoff from the data, bad samples, gaps, degraded mode,
determinism, covariance health and consistency over plant-generated flights."""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from _nav_flights import cached_flight, fly, nav_config_for, synthetic_pad
from scipy.stats import chi2

from vtvl_common.earth import G0_M_S2
from vtvl_common.quaternion import conj, exp_rotvec, log_rotvec, mul, to_rotmat
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import BaroSample, ImuSample, Tick
from vtvl_nav.navigator import Navigator, align_stationary
from vtvl_nav.registry import FILTERS, make_core
from vtvl_nav.riekf import RIEKF

DEG = 180.0 / math.pi
CFG = nav_config_for(VehicleConfig())


def _run(ticks, cfg=CFG, filt="riekf"):
    nav = Navigator(cfg, make_core(filt, cfg))
    return nav, [nav.step(t) for t in ticks]


def _errors(flight, states):
    e = np.zeros((len(states), 9))
    for k, s in enumerate(states):
        e[k, 0:3] = flight.p_n[k] - s.p_n
        e[k, 3:6] = flight.v_n[k] - s.v_n
        e[k, 6:9] = log_rotvec(mul(flight.q_nb[k], conj(s.q_nb)))
    return e


def _saturated_samples(ticks) -> int:
    """IMU samples of the data with an accelerometer axis at the range (the crash at the end of a ballistic
    flight): an independent count of what the navigator must report as clipped."""
    r = CFG.imu.accel_range_m_s2
    return sum(bool(np.any(np.abs(s.accel_m_s2) >= r)) for tk in ticks for s in tk.imu)


def _no_return_samples(ticks) -> int:
    """Rangefinder readings of the data without a return (above its range, or tilted past its incidence
    limit): all in flight, where the navigator must count each as ``range_no_return``."""
    return sum(math.isinf(s.range_m) for tk in ticks for s in tk.range)


def _tick_index(flight, t):
    return int(np.searchsorted(flight.t_s, t))


def test_default_flight_meets_the_accuracy_targets_with_a_healthy_covariance():
    fl = cached_flight(0)
    _, states = _run(fl.ticks)
    modes = [s.mode for s in states]
    # aligning -> pad -> flight, in that order, no degraded tick
    first_pad, first_flight = modes.index("pad"), modes.index("flight")
    assert set(modes[:first_pad]) == {"aligning"} and set(modes[first_pad:first_flight]) == {"pad"}
    assert set(modes[first_flight:]) == {"flight"}
    for s in states:
        np.testing.assert_array_equal(s.P, s.P.T)
        np.linalg.cholesky(s.P)  # positive definite
        assert abs(np.linalg.norm(s.q_nb) - 1.0) < 1e-12
    e = _errors(fl, states)[first_pad:]
    att = np.linalg.norm(e[:, 6:9], axis=1) * DEG
    # issue 3 targets for the RIEKF on the default flight
    assert np.sqrt(np.mean(att**2)) <= 0.5 and att.max() <= 1.5
    assert np.sqrt(np.mean(e[:, 2] ** 2)) <= 0.5
    assert np.sqrt(np.mean(e[:, 5] ** 2)) <= 0.3
    # clean data: nothing rejected or gated; the only samples counted are those the flight itself saturates
    # (the ballistic flight strikes the ground at ~20 m/s) and the rangefinder's readings without a return
    c = dict(states[-1].counters)
    assert c.pop("imu_clipped") == _saturated_samples(fl.ticks)
    assert c.pop("range_no_return") == _no_return_samples(fl.ticks) > 0
    assert sum(c.values()) == 0


def test_liftoff_is_detected_from_the_data_within_a_few_samples():
    fl = cached_flight(0)
    nav, states = _run(fl.ticks)
    t_true = fl.events["liftoff"]
    dt = 1.0 / CFG.imu.rate_hz
    # the first sample of the detecting run follows the true liftoff by the time the thrust takes to exceed the
    # weight by the margin (a few ms on this motor)
    assert t_true <= nav.liftoff_t_s <= t_true + 5 * dt
    k = next(i for i, s in enumerate(states) if s.mode == "flight")
    assert fl.t_s[k] - nav.liftoff_t_s <= (CFG.pad.liftoff_samples + 4) * dt


def test_replaying_the_same_samples_gives_identical_estimates():
    fl = cached_flight(0, moving=True)
    _, a = _run(fl.ticks)
    _, b = _run(copy.deepcopy(fl.ticks))
    for sa, sb in zip(a, b):
        for name in ("p_n", "v_n", "q_nb", "omega_b", "accel_bias_b", "gyro_bias_b", "P"):
            np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name))
        assert sa.mode == sb.mode and sa.counters == sb.counters


def _with(ticks, k, imu=None, baro=None):
    out = list(ticks)
    t = ticks[k]
    out[k] = Tick(t.t_s, list(t.imu) if imu is None else imu, list(t.baro) if baro is None else baro)
    return out


def test_nan_and_glitch_samples_are_rejected_and_counted_without_corrupting_the_state():
    fl = cached_flight(0, moving=True)
    ticks_bad, ticks_removed = list(fl.ticks), list(fl.ticks)
    nan3 = np.array([np.nan, 0.0, 0.0])
    for t_s in (1.0, 3.0, 6.0):  # aligning, flight (burn), flight (coast)
        k = _tick_index(fl, t_s)
        tk = fl.ticks[k]
        s1 = tk.imu[1]
        imu_bad = list(tk.imu)
        imu_bad[1] = ImuSample(s1.t_s, nan3, s1.accel_m_s2)  # NaN gyro
        imu_bad[2] = ImuSample(tk.imu[2].t_s, tk.imu[2].gyro_rad_s, np.array([0.0, np.inf, 9.8]))
        b = tk.baro[0]
        baro_bad = [BaroSample(b.t_s, b.pressure_pa + 500.0)]  # +500 Pa spike (~40 m)
        ticks_bad = _with(ticks_bad, k, imu=imu_bad, baro=baro_bad)
        ticks_removed = _with(ticks_removed, k, imu=[tk.imu[0], *tk.imu[3:]], baro=[])
    k = _tick_index(fl, 4.0)
    b = fl.ticks[k].baro[0]
    ticks_bad = _with(ticks_bad, k, baro=[BaroSample(b.t_s, float("nan"))])
    ticks_removed = _with(ticks_removed, k, baro=[])
    _, bad = _run(ticks_bad)
    _, removed = _run(ticks_removed)
    _, clean = _run(fl.ticks)
    c = bad[-1].counters
    assert c["imu_nonfinite"] == 6 and c["baro_nonfinite"] == 1 and c["baro_gated"] == 3
    for sb, sr in zip(bad, removed):  # a rejected sample is exactly a missing sample
        np.testing.assert_array_equal(sb.q_nb, sr.q_nb)
        np.testing.assert_array_equal(sb.p_n, sr.p_n)
        np.testing.assert_array_equal(sb.P, sr.P)
    e_bad, e_clean = _errors(fl, bad), _errors(fl, clean)
    first = next(i for i, s in enumerate(clean) if s.mode != "aligning")
    # and losing them costs little (this flight tumbles at up to 13 rad/s: a few missing samples and baro
    # updates move the attitude by hundredths of a degree)
    assert np.abs(e_bad[first:, 6:9] - e_clean[first:, 6:9]).max() < 0.1 / DEG
    assert np.abs(e_bad[first:, 2] - e_clean[first:, 2]).max() < 0.05


def test_clipped_and_stale_imu_samples_are_counted():
    fl = cached_flight(0)
    k = _tick_index(fl, 3.0)
    tk = fl.ticks[k]
    s0 = tk.imu[0]
    clipped = ImuSample(s0.t_s, s0.gyro_rad_s, np.array([0.0, 0.0, CFG.imu.accel_range_m_s2]))
    stale = ImuSample(tk.imu[1].t_s, tk.imu[1].gyro_rad_s, tk.imu[1].accel_m_s2)
    ticks = _with(fl.ticks, k, imu=[clipped, tk.imu[1], stale, *tk.imu[2:]])
    _, states = _run(ticks)
    assert states[-1].counters["imu_clipped"] == 1 + _saturated_samples(fl.ticks)
    assert states[-1].counters["imu_stale"] == 1


def test_a_gap_in_the_imu_samples_is_integrated_over_the_true_dt():
    """Vehicle spinning at 1 rad/s about the vertical on the pad; 0.1 s of IMU samples are lost. Integrated
    over one nominal sample period the gap would leave a 0.095 rad heading error."""
    rate = 1.0
    q0 = exp_rotvec(np.array([0.02, -0.03, 0.0]))
    ticks, q_true, _ = synthetic_pad(4.0, q0, yaw_rate_rad_s=rate, spin_start_s=2.5, seed=4)
    gap = (3.0, 3.1)
    gapped = [
        Tick(t.t_s, [s for s in t.imu if not gap[0] < s.t_s <= gap[1]], list(t.baro)) for t in ticks
    ]  # ticks inside the gap have no IMU data: degraded, propagated with the held sample
    _, states = _run(gapped, NavConfig())
    _, ref = _run(ticks, NavConfig())
    assert states[-1].counters["imu_gap"] == 1 and ref[-1].counters["imu_gap"] == 0
    e = log_rotvec(mul(q_true(ticks[-1].t_s), conj(states[-1].q_nb)))
    e_ref = log_rotvec(mul(q_true(ticks[-1].t_s), conj(ref[-1].q_nb)))
    # the gap costs (almost) nothing against the run without it (both carry the same ~rate dt / 2 artefact of
    # the rate step at spin-up, which samples cannot represent)
    assert abs(e[2] - e_ref[2]) < 0.001
    assert abs(e[2]) < 0.005
    assert [s.mode for s in states].count("degraded") == 5  # the ticks in (3.0, 3.1]: no sample


def test_an_imu_that_dies_while_aligning_is_degraded_not_an_endless_alignment():
    """The IMU stops 1.0 s into the 2 s alignment: every later tick is degraded (a detection on the pad), the
    alignment never finishes; tick 0 (no sample yet, by construction) stays aligning."""
    ticks, _q, _ = synthetic_pad(3.0, np.array([1.0, 0.0, 0.0, 0.0]), seed=2)
    dead = [Tick(t.t_s, [s for s in t.imu if s.t_s <= 1.0], list(t.baro)) for t in ticks]
    nav, states = _run(dead, NavConfig())
    modes = [s.mode for s in states]
    k1 = next(k for k, t in enumerate(dead) if t.t_s > 1.0)
    assert modes[0] == "aligning" and set(modes[1:k1]) == {"aligning"}
    assert set(modes[k1:]) == {"degraded"} and not nav.initialized
    assert states[-1].counters["degraded_ticks"] == len(dead) - k1


def test_ticks_without_imu_are_published_degraded_with_growing_covariance():
    fl = cached_flight(0)
    k0 = _tick_index(fl, 7.0)
    ticks = list(fl.ticks)
    for k in range(k0, k0 + 5):
        ticks[k] = Tick(ticks[k].t_s, [], list(ticks[k].baro) if k > k0 + 2 else [])
    _, states = _run(ticks)
    assert [s.mode for s in states[k0 - 1 : k0 + 6]] == ["flight"] + ["degraded"] * 5 + ["flight"]
    tr = [np.trace(states[k].P[:9, :9]) for k in range(k0 - 1, k0 + 3)]
    assert all(b > a for a, b in itertools.pairwise(tr))  # grows while nothing corrects it
    assert [states[k].t_s for k in range(k0, k0 + 5)] == [fl.t_s[k] for k in range(k0, k0 + 5)]
    assert states[-1].counters["degraded_ticks"] == 5
    e = _errors(fl, states)
    assert np.sqrt(np.mean(e[k0:, 2] ** 2)) < 0.5  # recovers


def test_static_alignment_levels_from_gravity_and_estimates_the_gyro_bias():
    """Tilted vehicle at rest: after alignment the tilt error is the one the horizontal accelerometer bias
    forces (δθ_h = A δb_a, inseparable from the tilt at rest) and the gyro bias is the mean gyro minus the
    earth rate."""
    psi = 0.5
    cfg = replace(NavConfig(), site=replace(NavConfig().site, pad_heading_rad=psi))
    tilt = np.array([0.035, -0.05, 0.0])  # 2.0 and 2.9 degrees: the shortest arc to the vertical
    q0 = mul(np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)]), exp_rotvec(tilt))
    ticks, _, imu = synthetic_pad(2.0, q0, seed=1)
    nav, states = _run(ticks, cfg)
    s = states[-1]
    assert s.mode == "pad" and nav.initialized
    n = sum(len(t.imu) for t in ticks)
    sf = cfg.imu.accel_noise_std_m_s2 / math.sqrt(n)
    sw = cfg.imu.gyro_noise_std_rad_s / math.sqrt(n)
    # gravity direction: error predicted by the horizontal bias, to within the noise of the mean
    R = to_rotmat(q0)
    dba = imu.accel_bias_b - s.accel_bias_b
    L = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    e = log_rotvec(mul(q0, conj(s.q_nb)))
    np.testing.assert_allclose(e[:2], (L @ R @ dba / G0_M_S2)[:2], atol=4 * sf / G0_M_S2 + 1e-6)
    # heading = pad heading, up to the second-order yaw of two shortest arcs that differ by the tilt error
    assert abs(e[2]) < 2 * np.linalg.norm(tilt) * np.linalg.norm(e[:2]) + 1e-9
    # the bias along gravity is the excess of |f| over g
    u = R.T @ [0.0, 0.0, 1.0]
    assert abs(u @ dba) < 4 * sf
    np.testing.assert_allclose(s.gyro_bias_b, imu.gyro_bias_b, atol=4 * sw)
    # the covariance says the same (per axis, 4 sigma)
    sd = np.sqrt(np.diag(s.P))
    assert np.all(np.abs(e) < 4 * sd[6:9])
    assert np.all(np.abs(imu.gyro_bias_b - s.gyro_bias_b) < 4 * sd[12:15])
    # z from the barometer (no bias by construction of eq. 86): the CG height 0.2 m
    assert abs(s.p_n[2] - 0.2) < 4 * math.sqrt(s.P[2, 2])


def test_align_stationary_covariance_correlates_tilt_and_horizontal_accel_bias():
    cfg = NavConfig()
    q, _, _, P = align_stationary(np.array([0.0, 0.0, G0_M_S2]), np.zeros(3), 400, cfg)
    np.testing.assert_allclose(q, [1.0, 0.0, 0.0, 0.0], atol=1e-15)
    # upright: δθ_x = -δb_a,y / g, δθ_y = δb_a,x / g -> correlation -1 and +1
    corr = P[0:3, 3:6] / np.sqrt(np.outer(np.diag(P)[0:3], np.diag(P)[3:6]))
    assert corr[0, 1] == pytest.approx(-1.0, abs=0.01) and corr[1, 0] == pytest.approx(1.0, abs=0.01)
    np.linalg.cholesky(P)


def _nees_runs(seeds, vcfg, cfg, filt="riekf"):
    out = []
    for seed in seeds:
        fl = fly(seed, vcfg)
        _, states = _run(fl.ticks, cfg, filt)
        e = _errors(fl, states)
        # airborne: up to the first ground contact (the legs' impact saturates the accelerometer)
        t_contact = fl.events.get("touchdown", math.inf)
        k = [i for i, s in enumerate(states) if s.mode == "flight" and fl.t_s[i] <= t_contact]
        out.append(np.array([e[i] @ np.linalg.solve(states[i].P[:9, :9], e[i]) for i in k]))
    n = min(len(x) for x in out)
    return np.array([x[:n] for x in out])


@pytest.mark.slow
@pytest.mark.parametrize("filt", list(FILTERS))
def test_nees_is_consistent_over_monte_carlo_flights(filt):
    """Monte Carlo over seeds with the biases drawn per run (turn-on) from the distribution the filter
    assumes: the average NEES over the M runs at each tick, M ε̄_k ~ χ²(9M), lies in its two-sided 95 %
    interval at most ticks (Bar-Shalom et al. 2001, §5.4.2). Every core: with small errors the four filters
    must all be consistent (they differ where the errors are large, docs/navigation.md)."""
    v = VehicleConfig()
    v = replace(
        v,
        imu=replace(
            v.imu, accel_bias_m_s2=(0.0, 0.0, 0.0), accel_bias_turn_on_std_m_s2=0.03, gyro_bias_turn_on_std_rad_s=0.003
        ),
    )
    cfg = nav_config_for(v, **{"imu.accel_bias_prior_std_m_s2": 0.03})
    M = 6
    nees = _nees_runs(range(M), v, cfg, filt)
    anees = nees.mean(axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], 9 * M) / M
    inside = np.mean((anees > lo) & (anees < hi))
    assert inside >= 0.8
    assert lo < anees.mean() < hi


def test_gnss_fixes_with_latency_bound_the_horizontal_errors():
    v = VehicleConfig()
    # the airframe without its landing ballast (docs/vehicle.md): a 116 m flight, long enough for the unaided
    # horizontal drift to grow well above the fix noise (the ballasted vehicle's 9 s hop drifts 0.1 m/s)
    a = replace(v.airframe, dry_mass_kg=0.55, dry_inertia_transverse_kg_m2=0.021, dry_inertia_axial_kg_m2=4.87e-4)
    v = replace(v, airframe=a, gnss=replace(v.gnss, enabled=True))
    fl = fly(0, v)
    res = {}
    for enabled in (True, False):
        cfg = nav_config_for(v, **{"gnss.enabled": enabled})
        _, states = _run(fl.ticks, cfg)
        e = _errors(fl, states)
        k = [i for i, s in enumerate(states) if s.mode == "flight"]
        res[enabled] = (np.sqrt(np.mean(e[k, 0:2] ** 2)), np.sqrt(np.mean(e[k, 3:5] ** 2)), states[-1].counters)
    assert res[True][2]["gnss_gated"] == 0
    assert res[True][2]["gnss_stale"] <= 1  # the first fix can predate the alignment
    # the fixes (1.5 m, 0.1 m/s, 0.1 s late) make the horizontal drift observable
    assert res[True][0] < 0.5 * res[False][0] and res[True][1] < 0.5 * res[False][1]
    assert res[True][1] < 0.1  # well inside the fix noise: the latency is compensated


def test_liftoff_during_the_alignment_ends_it_with_the_data_so_far():
    v = VehicleConfig()
    v = replace(v, integration=replace(v.integration, pad_hold_s=0.6))  # shorter than pad.align_time_s
    fl = fly(0, v)
    nav, states = _run(fl.ticks, nav_config_for(v))
    modes = [s.mode for s in states]
    assert "pad" not in modes[modes.index("flight") :] and nav.initialized
    assert fl.events["liftoff"] <= nav.liftoff_t_s <= fl.events["liftoff"] + 5 / CFG.imu.rate_hz
    e = _errors(fl, states)
    k = [i for i, m in enumerate(modes) if m == "flight"]
    assert np.sqrt(np.mean(np.sum(e[k, 6:9] ** 2, axis=1))) * DEG < 1.0
    assert np.sqrt(np.mean(e[k, 2] ** 2)) < 0.5
    for i in k:
        np.linalg.cholesky(states[i].P)


# ------------------------------------------------------------------------------------- output at the tick time
def _state_arrays(s):
    return [s.t_s, s.p_n, s.v_n, s.q_nb, s.omega_b, s.accel_bias_b, s.gyro_bias_b, s.P]


@pytest.mark.parametrize("filt", list(FILTERS))
def test_rate_dividing_the_tick_publishes_the_core_state_bit_for_bit(filt):
    """200 Hz IMU at 50 Hz ticks: the last sample of each tick is at the tick time, so propagating the output to
    the tick time must change nothing — the estimates equal those of a Navigator that publishes the core's own
    state, bit for bit (tick stamps k·0.02 and sample stamps m/200 differ by round-off, which must not count)."""
    fl = cached_flight(0)
    a = Navigator(CFG, make_core(filt, CFG))
    b = Navigator(CFG, make_core(filt, CFG), propagate_output=False)
    for tick in fl.ticks:
        sa, sb = a.step(tick), b.step(tick)
        for xa, xb in zip(_state_arrays(sa), _state_arrays(sb), strict=True):
            np.testing.assert_array_equal(xa, xb)
        assert sa.mode == sb.mode


def test_imu_rate_not_dividing_the_tick_publishes_the_state_at_the_tick_time():
    """333 Hz IMU (sim and nav) at 50 Hz ticks: the last sample of a tick is up to 3 ms before the tick time.

    The published position must refer to t_k: its error against the truth at t_k must not jump from tick to
    tick by the motion over the sample-to-tick offset (``|v| (t_k - t_last)``, up to |v|/333 ≈ 0.15 m at
    50 m/s). Reference: the truth at t_k; the tick-to-tick change of the error removes the slowly varying
    filter error, leaving the timing error. The Navigator that publishes the state at the last sample shows
    the effect (so the test can fail); the filter's own state is the same with and without the output
    propagation (it is done on a copy)."""
    rate = 333.0
    vcfg = VehicleConfig()
    vcfg = replace(vcfg, imu=replace(vcfg.imu, rate_hz=rate))
    fl = fly(0, vcfg)
    cfg = nav_config_for(vcfg)
    assert cfg.imu.rate_hz == rate
    a = Navigator(cfg, RIEKF(cfg))
    b = Navigator(cfg, RIEKF(cfg), propagate_output=False)
    sa, sb, offs = [], [], []
    for tick in fl.ticks:
        sa.append(a.step(tick))
        sb.append(b.step(tick))
        np.testing.assert_array_equal(a.core.x, b.core.x)  # the core itself is not disturbed
        np.testing.assert_array_equal(a.core.P, b.core.P)
        offs.append(tick.t_s - tick.imu[-1].t_s if tick.imu else 0.0)
    assert max(offs) > 0.5 / rate  # the case under test does occur
    assert all(s.t_s == tick.t_s for s, tick in zip(sa, fl.ticks, strict=True))
    ea = fl.p_n - np.array([s.p_n for s in sa])
    eb = fl.p_n - np.array([s.p_n for s in sb])
    speed = np.linalg.norm(fl.v_n, axis=1)
    k = np.flatnonzero((speed[1:] > 20.0) & (speed[:-1] > 20.0)) + 1  # fast part of the flight
    k = k[k < len(fl.ticks) - 1]  # the last tick's truth is at the touchdown instant, not at t_k
    motion = speed[k] / rate  # motion over one IMU period at each tick, m
    da = np.linalg.norm(ea[k] - ea[k - 1], axis=1)
    db = np.linalg.norm(eb[k] - eb[k - 1], axis=1)
    # without the propagation the error jumps by a good part of the per-sample motion
    assert np.max(db / motion) > 0.5
    assert np.sqrt(np.mean(db**2)) > 0.25 * np.sqrt(np.mean(motion**2))
    # with it, the error changes from tick to tick by well under that motion (what is left is the filter's
    # own tick-to-tick correction by the barometer, a few mm)
    assert np.max(da / motion) < 0.1
    assert np.sqrt(np.mean(da**2)) < 0.05 * np.sqrt(np.mean(motion**2))

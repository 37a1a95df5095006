"""The rangefinder in navigation: the filters' update (textbook Kalman algebra, the two cores agree), the
Navigator's use of it (flight only, bad readings, gate), its lever arm following the centre of mass, and the
ticks waiting for it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _nav_flights import cached_flight, fly, nav_config_for

from vtvl_common.params import from_flat
from vtvl_common.quaternion import normalize
from vtvl_common.ranging import BEAM_DOWN_B
from vtvl_common.timing import sample_times
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_nav.config import NavConfig
from vtvl_nav.ekf import QuaternionEKF
from vtvl_nav.interface import RangeSample, Tick
from vtvl_nav.measurements import range_model
from vtvl_nav.navigator import Navigator
from vtvl_nav.riekf import RIEKF, reset_jacobian
from vtvl_nav.ticks import TickAssembler

VEHICLE = VehicleConfig()
CFG = nav_config_for(VEHICLE)
NS = 1_000_000_000


def _spd(rng, n, scales):
    a = rng.normal(size=(n, n)) * 0.3
    d = np.diag(np.sqrt(scales))
    return d @ (np.eye(n) + a @ a.T / n) @ d


def _both(seed=3):
    """The two cores initialised on the same state and common covariance, 4 m up, tilted 0.2 rad."""
    rng = np.random.default_rng(seed)
    q = normalize(np.array([math.cos(0.1), math.sin(0.1) * 0.6, math.sin(0.1) * 0.8, 0.0]))
    Pc = _spd(rng, 15, [0.1, 0.1, 0.2, 0.03, 0.03, 0.03, 1e-3, 1e-3, 2e-3, 1e-3, 1e-3, 1e-3, 1e-5, 1e-5, 1e-5])
    p, v = np.array([0.3, -0.2, 4.0]), np.array([0.1, 0.0, -2.0])
    cores = [RIEKF(CFG), QuaternionEKF(CFG)]
    for c in cores:
        c.initialize(p, v, q, np.zeros(3), np.zeros(3), Pc)
    return cores, p, q, Pc


def test_range_update_is_the_textbook_kalman_update_and_both_cores_agree():
    (ri, ek), p, q, Pc = _both()
    lever = np.asarray(CFG.range.lever_arm_b_m)
    rho, H = range_model(p, q, lever, BEAM_DOWN_B)
    R = 0.02**2
    y = 0.05
    S = float((H @ Pc @ H.T)[0, 0]) + R
    K = Pc @ H.T / S
    res_r = ri.update_range(rho + y, R, lever, 16.0)
    res_e = ek.update_range(rho + y, R, lever, 16.0)
    assert res_r.accepted and res_e.accepted
    assert res_r.nis == pytest.approx(y * y / S, rel=1e-12)
    assert res_e.nis == pytest.approx(res_r.nis, rel=1e-9)
    # the position moves by K y; the posterior covariance is (I - K H) P (both cores, common coordinates)
    np.testing.assert_allclose(ri.state()[0], p + (K[:, 0] * y)[0:3], atol=1e-12)
    np.testing.assert_allclose(ek.state()[0], ri.state()[0], atol=1e-9)
    # (I - K H) P, then the attitude reset G of the injected correction (eqs. 92-94)
    G = reset_jacobian((K[:, 0] * y)[6:9])
    P_post = G @ (np.eye(15) - K @ H) @ Pc @ G.T
    np.testing.assert_allclose(ri.covariance_common(), P_post, atol=1e-12)
    np.testing.assert_allclose(ek.covariance_common(), P_post, rtol=1e-6, atol=1e-9)


def test_a_gated_or_impossible_range_leaves_the_state_alone():
    (ri, ek), p, q, _ = _both()
    lever = np.asarray(CFG.range.lever_arm_b_m)
    rho, _ = range_model(p, q, lever, BEAM_DOWN_B)
    for core in (ri, ek):
        x0, P0 = core.x.copy(), core.P.copy()
        res = core.update_range(rho + 5.0, 0.02**2, lever, 16.0)  # a 5 m glitch
        assert not res.accepted and res.nis > 16.0
        np.testing.assert_array_equal(core.x, x0)
        np.testing.assert_array_equal(core.P, P0)
    # an estimate that has the beam pointing up cannot predict a range: not applied, NIS NaN
    for core in (RIEKF(CFG), QuaternionEKF(CFG)):
        core.initialize(p, np.zeros(3), np.array([0.0, 1.0, 0.0, 0.0]), np.zeros(3), np.zeros(3), np.eye(15) * 1e-2)
        x0 = core.x.copy()
        res = core.update_range(3.0, 0.02**2, lever, 16.0)
        assert not res.accepted and math.isnan(res.nis)
        np.testing.assert_array_equal(core.x, x0)


# ------------------------------------------------------------------------------------------- navigator
def _run(ticks, cfg=CFG):
    nav = Navigator(cfg, RIEKF(cfg))
    return nav, [nav.step(t) for t in ticks]


def _replace_range(ticks, k, readings):
    out = list(ticks)
    t = ticks[k]
    out[k] = Tick(t.t_s, list(t.imu), list(t.baro), list(t.gnss), readings)
    return out


def _without_range(ticks, until_s=math.inf):
    return [
        Tick(t.t_s, list(t.imu), list(t.baro), list(t.gnss), [] if t.t_s <= until_s else list(t.range)) for t in ticks
    ]


def test_range_is_ignored_on_the_pad_and_sharpens_the_height_in_flight():
    fl = cached_flight(0)
    nav, with_range = _run(fl.ticks)
    _, pad_removed = _run(_without_range(fl.ticks, until_s=nav.liftoff_t_s - 0.1))
    # on the pad: bit for bit the estimate without any reading
    for a, b in zip(with_range, pad_removed):
        np.testing.assert_array_equal(a.p_n, b.p_n)
        np.testing.assert_array_equal(a.P, b.P)
    # in flight near the ground (the climb's first 12 m, the sensor's range): the height error shrinks
    _, baro_only = _run(fl.ticks, nav_config_for(VEHICLE, **{"range.enabled": False}))
    k = [i for i, s in enumerate(with_range) if s.mode == "flight" and 0.3 < fl.p_n[i][2] < 10.0 and fl.v_n[i][2] > 0]
    assert len(k) > 20
    e_r = np.sqrt(np.mean([(fl.p_n[i][2] - with_range[i].p_n[2]) ** 2 for i in k]))
    e_b = np.sqrt(np.mean([(fl.p_n[i][2] - baro_only[i].p_n[2]) ** 2 for i in k]))
    sd_r = np.sqrt(np.mean([with_range[i].P[2, 2] for i in k]))
    sd_b = np.sqrt(np.mean([baro_only[i].P[2, 2] for i in k]))
    assert e_r < 0.6 * e_b and sd_r < 0.6 * sd_b
    assert e_r < 3.0 * sd_r  # and the smaller covariance is earned


def test_bad_range_readings_are_counted_and_a_glitch_is_exactly_a_missing_reading():
    fl = cached_flight(0)
    _, clean = _run(fl.ticks)
    k = next(i for i, s in enumerate(clean) if s.mode == "flight" and 1.0 < fl.p_n[i][2] < 8.0)
    t = fl.ticks[k]
    (r0,) = t.range  # 50 Hz: one reading per tick
    base = clean[-1].counters
    cases = {
        "range_nonfinite": RangeSample(r0.t_s, math.nan),
        "range_no_return": RangeSample(r0.t_s, math.inf),
        "range_gated": RangeSample(r0.t_s, r0.range_m + 3.0),  # a 3 m glitch: ~150 σ
    }
    _, removed = _run(_replace_range(fl.ticks, k, []))
    for counter, reading in cases.items():
        _, bad = _run(_replace_range(fl.ticks, k, [reading]))
        c = bad[-1].counters
        assert c[counter] == base[counter] + 1, counter
        for other in ("range_nonfinite", "range_gated", "range_forced"):
            if other != counter:
                assert c[other] == base[other]
        for sb, sr in zip(bad, removed):
            np.testing.assert_array_equal(sb.p_n, sr.p_n)
            np.testing.assert_array_equal(sb.P, sr.P)
    # a below-minimum reading (-inf, REP 117) counts as no return too
    _, bad = _run(_replace_range(fl.ticks, k, [RangeSample(r0.t_s, -math.inf)]))
    assert bad[-1].counters["range_no_return"] == base["range_no_return"] + 1


def test_a_core_without_a_range_update_is_refused_when_range_is_enabled():
    class BaroOnly:
        name = "baro_only"

    with pytest.raises(ValueError, match="update_range"):
        Navigator(CFG, BaroOnly())
    Navigator(nav_config_for(VEHICLE, **{"range.enabled": False}), BaroOnly())  # fine without the rangefinder


def test_the_lever_arm_follows_the_centre_of_mass_through_both_burns():
    fl = fly(0, fire_at_s=6.0)  # the landing motor lit in the descent
    nav, states = _run(fl.ticks)
    t_ign = fl.events["landing_ignition"]
    # the landing thrust is detected from the accelerometer within its ramp to the threshold
    assert t_ign <= nav.landing_thrust_t_s <= t_ign + 0.2
    mount = VEHICLE.rangefinder.mount_from_tail_m
    k = [i for i, s in enumerate(states) if s.mode == "flight" and fl.t_s[i] < fl.events["touchdown"]]
    err = np.array([nav.range_lever_b(fl.t_s[i])[2] - (mount - fl.cg_from_tail_m[i]) for i in k])
    # the CG moves by 18 mm over the flight; the schedule tracks it to a millimetre
    assert np.ptp(fl.cg_from_tail_m[k]) > 0.015
    assert np.abs(err).max() < 1e-3


def test_a_start_in_the_air_uses_the_coast_lever_arm():
    nav = Navigator(CFG, RIEKF(CFG))
    nav.start_in_flight(
        10.0,
        np.array([0.0, 0.0, 40.0]),
        np.zeros(3),
        np.array([1.0, 0, 0, 0]),
        np.zeros(3),
        np.zeros(3),
        np.eye(15) * 1e-3,
    )
    lever = nav.range_lever_b(10.5)
    assert lever[2] == pytest.approx(CFG.range.lever_arm_b_m[2] + CFG.range.ascent_lever_dz_m[-1], abs=1e-12)


# ------------------------------------------------------------------------------------------- ticks
def test_ticks_wait_for_the_range_readings_only_when_the_rangefinder_is_used():
    for enabled in (True, False):
        cfg = from_flat(NavConfig, {"range.enabled": enabled})
        a = TickAssembler(cfg)
        a.announce(0)
        a.ready()
        a.announce(20_000_000)
        z = np.zeros(3)
        for t in sample_times(0.0, 0.02, cfg.imu.rate_hz):
            a.add_imu(round(t * NS), z, z)
        a.add_baro(20_000_000, 101325.0)
        if not enabled:
            (tick,) = a.ready()
            assert tick.range == []
            continue
        assert a.ready() == [] and a.waiting_for() == (20_000_000, {"imu": 0, "baro": 0, "gnss": 0, "range": 1})
        a.add_range(20_000_000, 1.25)
        (tick,) = a.ready()
        assert [(s.t_s, s.range_m) for s in tick.range] == [(0.02, 1.25)]


def test_a_persistent_range_offset_is_rejected_while_the_barometer_is_healthy_and_forced_in_without_it():
    """The recovery rule: BARO_FORCE_AFTER gated readings in a row leave the state alone (exactly as missing
    readings). The next one is rejected too while the barometer has been accepted within HEALTHY_WITHIN_S (then the
    rangefinder, not the filter, is wrong: ``range_rejected``); with the barometer silent it is applied without the
    gate (``range_forced``) and moves the height toward it, so a filter that has drifted can recover."""
    from vtvl_nav.navigator import BARO_FORCE_AFTER

    fl = cached_flight(0)
    _, clean = _run(fl.ticks)
    ks = [i for i, s in enumerate(clean) if s.mode == "flight" and 1.0 < fl.p_n[i][2] < 10.0 and fl.v_n[i][2] > 0]
    n = BARO_FORCE_AFTER
    for baro in (True, False):
        ticks = list(fl.ticks)
        if not baro:  # the barometer silent from the first bad reading on
            ticks = [Tick(t.t_s, list(t.imu), [] if i >= ks[0] else list(t.baro), list(t.gnss), list(t.range))
                     for i, t in enumerate(ticks)]  # fmt: skip
        bad, removed = list(ticks), list(ticks)
        for k in ks[: n + 1]:  # consecutive ticks, one reading each, all 2 m long
            (r0,) = ticks[k].range
            bad = _replace_range(bad, k, [RangeSample(r0.t_s, r0.range_m + 2.0)])
            removed = _replace_range(removed, k, [])
        _, b = _run(bad)
        _, r = _run(removed)
        before, at = ks[n - 1], ks[n]
        assert (b[before].counters["range_gated"], b[before].counters["range_forced"]) == (n, 0)
        for i in range(before + 1):
            np.testing.assert_array_equal(b[i].p_n, r[i].p_n)
            np.testing.assert_array_equal(b[i].P, r[i].P)
        if baro:
            assert (b[at].counters["range_rejected"], b[at].counters["range_forced"]) == (1, 0)
            np.testing.assert_array_equal(b[at].p_n, r[at].p_n)  # rejected: as if missing
        else:
            assert (b[at].counters["range_rejected"], b[at].counters["range_forced"]) == (0, 1)
            # forced in: the height moves toward the reading, by the gain of a 2 cm reading on a ~5 mm estimate
            dz = b[at].p_n[2] - r[at].p_n[2]
            assert 0.02 < dz < 2.0

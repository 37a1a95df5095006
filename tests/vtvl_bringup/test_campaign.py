"""Monte Carlo campaign: results do not depend on the workers, the GNSS path equals the graph's, the
aggregation computes what it says."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.stats import chi2
from scipy.stats import t as student_t

from vtvl_bringup.campaign import nav as C
from vtvl_common.geodesy import enu_to_geodetic
from vtvl_common.ros import conversions as cv
from vtvl_nav.evaluation import chi2_bounds
from vtvl_nav.gnss import gnss_sample
from vtvl_nav.navigator import PAD_HEADING_STD_RAD

SHORT = {"integration.max_time_s": 2.6}  # 2 s pad + a little flight; ends by timeout


def _strip(res):
    return json.dumps(res["runs"], sort_keys=True), json.dumps(res["aggregate"], sort_keys=True)


def test_one_or_two_workers_give_identical_results():
    scs = [C.scenario("default", SHORT), C.scenario("excited+gnss", SHORT)]
    one = C.run_campaign(scs, [3, 4], ("riekf",), workers=1, progress=False)
    two = C.run_campaign(scs, [3, 4], ("riekf",), workers=2, progress=False)
    inproc = C.run_campaign(scs, [3, 4], ("riekf",), workers=0, progress=False)
    assert _strip(one) == _strip(two) == _strip(inproc)
    assert [(r["scenario"], r["seed"]) for r in one["runs"]] == [
        ("default", 3), ("default", 4), ("excited+gnss", 3), ("excited+gnss", 4)
    ]  # fmt: skip
    # different seeds are different flights (the seed is the run's, not the worker's)
    r3, r4 = one["runs"][0]["filters"]["riekf"]["flight"], one["runs"][1]["filters"]["riekf"]["flight"]
    assert r3["att_rms_deg"] != r4["att_rms_deg"]
    assert all(r["end_reason"] == "timeout" for r in one["runs"])


def test_dask_executor_gives_the_same_results():
    pytest.importorskip("distributed")
    scs = [C.scenario("default", SHORT)]
    local = C.run_campaign(scs, [5], ("riekf",), workers=0, progress=False)
    dask = C.run_campaign(scs, [5], ("riekf",), workers=1, scheduler="local", progress=False)
    assert _strip(local) == _strip(dask)


def test_campaign_gnss_conversion_is_the_graphs():
    """Sim node -> NavSatFix/Twist -> nav node, with the real message conversions, vs the campaign shortcut."""
    vehicle = C.vehicle_for(C.scenario("default+gnss"))
    nav = C.nav_config(vehicle)
    conv = C._GnssAsSent(vehicle, nav)
    g, a = vehicle.gnss, vehicle.atmosphere
    rng = np.random.default_rng(0)

    class Fix:
        pass

    for _ in range(20):
        fix = Fix()
        fix.t_s = float(rng.uniform(0, 20))
        fix.p_n = rng.normal(scale=[30, 30, 100])
        fix.v_n = rng.normal(scale=20, size=3)
        t_fix = cv.ns_from_s(fix.t_s)
        lat, lon, alt = enu_to_geodetic(fix.p_n, a.latitude_rad, g.pad_longitude_rad, a.pad_altitude_m)
        pos_cov = np.diag([g.horizontal_std_m**2, g.horizontal_std_m**2, g.vertical_std_m**2])
        fm = cv.gnss_fix_msg(t_fix, lat, lon, alt, pos_cov)
        vm = cv.gnss_vel_msg(t_fix, fix.v_n, np.eye(3) * g.velocity_std_m_s**2)
        _, la, lo, al, pc = cv.gnss_fix_fields(fm)
        _, vn, vc = cv.gnss_vel_fields(vm)
        ref = gnss_sample(t_fix, la, lo, al, pc, vn, vc, nav.site)
        t_ns, got = conv.sample(fix)
        assert t_ns == t_fix and got.t_s == ref.t_s
        for f in ("p_n", "p_cov", "v_n", "v_cov"):
            np.testing.assert_array_equal(getattr(got, f), getattr(ref, f))
        np.testing.assert_allclose(got.p_n, fix.p_n, atol=1e-6)  # and the round trip is right


def _run(scenario, seed, rms, n, nees_series):
    m = {k: rms for k in C._POOLED_RMS}
    m.update(n_ticks=n, att_max_deg=2 * rms, nees_mean=float(np.mean(nees_series)))
    t = (np.arange(n) * 0.02).tolist()
    return {
        "scenario": scenario,
        "seed": seed,
        "filters": {"f": {"flight": m, "series": {"t_s": t, "nees": list(nees_series), "att_deg": [0.0] * n}}},
    }


def test_aggregate_pools_rms_and_averages_nees():
    runs = [_run("s", 0, 0.3, 100, np.full(100, 8.0)), _run("s", 1, 0.6, 300, np.full(300, 10.0))]
    a = C.aggregate(runs)["s/f"]
    assert a["runs"] == 2 and a["ticks"] == 400
    assert a["att_rms_deg"] == pytest.approx(math.sqrt((100 * 0.09 + 300 * 0.36) / 400))
    assert a["att_max_deg"] == pytest.approx(1.2) and a["att_max_deg_median_run"] == pytest.approx(0.9)
    # ticks 0..99 averaged over 2 runs (9.0), ticks 100..299 from run 1 only (10.0)
    assert a["anees_time_avg"] == pytest.approx((100 * 8 + 300 * 10) / 400)
    assert (a["anees_lo"], a["anees_hi"]) == pytest.approx(chi2_bounds(9, 2))
    lo1, hi1 = chi2_bounds(9, 1)
    assert lo1 < 10.0 < hi1 and lo1 < 9.0 < hi1
    assert a["anees_inside"] == pytest.approx(1.0)  # 9.0 in the M=2 band, 10.0 in the M=1 band
    assert a["runs_meeting_att_rms_deg"] == 1 and a["runs_meeting_att_max_deg"] == 2
    table = C.campaign_table({"aggregate": C.aggregate(runs)})
    assert "| s | f | 2 |" in table


def test_write_results(tmp_path):
    res = C.run_campaign([C.scenario("default", SHORT)], [1], ("riekf",), workers=0, progress=False)
    p = C.write_results(res, tmp_path)
    back = json.loads(p["json"].read_text())
    assert back["runs"][0]["seed"] == 1 and "default/riekf" in back["aggregate"]
    assert "| default | riekf | 1 |" in p["markdown"].read_text()


def test_aggregate_run_mean_interval_is_the_student_t_interval():
    runs = [_run("s", i, 0.3, 10, np.full(10, v)) for i, v in enumerate((6.0, 8.0, 10.0, 12.0))]
    a = C.aggregate(runs)["s/f"]
    vals = np.array([6.0, 8.0, 10.0, 12.0])
    half = student_t.ppf(0.975, 3) * vals.std(ddof=1) / 2.0  # independent reference: t interval of 4 values
    assert a["nees_run_mean"] == pytest.approx(9.0)
    assert (a["nees_run_mean_ci_lo"], a["nees_run_mean_ci_hi"]) == pytest.approx((9.0 - half, 9.0 + half))
    one = C.aggregate(runs[:1])["s/f"]
    assert one["nees_run_mean_ci_lo"] is None and one["nees_run_mean_ci_hi"] is None


def test_pad_heading_survey_error_is_drawn_from_the_filters_prior():
    """The surveyed pad heading of each run is off by n ~ N(0, PAD_HEADING_STD_RAD²) (the truth heading is 0)."""
    e = np.array([C.pad_heading_survey_error(s) for s in range(2000)])
    assert e.tolist() == [C.pad_heading_survey_error(s) for s in range(2000)]  # a function of the seed
    # sample variance: (n-1) s²/σ² ~ χ²(n-1), two-sided 99.9 %
    lo, hi = chi2.ppf([0.0005, 0.9995], e.size - 1) / (e.size - 1)
    assert lo < np.var(e, ddof=1) / PAD_HEADING_STD_RAD**2 < hi
    assert abs(e.mean()) < 3.3 * PAD_HEADING_STD_RAD / math.sqrt(e.size)
    sc = C.scenario("default")
    assert C.run_nav_config(sc, 11).site.pad_heading_rad == C.pad_heading_survey_error(11)
    fixed = C.Scenario("fixed", nav_overrides={"site.pad_heading_rad": 0.25})
    assert C.run_nav_config(fixed, 11).site.pad_heading_rad == 0.25


def test_a_poor_heading_scenario_is_off_by_its_magnitude_with_an_honest_prior():
    """heading90+gnss: the surveyed heading is off by ±90° (both signs over the seeds), and the navigator is told
    a 90° standard deviation; the plant is the excited flight with GNSS."""
    sc = C.scenario("heading90+gnss")
    errs = []
    for seed in range(20):
        cfg = C.run_nav_config(sc, seed)
        assert cfg.site.pad_heading_std_rad == pytest.approx(math.radians(90.0))
        assert abs(cfg.site.pad_heading_rad) == pytest.approx(math.radians(90.0))
        errs.append(cfg.site.pad_heading_rad)
    assert min(errs) < 0.0 < max(errs)
    assert C.vehicle_for(sc).gnss.enabled and not C.vehicle_for(sc).aero_enabled
    # the default scenarios keep the surveyed pad's prior
    assert C.run_nav_config(C.scenario("default"), 3).site.pad_heading_std_rad == PAD_HEADING_STD_RAD


def test_matched_pad_pseudo_measurements_describe_the_rigid_pad():
    """The plant holds the vehicle exactly still at the origin on the pad: the pseudo-measurements are exact,
    so the matched filter's stds are far below one IMU sample's velocity / position noise."""
    vehicle = C.vehicle_for(C.scenario("default"))
    nav = C.nav_config(vehicle)
    dt = 1.0 / vehicle.imu.rate_hz
    assert nav.pad.zupt_velocity_std_m_s < vehicle.imu.accel_noise_std_m_s2 * dt
    assert nav.pad.zupt_position_std_m < vehicle.imu.accel_noise_std_m_s2 * dt


def test_errors_at_liftoff_are_drawn_from_the_filters_covariance():
    """Right after liftoff the velocity and heading errors are those the pad phase left: over M runs the
    block NEES at the first flight ticks averages to its dof, M ε̄ ~ χ²(dof M) (Bar-Shalom et al. §5.4.2).
    Regression test of the under-confidence root cause: with pad pseudo-measurement noise the rigid pad never
    realises, and a surveyed heading equal to the truth, these were ~0.1 and ~0.01 of their dof."""
    from vtvl_nav.evaluation import compute_errors, flight_window, nav_block

    sc = C.scenario("default", {"integration.max_time_s": 2.4})
    M = 40
    blocks = {"velocity": [3, 4, 5], "heading": [8]}
    sums = {k: np.zeros(5) for k in blocks}
    for seed in range(M):
        r = C.fly(sc, seed, ("riekf",))
        err = compute_errors(r["est"]["riekf"], r["truth"])
        t_lift, _ = flight_window(r["truth"], r["events"])
        # the first ticks the filter flies: after the truth's liftoff and once it has declared its own (a liftoff
        # just before a tick leaves that tick on the pad, pinned by its zero-velocity pseudo-measurements)
        mode = np.asarray(r["est"]["riekf"]["mode"])
        k0 = int(np.flatnonzero((err.t_s > t_lift) & (mode == "flight"))[0])
        P9 = nav_block(r["est"]["riekf"]["P"][k0 : k0 + 5])
        for name, idx in blocks.items():
            e = err.e9[k0 : k0 + 5][:, idx]
            Pb = P9[:, idx][:, :, idx]
            sums[name] += np.einsum("ki,ki->k", e, np.linalg.solve(Pb, e[..., None])[..., 0])
    for name, idx in blocks.items():
        lo, hi = chi2.ppf([0.0005, 0.9995], len(idx) * M) / M
        assert np.all((lo < sums[name] / M) & (sums[name] / M < hi)), (name, sums[name] / M, lo, hi)

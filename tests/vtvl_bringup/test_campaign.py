"""Monte Carlo campaign: results do not depend on the workers, the GNSS path equals the graph's, the
aggregation computes what it says."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vtvl_bringup import campaign as C
from vtvl_common.geodesy import enu_to_geodetic
from vtvl_common.ros import conversions as cv
from vtvl_nav.evaluation import chi2_bounds
from vtvl_nav.gnss import gnss_sample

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
    assert all(r["end_event"] == "timeout" for r in one["runs"])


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

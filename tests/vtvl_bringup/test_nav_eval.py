"""Replay evaluation: the replay hands the Navigator the node's Ticks, reproduces the recorded /nav/odom bit for
bit, reads the run's NavConfig, and scores the estimates against /truth/odom."""

from __future__ import annotations

import random
from dataclasses import replace

import numpy as np
import pytest
from navbag import nav_messages, node_ticks, sim_messages, write_bag

from vtvl_bringup.campaign import nav as C
from vtvl_bringup.campaign import nav_eval as NE
from vtvl_nav.evaluation import compute_errors
from vtvl_nav.navigator import Navigator
from vtvl_nav.riekf import RIEKF

SHORT = {"integration.max_time_s": 3.2}  # 2 s pad, ~1 s of powered flight, ends by timeout


@pytest.fixture(scope="module")
def gnss_flight():
    sc = C.scenario("default+gnss", SHORT)
    ticks, vehicle, nav = sim_messages(sc, seed=7)
    return sc, ticks, vehicle, nav


def _assert_same_ticks(a, b):
    assert len(a) == len(b) and len(a) > 100
    for x, y in zip(a, b):
        assert x.t_s == y.t_s
        assert [s.t_s for s in x.imu] == [s.t_s for s in y.imu]
        for s, r in zip(x.imu, y.imu):
            np.testing.assert_array_equal(s.gyro_rad_s, r.gyro_rad_s)
            np.testing.assert_array_equal(s.accel_m_s2, r.accel_m_s2)
        assert [(s.t_s, s.pressure_pa) for s in x.baro] == [(s.t_s, s.pressure_pa) for s in y.baro]
        assert [(s.t_s, s.range_m) for s in x.range] == [(s.t_s, s.range_m) for s in y.range]
        assert [s.t_s for s in x.gnss] == [s.t_s for s in y.gnss]
        for s, r in zip(x.gnss, y.gnss):
            for f in ("p_n", "p_cov", "v_n", "v_cov"):
                np.testing.assert_array_equal(getattr(s, f), getattr(r, f))


def _flat(ticks):
    return [(t, m) for _k, msgs in ticks for t, m in msgs]


def test_replay_builds_the_nodes_ticks_in_any_arrival_order(gnss_flight, tmp_path):
    _sc, ticks, _vehicle, nav = gnss_flight
    ref = node_ticks(_flat(ticks), nav)
    assert sum(len(t.gnss) for t in ref) >= 8  # GNSS fixes did reach the ticks
    assert sum(len(t.range) for t in ref) >= 100  # and the rangefinder's readings
    bag = write_bag(tmp_path / "run", ticks, nav)
    cfg, source = NE.bag_nav_config(bag)
    assert cfg == nav and source.endswith("params.yaml")
    _assert_same_ticks(list(NE.replay_ticks(bag, cfg)), ref)
    # the recorder's arrival order differs from the publication order: same ticks
    rng = random.Random(3)
    shuffled = write_bag(tmp_path / "run2", ticks, nav, reorder=lambda m: rng.sample(m, len(m)))
    _assert_same_ticks(list(NE.replay_ticks(shuffled, cfg)), ref)


def test_replayed_estimates_equal_the_recorded_nav_odom(gnss_flight, tmp_path):
    _sc, ticks, _vehicle, nav = gnss_flight
    navigator = Navigator(nav, RIEKF(nav))
    states = [navigator.step(t) for t in node_ticks(_flat(ticks), nav)]  # what the node would publish
    bag = write_bag(tmp_path / "run", ticks, nav, extra=nav_messages(states, nav, "riekf"))
    est = NE.replay_estimates(bag, "riekf")
    assert set(est) >= {"t_s", "p_n", "v_n", "q_nb", "P"}
    np.testing.assert_array_equal(est["p_n"], np.array([s.p_n for s in states]))
    np.testing.assert_array_equal(est["q_nb"], np.array([s.q_nb for s in states]))
    np.testing.assert_array_equal(est["P"], np.array([s.P for s in states]))
    rec = NE.recorded_estimates(bag)
    assert NE.recorded_filter_name(bag) == "riekf"
    d = NE.compare_with_recorded(est, rec)
    assert d["n_common"] == d["n_replayed"] == d["n_recorded"] == len(states)
    assert d["max_dp_m"] == 0.0 and d["max_dq"] == 0.0 and d["max_dpose_cov"] == 0.0
    assert d["max_dv_m_s"] < 1e-12  # through base_link and back
    # replaying the same bag twice gives identical estimates (issue 3)
    again = NE.replay_estimates(bag, "riekf")
    for k in ("p_n", "v_n", "q_nb", "P"):
        np.testing.assert_array_equal(again[k], est[k])


def test_replay_equals_the_campaign_path(gnss_flight, tmp_path):
    """Graph-format bag -> replay and in-process campaign ticks give the same estimates."""
    sc, ticks, _vehicle, nav = gnss_flight
    bag = write_bag(tmp_path / "run", ticks, nav)
    est = NE.replay_estimates(bag, "riekf")
    direct = C.fly(sc, 7, ("riekf",))["est"]["riekf"]
    for k in ("t_s", "p_n", "v_n", "q_nb", "P"):
        np.testing.assert_array_equal(direct[k], est[k])


def test_config_fallback_and_gnss_override(gnss_flight, tmp_path):
    _sc, ticks, _vehicle, nav = gnss_flight
    no_gnss = [(k, [(t, m) for t, m in msgs if not t.startswith("/gnss")]) for k, msgs in ticks]
    bag = write_bag(tmp_path / "run", no_gnss, nav, params=False)
    cfg, source = NE.bag_nav_config(bag)
    assert "default vehicle" in source and not cfg.gnss.enabled  # no params.yaml; bag without GNSS -> off
    with pytest.raises(ValueError, match="GNSS"):
        NE.bag_nav_config(bag, gnss=True)
    bag2 = write_bag(tmp_path / "run2", ticks, replace(nav, baro=replace(nav.baro, noise_std_pa=2.5)))
    cfg2, _ = NE.bag_nav_config(bag2, gnss=False)
    assert cfg2.baro.noise_std_pa == 2.5 and not cfg2.gnss.enabled
    # without GNSS the replay still completes every tick
    est = NE.replay_estimates(bag, "riekf")
    assert len(est["t_s"]) == len(ticks)


def test_evaluate_bag_table_and_plots(gnss_flight, tmp_path):
    _sc, ticks, _vehicle, nav = gnss_flight
    bag = write_bag(tmp_path / "run", ticks, nav)
    res = NE.evaluate_bag(bag, ["riekf", "ekf"])
    lift = next(e.t_s for e in res.events if e.name == "liftoff")
    end = next(e.t_s for e in res.events if e.name == "flight_end")
    assert res.window == (pytest.approx(lift), pytest.approx(end))
    fe = res.filters["riekf"]
    # the flight metrics are those of the errors at the ticks after liftoff (independent recomputation)
    truth = NE.bagmod.odometry_arrays(bag)
    err = compute_errors(fe.est, truth)
    sel = (err.t_s > lift) & (err.t_s <= end)
    assert fe.flight["n_ticks"] == sel.sum() > 40
    assert fe.flight["pos_vert_rms_m"] == pytest.approx(np.sqrt(np.mean(err.dp_n[sel, 2] ** 2)))
    assert fe.pad["n_ticks"] + fe.flight["n_ticks"] == len(err.t_s)
    table = NE.metrics_table(res)
    assert "| attitude RMS [deg] |" in table and "riekf" in table and "ekf" in table
    paths = NE.plot_evaluation(res, tmp_path / "plots")
    assert set(paths) == {"errors_riekf", "nees_riekf", "errors_ekf", "nees_ekf", "attitude_error"}
    for p in paths.values():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_filter_is_refused():
    with pytest.raises(ValueError, match="unknown filter"):
        NE.make_core("kalman9000", None)
    core = NE.make_core("vtvl_nav.riekf:RIEKF", C.nav_config(C.vehicle_for(C.scenario("default"))))
    assert core.name == "riekf"

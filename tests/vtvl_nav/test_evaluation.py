"""Evaluation metrics against cases with a known answer (synthetic estimates, analytic errors, χ² statistics)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from vtvl_common import quaternion as quat
from vtvl_nav import evaluation as ev
from vtvl_nav.interface import ERR

DEG = math.pi / 180.0
N_TICKS = 400


def _truth(n=N_TICKS, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.02
    p = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    v = rng.normal(size=(n, 3))
    q = ev.quat_exp(rng.normal(scale=0.7, size=(n, 3)))
    return {"t_s": t, "p_n": p, "v_n": v, "q_nb": q}


def _random_spd(rng, n=15):
    a = rng.normal(size=(n, n))
    s = np.exp(rng.uniform(np.log(1e-3), np.log(1e-1), size=n))
    return (a @ a.T / n + np.eye(n)) * np.outer(s, s)


def _estimates_from_P(truth, P, rng):
    """estimate = truth - e with e ~ N(0, P_9) in ERR coordinates (δp = p_true - p_est, q_true = exp(δθ)⊗q_est)."""
    n = len(truth["t_s"])
    P9 = ev.nav_block(P)
    L = np.linalg.cholesky(P9)
    e = np.einsum("nij,nj->ni", L, rng.normal(size=(n, 9)))
    q_est = ev.quat_mul(ev.quat_conj(ev.quat_exp(e[:, 6:9])), truth["q_nb"])
    return {
        "t_s": truth["t_s"].copy(),
        "p_n": truth["p_n"] - e[:, :3],
        "v_n": truth["v_n"] - e[:, 3:6],
        "q_nb": q_est,
        "P": P,
    }, e


def test_quaternion_helpers_match_the_njit_reference():
    rng = np.random.default_rng(1)
    a = ev.quat_exp(rng.normal(size=(20, 3)))
    b = ev.quat_exp(rng.normal(size=(20, 3)))
    for i in range(20):
        np.testing.assert_allclose(ev.quat_mul(a[i], b[i]), quat.mul(a[i], b[i]), atol=1e-15)
        np.testing.assert_allclose(ev.quat_log(a[i]), quat.log_rotvec(a[i]), atol=1e-13)
    phi = rng.normal(size=(20, 3))
    np.testing.assert_allclose(ev.quat_log(ev.quat_exp(phi * 0.5)), phi * 0.5, atol=1e-12)


def test_one_degree_attitude_offset_gives_one_degree_in_the_navigation_frame():
    truth = _truth()
    # q_true = exp(δθ) ⊗ q_est with δθ = 1 deg about north: q_est = exp(-δθ) ⊗ q_true
    dth = np.array([0.0, 1.0 * DEG, 0.0])
    est = dict(truth, q_nb=ev.quat_mul(ev.quat_conj(ev.quat_exp(np.tile(dth, (N_TICKS, 1)))), truth["q_nb"]))
    err = ev.compute_errors(est, truth)
    np.testing.assert_allclose(err.dth_n, np.tile(dth, (N_TICKS, 1)), atol=1e-12)
    np.testing.assert_allclose(err.att_deg, 1.0, atol=1e-10)
    np.testing.assert_allclose(err.tilt_deg, 1.0, atol=1e-10)
    np.testing.assert_allclose(err.heading_deg, 0.0, atol=1e-10)
    m = ev.run_metrics(err)
    assert m["att_rms_deg"] == pytest.approx(1.0, abs=1e-9) and m["att_max_deg"] == pytest.approx(1.0, abs=1e-9)
    assert m["pos_vert_rms_m"] == 0.0 and m["vel_horiz_rms_m_s"] == 0.0
    # a body-frame offset is not the same as a navigation-frame one: rotate about body y instead
    est_b = dict(truth, q_nb=ev.quat_mul(truth["q_nb"], ev.quat_conj(ev.quat_exp(np.tile(dth, (N_TICKS, 1))))))
    err_b = ev.compute_errors(est_b, truth)
    np.testing.assert_allclose(err_b.att_deg, 1.0, atol=1e-10)  # same angle...
    expect = np.array([quat.rotate(truth["q_nb"][i], dth) for i in range(N_TICKS)])
    np.testing.assert_allclose(err_b.dth_n, expect, atol=1e-12)  # ...about the body axis seen in n


def test_position_velocity_errors_and_axis_metrics():
    truth = _truth()
    est = dict(truth, p_n=truth["p_n"] - [3.0, -4.0, 0.5], v_n=truth["v_n"] + [0.0, 0.0, 0.2])
    m = ev.run_metrics(ev.compute_errors(est, truth))
    assert m["pos_horiz_rms_m"] == pytest.approx(5.0) and m["pos_vert_rms_m"] == pytest.approx(0.5)
    assert m["pos_rms_m_e"] == pytest.approx(3.0) and m["pos_max_m_n"] == pytest.approx(4.0)
    assert m["vel_vert_rms_m_s"] == pytest.approx(0.2) and m["vel_horiz_rms_m_s"] == 0.0
    assert m["pos_max_m"] == pytest.approx(math.sqrt(25.25))


def test_errors_are_taken_at_common_stamps_only():
    truth = _truth()
    sel = np.arange(5, N_TICKS, 3)
    est = {k: v[sel] for k, v in truth.items()}
    est["p_n"] = est["p_n"] + 1.0
    err = ev.compute_errors(est, truth)
    np.testing.assert_array_equal(err.t_s, truth["t_s"][sel])
    np.testing.assert_allclose(err.dp_n, -1.0)


def test_nees_of_errors_drawn_from_P_is_chi2_9():
    rng = np.random.default_rng(2)
    truth = _truth(2000)
    P = np.array([_random_spd(rng) for _ in range(2000)])
    est, e = _estimates_from_P(truth, P, rng)
    err = ev.compute_errors(est, truth)
    np.testing.assert_allclose(err.e9, e, atol=1e-9)  # the drawn errors are recovered exactly
    # direct reference: e^T P9^-1 e
    P9 = ev.nav_block(P)
    ref = np.array([e[i] @ np.linalg.inv(P9[i]) @ e[i] for i in range(2000)])
    np.testing.assert_allclose(err.nees, ref, rtol=1e-8)
    # mean of 2000 χ²(9): std = sqrt(18/2000) = 0.095 -> 4.5 sigma band
    assert abs(np.mean(err.nees) - 9.0) < 0.43
    m = ev.run_metrics(err)
    assert m["nees_mean_lo"] <= m["nees_mean"] <= m["nees_mean_hi"]
    # fraction inside the 95 % interval: binomial(2000, 0.95), std 0.0049
    assert abs(m["nees_in_bounds"] - 0.95) < 0.025


def test_nav_block_picks_p_v_theta():
    P = np.arange(15 * 15, dtype=float).reshape(15, 15)
    B = ev.nav_block(P[None])[0]
    np.testing.assert_array_equal(B, P[:9, :9])  # ERR lays p, v, θ out first
    assert (ERR.P.start, ERR.TH.stop) == (0, 9)


def test_chi2_bounds_values():
    lo, hi = ev.chi2_bounds(9, 1)
    assert lo == pytest.approx(2.700389, rel=1e-5) and hi == pytest.approx(19.022768, rel=1e-5)
    lo, hi = ev.chi2_bounds(9, 50)
    assert lo == pytest.approx(chi2.ppf(0.025, 450) / 50) and hi == pytest.approx(chi2.ppf(0.975, 450) / 50)
    assert lo < 9.0 < hi


def _mc(M, scale_P=1.0, n=300, seed=3):
    rng = np.random.default_rng(seed)
    base = np.array([_random_spd(rng) for _ in range(n)])
    runs = []
    for i in range(M):
        truth = _truth(n, seed=100 + i)
        est, _ = _estimates_from_P(truth, base, rng)
        est["P"] = base * scale_P
        err = ev.compute_errors(est, truth)
        runs.append((err.t_s, err.nees))
    return ev.anees(runs)


def test_anees_of_a_consistent_filter_is_near_9_and_inside_bounds():
    r = _mc(20)
    assert r["runs"] == 20 and np.all(r["m"] == 20)
    lo, hi = ev.chi2_bounds(9, 20)
    np.testing.assert_allclose(r["lo"], lo) and np.testing.assert_allclose(r["hi"], hi)
    assert abs(r["inside"] - 0.95) < 0.06  # binomial(300, 0.95): std 0.0126
    assert r["time_avg_lo"] <= r["time_avg"] <= r["time_avg_hi"]  # errors independent across ticks here
    assert abs(r["time_avg"] - 9.0) < 0.2


def test_scaled_down_P_is_detected_as_overconfident():
    r = _mc(20, scale_P=0.5)  # filter claims half the variance it has: NEES doubles
    assert r["inside"] < 0.05 and r["time_avg"] > r["time_avg_hi"]
    assert abs(r["time_avg"] - 18.0) < 0.5
    r2 = _mc(20, scale_P=2.0)  # pessimistic: NEES halves, below the lower bound
    assert r2["inside"] < 0.05 and r2["time_avg"] < r2["time_avg_lo"]


def test_anees_with_runs_of_different_length_uses_per_tick_counts():
    t = np.arange(10) * 0.02
    r = ev.anees([(t, np.full(10, 9.0)), (t[:6], np.full(6, 3.0))])
    np.testing.assert_array_equal(r["m"], [2] * 6 + [1] * 4)
    np.testing.assert_allclose(r["anees"], [6.0] * 6 + [9.0] * 4)
    assert r["lo"][0] == pytest.approx(ev.chi2_bounds(9, 2)[0]) and r["lo"][-1] == pytest.approx(
        ev.chi2_bounds(9, 1)[0]
    )


def test_non_positive_definite_P_gives_nan_nees_not_an_exception():
    truth = _truth(5)
    P = np.tile(np.eye(15), (5, 1, 1))
    P[2] = 0.0
    err = ev.compute_errors(dict(truth, P=P), truth)
    assert np.isnan(err.nees[2]) and np.all(err.nees[[0, 1, 3, 4]] < 1e-20)
    assert ev.run_metrics(err)["nees_nonfinite"] == 1


class _Ev:
    def __init__(self, t_s, name):
        self.t_s, self.name = t_s, name


def test_flight_window_from_events_and_from_truth():
    t = np.arange(0, 5.0001, 0.02)
    z = np.where(t > 2.1, (t - 2.1) ** 2, 0.0)
    vz = np.where(t > 2.1, 2 * (t - 2.1), 0.0)
    truth = {"t_s": t, "p_n": np.c_[0 * t, 0 * t, z], "v_n": np.c_[0 * t, 0 * t, vz]}
    w = ev.flight_window(truth, [_Ev(2.13, "liftoff"), _Ev(3.0, "apogee"), _Ev(4.513, "touchdown")])
    assert w == (2.13, 4.513)
    masks = ev.phase_masks(t, w)
    assert ev.phase_masks(t, (2.13, 4.52))["flight"][t > 4.51].sum() == 1  # an end on a tick keeps it
    sel = t[masks["flight"]]
    assert sel[0] == pytest.approx(2.14) and sel[-1] == pytest.approx(4.50)  # not the tick containing touchdown
    assert t[masks["pad"]][-1] == pytest.approx(2.12)
    w2 = ev.flight_window(truth)  # truth: last stamp before motion (2.10 s, moving from 2.12 s)
    assert w2[0] == pytest.approx(2.10) and w2[1] == pytest.approx(5.0)

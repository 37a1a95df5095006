"""Tests of the §6.3 quaternion EKF baseline (vtvl_nav.ekf)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vtvl_common.earth import G0_M_S2, earth_rate_n
from vtvl_common.quaternion import conj, exp_rotvec, log_rotvec, mul, normalize, rotate_inv, skew, tilt_angle, to_rotmat
from vtvl_nav.config import NavConfig
from vtvl_nav.ekf import IX, NX, QuaternionEKF, attitude_error, common_map, dtheta_dq, process_model
from vtvl_nav.interface import ERR
from vtvl_nav.measurements import imu_noise_variances

ROOT = Path(__file__).resolve().parents[2]
CONFIG_DIR = ROOT / "src" / "vtvl_bringup" / "config"
DEG = np.pi / 180.0


def _random_state(rng, q_norm=1.0):
    q = normalize(rng.normal(size=4)) * q_norm
    return np.concatenate(
        [rng.normal(size=3) * 10, rng.normal(size=3) * 5, q, rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.01]
    )


def _num_jac(fun, x, h=1e-6):
    f0 = fun(x)
    J = np.zeros((f0.size, x.size))
    for j in range(x.size):
        d = np.zeros(x.size)
        d[j] = h
        J[:, j] = (fun(x + d) - fun(x - d)) / (2 * h)
    return J


def _spd(rng, n, scales):
    A = rng.normal(size=(n, n))
    C = A @ A.T / n + 0.5 * np.eye(n)
    d = np.asarray(scales)
    return C * np.outer(d, d)


# ------------------------------------------------------------------------------------------- Jacobians
@pytest.mark.parametrize(
    ("seed", "q_norm", "gyro_scale", "dt"),
    [(0, 1.0, 1.0, 0.005), (1, 1.3, 3.0, 0.005), (2, 1.0, 1e-5, 0.005), (3, 0.8, 0.5, 0.05), (4, 1.1, 10.0, 0.05)],
)
def test_F_and_B_match_finite_differences(seed, q_norm, gyro_scale, dt):
    """Analytic F, B vs central differences of f, including the mid-step-attitude terms of the velocity and
    position rows (case 4: |ω| dt ~ 0.9 rad, so the mid-step rotation is far from the start or end attitude)."""
    rng = np.random.default_rng(seed)
    x = _random_state(rng, q_norm)
    gyro = rng.normal(size=3) * gyro_scale
    accel = rng.normal(size=3) * 5 + np.array([0, 0, 9.8])
    earth = earth_rate_n(0.9) * 1e3  # exaggerated so that the earth-rate terms matter numerically
    _, F, B, _ = process_model(x, dt, gyro, accel, earth)
    Fn = _num_jac(lambda xx: process_model(xx, dt, gyro, accel, earth)[0], x)
    u = np.concatenate([gyro, accel])
    Bn = _num_jac(lambda uu: process_model(x, dt, uu[:3], uu[3:], earth)[0], u)
    np.testing.assert_allclose(F, Fn, atol=2e-8)
    np.testing.assert_allclose(B, Bn, atol=2e-8)


def test_process_model_matches_analytic_step():
    """Constant body rate and a specific force with a known n-frame acceleration at the middle of the step:
    exact quaternion step ``q ⊗ exp(ω dt/2)`` (§6.3), Euler/Taylor position and velocity with the specific
    force rotated by the mid-step attitude ``R(q) Exp(ω dt/2)``, earth rate subtracted (eq. 83)."""
    rng = np.random.default_rng(4)
    q = normalize(rng.normal(size=4))
    omega = np.array([0.4, -0.7, 1.1])
    earth = earth_rate_n(0.9)
    a_n = np.array([0.3, -0.2, 4.0])
    ba, bg = np.array([0.05, -0.02, 0.01]), np.array([0.002, 0.001, -0.003])
    gyro = omega + rotate_inv(q, earth) + bg
    dt = 0.01
    q1 = mul(q, exp_rotvec(omega * dt))  # attitude at the end of the step
    qm = mul(q, exp_rotvec(0.5 * omega * dt))  # mid-step attitude (the trapezoid-mean sample's instant)
    accel = rotate_inv(qm, a_n - np.array([0, 0, -G0_M_S2])) + ba
    x = np.concatenate([[1.0, 2.0, 3.0], [0.5, -0.5, 2.0], q, ba, bg])
    xn, _, _, w = process_model(x, dt, gyro, accel, earth)
    np.testing.assert_allclose(w, omega, atol=1e-14)
    np.testing.assert_allclose(xn[IX.Q], q1, atol=1e-14)
    np.testing.assert_allclose(xn[IX.V], x[IX.V] + a_n * dt, atol=1e-12)
    np.testing.assert_allclose(xn[IX.P], x[IX.P] + x[IX.V] * dt + 0.5 * a_n * dt**2, atol=1e-12)
    np.testing.assert_array_equal(xn[10:], x[10:])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_nominal_step_equals_the_riekf_strapdown(seed):
    """Like-for-like comparison: with the same state and inputs, one EKF step and one RIEKF strapdown step give
    the same position, velocity and attitude (same discretisation; only the error parameterisation differs)."""
    from vtvl_nav.riekf import RIEKF

    rng = np.random.default_rng(10 + seed)
    x = _random_state(rng)
    gyro = rng.normal(size=3) * 2.0
    accel = rng.normal(size=3) * 5 + np.array([0, 0, 30.0])
    cfg = NavConfig()
    dt = 1.0 / 333.0
    r = RIEKF(cfg)
    r.initialize(x[IX.P], x[IX.V], x[IX.Q], x[IX.BA], x[IX.BG], np.eye(ERR.N) * 1e-4)
    r.predict(dt, gyro, accel)
    xe = process_model(x, dt, gyro, accel, earth_rate_n(cfg.site.latitude_rad))[0]
    p, v, q = r.state()[0:3]
    np.testing.assert_allclose(xe[IX.P], p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(xe[IX.V], v, rtol=0, atol=1e-12)
    assert np.linalg.norm(attitude_error(xe[IX.Q], q)) < 1e-14
    # and the end-of-step attitude would differ by ~|f||ω|dt/2 in acceleration: the test can tell them apart
    qe = mul(x[IX.Q], exp_rotvec(gyro * dt))
    a_end = to_rotmat(qe) @ (accel - x[IX.BA])
    a_mid = (xe[IX.V] - x[IX.V]) / dt + np.array([0, 0, G0_M_S2])
    assert np.linalg.norm(a_end - a_mid) > 1e-3


def test_baro_H_matches_finite_differences():
    cfg = NavConfig()
    f = QuaternionEKF(cfg)
    rng = np.random.default_rng(5)
    for z in (0.0, 57.3, 1200.0):
        x = _random_state(rng)
        x[2] = z
        _, H = f.baro_model(x)
        Hn = _num_jac(lambda xx: np.array([f.baro_model(xx)[0]]), x, h=1e-3)
        np.testing.assert_allclose(H, Hn, rtol=1e-6, atol=1e-9)
        assert H[0, 2] < 0  # pressure falls with height


def test_position_velocity_H_match_finite_differences():
    f = QuaternionEKF()
    x = _random_state(np.random.default_rng(6))
    np.testing.assert_allclose(f._H_pos, _num_jac(lambda xx: xx[IX.P], x), atol=1e-9)
    np.testing.assert_allclose(f._H_vel, _num_jac(lambda xx: xx[IX.V], x), atol=1e-9)


# ------------------------------------------------------------------------------------------- covariance map
def test_dtheta_dq_matches_finite_differences():
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = normalize(rng.normal(size=4))

        def dth(qq, q=q):
            return log_rotvec(mul(normalize(qq), conj(q)))

        np.testing.assert_allclose(dtheta_dq(q), _num_jac(dth, q), atol=1e-8)
        np.testing.assert_allclose(dtheta_dq(q) @ q, 0.0, atol=1e-15)


def test_common_covariance_round_trip():
    rng = np.random.default_rng(8)
    f = QuaternionEKF()
    q = normalize(rng.normal(size=4))
    Pc = _spd(rng, 15, [1, 1, 1, 0.1, 0.1, 0.1, 0.01, 0.01, 0.02, 0.05, 0.05, 0.05, 1e-3, 1e-3, 1e-3])
    f.initialize(np.zeros(3), np.zeros(3), q, np.zeros(3), np.zeros(3), Pc)
    np.testing.assert_allclose(f.covariance_common(), Pc, rtol=1e-12, atol=1e-18)
    assert np.linalg.eigvalsh(f.P).min() > 0  # the 16-state covariance is PD (small variance along q)
    np.testing.assert_allclose(f.P[IX.Q, IX.Q] @ q, 1e-12 * q, atol=1e-15)  # decoupled norm direction


def test_common_covariance_matches_monte_carlo():
    """Sample the 16-state Gaussian, convert every sample to the common error coordinates with the exact
    nonlinear map (normalise, ``δθ = log(q_s ⊗ q̂*)``), compare with ``covariance_common()``."""
    rng = np.random.default_rng(9)
    q = normalize(rng.normal(size=4))
    # a 16-state covariance with a generic (not tangent-only) quaternion block
    P16 = _spd(rng, NX, [1, 1, 1, 0.1, 0.1, 0.1, 5e-4, 5e-4, 5e-4, 5e-4, 0.05, 0.05, 0.05, 1e-3, 1e-3, 1e-3])
    f = QuaternionEKF()
    f.x = np.concatenate([np.zeros(6), q, np.zeros(6)])
    f.P = P16
    Pc = f.covariance_common()
    n = 40000
    X = rng.multivariate_normal(f.x, P16, size=n)
    E = np.empty((n, ERR.N))
    E[:, :6] = X[:, :6] - f.x[:6]
    E[:, 9:] = X[:, 10:] - f.x[10:]
    qc = conj(q)
    for i in range(n):
        E[i, ERR.TH] = log_rotvec(mul(normalize(X[i, IX.Q]), qc))
    S = np.cov(E.T)
    L = np.linalg.cholesky(Pc)
    W = np.linalg.solve(L, np.linalg.solve(L, S).T)  # L^-1 S L^-T ~ I
    # Wishart: element std ~ sqrt(2/n) (diagonal), sqrt(1/n) off-diagonal -> 6 sigma bound
    assert np.abs(W - np.eye(ERR.N)).max() < 6 * np.sqrt(2.0 / n)


def test_process_noise_over_true_dt():
    """From a zero covariance, one predict adds the angle and velocity random walk of
    :func:`imu_noise_variances` over the true dt (here a gap of 3 nominal periods)."""
    cfg = NavConfig()
    f = QuaternionEKF(cfg)
    q = normalize(np.array([0.9, 0.1, -0.2, 0.3]))
    f.initialize(np.zeros(3), np.zeros(3), q, np.zeros(3), np.zeros(3), np.zeros((15, 15)))
    dt = 3.0 / cfg.imu.rate_hz
    f_n = np.array([0.3, -0.4, G0_M_S2])  # specific force in n (tilted slightly so all axes couple)
    gyro = rotate_inv(q, earth_rate_n(cfg.site.latitude_rad))  # at rest: the gyro sees the earth rate only
    f.predict(dt, gyro, rotate_inv(q, f_n))
    np.testing.assert_allclose(f.x[IX.Q], q, atol=1e-16)
    vth, vdv, vbg, vba = imu_noise_variances(dt, cfg.imu)
    Pc = f.covariance_common()
    # angle increment noise n_θ (n frame, var vth) over the step tilts the MID-step attitude by n_θ/2, which
    # rotates the specific force: δv = (dt/2)·(-[f_n]×)·n_θ + n_dv, δp = (dt/2)·δv
    Sf = skew(f_n)
    np.testing.assert_allclose(Pc[ERR.TH, ERR.TH], vth * np.eye(3), rtol=1e-9, atol=1e-20)
    np.testing.assert_allclose(Pc[ERR.V, ERR.TH], -dt / 2 * vth * Sf, rtol=1e-6, atol=1e-22)
    np.testing.assert_allclose(Pc[ERR.V, ERR.V], vdv * np.eye(3) + dt**2 / 4 * vth * Sf @ Sf.T, rtol=1e-6, atol=1e-22)
    np.testing.assert_allclose(
        Pc[ERR.P, ERR.P], dt**2 / 4 * (vdv * np.eye(3) + dt**2 / 4 * vth * Sf @ Sf.T), rtol=1e-6, atol=1e-24
    )
    np.testing.assert_allclose(Pc[ERR.BG, ERR.BG], vbg * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(Pc[ERR.BA, ERR.BA], vba * np.eye(3), rtol=1e-12)


# ------------------------------------------------------------------------------------------- updates
def test_joseph_update_equals_textbook_and_gate():
    rng = np.random.default_rng(10)
    f = QuaternionEKF()
    q = normalize(rng.normal(size=4))
    Pc = _spd(rng, 15, [1, 1, 2, 0.3, 0.3, 0.3, 0.01, 0.01, 0.02, 0.05, 0.05, 0.05, 1e-3, 1e-3, 1e-3])
    f.initialize(np.array([1.0, 2.0, 3.0]), np.zeros(3), q, np.zeros(3), np.zeros(3), Pc)
    P0 = f.P.copy()
    x0 = f.x.copy()
    R = np.diag([0.5, 0.7, 0.9])
    # zero innovation: the state does not move, P must equal the optimal-gain forms (eqs. 70, 72)
    res = f.update_position(x0[IX.P], R, 25.0)
    assert res.accepted and res.nis == pytest.approx(0.0, abs=1e-20)
    H = f._H_pos
    K = P0 @ H.T @ np.linalg.inv(H @ P0 @ H.T + R)
    np.testing.assert_allclose(f.P, (np.eye(NX) - K @ H) @ P0, atol=1e-12)
    np.testing.assert_allclose(f.x, x0, atol=1e-15)
    # an innovation: NIS = y^T S^-1 y, the state moves by K y
    f.x, f.P = x0.copy(), P0.copy()
    y = np.array([0.5, -0.3, 0.2])
    res = f.update_position(x0[IX.P] + y, R, 25.0)
    S = H @ P0 @ H.T + R
    assert res.nis == pytest.approx(y @ np.linalg.solve(S, y), rel=1e-12)
    np.testing.assert_allclose(f.x[IX.P], x0[IX.P] + (K @ y)[IX.P], atol=1e-12)
    assert np.linalg.norm(f.x[IX.Q]) == pytest.approx(1.0, abs=1e-15)
    # gated: a 10-sigma baro glitch is rejected and nothing changes
    x1, P1 = f.x.copy(), f.P.copy()
    h, Hb = f.baro_model(f.x)
    s = float((Hb @ f.P @ Hb.T)[0, 0]) + 4.0
    res = f.update_baro(h + 10 * np.sqrt(s), 4.0, 16.0)
    assert not res.accepted and res.nis == pytest.approx(100.0, rel=1e-9)
    np.testing.assert_array_equal(f.x, x1)
    np.testing.assert_array_equal(f.P, P1)
    assert not f.update_baro(float("nan"), 4.0, 16.0).accepted
    np.testing.assert_array_equal(f.x, x1)


def test_quaternion_stays_unit_and_P_pd():
    rng = np.random.default_rng(11)
    f = QuaternionEKF()
    f.initialize(np.zeros(3), np.zeros(3), normalize(rng.normal(size=4)), np.zeros(3), np.zeros(3), np.eye(15) * 0.01)
    for k in range(5000):
        f.predict(0.005, rng.normal(size=3) * 5.0, rng.normal(size=3) * 20.0)
        if k % 4 == 0:
            f.update_baro(101325.0 + rng.normal() * 50, 4.0, 1e12)
            f.update_velocity(rng.normal(size=3), np.eye(3), 1e12)
        assert abs(np.linalg.norm(f.x[IX.Q]) - 1.0) < 1e-14
    assert np.linalg.eigvalsh(f.P).min() > 0
    assert np.linalg.eigvalsh(f.covariance_common()).min() > 0


# ------------------------------------------------------------------------------------------- scenarios
def _imu(seed, **over):
    from dataclasses import replace

    from vtvl_common.vehicle.config import ImuConfig
    from vtvl_sim.sensors import ImuModel

    cfg = replace(ImuConfig(), **over)
    return ImuModel(cfg, NavConfig().site.latitude_rad, np.random.default_rng(seed))


def _prior(att_std, ba_std, bg_std, p_std=0.1, v_std=0.05):
    return np.diag([p_std**2] * 3 + [v_std**2] * 3 + [att_std**2] * 3 + [ba_std**2] * 3 + [bg_std**2] * 3)


def test_static_vehicle_estimates_gyro_bias_and_gravity_direction():
    """Upright vehicle at rest for 15 s, IMU from the plant's model (gravity + earth rate + bias + noise),
    zero-velocity/position pseudo-measurements. The horizontal gyro bias (body x, y = n east, north here) is
    observable through the tilt; the vertical one (heading drift) is not (only through the tiny earth rate).
    The estimated gravity direction converges to the measured one, true tilt + horizontal accelerometer
    bias / g (indistinguishable at rest); the tilt error stays inside the filter's 3 sigma."""
    cfg = NavConfig()
    imu = _imu(12)
    q_true = np.array([1.0, 0.0, 0.0, 0.0])
    f = QuaternionEKF(cfg)
    q0 = mul(exp_rotvec(np.array([0.6, -0.8, 0.0]) * DEG), q_true)  # 1 deg tilt error
    f.initialize(np.zeros(3), np.zeros(3), q0, np.zeros(3), np.zeros(3), _prior(2 * DEG, 0.1, 0.01))
    dt = 1.0 / cfg.imu.rate_hz
    fb = np.array([0.0, 0.0, G0_M_S2])
    for k in range(int(15 / dt)):
        g, a = imu.sample(q_true, np.zeros(3), fb)
        f.predict(dt, g, a)
        if k % 4 == 3:
            assert f.update_velocity(np.zeros(3), np.eye(3) * 1e-4, 1e6).accepted
            f.update_position(np.zeros(3), np.eye(3) * 1e-4, 1e6)
    _, _, q, ba, bg = f.state()
    Pc = f.covariance_common()
    sd_bg = np.sqrt(np.diag(Pc)[ERR.BG])
    err_bg = imu.gyro_bias_b - bg
    assert np.all(np.abs(err_bg[:2]) < 4 * sd_bg[:2])
    assert np.all(np.abs(err_bg[:2]) < 2e-4)  # 50x below the 0.01 rad/s prior
    # the vertical bias drives the heading, seen only through the tiny earth-rate cross-coupling
    # (gyrocompassing): far less certain than the horizontal ones, and still consistent
    assert sd_bg[2] > 5 * sd_bg[:2].max()
    assert abs(err_bg[2]) < 4 * sd_bg[2]
    # gravity direction in body axes: estimated vs what the accelerometer sees on average
    up_est = rotate_inv(q, np.array([0, 0, 1.0]))
    up_meas = (fb + imu.accel_bias_b - ba) / np.linalg.norm(fb + imu.accel_bias_b - ba)
    assert np.degrees(np.arccos(min(1.0, up_est @ up_meas))) < 0.05
    # and the true tilt error is bounded by the bias ambiguity |b_a,h|/g plus noise, inside 3 sigma
    tilt_err = attitude_error(q_true, q)[:2]
    assert np.linalg.norm(tilt_err) < np.linalg.norm(imu.accel_bias_b[:2]) / G0_M_S2 + 0.2 * DEG
    assert np.all(np.abs(tilt_err) < 3 * np.sqrt(np.diag(Pc)[ERR.TH][:2]))
    assert tilt_angle(q) < 1.0 * DEG


def test_constant_rate_rotation_is_tracked():
    """The vehicle spins about its CG at a constant body rate (truth q(t) = q0 ⊗ exp(ω t/2)), at rest in
    position. Attitude error stays small and consistent; the rotation makes every gyro-bias axis observable.
    Each step gets the mean of the samples at both ends of the interval, as the Navigator feeds it."""
    cfg = NavConfig()
    imu = _imu(13)
    omega = np.array([0.3, -0.2, 1.0])
    q0 = normalize(np.array([0.95, 0.1, 0.2, -0.1]))
    f = QuaternionEKF(cfg)
    f.initialize(np.zeros(3), np.zeros(3), q0, np.zeros(3), np.zeros(3), _prior(0.5 * DEG, 0.1, 0.01))
    dt = 1.0 / cfg.imu.rate_hz
    n = int(40 / dt)
    errs = np.empty((n, 3))
    sds = np.empty((n, 3))
    g0, a0 = imu.sample(q0, omega, rotate_inv(q0, np.array([0, 0, G0_M_S2])))
    for k in range(n):
        t = (k + 1) * dt
        q_true = mul(q0, exp_rotvec(omega * t))
        g, a = imu.sample(q_true, omega, rotate_inv(q_true, np.array([0, 0, G0_M_S2])))
        f.predict(dt, 0.5 * (g0 + g), 0.5 * (a0 + a))
        g0, a0 = g, a
        if k % 4 == 3:
            f.update_velocity(np.zeros(3), np.eye(3) * 1e-4, 1e6)
            f.update_position(np.zeros(3), np.eye(3) * 1e-4, 1e6)
        errs[k] = attitude_error(q_true, f.state()[2])
        sds[k] = np.sqrt(np.diag(f.covariance_common())[ERR.TH])
    assert np.linalg.norm(errs, axis=1).max() < 2.0 * DEG
    last = slice(n // 2, n)
    assert np.sqrt((np.linalg.norm(errs[last], axis=1) ** 2).mean()) < 0.3 * DEG
    # normalised attitude errors over the second half: chi2(3)-like, mean 3 (loose, samples correlated)
    nees = ((errs[last] / sds[last]) ** 2).sum(axis=1).mean()
    assert 0.3 < nees < 9.0
    err_bg = imu.gyro_bias_b - f.state()[4]
    assert np.all(np.abs(err_bg) < 5e-4)
    # the compensated rate reproduces the true body rate within the gyro noise
    assert np.linalg.norm(f.omega_b - omega) < 5 * cfg.imu.gyro_noise_std_rad_s * np.sqrt(3)


@pytest.fixture(scope="module")
def default_flight():
    from vtvl_common.vehicle.config import VehicleConfig
    from vtvl_sim.plant import Plant

    plant = Plant.from_config(VehicleConfig(), CONFIG_DIR, 3)
    outs = [plant.initial_output()]
    while not outs[-1].done:
        outs.append(plant.step(np.zeros(3)))
    return plant, outs


def test_default_flight_covariance_spd_and_errors_bounded(default_flight):
    plant, outs = default_flight
    cfg = NavConfig()
    f = QuaternionEKF(cfg)
    tr = outs[0].truth
    f.initialize(
        tr.p_n,
        tr.v_n,
        tr.q_nb,
        plant.imu_model.accel_bias_b,
        plant.imu_model.gyro_bias_b,
        _prior(0.5 * DEG, 0.02, 1e-3),
    )
    t_prev = tr.t_s
    var_baro = cfg.baro.noise_std_pa**2
    att, dz, dvz, rejected = [], [], [], 0
    for o in outs[1:]:
        for s in o.imu:
            f.predict(s.t_s - t_prev, s.gyro_rad_s, s.accel_m_s2)
            t_prev = s.t_s
        for b in o.baro:
            rejected += not f.update_baro(b.pressure_pa, var_baro, cfg.baro.gate_chi2).accepted
        Pc = f.covariance_common()
        np.testing.assert_allclose(Pc, Pc.T, rtol=0, atol=0)
        np.linalg.cholesky(Pc)  # raises if not PD
        np.linalg.cholesky(f.P)
        p, v, q, _, _ = f.state()
        assert abs(np.linalg.norm(q) - 1.0) < 1e-14
        att.append(np.linalg.norm(attitude_error(o.truth.q_nb, q)))
        dz.append(o.truth.p_n[2] - p[2])
        dvz.append(o.truth.v_n[2] - v[2])
    assert outs[-1].truth.t_s > 8.0  # a whole flight (pad hold, burn, coast, descent)
    assert max(o.truth.p_n[2] for o in outs) > 20.0  # a real climb (the reference: 28 m)
    assert rejected <= 3  # ~0 expected at a 4-sigma gate on ~700 samples
    assert max(att) < 0.5 * DEG
    assert np.sqrt(np.mean(np.square(dz))) < 0.3
    assert np.sqrt(np.mean(np.square(dvz))) < 0.15


def test_rotation_of_common_map_is_rotation_invariant():
    """``J(q)`` is ``2 [0 I] M(q*)``: for q = identity it is ``[0 | 2 I3]``, and ``T`` keeps the other blocks."""
    T = common_map(np.array([1.0, 0, 0, 0]))
    np.testing.assert_array_equal(T[ERR.TH, IX.Q], np.hstack([np.zeros((3, 1)), 2 * np.eye(3)]))
    q = normalize(np.array([0.3, -0.5, 0.7, 0.2]))
    J = dtheta_dq(q)
    np.testing.assert_allclose(J @ J.T, 4 * np.eye(3), atol=1e-14)
    # a body-frame rotation δθ_b applied on the right is the n-frame δθ = R δθ_b
    dth_b = np.array([1e-7, -2e-7, 3e-7])
    dq = mul(q, exp_rotvec(dth_b)) - q
    np.testing.assert_allclose(J @ dq, to_rotmat(q) @ dth_b, atol=1e-13)

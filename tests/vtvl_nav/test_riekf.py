"""RIEKF core: Jacobians F, G, H against finite differences of the nonlinear maps, Joseph update against the
textbook KF, gating, strapdown against analytic motion (constant-rate rotation in free fall)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtvl_common.earth import G0_M_S2, earth_rate_n
from vtvl_common.quaternion import conj, exp_rotvec, log_rotvec, mul
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import ERR
from vtvl_nav.measurements import H_POS, baro_pressure
from vtvl_nav.riekf import (
    RIEKF,
    error_jacobian,
    inject,
    left_jacobian,
    predict_kernel,
    reset_jacobian,
    state_error,
)

RNG = np.random.default_rng(42)


def _random_state(rng) -> np.ndarray:
    x = np.zeros(16)
    x[0:3] = rng.normal(size=3) * [5.0, 5.0, 50.0]
    x[3:6] = rng.normal(size=3) * [2.0, 2.0, 20.0]
    x[6:10] = exp_rotvec(rng.normal(size=3))
    x[10:13] = rng.normal(size=3) * 0.05
    x[13:16] = rng.normal(size=3) * 0.005
    return x


def _propagate(x, dt, gyro, accel, earth):
    y = x.copy()
    P = np.eye(15)
    predict_kernel(y, P, dt, gyro, accel, earth, G0_M_S2, np.zeros(4))
    return y


@pytest.mark.parametrize("case", range(6))
def test_error_jacobian_F_matches_finite_differences(case):
    """Perturb the nominal state through the injection (eq. 91), propagate both with the strapdown and
    compare the propagated error with F δx."""
    rng = np.random.default_rng(case)
    x = _random_state(rng)
    gyro = rng.normal(size=3) * 2.0
    accel = rng.normal(size=3) * 10.0 + [0.0, 0.0, 20.0]
    earth = earth_rate_n(0.9) * (1.0 if case % 2 else 2000.0)  # exaggerated: makes the earth-rate terms visible
    dt = [0.005, 0.05][case % 2]
    F = error_jacobian(x, dt, gyro, accel, earth)
    x1 = _propagate(x, dt, gyro, accel, earth)
    h = 1e-6
    J = np.zeros((15, 15))
    for i in range(15):
        d = np.zeros(15)
        d[i] = h
        ep = state_error(_propagate(inject(x, d), dt, gyro, accel, earth), x1)
        em = state_error(_propagate(inject(x, -d), dt, gyro, accel, earth), x1)
        J[:, i] = (ep - em) / (2 * h)
    np.testing.assert_allclose(F, J, atol=2e-8 * max(1.0, np.abs(F).max()))
    # the blocks that must be exactly structural
    np.testing.assert_array_equal(F[ERR.BA, :], np.eye(15)[ERR.BA, :])
    np.testing.assert_array_equal(F[ERR.BG, :], np.eye(15)[ERR.BG, :])


@pytest.mark.parametrize("case", range(4))
def test_reset_jacobian_G_matches_finite_differences(case):
    """δθ⁺(δθ) = log(exp(δθ/2) ⊗ exp(-δθ̂/2)); G = ∂δθ⁺/∂δθ at δθ = δθ̂ (eq. 94)."""
    rng = np.random.default_rng(10 + case)
    th_hat = rng.normal(size=3) * [0.01, 0.1, 0.5, 1.5][case]

    def new_err(th):
        return log_rotvec(mul(exp_rotvec(th), conj(exp_rotvec(th_hat))))

    h = 1e-6
    J = np.zeros((3, 3))
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        J[:, i] = (new_err(th_hat + d) - new_err(th_hat - d)) / (2 * h)
    G = reset_jacobian(th_hat)
    np.testing.assert_allclose(G[ERR.TH, ERR.TH], J, atol=1e-8)
    G_other = G.copy()
    G_other[ERR.TH, ERR.TH] = np.eye(3)
    np.testing.assert_array_equal(G_other, np.eye(15))
    if case == 0:  # first order: I + [δθ̂/2]x for the n-frame error
        first = np.eye(3) + 0.5 * np.array(
            [[0, -th_hat[2], th_hat[1]], [th_hat[2], 0, -th_hat[0]], [-th_hat[1], th_hat[0], 0]]
        )
        np.testing.assert_allclose(G[ERR.TH, ERR.TH], first, atol=np.dot(th_hat, th_hat))


def test_left_jacobian_matches_finite_differences_and_small_angle_series():
    for scale in [1e-6, 1e-3, 0.5, 2.5]:
        phi = RNG.normal(size=3) * scale
        h = 1e-7
        J = np.zeros((3, 3))
        for i in range(3):
            d = np.zeros(3)
            d[i] = h
            qp = mul(exp_rotvec(phi + d), conj(exp_rotvec(phi)))
            qm = mul(exp_rotvec(phi - d), conj(exp_rotvec(phi)))
            J[:, i] = (log_rotvec(qp) - log_rotvec(qm)) / (2 * h)
        np.testing.assert_allclose(left_jacobian(phi), J, atol=1e-7)


def test_baro_jacobian_matches_finite_differences():
    cfg = NavConfig()
    core = RIEKF(cfg)
    x = _random_state(np.random.default_rng(5))
    x[2] = 80.0
    core.initialize(x[0:3], x[3:6], x[6:10], x[10:13], x[13:16], np.eye(15))
    s = cfg.site
    ref = (s.pad_altitude_m, s.sea_level_pressure_pa, s.sea_level_temperature_k)
    # the core's H: one update with a huge measurement noise exposes S - R = H P H^T with P = I
    core.P = np.eye(15)
    y_meas = baro_pressure(x[2], *ref) + 3.0
    res = core.update_baro(y_meas, 1e12, math.inf)
    h = 1e-3  # pressure ~1e5 Pa: a smaller step loses digits to rounding
    J = np.zeros(15)
    for i in range(15):
        d = np.zeros(15)
        d[i] = h
        J[i] = (baro_pressure(inject(x, d)[2], *ref) - baro_pressure(inject(x, -d)[2], *ref)) / (2 * h)
    assert np.count_nonzero(np.abs(J) > 1e-9) == 1  # only δp_z
    S = J @ J + 1e12
    assert res.nis == pytest.approx(9.0 / S, rel=1e-9)
    np.testing.assert_allclose(core._H_baro[0], J, rtol=1e-7, atol=1e-9)


def _core_with(P, x):
    core = RIEKF(NavConfig())
    core.initialize(x[0:3], x[3:6], x[6:10], x[10:13], x[13:16], P)
    return core


def _spd(rng, n=15, scale=1e-2):
    A = rng.normal(size=(n, n)) * math.sqrt(scale)
    return A @ A.T + 1e-4 * np.eye(n)


def test_position_update_is_the_joseph_kalman_update_followed_by_injection_and_reset():
    rng = np.random.default_rng(8)
    x = _random_state(rng)
    P = _spd(rng)
    Rm = np.diag([0.3, 0.2, 0.5])
    z = x[0:3] + rng.normal(size=3) * 0.3
    core = _core_with(P, x)
    res = core.update_position(z, Rm, math.inf)
    # textbook KF in the error state (independent numpy implementation)
    H = H_POS
    y = z - x[0:3]
    S = H @ P @ H.T + Rm
    K = P @ H.T @ np.linalg.inv(S)
    dx = K @ y
    P_post = P - K @ S @ K.T  # optimal-gain form, equal to Joseph for the optimal K
    G = reset_jacobian(dx[6:9])
    assert res.accepted and res.nis == pytest.approx(y @ np.linalg.solve(S, y))
    np.testing.assert_allclose(core.P, G @ P_post @ G.T, atol=1e-12)
    x_ref = inject(x, dx)
    np.testing.assert_allclose(core.x, x_ref, atol=1e-12)
    assert abs(np.linalg.norm(core.x[6:10]) - 1.0) < 1e-14
    np.testing.assert_array_equal(core.P, core.P.T)


def test_gate_rejects_large_innovations_without_touching_the_state():
    rng = np.random.default_rng(9)
    x = _random_state(rng)
    P = _spd(rng)
    core = _core_with(P, x)
    Rm = 0.01 * np.eye(3)
    z = x[0:3] + np.array([0.0, 0.0, 50.0])
    S = P[0:3, 0:3] + Rm
    y = z - x[0:3]
    res = core.update_position(z, Rm, 25.0)
    assert not res.accepted and res.nis == pytest.approx(y @ np.linalg.solve(S, y))
    np.testing.assert_array_equal(core.x, x)
    np.testing.assert_array_equal(core.P, 0.5 * (P + P.T))
    nan = core.update_velocity(np.array([np.nan, 0.0, 0.0]), Rm, 25.0)  # NaN NIS never passes a gate
    assert not nan.accepted
    np.testing.assert_array_equal(core.x, x)


def test_constant_rate_rotation_in_free_fall_is_tracked_exactly():
    """Noise-free IMU (earth rate included) of a body spinning at a constant rate in free fall (specific force
    zero): q(t) = q0 ⊗ exp(ω t / 2), v = v0 + g t, p = p0 + v0 t + g t²/2 analytically."""
    cfg = NavConfig()
    core = RIEKF(cfg)
    earth = earth_rate_n(cfg.site.latitude_rad)
    w = np.array([0.4, -0.3, 2.0])
    q0 = exp_rotvec(np.array([0.1, 0.2, -0.3]))
    p0, v0 = np.array([1.0, 2.0, 3.0]), np.array([0.5, -0.5, 30.0])
    bg = np.array([0.002, -0.001, 0.0015])
    ba = np.array([0.03, -0.02, 0.04])
    core.initialize(p0, v0, q0, ba, bg, 1e-6 * np.eye(15))
    rate, T = 200.0, 10.0
    n = int(rate * T)
    g_n = np.array([0.0, 0.0, -G0_M_S2])
    for k in range(1, n + 1):
        t_mid = (k - 0.5) / rate
        q_mid = mul(q0, exp_rotvec(w * t_mid))
        gyro = w + (conj_rot(q_mid) @ earth) + bg
        core.predict(1.0 / rate, gyro, ba + 0.0)
    p, v, q, _, _ = core.state()
    q_ref = mul(q0, exp_rotvec(w * T))
    att_err = np.linalg.norm(log_rotvec(mul(q_ref, conj(q))))
    # exact but for the earth-rate compensation, evaluated at the start attitude of each interval: a rate error
    # of at most |ω_ie| |ω| dt / 2, which accumulates to at most |ω_ie| |ω| dt T / 2 (3.7e-6 rad here)
    bound = np.linalg.norm(earth) * np.linalg.norm(w) * T / rate / 2
    assert att_err < bound
    np.testing.assert_allclose(v, v0 + g_n * T, atol=1e-9)
    np.testing.assert_allclose(p, p0 + v0 * T + 0.5 * g_n * T * T, atol=1e-8)


def conj_rot(q):
    """R_bn of q_nb."""
    from vtvl_common.quaternion import to_rotmat

    return to_rotmat(q).T


def test_predict_keeps_covariance_symmetric_and_grows_it_by_the_process_noise():
    cfg = NavConfig()
    core = RIEKF(cfg)
    core.initialize(np.zeros(3), np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(3), np.zeros(3), np.zeros((15, 15)))
    dt = 1.0 / cfg.imu.rate_hz
    core.predict(dt, np.zeros(3), np.array([0.0, 0.0, G0_M_S2]))
    # from P = 0 one step gives Q: angle random walk and velocity random walk of one sample
    assert core.P[6, 6] == pytest.approx((cfg.imu.gyro_noise_std_rad_s * dt) ** 2)
    assert core.P[3, 3] == pytest.approx((cfg.imu.accel_noise_std_m_s2 * dt) ** 2)
    assert core.P[12, 12] == pytest.approx(cfg.imu.gyro_bias_walk_rad_s_sqrt_s**2 * dt)
    np.testing.assert_array_equal(core.P, core.P.T)
    np.linalg.cholesky(core.P)


def test_static_vehicle_gyro_bias_and_attitude_consistent_with_covariance():
    """A core at rest with a noisy IMU (vtvl_sim's model) and zero-velocity updates keeps its attitude and its
    errors inside the covariance (4 sigma per axis)."""
    from vtvl_common.vehicle.config import ImuConfig
    from vtvl_sim.sensors import ImuModel

    cfg = NavConfig()
    imu = ImuModel(ImuConfig(), cfg.site.latitude_rad, np.random.default_rng(3))
    q_true = exp_rotvec(np.array([0.03, -0.02, 0.7]))
    f_b = conj_rot(q_true) @ np.array([0.0, 0.0, G0_M_S2])
    core = RIEKF(cfg)
    P0 = np.diag([1e-4] * 6 + [1e-6] * 3 + [1e-6] * 3 + [1e-4] * 3)
    ba0 = imu.accel_bias_b.copy()  # accel bias known (isolates the gyro bias estimation)
    core.initialize(np.zeros(3), np.zeros(3), q_true, ba0, np.zeros(3), P0)
    dt = 1.0 / cfg.imu.rate_hz
    for k in range(int(30 / dt)):
        gyro, accel = imu.sample(q_true, np.zeros(3), f_b)
        core.predict(dt, gyro, accel)
        if k % 4 == 3:
            core.update_velocity(np.zeros(3), 1e-4 * np.eye(3), math.inf)
            core.update_position(np.zeros(3), 1e-4 * np.eye(3), math.inf)
    _, _, q, _, bg = core.state()
    sd = np.sqrt(np.diag(core.P))
    e_th = log_rotvec(mul(q_true, conj(q)))
    e_bg = imu.gyro_bias_b - bg
    assert np.all(np.abs(e_th) < 4 * sd[ERR.TH])
    # the horizontal gyro biases are observable through tilt -> velocity (ZUPT): estimated
    assert np.all(np.abs(e_bg[:2]) < 4 * sd[ERR.BG][:2])
    assert np.all(sd[ERR.BG][:2] < 2e-4)

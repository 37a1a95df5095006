"""Run-time cost of a filter core and of ``Navigator.step`` (ROS-free; wired into scripts/bench.py).

Synthetic data of a vehicle at rest on the pad then accelerating (gravity + earth rate + bias + noise): the
cost of one predict, one barometer update and one Navigator tick (``rate/tick`` IMU samples + the barometer
samples of the tick) does not depend on the trajectory.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from vtvl_common.earth import G0_M_S2, earth_rate_n
from vtvl_common.timing import sample_times

from .config import NavConfig
from .interface import BaroSample, FilterCore, ImuSample, Tick
from .measurements import baro_pressure
from .navigator import Navigator

__all__ = ["bench_core", "synthetic_ticks"]


def synthetic_ticks(cfg: NavConfig, n_ticks: int, seed: int = 0) -> list[Tick]:
    """Ticks of a vehicle at rest upright (specific force g, earth rate, a gyro bias, white noise).

    Parameters
    ----------
    cfg : NavConfig
        Rates, noise figures, tick and site.
    n_ticks : int
        Number of ticks from t = tick.
    seed : int
        Noise seed.
    """
    rng = np.random.default_rng(seed)
    tick = cfg.lockstep.tick_s
    s = cfg.site
    earth = earth_rate_n(s.latitude_rad)
    bg = np.array([0.002, -0.001, 0.0015])
    p_pad = float(baro_pressure(0.2, s.pad_altitude_m, s.sea_level_pressure_pa, s.sea_level_temperature_k))
    ticks = []
    for k in range(1, n_ticks + 1):
        t0, t1 = (k - 1) * tick, k * tick
        imu = [
            ImuSample(
                float(t),
                earth + bg + cfg.imu.gyro_noise_std_rad_s * rng.standard_normal(3),
                np.array([0.0, 0.0, G0_M_S2]) + cfg.imu.accel_noise_std_m_s2 * rng.standard_normal(3),
            )
            for t in sample_times(t0, t1, cfg.imu.rate_hz)
        ]
        baro = [
            BaroSample(float(t), p_pad + cfg.baro.noise_std_pa * rng.standard_normal())
            for t in sample_times(t0, t1, cfg.baro.rate_hz)
        ]
        ticks.append(Tick(t1, imu, baro))
    return ticks


def _per_call_us(fn: Callable[[], object], n: int) -> float:
    fn()  # warm-up (numba compilation, caches)
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def bench_core(make_core: Callable[[NavConfig], FilterCore], cfg: NavConfig | None = None, n: int = 2000) -> dict:
    """Microseconds per predict, per barometer update, per position update and per Navigator tick.

    Parameters
    ----------
    make_core : callable
        ``make_core(cfg) -> FilterCore`` (e.g. the class ``RIEKF``).
    cfg : NavConfig, optional
        Navigation parameters (default ``NavConfig()``).
    n : int
        Repetitions per figure.

    Returns
    -------
    dict
        ``{"predict_us", "baro_update_us", "position_update_us", "tick_us", "tick_flight_us", "tick_flight_p50_us",
        "tick_flight_p99_us", "tick_flight_max_us", "imu_per_tick", "baro_per_tick"}``: ``tick_us`` is the mean over
        a pad phase (alignment, then ZUPTs), ``tick_flight_*`` over 400 ticks after the alignment without pad
        pseudo-measurements (the flight cost: mean, p50, p99, max).
    """
    cfg = cfg or NavConfig()
    core = make_core(cfg)
    P0 = np.diag([0.01] * 6 + [1e-4] * 3 + [1e-2] * 3 + [1e-6] * 3)
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    core.initialize(np.zeros(3), np.zeros(3), q0, np.zeros(3), np.zeros(3), P0)
    dt = 1.0 / cfg.imu.rate_hz
    gyro = np.array([0.01, -0.02, 0.03])
    accel = np.array([0.1, -0.2, 1.5 * G0_M_S2])
    out = {"predict_us": _per_call_us(lambda: core.predict(dt, gyro, accel), n)}
    s = cfg.site
    p = float(baro_pressure(0.0, s.pad_altitude_m, s.sea_level_pressure_pa, s.sea_level_temperature_k))
    var = cfg.baro.noise_std_pa**2

    def baro():
        core.initialize(np.zeros(3), np.zeros(3), q0, np.zeros(3), np.zeros(3), P0)
        core.update_baro(p, var, math.inf)

    init_us = _per_call_us(lambda: core.initialize(np.zeros(3), np.zeros(3), q0, np.zeros(3), np.zeros(3), P0), n)
    out["baro_update_us"] = _per_call_us(baro, n) - init_us
    cov = 0.01 * np.eye(3)

    def pos():
        core.initialize(np.zeros(3), np.zeros(3), q0, np.zeros(3), np.zeros(3), P0)
        core.update_position(np.zeros(3), cov, math.inf)

    out["position_update_us"] = _per_call_us(pos, n) - init_us
    n_ticks = max(round(cfg.pad.align_time_s / cfg.lockstep.tick_s) + 10, 200)
    ticks = synthetic_ticks(cfg, n_ticks)
    Navigator(cfg, make_core(cfg)).step(ticks[0])  # warm-up
    nav = Navigator(cfg, make_core(cfg))
    t0 = time.perf_counter()
    for tk in ticks:
        nav.step(tk)
    out["tick_us"] = (time.perf_counter() - t0) / len(ticks) * 1e6
    nav.mode = "flight"  # no pad pseudo-measurements: the flight cost
    more = synthetic_ticks(cfg, n_ticks + 400, seed=1)[n_ticks:]
    per = np.empty(len(more))
    for i, tk in enumerate(more):
        t0 = time.perf_counter()
        nav.step(tk)
        per[i] = time.perf_counter() - t0
    out["tick_flight_us"] = float(per.mean() * 1e6)
    out["tick_flight_p50_us"], out["tick_flight_p99_us"] = (float(v) * 1e6 for v in np.percentile(per, [50, 99]))
    out["tick_flight_max_us"] = float(per.max() * 1e6)
    out["imu_per_tick"] = len(ticks[-1].imu)
    out["baro_per_tick"] = len(ticks[-1].baro)
    return out


if __name__ == "__main__":  # pragma: no cover
    from .riekf import RIEKF

    for k, v in bench_core(RIEKF).items():
        print(f"{k:20s} {v:10.1f}")

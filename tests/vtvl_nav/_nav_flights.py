"""Flights generated with the plant for the navigation tests (ticks as the Navigator sees them + truth)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from vtvl_bringup.launch.nav_tuning import nav_config
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import BaroSample, GnssSample, ImuSample, RangeSample, Tick
from vtvl_sim.plant import Plant

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"


@dataclass
class Flight:
    ticks: list[Tick]
    t_s: np.ndarray  # (K,) tick times
    p_n: np.ndarray  # (K, 3) truth
    v_n: np.ndarray
    q_nb: np.ndarray  # (K, 4)
    events: dict[str, float]
    gyro_bias_b: np.ndarray
    accel_bias_b: np.ndarray
    cg_from_tail_m: np.ndarray  # (K,) truth


def nav_config_for(vcfg: VehicleConfig, **overrides) -> NavConfig:
    """The NavConfig matching the plant's sensors (what run_sil does by default), with flat overrides."""
    return nav_config(vcfg, overrides)


def moment_profile(t: float) -> np.ndarray:
    """A small open-loop moment that makes the vehicle rotate during the flight (attitude motion)."""
    return np.array([0.004 * math.sin(2 * math.pi * 1.3 * t), -0.003 * math.sin(2 * math.pi * 0.7 * t), 0.0])


def fly(seed: int = 0, vcfg: VehicleConfig | None = None, moment=None, fire_at_s: float | None = None) -> Flight:
    """A flight without control (``moment``: an open-loop moment profile), the landing motor fired at
    ``fire_at_s`` if given."""
    vcfg = vcfg or VehicleConfig()
    plant = Plant.from_config(vcfg, CONFIG_DIR, seed)
    out = plant.initial_output()
    ticks, ts, ps, vs, qs, cgs, events = [], [], [], [], [], [], {}
    while True:
        t = out.t_s
        u = moment(t) if moment is not None else np.zeros(3)
        out = plant.step(u, fire_at_s is not None and t >= fire_at_s)
        ticks.append(
            Tick(
                out.t_s,
                [ImuSample(s.t_s, s.gyro_rad_s, s.accel_m_s2) for s in out.imu],
                [BaroSample(s.t_s, s.pressure_pa) for s in out.baro],
                [
                    GnssSample(s.t_s, s.p_n, plant.gnss_model.position_cov_n, s.v_n, plant.gnss_model.velocity_cov_n)
                    for s in out.gnss
                ],
                [RangeSample(s.t_s, float(np.float32(s.range_m))) for s in out.range],
            )
        )
        tr = out.truth
        ts.append(tr.t_s)
        ps.append(tr.p_n)
        vs.append(tr.v_n)
        qs.append(tr.q_nb)
        cgs.append(tr.cg_from_tail_m)
        for e in out.events:
            events.setdefault(e.name, e.t_s)
        if out.done:
            break
    return Flight(
        ticks,
        np.array(ts),
        np.array(ps),
        np.array(vs),
        np.array(qs),
        events,
        plant.imu_model.gyro_bias_b.copy(),
        plant.imu_model.accel_bias_b.copy(),
        np.array(cgs),
    )


@lru_cache(maxsize=8)
def cached_flight(seed: int = 0, moving: bool = False) -> Flight:
    return fly(seed, moment=moment_profile if moving else None)


def synthetic_pad(
    T_s: float,
    q0_nb: np.ndarray,
    yaw_rate_rad_s: float = 0.0,
    spin_start_s: float = 0.0,
    seed: int = 0,
    tick_s: float = 0.02,
    z_m: float = 0.2,
):
    """Ticks of a vehicle standing on the pad (vtvl_sim's IMU and barometer models, default noise and
    biases), spinning about the n vertical at ``yaw_rate_rad_s`` from ``spin_start_s`` on.

    Returns ``(ticks, q_true, imu)``: ``q_true(t) = q_z(ψ(t)) ⊗ q0`` with ``ψ = rate · max(0, t - start)``, and
    the IMU model (its biases are the truth).
    """
    from vtvl_common.quaternion import mul, to_rotmat
    from vtvl_common.timing import sample_times
    from vtvl_common.vehicle.config import AtmosphereConfig, BaroConfig, ImuConfig
    from vtvl_sim.plant import G0
    from vtvl_sim.sensors import BaroModel, ImuModel

    icfg, bcfg = ImuConfig(), BaroConfig()
    ss = np.random.SeedSequence(seed).spawn(2)
    imu = ImuModel(icfg, AtmosphereConfig().latitude_rad, np.random.default_rng(ss[0]))
    baro = BaroModel(bcfg, AtmosphereConfig(), np.random.default_rng(ss[1]))

    def q_true(t):
        a = yaw_rate_rad_s * max(0.0, t - spin_start_s)
        return mul(np.array([math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]), q0_nb)

    ticks = []
    for k in range(1, round(T_s / tick_s) + 1):
        t0, t1 = (k - 1) * tick_s, k * tick_s
        ims = []
        for t in sample_times(t0, t1, icfg.rate_hz):
            t = float(t)
            R = to_rotmat(q_true(t))
            r = yaw_rate_rad_s if t > spin_start_s else 0.0
            g, a = imu.sample(q_true(t), R.T @ np.array([0.0, 0.0, r]), R.T @ np.array([0.0, 0.0, G0]))
            ims.append(ImuSample(t, g, a))
        bs = [BaroSample(float(t), baro.sample(z_m)) for t in sample_times(t0, t1, bcfg.rate_hz)]
        ticks.append(Tick(t1, ims, bs))
    return ticks, q_true, imu

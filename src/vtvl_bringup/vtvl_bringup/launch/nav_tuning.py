"""Navigation parameters derived from the vehicle (the sensors the filter expects are the ones the vehicle
carries, with their true noise: a matched filter). A study that mis-tunes the filter on purpose overrides
keys of the result."""

from __future__ import annotations

import math
from typing import Any

from vtvl_common.params import from_flat
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_nav.config import NavConfig

PAD_RIGID_STD_M_S = 1e-4
"""Pad zero-velocity pseudo-measurement std for the plant's rigid pad, m/s (exact constraint; a floor well
below one IMU sample's velocity noise, 0.05 m/s² × 5 ms = 2.5e-4 m/s, keeps the update well conditioned)."""
PAD_RIGID_STD_M = 1e-4
"""Pad horizontal-position pseudo-measurement std for the plant's pad (the CG sits exactly at the n origin), m."""


def nav_config(vehicle: VehicleConfig, overrides: dict[str, Any] | None = None, source: str = "--nav-set") -> NavConfig:
    """The NavConfig matching ``vehicle``'s IMU, barometer, GNSS, site and tick, with ``overrides`` applied."""
    v = vehicle
    # the bias prior covers what the vehicle's IMU can have: its fixed part (rms over axes) and its
    # per-run turn-on spread, so that over a Monte Carlo the true biases are draws from the filter's prior
    gb = math.sqrt(sum(b * b for b in v.imu.gyro_bias_rad_s) / 3 + v.imu.gyro_bias_turn_on_std_rad_s**2)
    ab = math.sqrt(sum(b * b for b in v.imu.accel_bias_m_s2) / 3 + v.imu.accel_bias_turn_on_std_m_s2**2)
    flat: dict[str, Any] = {
        "imu.gyro_bias_prior_std_rad_s": max(gb, 1e-6),
        "imu.accel_bias_prior_std_m_s2": max(ab, 1e-5),
        "imu.rate_hz": v.imu.rate_hz,
        "imu.gyro_noise_std_rad_s": max(v.imu.gyro_noise_std_rad_s, 1e-7),
        "imu.accel_noise_std_m_s2": max(v.imu.accel_noise_std_m_s2, 1e-6),
        "imu.accel_range_m_s2": v.imu.accel_range_m_s2,
        "baro.rate_hz": v.baro.rate_hz,
        "baro.noise_std_pa": max(v.baro.noise_std_pa, 1e-3),
        "gnss.enabled": v.gnss.enabled,
        "gnss.rate_hz": v.gnss.rate_hz,
        "gnss.latency_s": v.gnss.latency_s,
        "gnss.horizontal_std_m": max(v.gnss.horizontal_std_m, 1e-3),
        "gnss.vertical_std_m": max(v.gnss.vertical_std_m, 1e-3),
        "gnss.velocity_std_m_s": max(v.gnss.velocity_std_m_s, 1e-4),
        "site.pad_altitude_m": v.atmosphere.pad_altitude_m,
        "site.sea_level_pressure_pa": v.atmosphere.sea_level_pressure_pa,
        "site.sea_level_temperature_k": v.atmosphere.sea_level_temperature_k,
        "site.latitude_rad": v.atmosphere.latitude_rad,
        "site.pad_longitude_rad": v.gnss.pad_longitude_rad,
        "lockstep.tick_s": v.integration.tick_s,
        # the plant holds the vehicle rigidly on the pad (v = 0 and the CG at the n origin horizontally, exactly):
        # the pad pseudo-measurements are exact, so their matched noise is ~0. The NavConfig defaults (1 cm/s,
        # 1 cm) are margins for a real pad; kept here they are a variance the truth never realises, and it
        # stays in P after liftoff (horizontal position is unobservable): ANEES 7.8 instead of 9
        # (docs/navigation.md, "Consistency: root cause"). PAD_RIGID_STD is a floor, not a tuning knob.
        "pad.zupt_velocity_std_m_s": PAD_RIGID_STD_M_S,
        "pad.zupt_position_std_m": PAD_RIGID_STD_M,
    }
    flat.update(overrides or {})
    return from_flat(NavConfig, flat, source=source)

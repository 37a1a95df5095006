"""Navigation parameters derived from the vehicle (the sensors the filter expects are the ones the vehicle
carries, with their true noise: a matched filter). A study that mis-tunes the filter on purpose overrides
keys of the result."""

from __future__ import annotations

from typing import Any

from vtvl_common.params import from_flat
from vtvl_nav.config import NavConfig
from vtvl_sim.config import VehicleConfig


def nav_config(vehicle: VehicleConfig, overrides: dict[str, Any] | None = None, source: str = "--nav-set") -> NavConfig:
    """The NavConfig matching ``vehicle``'s IMU, barometer, GNSS, site and tick, with ``overrides`` applied."""
    v = vehicle
    flat: dict[str, Any] = {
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
    }
    flat.update(overrides or {})
    return from_flat(NavConfig, flat, source=source)

"""Navigation parameters derived from the vehicle (the sensors the filter expects are the ones the vehicle
carries, with their true noise: a matched filter). A study that mis-tunes the filter on purpose overrides
keys of the result."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from vtvl_bringup import paths
from vtvl_common.earth import G0_M_S2
from vtvl_common.params import from_flat
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_common.vehicle.massprops import mass_properties, massprops_params
from vtvl_common.vehicle.motor import load_motors
from vtvl_nav.config import LEVER_KNOTS, NavConfig

PAD_RIGID_STD_M_S = 1e-4
"""Pad zero-velocity pseudo-measurement std for the plant's rigid pad, m/s (exact constraint; a floor well
below one IMU sample's velocity noise, 0.05 m/s² × 5 ms = 2.5e-4 m/s, keeps the update well conditioned)."""
PAD_RIGID_STD_M = 1e-4
"""Pad horizontal-position pseudo-measurement std for the plant's pad (the CG sits exactly at the n origin), m."""


def _mass_model(vehicle: VehicleConfig, config_dir: str | Path | None):
    v = vehicle
    ascent, landing = load_motors(v, config_dir if config_dir is not None else paths.config_dir())
    mp = massprops_params(
        v.airframe, ascent, v.ascent_motor.aft_end_from_tail_m, landing, v.landing_motor.aft_end_from_tail_m
    )
    return ascent, landing, mp


def landing_cg_from_tail(vehicle: VehicleConfig, config_dir: str | Path | None = None) -> float:
    """The centre of mass at the landing motor's burnout (both motors spent), m from the tail: the rangefinder's
    reference lever arm, exact at touchdown. ``config_dir``: the folder the motor paths are relative to (default:
    the package's config folder)."""
    ascent, landing, mp = _mass_model(vehicle, config_dir)
    imp_l = landing.total_impulse_ns if landing is not None else 0.0
    return float(mass_properties(ascent.total_impulse_ns, imp_l, mp)[1])


def range_lever_schedules(
    vehicle: VehicleConfig,
    liftoff_accel_m_s2: float,
    landing_thrust_accel_m_s2: float,
    knots: int = LEVER_KNOTS,
    config_dir: str | Path | None = None,
) -> dict[str, Any]:
    """The rangefinder lever arm's z shifts (``range.*`` keys of :class:`vtvl_nav.config.NavRangeConfig`) as the
    motors burn, from the vehicle's mass model: ``dz(t) = cg_ref - cg(t)`` with ``cg_ref`` the landing burnout's
    centre of mass.

    Each schedule starts where the Navigator detects its motor: the ascent where the thrust over the vehicle's
    weight first exceeds ``liftoff_accel_m_s2`` (its liftoff detection), the landing where the thrust alone first
    gives ``landing_thrust_accel_m_s2`` of specific force; both run to the motor's burnout (the CG moves by
    ~3 mm/s, so a detection a few samples late costs a fraction of a millimetre)."""
    ascent, landing, mp = _mass_model(vehicle, config_dir)
    imp_a = ascent.total_impulse_ns
    imp_l = landing.total_impulse_ns if landing is not None else 0.0
    cg_ref = float(mass_properties(imp_a, imp_l, mp)[1])

    def onset(motor, threshold: float, mass_of) -> float:
        t = np.linspace(0.0, motor.burn_time_s, 4001)
        f = np.asarray(motor.thrust(t)) / np.array([mass_of(x) for x in np.asarray(motor.impulse(t))])
        above = np.nonzero(f > threshold)[0]
        return float(t[above[0]]) if above.size else 0.0

    t0 = onset(ascent, liftoff_accel_m_s2, lambda i: mass_properties(i, 0.0, mp)[0])
    ta = t0 + np.linspace(0.0, ascent.burn_time_s - t0, knots)
    dz_a = [cg_ref - float(mass_properties(float(ascent.impulse(x)), 0.0, mp)[1]) for x in ta]
    out: dict[str, Any] = {"range.ascent_lever_dz_m": dz_a, "range.ascent_span_s": float(ta[-1] - ta[0])}
    if landing is None:
        out.update({"range.landing_lever_dz_m": [dz_a[-1]] * knots, "range.landing_span_s": 1.0})
        return out
    t1 = onset(landing, landing_thrust_accel_m_s2, lambda i: mass_properties(imp_a, i, mp)[0])
    tl = t1 + np.linspace(0.0, landing.burn_time_s - t1, knots)
    dz_l = [cg_ref - float(mass_properties(imp_a, float(landing.impulse(x)), mp)[1]) for x in tl]
    out.update({"range.landing_lever_dz_m": dz_l, "range.landing_span_s": float(tl[-1] - tl[0])})
    return out


def nav_config(
    vehicle: VehicleConfig,
    overrides: dict[str, Any] | None = None,
    source: str = "--nav-set",
    config_dir: str | Path | None = None,
) -> NavConfig:
    """The NavConfig matching ``vehicle``'s IMU, barometer, GNSS, rangefinder, site and tick, with ``overrides``
    applied. The rangefinder's lever arm is taken at the landing burnout's centre of mass
    (:func:`landing_cg_from_tail`; the filter holds it fixed, the plant's sensor moves with the true CG)."""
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
        "range.enabled": v.rangefinder.enabled,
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
    if v.rangefinder.enabled:
        r = v.rangefinder
        flat["range.rate_hz"] = r.rate_hz
        flat["range.noise_std_m"] = max(r.noise_std_m, 1e-4)
        dz = r.mount_from_tail_m - landing_cg_from_tail(v, config_dir)
        flat["range.lever_arm_b_m"] = [float(r.mount_xy_m[0]), float(r.mount_xy_m[1]), float(dz)]
    flat.update(overrides or {})
    if v.rangefinder.enabled:
        base = from_flat(NavConfig, flat, source=source)  # the detection thresholds, overrides included
        sched = range_lever_schedules(
            v,
            G0_M_S2 + base.pad.liftoff_accel_margin_m_s2,
            base.range.landing_thrust_accel_m_s2,
            config_dir=config_dir,
        )
        flat.update({k: x for k, x in sched.items() if k not in (overrides or {})})
    return from_flat(NavConfig, flat, source=source)

"""Configuration schema of the navigation nodes (parameters of node ``vtvl_nav``).

The sensor rates and noise figures describe the sensors the filter expects; ``run_sil.py`` copies them
from the vehicle file by default (a filter tuned to the true noise), and a study can override them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vtvl_common.params import spec

DEG = math.pi / 180.0


@dataclass(frozen=True)
class NavImuConfig:
    """The IMU as the filter models it."""

    rate_hz: float = spec(200.0, "Hz", 1.0, 2000.0, "expected IMU sample rate")
    gyro_noise_std_rad_s: float = spec(0.003, "rad/s", 1e-7, 1.0, "gyro white noise per sample")
    accel_noise_std_m_s2: float = spec(0.05, "m/s^2", 1e-6, 10.0, "accelerometer white noise per sample")
    gyro_bias_prior_std_rad_s: float = spec(0.01, "rad/s", 1e-7, 1.0, "prior std of the gyro bias before alignment")
    accel_bias_prior_std_m_s2: float = spec(0.1, "m/s^2", 1e-6, 5.0, "prior std of the accelerometer bias")
    gyro_bias_walk_rad_s_sqrt_s: float = spec(1e-5, "rad/s/sqrt(s)", 0.0, 1.0, "gyro bias random walk (process noise)")
    accel_bias_walk_m_s2_sqrt_s: float = spec(1e-4, "m/s^2/sqrt(s)", 0.0, 1.0, "accel bias random walk (process noise)")
    accel_range_m_s2: float = spec(156.9, "m/s^2", 1.0, 2000.0, "samples at or beyond this are treated as clipped")


@dataclass(frozen=True)
class NavBaroConfig:
    """The barometer as the filter models it (eq. 86)."""

    rate_hz: float = spec(50.0, "Hz", 0.1, 1000.0, "expected barometer sample rate")
    noise_std_pa: float = spec(2.0, "Pa", 1e-3, 1000.0, "white noise per sample")
    gate_chi2: float = spec(16.0, "-", 1.0, 1e6, "innovation gate: reject when NIS exceeds this (1 dof; 16 ~ 4 sigma)")


@dataclass(frozen=True)
class NavGnssConfig:
    """Optional GNSS position and velocity (the paper's future work)."""

    enabled: bool = spec(False, "", doc="use /gnss/fix and /gnss/vel")
    rate_hz: float = spec(10.0, "Hz", 0.1, 100.0, "expected GNSS rate")
    latency_s: float = spec(
        0.1, "s", 0.0, 2.0, "delay from measurement instant to publication (the stamp is the measurement instant)"
    )
    horizontal_std_m: float = spec(1.5, "m", 1e-3, 100.0, "horizontal position noise std")
    vertical_std_m: float = spec(3.0, "m", 1e-3, 100.0, "vertical position noise std")
    velocity_std_m_s: float = spec(0.1, "m/s", 1e-4, 10.0, "velocity noise std per axis")
    gate_chi2: float = spec(25.0, "-", 1.0, 1e6, "innovation gate per 3-dof update")


LEVER_KNOTS = 9
"""Knots of the rangefinder lever arm's schedules (:class:`NavRangeConfig`)."""


@dataclass(frozen=True)
class NavRangeConfig:
    """Optional downward rangefinder: slant range to the flat ground along the body's -z axis."""

    enabled: bool = spec(False, "", doc="use /range")
    rate_hz: float = spec(50.0, "Hz", 1.0, 1000.0, "expected rangefinder sample rate")
    noise_std_m: float = spec(0.02, "m", 1e-4, 10.0, "white noise per sample")
    lever_arm_b_m: tuple = spec(
        (0.0, 0.05, -0.17), "m", -5.0, 5.0, "sensor position relative to the centre of mass, body x, y, z"
    )
    gate_chi2: float = spec(16.0, "-", 1.0, 1e6, "innovation gate: reject when NIS exceeds this (1 dof)")
    ascent_lever_dz_m: tuple = spec(
        (0.0,) * LEVER_KNOTS,
        "m",
        -1.0,
        1.0,
        f"lever arm's z shift as the ascent motor burns (the centre of mass moves): {LEVER_KNOTS} knots evenly over "
        "ascent_span_s from the detected liftoff, linear between them, the last held (the coast)",
    )
    ascent_span_s: float = spec(1.0, "s", 1e-3, 100.0, "time the ascent knots span")
    landing_lever_dz_m: tuple = spec(
        (0.0,) * LEVER_KNOTS,
        "m",
        -1.0,
        1.0,
        f"lever arm's z shift as the landing motor burns: {LEVER_KNOTS} knots evenly over landing_span_s from the "
        "detected landing thrust, the last held",
    )
    landing_span_s: float = spec(1.0, "s", 1e-3, 100.0, "time the landing knots span")
    landing_thrust_accel_m_s2: float = spec(
        6.0,
        "m/s^2",
        0.1,
        1000.0,
        "landing thrust detected when |f| exceeds this for pad.liftoff_samples samples, after the ascent span",
    )


@dataclass(frozen=True)
class NavSiteConfig:
    """The pad: ISA reference for the barometer, latitude for the earth rate, initial heading."""

    pad_altitude_m: float = spec(0.0, "m", -400.0, 5000.0, "pad altitude above sea level")
    sea_level_pressure_pa: float = spec(101325.0, "Pa", 80000.0, 110000.0, "ISA sea-level pressure assumed by eq. 86")
    sea_level_temperature_k: float = spec(288.15, "K", 200.0, 330.0, "ISA sea-level temperature")
    latitude_rad: float = spec(52.0 * DEG, "rad", -math.pi / 2, math.pi / 2, "pad latitude (earth-rate compensation)")
    pad_longitude_rad: float = spec(0.0, "rad", -math.pi, math.pi, "pad longitude (GNSS fixes are geodetic)")
    pad_heading_rad: float = spec(0.0, "rad", -math.pi, math.pi, "known yaw on the pad (unobservable from accel)")
    pad_heading_std_rad: float = spec(
        1.0e-3, "rad", 1e-6, 3.2, "std of the known pad heading (a surveyed pad: 1 mrad; a poor compass: tens of deg)"
    )


@dataclass(frozen=True)
class NavPadConfig:
    """Alignment, zero-velocity updates and liftoff detection."""

    align_time_s: float = spec(2.0, "s", 0.05, 600.0, "stationary data used for levelling and gyro-bias estimation")
    zupt_velocity_std_m_s: float = spec(0.01, "m/s", 1e-5, 10.0, "zero-velocity pseudo-measurement std on the pad")
    zupt_position_std_m: float = spec(0.01, "m", 1e-5, 10.0, "pad-position pseudo-measurement std on the pad")
    liftoff_accel_margin_m_s2: float = spec(
        0.3, "m/s^2", 0.05, 50.0, "specific force above g that means thrust > weight"
    )
    liftoff_samples: int = spec(4, "-", 1, 1000, "consecutive IMU samples above the margin that declare liftoff")


@dataclass(frozen=True)
class NavLockstepConfig:
    """Tick grid and waiting."""

    tick_s: float = spec(0.02, "s", 0.001, 0.1, "lockstep tick (must equal the sim's)")
    sample_timeout_s: float = spec(2.0, "s", 0.001, 600.0, "wall wait for a tick's samples before going on degraded")


@dataclass(frozen=True)
class NavConfig:
    """Everything a navigation node needs."""

    imu: NavImuConfig = field(default_factory=NavImuConfig)
    baro: NavBaroConfig = field(default_factory=NavBaroConfig)
    gnss: NavGnssConfig = field(default_factory=NavGnssConfig)
    range: NavRangeConfig = field(default_factory=NavRangeConfig)
    site: NavSiteConfig = field(default_factory=NavSiteConfig)
    pad: NavPadConfig = field(default_factory=NavPadConfig)
    lockstep: NavLockstepConfig = field(default_factory=NavLockstepConfig)

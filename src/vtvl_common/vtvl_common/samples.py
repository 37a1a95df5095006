"""Sensor sample records shared by the plant (which produces them) and the estimators (which consume them)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["ImuSample", "BaroSample", "RangeSample"]


class ImuSample(NamedTuple):
    """One IMU sample: time s, gyro rad/s (body), accelerometer specific force m/s^2 (body)."""

    t_s: float
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray


class BaroSample(NamedTuple):
    """One barometer sample: time s, static pressure Pa."""

    t_s: float
    pressure_pa: float


class RangeSample(NamedTuple):
    """One rangefinder sample: time s, slant range m along the beam (``+inf``: no return, ``-inf``: closer
    than the sensor's minimum range, REP 117)."""

    t_s: float
    range_m: float

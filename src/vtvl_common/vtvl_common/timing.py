"""Sensor sample grids shared by the plant (which samples) and the estimators (which expect samples)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["GRID_TOLERANCE", "sample_times"]

GRID_TOLERANCE = 1e-4
"""Tolerance, in sample periods, within which a time is taken to lie on a grid instant (absorbs the
rounding of a caller's tick times; 50 ns at 2 kHz)."""


def _grid_index(t_s: float, rate_hz: float) -> int:
    """Largest ``k`` with ``k / rate <= t`` (within :data:`GRID_TOLERANCE` samples)."""
    return math.floor(t_s * rate_hz + GRID_TOLERANCE)


def sample_times(t0_s: float, t1_s: float, rate_hz: float) -> np.ndarray:
    """Sample instants of a sensor in the half-open window ``(t0, t1]``.

    The instants are ``k / rate`` for the integers ``k`` with ``k0 < k <= k1``, where ``k0``, ``k1`` are the
    grid indices of ``t0``, ``t1`` (a time within :data:`GRID_TOLERANCE` sample periods of a grid instant
    counts as on it). Every instant is computed from its integer index, never accumulated, so over a long
    run there is no drift, and consecutive windows ``(t0, t1], (t1, t2], ...`` partition the grid exactly:
    no sample is duplicated or lost, whatever the ratio of tick to sample period.

    Parameters
    ----------
    t0_s, t1_s : float
        Window bounds, s of sim time (``t0`` excluded, ``t1`` included).
    rate_hz : float
        Sample rate, Hz (> 0).

    Returns
    -------
    np.ndarray
        Sample instants, s, increasing (possibly empty).
    """
    if rate_hz <= 0.0:
        raise ValueError("rate_hz must be positive")
    k0 = _grid_index(t0_s, rate_hz)
    k1 = _grid_index(t1_s, rate_hz)
    if k1 <= k0:
        return np.empty(0)
    return np.arange(k0 + 1, k1 + 1, dtype=np.float64) / rate_hz

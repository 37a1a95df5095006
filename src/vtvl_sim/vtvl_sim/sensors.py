"""Sensor models of the plant: gyroscope, accelerometer (IMU) and barometer, paper §6.3 eqs. 82-86.

All randomness comes from the :class:`numpy.random.Generator` handed to each model (the plant spawns one
per model from the run seed). Draws happen in a fixed order, so identical seeds give identical samples:

* :class:`ImuModel` construction: 3 gyro turn-on bias normals, then 3 accelerometer turn-on bias normals
  (always drawn, even when the turn-on standard deviation is 0, so the noise stream does not depend on it);
* each :meth:`ImuModel.sample`: 6 normals, gyro x, y, z then accelerometer x, y, z;
* each :meth:`BaroModel.sample`: 1 normal.

Sample instants come from :func:`sample_times`, which works on the integer grid ``k / rate`` so that
consecutive lockstep ticks partition the grid exactly (no drift, no sample lost or duplicated).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vtvl_common.atmosphere import isa_pressure
from vtvl_common.earth import earth_rate_n
from vtvl_common.quaternion import rotmat_elements
from vtvl_sim.config import AtmosphereConfig, BaroConfig, ImuConfig

__all__ = ["ImuModel", "BaroModel"]


@njit(cache=True)
def _imu_kernel(q_nb, omega_b, specific_force_b, earth_n, gyro_bias_b, accel_bias_b, noise6, cfg4):
    """Eqs. 83 and 85 with saturation. ``cfg4 = [gyro_std, accel_std, gyro_range, accel_range]``."""
    w, x, y, z = q_nb[0], q_nb[1], q_nb[2], q_nb[3]
    # R_bn = R_nb^T applied to the earth rate (n -> b)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotmat_elements(w, x, y, z)
    e0, e1, e2 = earth_n[0], earth_n[1], earth_n[2]
    earth_b0 = r00 * e0 + r10 * e1 + r20 * e2
    earth_b1 = r01 * e0 + r11 * e1 + r21 * e2
    earth_b2 = r02 * e0 + r12 * e1 + r22 * e2
    gstd, astd, grange, arange = cfg4[0], cfg4[1], cfg4[2], cfg4[3]
    gyro = np.empty(3)
    accel = np.empty(3)
    gyro[0] = omega_b[0] + earth_b0 + gyro_bias_b[0] + gstd * noise6[0]
    gyro[1] = omega_b[1] + earth_b1 + gyro_bias_b[1] + gstd * noise6[1]
    gyro[2] = omega_b[2] + earth_b2 + gyro_bias_b[2] + gstd * noise6[2]
    for i in range(3):
        accel[i] = specific_force_b[i] + accel_bias_b[i] + astd * noise6[3 + i]
        gyro[i] = min(grange, max(-grange, gyro[i]))
        accel[i] = min(arange, max(-arange, accel[i]))
    return gyro, accel


class ImuModel:
    """Strapdown IMU: 3-axis gyroscope and 3-axis accelerometer in body axes, eqs. 82-85.

    Gyro (eq. 83): ``ω_m = ω_b^{bn} + R^{bn} ω_ie^n + b_g + n_g``; accelerometer (eq. 85):
    ``a_m = f^b + b_a + n_a`` with ``f^b = R^{bn} (a^n - g^n)`` the specific force, which the caller
    computes from the dynamics. Each axis is clipped to ``±range`` after bias and noise (saturation).

    Parameters
    ----------
    cfg : ImuConfig
        Noise standard deviations, fixed biases, turn-on bias standard deviations and ranges.
    latitude_rad : float
        Latitude of the pad, rad (direction of the earth rate, :func:`earth_rate_n`).
    rng : np.random.Generator
        This model's own generator. The per-run turn-on biases are drawn from it here, then the per-sample
        noise in :meth:`sample`.

    Attributes
    ----------
    gyro_bias_b : np.ndarray, shape (3,)
        Total gyro bias of this run (fixed + turn-on), rad/s, body axes.
    accel_bias_b : np.ndarray, shape (3,)
        Total accelerometer bias of this run (fixed + turn-on), m/s², body axes.
    earth_rate_n : np.ndarray, shape (3,)
        Earth rate used, rad/s, ENU.
    """

    def __init__(self, cfg: ImuConfig, latitude_rad: float, rng: np.random.Generator):
        self.cfg = cfg
        self._rng = rng
        self.earth_rate_n = earth_rate_n(latitude_rad)
        turn_on = rng.standard_normal(6)
        self.gyro_bias_b = (
            np.asarray(cfg.gyro_bias_rad_s, dtype=np.float64) + cfg.gyro_bias_turn_on_std_rad_s * turn_on[:3]
        )
        self.accel_bias_b = (
            np.asarray(cfg.accel_bias_m_s2, dtype=np.float64) + cfg.accel_bias_turn_on_std_m_s2 * turn_on[3:]
        )
        self._cfg4 = np.array(
            [cfg.gyro_noise_std_rad_s, cfg.accel_noise_std_m_s2, cfg.gyro_range_rad_s, cfg.accel_range_m_s2]
        )

    def sample(
        self, q_nb: np.ndarray, omega_b: np.ndarray, specific_force_b: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """One IMU sample at the true state of its instant.

        Parameters
        ----------
        q_nb : np.ndarray, shape (4,)
            True attitude, unit quaternion body -> n, scalar first.
        omega_b : np.ndarray, shape (3,)
            True angular velocity of b relative to n, ``[ω^b]^{bn}``, rad/s, body axes.
        specific_force_b : np.ndarray, shape (3,)
            True specific force (non-gravitational acceleration of the IMU, ``a - g``), m/s², body axes;
            ``[0, 0, g]`` at rest upright.

        Returns
        -------
        gyro_rad_s : np.ndarray, shape (3,)
            Measured angular rate relative to inertial space, rad/s, body axes (eq. 83).
        accel_m_s2 : np.ndarray, shape (3,)
            Measured specific force, m/s², body axes (eq. 85).
        """
        noise6 = self._rng.standard_normal(6)
        return _imu_kernel(
            np.asarray(q_nb, dtype=np.float64),
            np.asarray(omega_b, dtype=np.float64),
            np.asarray(specific_force_b, dtype=np.float64),
            self.earth_rate_n,
            self.gyro_bias_b,
            self.accel_bias_b,
            noise6,
            self._cfg4,
        )


class BaroModel:
    """Static-pressure barometer, eq. 86: ISA pressure at the sensor's altitude plus white noise.

    ``p_m = p_ISA(h_pad + z) + n_p``, ``n_p ~ N(0, σ_p²)``; no bias (as in the paper, §6.3).

    Parameters
    ----------
    cfg : BaroConfig
        Sample rate and noise standard deviation.
    atm : AtmosphereConfig
        Pad altitude and ISA sea-level pressure and temperature.
    rng : np.random.Generator
        This model's own generator (one normal per sample).
    """

    def __init__(self, cfg: BaroConfig, atm: AtmosphereConfig, rng: np.random.Generator):
        self.cfg = cfg
        self.atm = atm
        self._rng = rng
        self._pad_altitude_m = float(atm.pad_altitude_m)
        self._p0 = float(atm.sea_level_pressure_pa)
        self._t0 = float(atm.sea_level_temperature_k)
        self._std = float(cfg.noise_std_pa)

    def true_pressure(self, z_m: float) -> float:
        """Noise-free static pressure, Pa, at height ``z_m`` (m) above the pad (eq. 86 without ``ρ_n``)."""
        return float(isa_pressure(self._pad_altitude_m + float(z_m), self._p0, self._t0))

    def sample(self, z_m: float) -> float:
        """One barometer sample.

        Parameters
        ----------
        z_m : float
            True height of the sensor above the pad, m (n-frame z).

        Returns
        -------
        float
            Measured static pressure, Pa.
        """
        noise = self._rng.standard_normal()
        return self.true_pressure(z_m) + self._std * noise

"""Sensor models of the plant: gyroscope, accelerometer (IMU), barometer (paper §6.3 eqs. 82-86), GNSS and a
downward rangefinder.

All randomness comes from the :class:`numpy.random.Generator` handed to each model (the plant spawns one
per model from the run seed). Draws happen in a fixed order, so identical seeds give identical samples:

* :class:`ImuModel` construction: 3 gyro turn-on bias normals, then 3 accelerometer turn-on bias normals
  (always drawn, even when the turn-on standard deviation is 0, so the noise stream does not depend on it);
* each :meth:`ImuModel.sample`: 6 normals, gyro x, y, z then accelerometer x, y, z;
* each :meth:`BaroModel.sample`: 1 normal;
* each :meth:`GnssModel.sample`: 6 normals, position east, north, up then velocity east, north, up;
* each :meth:`RangefinderModel.sample`: 1 normal (drawn also when the reading is out of range).

Sample instants come from :func:`sample_times`, which works on the integer grid ``k / rate`` so that
consecutive lockstep ticks partition the grid exactly (no drift, no sample lost or duplicated).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.atmosphere import isa_pressure
from vtvl_common.earth import earth_rate_n
from vtvl_common.quaternion import rotmat_elements
from vtvl_common.ranging import BEAM_DOWN_B, slant_range
from vtvl_common.timing import sample_times
from vtvl_common.vehicle.config import AtmosphereConfig, BaroConfig, GnssConfig, ImuConfig, RangefinderConfig

__all__ = ["ImuModel", "BaroModel", "GnssModel", "RangefinderModel"]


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


class GnssModel:
    """GNSS receiver: position and velocity fixes of the centre of mass in n (ENU) with white noise.

    ``p_m = p + n_p``, ``n_p ~ N(0, diag(σ_h², σ_h², σ_v²))``; ``v_m = v + n_v``, ``n_v ~ N(0, σ_vel² I)``.
    Not in the paper (its future work). Fixes are measured on the grid ``k / rate_hz`` and published
    ``latency_s`` later; the plant evaluates the truth at the measurement instant (a breakpoint) and holds
    the fix until its publication tick (see :mod:`.plant`). The antenna sits at the centre of mass.

    Parameters
    ----------
    cfg : GnssConfig
        Rate, latency and noise standard deviations.
    rng : np.random.Generator
        This model's own generator (6 normals per fix: position e, n, u then velocity e, n, u).
    """

    def __init__(self, cfg: GnssConfig, rng: np.random.Generator):
        self.cfg = cfg
        self._rng = rng
        h, v, w = float(cfg.horizontal_std_m), float(cfg.vertical_std_m), float(cfg.velocity_std_m_s)
        self._std6 = np.array([h, h, v, w, w, w])

    @property
    def position_cov_n(self) -> np.ndarray:
        """Position noise covariance, m², ENU (3x3 diagonal)."""
        return np.diag(self._std6[:3] ** 2)

    @property
    def velocity_cov_n(self) -> np.ndarray:
        """Velocity noise covariance, m²/s², ENU (3x3 diagonal)."""
        return np.diag(self._std6[3:] ** 2)

    def measurement_times(self, t0_s: float, t1_s: float) -> np.ndarray:
        """Measurement instants in ``(t0, t1]``, s (the grid ``k / rate_hz``, :func:`sample_times`)."""
        return sample_times(t0_s, t1_s, self.cfg.rate_hz)

    def publish_time(self, t_meas_s: float) -> float:
        """Publication instant of the fix measured at ``t_meas_s``: ``t_meas + latency_s``, s."""
        return float(t_meas_s) + float(self.cfg.latency_s)

    def sample(self, p_n: np.ndarray, v_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One fix at the true state of its measurement instant.

        Parameters
        ----------
        p_n : np.ndarray, shape (3,)
            True position of the centre of mass, m, n (ENU at the pad).
        v_n : np.ndarray, shape (3,)
            True velocity, m/s, n.

        Returns
        -------
        p_meas_n : np.ndarray, shape (3,)
            Measured position, m, n.
        v_meas_n : np.ndarray, shape (3,)
            Measured velocity, m/s, n.
        """
        noise = self._rng.standard_normal(6) * self._std6
        p = np.asarray(p_n, dtype=np.float64) + noise[:3]
        v = np.asarray(v_n, dtype=np.float64) + noise[3:]
        return p, v


class RangefinderModel:
    """Downward laser rangefinder: slant range to the flat ground along the body -z axis, plus white noise.

    ``ρ_m = h_s / cos θ + n_ρ``, ``n_ρ ~ N(0, σ²)`` (:func:`slant_range`). The reading is ``+inf`` (no return)
    when ``cos θ < cos(max_incidence_rad)`` or the true range exceeds ``max_range_m``, ``-inf`` when it is below
    ``min_range_m`` (REP 117's conventions for ``sensor_msgs/Range``). The sensor's position follows the
    moving centre of mass: its lever arm is ``(x, y, mount_from_tail - cg_from_tail)`` in body axes.

    Parameters
    ----------
    cfg : RangefinderConfig
        Rate, noise, limits and mounting.
    rng : np.random.Generator
        This model's own generator (one normal per sample, always drawn).
    """

    def __init__(self, cfg: RangefinderConfig, rng: np.random.Generator):
        self.cfg = cfg
        self._rng = rng
        self._std = float(cfg.noise_std_m)
        self._cos_max = math.cos(float(cfg.max_incidence_rad))

    def lever_arm_b(self, cg_from_tail_m: float) -> np.ndarray:
        """Sensor position relative to the centre of mass, m, body axes."""
        x, y = self.cfg.mount_xy_m
        return np.array([float(x), float(y), float(self.cfg.mount_from_tail_m) - float(cg_from_tail_m)])

    def measurement_times(self, t0_s: float, t1_s: float) -> np.ndarray:
        """Sample instants in ``(t0, t1]``, s (the grid ``k / rate_hz``)."""
        return sample_times(t0_s, t1_s, self.cfg.rate_hz)

    def sample(self, p_n: np.ndarray, q_nb: np.ndarray, cg_from_tail_m: float) -> float:
        """One reading at the true state of its instant.

        Parameters
        ----------
        p_n : np.ndarray, shape (3,)
            True CG position, m, n.
        q_nb : np.ndarray, shape (4,)
            True attitude, body -> n.
        cg_from_tail_m : float
            True CG position along the body, m from the tail.

        Returns
        -------
        float
            Measured slant range, m (``±inf`` out of range, see the class docstring).
        """
        noise = self._rng.standard_normal()
        rho, c = slant_range(p_n, q_nb, self.lever_arm_b(cg_from_tail_m), BEAM_DOWN_B)
        if c < self._cos_max or rho > self.cfg.max_range_m:
            return math.inf
        if rho < self.cfg.min_range_m:
            return -math.inf
        return rho + self._std * noise

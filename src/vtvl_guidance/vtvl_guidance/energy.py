"""Energy management in the ascent: the apogee capped against a hot ascent motor.

Why. The landing burn can shed a Δv surplus (coning) but cannot make up a shortfall, and the ascent motor's
impulse scatter (σ = 2 %) decides most of it: the F15 lifts the vehicle at a thrust-to-weight of about 1.3, so
2 % more impulse is about 9 % more net Δv and 2.3 m more apogee, and the fall from there meets the landing
motor 1.2 m/s faster (campaign fit, ``docs/guidance.md``). Of the reference campaign's runs whose ascent motor was
more than 1σ hot, 1 in 15 landed.

How. The ascent motor's delivered impulse is estimated from the accelerometer after liftoff
(:class:`~vtvl_guidance.mission.ThrustEstimator` with ``motor="ascent"``). On every ascent tick the apogee the
rest of the burn would give is predicted by a vertical point-mass integration (the motor's curve times the
estimated scale, its mass flow, the nose-first drag) for the thrust's vertical part held at a fraction
``k = cos θ`` of the thrust until ``upright_before_burnout_s`` before burnout; ``k`` is the largest for which the
predicted apogee stays at or below the cap, the apogee a motor ``apogee_cap_scale`` times nominal reaches flown
upright (the same model, so its errors cancel). The guidance flies the mean thrust ``k A u`` (``u`` the position
loop's direction) by coning (:class:`~vtvl_guidance.trajectory.ConingRealiser`): the cone's tilt gives up
``1 - k`` of the vertical thrust and its azimuth turns, so the horizontal velocity circles instead of growing.
Re-solved every tick from the estimate, it is a shooting law: whatever the cone's drag or lag does, the next tick
sees it in the state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.vehicle.massprops import mass_properties
from vtvl_common.vehicle.motor import impulse_at, thrust_at

from .model import G, GuidanceModel

__all__ = ["AscentEnergy", "predict_apogee"]

_UP = np.array([0.0, 0.0, 1.0])


@njit(cache=True)
def _accel(tau, z, v, scale, k, tau_keep, time_s, thrust_n, cum_impulse_ns, mp, drag_c, g, z_pad):
    thrust = scale * thrust_at(tau, time_s, thrust_n)
    if tau < tau_keep:
        thrust *= k
    m = mass_properties(impulse_at(max(tau, 0.0), time_s, thrust_n, cum_impulse_ns), 0.0, mp)[0]
    a = (thrust - drag_c * v * abs(v)) / m - g
    if z <= z_pad and v <= 0.0 and a < 0.0:  # on the pad: its reaction holds the vehicle
        return 0.0
    return a


@njit(cache=True)
def _apogee(z0, v0, tau0, scale, k, tau_keep, time_s, thrust_n, cum_impulse_ns, mp, drag_c, g, z_pad, dt):
    """Apogee (m) of a vertical flight from ``(z0, v0)`` ``tau0`` after the ascent ignition (midpoint steps)."""
    z, v, tau = z0, v0, tau0
    t_end = time_s[time_s.shape[0] - 1]
    while tau < t_end:
        h = min(dt, t_end - tau)
        a1 = _accel(tau, z, v, scale, k, tau_keep, time_s, thrust_n, cum_impulse_ns, mp, drag_c, g, z_pad)
        vm = v + 0.5 * h * a1
        zm = z + 0.5 * h * v
        a2 = _accel(tau + 0.5 * h, zm, vm, scale, k, tau_keep, time_s, thrust_n, cum_impulse_ns, mp, drag_c, g, z_pad)
        z += h * vm
        v += h * a2
        tau += h
        if z < z_pad:
            z, v = z_pad, max(v, 0.0)
    m = mass_properties(impulse_at(t_end, time_s, thrust_n, cum_impulse_ns), 0.0, mp)[0]
    c = drag_c / m
    if v <= 0.0:
        return z
    # the coast up, drag quadratic: the exact rise of v' = -g - c v², z_top = z + ln(1 + c v² / g) / (2 c)
    if c > 0.0:
        return z + math.log1p(c * v * v / g) / (2.0 * c)
    return z + v * v / (2.0 * g)


def predict_apogee(
    model: GuidanceModel,
    z_m: float,
    vz_m_s: float,
    tau_s: float,
    scale: float = 1.0,
    vertical_fraction: float = 1.0,
    tau_keep_s: float = math.inf,
    dt_s: float = 0.01,
    z_pad_m: float | None = None,
) -> float:
    """The apogee (m, CG above the pad) of a vertical ascent from CG height ``z_m`` and speed ``vz_m_s``,
    ``tau_s`` after the ascent ignition, with the motor's curve times ``scale`` and only ``vertical_fraction`` of it
    vertical until ``tau_keep_s`` after ignition (mass flow from the nominal curve; nose-first drag, quadratic).
    ``z_pad_m``: the CG height standing on the pad (computed from the model if not given)."""
    mot = model.ascent
    if z_pad_m is None:
        z_pad_m = model.standing_cg_height(model.ascent_mass_cg(0.0)[1])
    return float(
        _apogee(
            float(z_m),
            float(vz_m_s),
            float(tau_s),
            float(scale),
            float(vertical_fraction),
            float(tau_keep_s),
            mot.time_s,
            mot.thrust_n,
            mot.cum_impulse_ns,
            model._mp,
            model.ascent_drag_coefficient,
            G,
            float(z_pad_m),
            float(dt_s),
        )
    )


class AscentEnergy:
    """The apogee cap of the module docstring. ``step`` gives the fraction of the thrust to keep vertical."""

    def __init__(self, model: GuidanceModel, cfg):
        from .mission import ThrustEstimator  # the one estimator, with the ascent motor's mass and curve

        self.model = model
        self.cfg = cfg
        m0, _cg = model.ascent_mass_cg(0.0)
        self.estimator = ThrustEstimator(model, onset_n=1.1 * m0 * G, motor="ascent")
        self.estimator.fired(model.t_ascent_ignition_s)
        self.burn_s = float(model.ascent.burn_time_s)
        self.tau_keep_s = self.burn_s - float(cfg.upright_before_burnout_s)
        self.z_pad_m = model.standing_cg_height(_cg)
        self.cap_m = predict_apogee(model, self.z_pad_m, 0.0, 0.0, cfg.apogee_cap_scale, z_pad_m=self.z_pad_m)
        self._tilts = np.linspace(0.0, float(cfg.max_cone_tilt_rad), 9)
        self.vertical_fraction = 1.0

    def step(self, t_s: float, z_m: float, vz_m_s: float, imu, v_n, axis_n) -> tuple[float, dict]:
        """``(k, info)`` for the tick at ``t_s``: ``k`` the fraction of the thrust to keep vertical (1: none given
        up). ``imu`` is the tick's ``(t_s, f_b)`` samples, fed to the estimator."""
        est = self.estimator
        est.update(imu, np.asarray(v_n, dtype=float), np.asarray(axis_n, dtype=float), float(z_m))
        info: dict[str, float] = {"ascent_scale": est.scale, "apogee_cap_m": self.cap_m}
        t_ig = est.t_ignition
        self.vertical_fraction = 1.0
        if not est.ready or t_ig is None:
            return 1.0, info
        tau = t_s - t_ig
        if tau >= self.tau_keep_s:
            return 1.0, info
        ap = np.array(
            [
                predict_apogee(
                    self.model, z_m, vz_m_s, tau, est.scale, math.cos(th), self.tau_keep_s, z_pad_m=self.z_pad_m
                )
                for th in self._tilts
            ]
        )
        info["apogee_upright_m"] = float(ap[0])
        if ap[0] <= self.cap_m:
            return 1.0, info
        over = np.flatnonzero(ap <= self.cap_m)
        if len(over) == 0:
            th = float(self._tilts[-1])
        else:  # the predicted apogee falls with the tilt: interpolate the tilt that meets the cap
            j = int(over[0])
            t0, t1, a0, a1 = self._tilts[j - 1], self._tilts[j], ap[j - 1], ap[j]
            th = float(t0 + (a0 - self.cap_m) * (t1 - t0) / (a0 - a1))
        self.vertical_fraction = math.cos(th)
        info["ascent_cone_tilt_rad"] = th
        return self.vertical_fraction, info

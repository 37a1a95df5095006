"""Accuracy and consistency of navigation estimates against the truth (ROS-free, arrays only).

Conventions (:mod:`vtvl_nav.interface`): errors in the common error coordinates ``ERR`` —
``δp = p_true - p_est``, ``δv = v_true - v_est`` (navigation frame n = ENU, m and m/s) and the attitude error
in the navigation frame ``δθ = log(q_true ⊗ q_est^{-1})`` (rad), so that ``q_true = exp(δθ/2) ⊗ q_est``.
The horizontal components of δθ (about east and north) are the *tilt* error (roll/pitch), its vertical
component is the *heading* error (yaw about the vertical).

NEES (normalised estimation error squared) over the nine navigation states ``e = [δp, δv, δθ]`` with the
matching 9×9 block of the estimate's covariance ``P`` (the recorded truth has no biases):
``ε = e^T P_9^{-1} e``; for a consistent filter ``ε ~ χ²(9)``.

Monte Carlo consistency (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking and
Navigation*, 2001, §5.4.2): with M independent runs the average NEES at tick k,
``ε̄_k = (1/M) Σ_i ε_{i,k}``, satisfies ``M ε̄_k ~ χ²(9M)``, so the two-sided 95 % acceptance interval is
``[χ²_{0.025}(9M)/M, χ²_{0.975}(9M)/M]``; about 95 % of the ticks of a consistent filter fall inside. The time
average over K ticks is tested against ``[χ²_{0.025}(9MK)/(MK), χ²_{0.975}(9MK)/(MK)]`` — strictly valid for
independent errors only; NEES is correlated in time, so this interval is very narrow and the per-tick
fraction is the more honest figure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from vtvl_common.verdict import END_EVENT
from vtvl_nav.interface import ERR

__all__ = [
    "N_NAV",
    "Errors",
    "quat_mul",
    "quat_conj",
    "quat_log",
    "quat_exp",
    "common_indices",
    "attitude_error",
    "compute_errors",
    "flight_window",
    "phase_masks",
    "run_metrics",
    "chi2_bounds",
    "anees",
    "METRIC_LABELS",
]

#: number of navigation states in the NEES: δp, δv, δθ
N_NAV = 9
NS = 1_000_000_000
DEG = 180.0 / math.pi


# -- vectorised quaternion helpers ([w, x, y, z], Hamilton, arrays (N, 4)) ------------------------------------
def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` of arrays of quaternions, shape (..., 4)."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion), shape (..., 4)."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_log(q: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of unit quaternions (..., 4), the shorter of ``q`` and ``-q``.

    ``2 atan2(|v|, w) v / |v|``.
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0.0, -q, q)
    w, v = q[..., 0], q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    # 2 atan2(s, w) / s -> 2 / w as s -> 0
    k = np.where(s > 1e-12, 2.0 * np.arctan2(s, w) / np.where(s > 1e-12, s, 1.0), 2.0 / np.maximum(w, 1e-300))
    return v * k[..., None]


def quat_exp(phi: np.ndarray) -> np.ndarray:
    """Unit quaternion ``exp(φ/2)`` of rotation vectors φ (..., 3) rad."""
    phi = np.asarray(phi, dtype=float)
    a = np.linalg.norm(phi, axis=-1)
    half = 0.5 * a
    k = np.where(a > 1e-8, np.sin(half) / np.where(a > 1e-8, a, 1.0), 0.5 - a * a / 48.0)
    return np.concatenate([np.cos(half)[..., None], phi * k[..., None]], axis=-1)


# -- errors ---------------------------------------------------------------------------------------------------
def _stamps_ns(t_s: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t_s, dtype=float) * NS).astype(np.int64)


def common_indices(t_a_s: np.ndarray, t_b_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(ia, ib)`` of the stamps present in both time arrays (s, compared as integer ns), in order."""
    a, b = _stamps_ns(t_a_s), _stamps_ns(t_b_s)
    _, ia, ib = np.intersect1d(a, b, assume_unique=False, return_indices=True)
    return ia, ib


def attitude_error(q_true: np.ndarray, q_est: np.ndarray) -> np.ndarray:
    """δθ = log(q_true ⊗ q_est^{-1}) (N, 3), rad, navigation frame (so ``q_true = exp(δθ/2) ⊗ q_est``)."""
    return quat_log(quat_mul(q_true, quat_conj(q_est)))


@dataclass
class Errors:
    """Estimation errors at the common stamps of one run.

    Attributes
    ----------
    t_s : (N,) s
    dp_n, dv_n, dth_n : (N, 3)
        ``p_true - p_est`` (m), ``v_true - v_est`` (m/s), ``log(q_true ⊗ q_est^{-1})`` (rad), frame n.
    sigma : (N, 9)
        Square roots of the diagonal of the 9×9 navigation block of P (m, m/s, rad) — the 1σ envelopes.
    nees : (N,)
        ``e^T P_9^{-1} e`` (NaN where P_9 is not positive definite or absent).
    """

    t_s: np.ndarray
    dp_n: np.ndarray
    dv_n: np.ndarray
    dth_n: np.ndarray
    sigma: np.ndarray
    nees: np.ndarray

    @property
    def att_deg(self) -> np.ndarray:
        """Attitude error angle ``|δθ|``, deg."""
        return np.linalg.norm(self.dth_n, axis=1) * DEG

    @property
    def tilt_deg(self) -> np.ndarray:
        """Tilt (roll/pitch) part: ``|δθ_E, δθ_N|``, deg."""
        return np.linalg.norm(self.dth_n[:, :2], axis=1) * DEG

    @property
    def heading_deg(self) -> np.ndarray:
        """Heading (yaw) part: ``δθ_U``, deg (signed)."""
        return self.dth_n[:, 2] * DEG

    @property
    def e9(self) -> np.ndarray:
        """``[δp, δv, δθ]`` (N, 9)."""
        return np.concatenate([self.dp_n, self.dv_n, self.dth_n], axis=1)

    def select(self, mask: np.ndarray) -> Errors:
        """The errors at the ticks where ``mask`` is true."""
        return Errors(*(getattr(self, k)[mask] for k in ("t_s", "dp_n", "dv_n", "dth_n", "sigma", "nees")))


def nav_block(P: np.ndarray) -> np.ndarray:
    """The 9×9 (p, v, θ) block of 15×15 covariances in ERR coordinates, shape (N, 9, 9)."""
    P = np.asarray(P, dtype=float)
    idx = np.r_[
        np.arange(ERR.P.start, ERR.P.stop), np.arange(ERR.V.start, ERR.V.stop), np.arange(ERR.TH.start, ERR.TH.stop)
    ]
    return P[..., idx[:, None], idx[None, :]]


def nees(e9: np.ndarray, P9: np.ndarray) -> np.ndarray:
    """``e^T P^{-1} e`` per row, by Cholesky; NaN where ``P`` is not positive definite."""
    e9 = np.asarray(e9, dtype=float)
    out = np.full(len(e9), np.nan)
    for i in range(len(e9)):
        try:
            L = np.linalg.cholesky(0.5 * (P9[i] + P9[i].T))
        except np.linalg.LinAlgError:
            continue
        y = np.linalg.solve(L, e9[i])
        out[i] = float(y @ y)
    return out


def compute_errors(est: dict[str, np.ndarray], truth: dict[str, np.ndarray]) -> Errors:
    """Errors of estimates against the truth at their common stamps.

    Parameters
    ----------
    est : dict
        ``t_s (N,)`` s, ``p_n (N,3)`` m, ``v_n (N,3)`` m/s (frame n), ``q_nb (N,4)`` [w,x,y,z] body->n, and
        optionally ``P (N,15,15)`` in ERR coordinates (without it ``sigma`` and ``nees`` are NaN).
    truth : dict
        ``t_s``, ``p_n``, ``v_n``, ``q_nb`` of the truth (e.g. :func:`vtvl_bringup.record.bag.odometry_arrays`).
    """
    ie, it = common_indices(est["t_s"], truth["t_s"])
    dp = np.asarray(truth["p_n"], float)[it] - np.asarray(est["p_n"], float)[ie]
    dv = np.asarray(truth["v_n"], float)[it] - np.asarray(est["v_n"], float)[ie]
    dth = attitude_error(np.asarray(truth["q_nb"], float)[it], np.asarray(est["q_nb"], float)[ie])
    t = np.asarray(est["t_s"], float)[ie]
    if est.get("P") is not None and len(est["P"]):
        P9 = nav_block(np.asarray(est["P"], float)[ie])
        sigma = np.sqrt(np.clip(np.diagonal(P9, axis1=1, axis2=2), 0.0, None))
        eps = nees(np.concatenate([dp, dv, dth], axis=1), P9)
    else:
        sigma = np.full((len(t), N_NAV), np.nan)
        eps = np.full(len(t), np.nan)
    return Errors(t, dp, dv, dth, sigma, eps)


# -- phases ---------------------------------------------------------------------------------------------------
def flight_window(
    truth: dict[str, np.ndarray], events: Sequence | None = None, moving_tol: float = 1e-6
) -> tuple[float, float]:
    """``(t_liftoff_s, t_end_s)`` of the flight phase.

    From the events when given (objects with ``t_s`` and ``name``, e.g. :class:`vtvl_bringup.record.bag.Event`):
    liftoff, and the end of the airborne phase = the first ground contact (``touchdown``) or, without one, the end
    of the flight (``flight_end``; the legs' impact and the ground phase after it are not navigation in flight:
    a hard contact saturates the accelerometer). Otherwise from the truth: liftoff = the last stamp before the
    vehicle first moves (``|v| > moving_tol`` m/s or ``z > moving_tol`` m), end = the last stamp.
    """
    t = np.asarray(truth["t_s"], float)
    t_lift = t_end = t_contact = None
    for ev in events or ():
        if ev.name == "liftoff" and t_lift is None:
            t_lift = float(ev.t_s)
        if ev.name == "touchdown" and t_contact is None:
            t_contact = float(ev.t_s)
        if ev.name == END_EVENT and t_end is None:
            t_end = float(ev.t_s)
    if t_contact is not None:
        t_end = t_contact
    if t_lift is None:
        v = np.linalg.norm(np.asarray(truth["v_n"], float), axis=1)
        z = np.asarray(truth["p_n"], float)[:, 2]
        moving = np.flatnonzero((v > moving_tol) | (z > moving_tol))
        t_lift = float(t[max(moving[0] - 1, 0)]) if len(moving) else float(t[-1]) if len(t) else 0.0
    if t_end is None:
        t_end = float(t[-1]) if len(t) else t_lift
    return t_lift, t_end


def phase_masks(t_s: np.ndarray, window: tuple[float, float]) -> dict[str, np.ndarray]:
    """``{"flight": mask, "pad": mask}`` over tick stamps: flight = ``t_liftoff < t <= t_end``, pad =
    ``t <= t_liftoff``.

    The tick that contains a touchdown is left out of the flight phase: its /truth/odom is the state at the
    touchdown instant but stamped on the tick, while the estimate refers to the last sample before touchdown
    — comparing them would score a stamping artefact (centimetres at 38 m/s), not the filter.
    """
    t = np.asarray(t_s, float)
    t_lift, t_end = window
    return {"flight": (t > t_lift) & (t <= t_end + 1e-9), "pad": t <= t_lift}


# -- per-run metrics ------------------------------------------------------------------------------------------
def _rms(x: np.ndarray) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def _max(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if np.size(x) else math.nan


#: metric key -> (label, unit) for tables
METRIC_LABELS: dict[str, tuple[str, str]] = {
    "att_rms_deg": ("attitude RMS", "deg"),
    "att_max_deg": ("attitude max", "deg"),
    "tilt_rms_deg": ("tilt RMS", "deg"),
    "heading_rms_deg": ("heading RMS", "deg"),
    "pos_vert_rms_m": ("vertical position RMS", "m"),
    "vel_vert_rms_m_s": ("vertical velocity RMS", "m/s"),
    "pos_horiz_rms_m": ("horizontal position RMS", "m"),
    "vel_horiz_rms_m_s": ("horizontal velocity RMS", "m/s"),
    "pos_max_m": ("position max |δp| (3D)", "m"),
    "vel_max_m_s": ("velocity max |δv| (3D)", "m/s"),
    "nees_mean": ("mean NEES (9 dof)", "-"),
    "nees_in_bounds": ("ticks with NEES in χ²(9) 95 %", "-"),
}


def run_metrics(err: Errors, mask: np.ndarray | None = None) -> dict[str, float]:
    """Accuracy and consistency figures of one run over the ticks in ``mask`` (all when None).

    Keys: :data:`METRIC_LABELS`, plus per-axis ``pos_rms_m_{e,n,u}``, ``pos_max_m_{e,n,u}``,
    ``vel_rms_m_s_{e,n,u}``, ``vel_max_m_s_{e,n,u}``, the single-run NEES bounds ``nees_lo``/``nees_hi``
    (χ²(9) 2.5 %/97.5 %), the time-average bounds ``nees_mean_lo``/``nees_mean_hi`` (χ²(9K)/K) and ``n_ticks``.
    Horizontal RMS = ``sqrt(mean(δE² + δN²))``.
    """
    e = err if mask is None else err.select(np.asarray(mask, bool))
    m: dict[str, float] = {"n_ticks": len(e.t_s)}
    m["att_rms_deg"] = _rms(e.att_deg)
    m["att_max_deg"] = _max(e.att_deg)
    m["tilt_rms_deg"] = _rms(e.tilt_deg)
    m["heading_rms_deg"] = _rms(e.heading_deg)
    m["pos_vert_rms_m"] = _rms(e.dp_n[:, 2])
    m["vel_vert_rms_m_s"] = _rms(e.dv_n[:, 2])
    m["pos_horiz_rms_m"] = _rms(np.linalg.norm(e.dp_n[:, :2], axis=1))
    m["vel_horiz_rms_m_s"] = _rms(np.linalg.norm(e.dv_n[:, :2], axis=1))
    m["pos_max_m"] = _max(np.linalg.norm(e.dp_n, axis=1))
    m["vel_max_m_s"] = _max(np.linalg.norm(e.dv_n, axis=1))
    for i, c in enumerate("enu"):
        m[f"pos_rms_m_{c}"] = _rms(e.dp_n[:, i])
        m[f"pos_max_m_{c}"] = _max(e.dp_n[:, i])
        m[f"vel_rms_m_s_{c}"] = _rms(e.dv_n[:, i])
        m[f"vel_max_m_s_{c}"] = _max(e.dv_n[:, i])
    good = e.nees[np.isfinite(e.nees)]
    lo, hi = chi2_bounds(N_NAV, 1)
    m["nees_lo"], m["nees_hi"] = lo, hi
    m["nees_mean"] = float(np.mean(good)) if good.size else math.nan
    m["nees_in_bounds"] = float(np.mean((good >= lo) & (good <= hi))) if good.size else math.nan
    m["nees_mean_lo"], m["nees_mean_hi"] = chi2_bounds(N_NAV, max(good.size, 1))
    m["nees_nonfinite"] = int(len(e.nees) - good.size)
    return m


# -- Monte Carlo ----------------------------------------------------------------------------------------------
def chi2_bounds(dof: int, runs: int, prob: float = 0.95) -> tuple[float, float]:
    """Two-sided ``prob`` acceptance interval of the average of ``runs`` independent χ²(``dof``) variables:
    ``[χ²_{(1-prob)/2}(dof·runs)/runs, χ²_{(1+prob)/2}(dof·runs)/runs]``."""
    a = 0.5 * (1.0 - prob)
    n = dof * runs
    return float(chi2.ppf(a, n) / runs), float(chi2.ppf(1.0 - a, n) / runs)


def anees(
    runs: Sequence[tuple[np.ndarray, np.ndarray]], dof: int = N_NAV, prob: float = 0.95
) -> dict[str, np.ndarray | float | int]:
    """Average NEES across Monte Carlo runs at each common tick, with its χ² acceptance interval.

    Parameters
    ----------
    runs : sequence of ``(t_s (N_i,), nees (N_i,))``
        Each run's NEES on its ticks (already restricted to the phase of interest). Ticks are matched by stamp
        (integer ns); a tick present in only some runs is averaged over those (its bounds use that count).

    Returns
    -------
    dict
        ``t_s (K,)``, ``anees (K,)``, ``m (K,)`` runs per tick, ``lo (K,)``, ``hi (K,)`` bounds; ``inside``
        fraction of ticks in bounds; ``time_avg`` = mean over all (run, tick) NEES values with
        ``time_avg_lo``/``time_avg_hi`` = χ²(dof·n)/n, n = number of values; ``runs`` = M.
    """
    stamps: dict[int, list[float]] = {}
    for t, e in runs:
        for ts, v in zip(_stamps_ns(t), np.asarray(e, float)):
            if np.isfinite(v):
                stamps.setdefault(int(ts), []).append(float(v))
    keys = sorted(stamps)
    t = np.array(keys, dtype=np.int64) / NS
    m = np.array([len(stamps[k]) for k in keys], dtype=int)
    avg = np.array([np.mean(stamps[k]) for k in keys])
    lo = np.empty(len(keys))
    hi = np.empty(len(keys))
    cache: dict[int, tuple[float, float]] = {}
    for i, mk in enumerate(m):
        if mk not in cache:
            cache[int(mk)] = chi2_bounds(dof, int(mk), prob)
        lo[i], hi[i] = cache[int(mk)]
    n_vals = int(m.sum())
    allv = np.concatenate([np.asarray(stamps[k]) for k in keys]) if keys else np.zeros(0)
    t_lo, t_hi = chi2_bounds(dof, max(n_vals, 1), prob)
    return {
        "t_s": t,
        "anees": avg,
        "m": m,
        "lo": lo,
        "hi": hi,
        "inside": float(np.mean((avg >= lo) & (avg <= hi))) if len(avg) else math.nan,
        "time_avg": float(np.mean(allv)) if allv.size else math.nan,
        "time_avg_lo": t_lo,
        "time_avg_hi": t_hi,
        "runs": len(runs),
    }

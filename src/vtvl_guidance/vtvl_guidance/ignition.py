"""Optimal landing-motor ignition time (paper §5.1): the touchdown-speed table, the γ table and their interpolants.

The vehicle falls tail-first and burns its landing motor straight up (eq. 49 plus the tail-first drag, the real
thrust curve and mass flow of :class:`~vtvl_guidance.model.GuidanceModel`). ``h`` is the height of the centre of
mass above where it stands on its feet (:meth:`GuidanceModel.standing_cg_height`), ``V`` the descent speed.

* :meth:`IgnitionTable.touchdown_speed_ode` integrates one burn from an ignition state ``(h_i, V_i)`` and the fall
  after burnout; it returns the speed at which the feet meet the ground, or ``inf`` when they meet it *before*
  burnout (the paper's §5.1 counts that as a failure: the vehicle would lift off again).
* The **touchdown-speed table** ``S(h_i, V_i)`` samples it on a grid (the paper's Fig. 5 and 6).
* The **γ table**: from a state ``(h, V)`` now, the coast time ``γ`` to ignition that minimises the touchdown
  speed (the coast propagated with drag; ``S`` along it from the table). Online, guidance fires when
  ``γ < ignition delay`` (the paper's "γ < constant"), at the instant ``γ - delay`` inside the coming tick.
* Interpolants of ``γ``: ``nearest`` (the paper's choice: "linear, cubic, makima resulted in noisy data") and
  ``linear`` on the γ table itself, which is smooth where it matters (the paper interpolated the noisy speed
  surface instead). :meth:`IgnitionTable.interpolation_error` measures both against the directly optimised γ.

Built once per vehicle and motor: cached under a hash of the vehicle's parameters, the thrust curve and the grid
(``$VTVL_CACHE_DIR`` or ``~/.cache/vtvl_sil``), with the generation time recorded.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import RegularGridInterpolator

from vtvl_common.params import flatten

from .model import G, GuidanceModel

__all__ = ["IgnitionTable", "cache_dir"]

_UP = np.array([0.0, 0.0, 1.0])


def cache_dir() -> Path:
    """Where generated tables are kept (``$VTVL_CACHE_DIR``, else ``~/.cache/vtvl_sil``)."""
    return Path(os.environ.get("VTVL_CACHE_DIR", Path.home() / ".cache" / "vtvl_sil")) / "guidance"


@dataclass
class IgnitionTable:
    """The §5.1 tables of one vehicle (module docstring)."""

    heights_m: np.ndarray
    speeds_m_s: np.ndarray
    touchdown_m_s: np.ndarray  # (H, V): S(h_i, V_i), inf = contact before burnout
    gamma_s: np.ndarray  # (H, V): optimal coast time from (h, V)
    generation_s: float
    interpolant: str = "linear"

    def __post_init__(self) -> None:
        grid = (self.heights_m, self.speeds_m_s)
        self._lin = RegularGridInterpolator(grid, self.gamma_s, bounds_error=False, fill_value=None)
        self._near = RegularGridInterpolator(grid, self.gamma_s, method="nearest", bounds_error=False, fill_value=None)

    # -- the model (vectorised over many states: fixed-step RK4 on a shared time grid) ----------------------
    @staticmethod
    def _drag_lookup(model: GuidanceModel, cg: float):
        """Vertical aerodynamic force (N, positive up) of the upright vehicle against its vertical velocity: the
        plant's aerodynamics tabulated at the pad altitude (the density changes ~1 % over the table's 120 m)."""
        vgrid = np.linspace(-80.0, 80.0, 641)
        f = np.array([model.aero_force_n(np.array([0.0, 0.0, v]), _UP, 0.0, cg)[2] for v in vgrid])
        return lambda v: np.interp(v, vgrid, f)

    @classmethod
    def _integrate(cls, model: GuidanceModel, h, v, scale: float = 1.0, dt: float = 0.005):
        """Burn from ignition states ``(h, v)`` (arrays; v positive up): ``(h_bo, v_bo, touched)`` at burnout,
        ``touched`` where the feet reached the ground before it."""
        tb = model.landing_burn_s
        _m1, cg = model.mass_cg(model.landing.total_impulse_ns)
        drag = cls._drag_lookup(model, cg)
        n = max(1, math.ceil(tb / dt))
        ts = np.linspace(0.0, tb, n + 1)
        tm = 0.5 * (ts[1:] + ts[:-1])
        acc_t = (
            scale
            * np.asarray(model.landing_thrust(np.r_[ts, tm]), float)
            / np.asarray(model.landing_mass(np.r_[ts, tm]), float)
        )
        mass = np.asarray(model.landing_mass(np.r_[ts, tm]), float)
        a_t, a_m = acc_t[: n + 1], acc_t[n + 1 :]
        m_t, m_m = mass[: n + 1], mass[n + 1 :]
        h = np.array(h, dtype=float)
        v = np.array(v, dtype=float)
        touched = h <= 0.0
        for k in range(n):
            hh = ts[k + 1] - ts[k]

            def f(hv, vv, a, m):
                return vv, a - G + drag(vv) / m

            k1h, k1v = f(h, v, a_t[k], m_t[k])
            k2h, k2v = f(h + 0.5 * hh * k1h, v + 0.5 * hh * k1v, a_m[k], m_m[k])
            k3h, k3v = f(h + 0.5 * hh * k2h, v + 0.5 * hh * k2v, a_m[k], m_m[k])
            k4h, k4v = f(h + hh * k3h, v + hh * k3v, a_t[k + 1], m_t[k + 1])
            h = h + hh / 6.0 * (k1h + 2 * k2h + 2 * k3h + k4h)
            v = v + hh / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
            touched |= h <= 0.0
        return h, v, touched

    @classmethod
    def _fall_speed(cls, model: GuidanceModel, h, v, dt: float = 0.005):
        """Speed at which unpowered states ``(h, v)`` (after burnout) reach the ground, m/s."""
        m1, cg = model.mass_cg(model.landing.total_impulse_ns)
        drag = cls._drag_lookup(model, cg)
        h = np.array(h, dtype=float)
        v = np.array(v, dtype=float)
        out = np.where(h <= 0.0, np.abs(v), np.nan)
        for _ in range(20000):
            live = np.isnan(out)
            if not live.any():
                break
            a = -G + drag(v) / m1
            h1 = h + dt * v + 0.5 * dt * dt * a
            v1 = v + dt * a
            hit = live & (h1 <= 0.0)
            # the crossing inside the step: speed by energy over the last bit of fall
            out[hit] = np.sqrt(np.maximum(v[hit] ** 2 + 2.0 * (-a[hit]) * np.maximum(h[hit], 0.0), 0.0))
            h, v = h1, v1
        return np.where(np.isnan(out), np.inf, out)

    @classmethod
    def touchdown_speeds(cls, model: GuidanceModel, h_i, v_i, scale: float = 1.0) -> np.ndarray:
        """Touchdown speeds after a vertical burn ignited at heights ``h_i`` (m above standing) descending at
        ``v_i`` (m/s, positive down); ``inf`` where the feet touch before burnout (module docstring)."""
        h, v, touched = cls._integrate(model, h_i, -np.asarray(v_i, dtype=float), scale)
        s = cls._fall_speed(model, h, v)
        return np.where(touched, np.inf, s)

    @classmethod
    def touchdown_speed_ode(cls, model: GuidanceModel, h_i: float, v_i: float, scale: float = 1.0) -> float:
        """One state of :meth:`touchdown_speeds`, by scipy's adaptive integrator (the independent reference)."""
        tb = model.landing_burn_s
        _m1, cg1 = model.mass_cg(model.landing.total_impulse_ns)
        drag = cls._drag_lookup(model, cg1)

        def burn(t, y):
            m = float(model.landing_mass(t))
            return [y[1], scale * float(model.landing_thrust(t)) / m - G + float(drag(y[1])) / m]

        def ground(t, y):
            return y[0]

        ground.terminal = True
        ground.direction = -1
        sol = solve_ivp(burn, (0.0, tb), [h_i, -v_i], events=ground, rtol=1e-9, atol=1e-10, max_step=0.01)
        if sol.t_events[0].size:
            return math.inf
        m1 = float(model.landing_mass(tb))
        sol = solve_ivp(
            lambda t, y: [y[1], -G + float(drag(y[1])) / m1],
            (0.0, 60.0),
            [sol.y[0, -1], sol.y[1, -1]],
            events=ground,
            rtol=1e-9,
            atol=1e-10,
            max_step=0.01,
        )
        return float(abs(sol.y_events[0][0][1])) if sol.t_events[0].size else math.inf

    @classmethod
    def coast_paths(cls, model: GuidanceModel, h0, v0, t_max: float, dt: float = 0.01):
        """``(t, H, V)``: unpowered tail-first falls from states ``(h0, V0)`` (V positive down), sampled every ``dt``
        (``H`` (T, N) stays at 0 once on the ground)."""
        m, cg = model.mass_cg(0.0)
        drag = cls._drag_lookup(model, cg)
        h = np.array(h0, dtype=float)
        v = -np.array(v0, dtype=float)
        n = round(t_max / dt)
        H, V = [h.copy()], [-v.copy()]
        for _ in range(n):
            a = -G + drag(v) / m
            v_m = v + 0.5 * dt * a
            a2 = -G + drag(v_m) / m
            h = np.maximum(h + dt * v_m, 0.0)
            v = v + dt * a2
            H.append(h.copy())
            V.append(-v.copy())
        return np.arange(n + 1) * dt, np.array(H), np.array(V)

    # -- building ----------------------------------------------------------------------------------------
    @classmethod
    def ignition_curve(cls, model: GuidanceModel, height_max_m: float, curves: int = 60, dt: float = 0.002):
        """The optimal ignition states ``(h*, V*)`` (sorted by height): along each unpowered fall (from rest at
        heights up to 1.5 ``height_max_m``), the state whose vertical burn touches down slowest after burnout."""
        tops = np.linspace(1.0, 1.5 * height_max_m, curves)
        _t, H, V = cls.coast_paths(model, tops, np.zeros(curves), 12.0, dt=dt)
        pts = []
        for c in range(curves):
            alive = (H[:, c] > 0.0) & (H[:, c] <= 1.5 * height_max_m)
            if alive.sum() < 3:
                continue
            s = cls.touchdown_speeds(model, H[alive, c], V[alive, c])
            if not np.isfinite(s).any():
                continue
            k = int(np.argmin(np.where(np.isfinite(s), s, np.inf)))
            pts.append((H[alive, c][k], V[alive, c][k], s[k]))
        pts = np.array(sorted(pts))
        return pts[:, 0], pts[:, 1], pts[:, 2]

    @classmethod
    def build(cls, model: GuidanceModel, cfg) -> IgnitionTable:
        """Sample ``S`` on the grid of ``cfg`` (``IgnitionSection``) and derive the γ table: the coast time from
        each grid state to the ignition curve (:meth:`ignition_curve`; γ = 0 past it)."""
        t0 = time.perf_counter()
        hs = np.linspace(0.0, cfg.height_max_m, cfg.height_points)
        vs = np.linspace(0.0, cfg.speed_max_m_s, cfg.speed_points)
        hh, vv = np.meshgrid(hs, vs, indexing="ij")
        S = cls.touchdown_speeds(model, hh.ravel(), vv.ravel()).reshape(hh.shape)
        h_c, v_c, _s_c = cls.ignition_curve(model, cfg.height_max_m)
        t, H, V = cls.coast_paths(model, hh.ravel(), vv.ravel(), 12.0, dt=0.002)
        # past the curve: descending faster than the optimal ignition speed at that height
        past = V >= np.interp(H, h_c, v_c)
        first = np.where(past.any(axis=0), np.argmax(past, axis=0), len(t) - 1)
        gamma = t[first].reshape(hh.shape)
        return cls(hs, vs, S, gamma, time.perf_counter() - t0, cfg.interpolant)

    @classmethod
    def cached(cls, model: GuidanceModel, cfg) -> IgnitionTable:
        """The table of this vehicle and grid: loaded from the cache, or built and stored there."""
        key = {
            "vehicle": {
                k: v for k, v in flatten(model.vehicle).items() if not k.startswith(("imu.", "baro.", "gnss."))
            },
            "landing": [np.asarray(model.landing.time_s).tolist(), np.asarray(model.landing.thrust_n).tolist()],
            "grid": [cfg.height_max_m, cfg.speed_max_m_s, cfg.height_points, cfg.speed_points],
            "version": 1,
        }
        digest = hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:20]
        path = cache_dir() / f"ignition-{digest}.npz"
        if path.is_file():
            try:
                d = np.load(path)
                return cls(d["h"], d["v"], d["S"], d["gamma"], float(d["gen"]), cfg.interpolant)
            except (OSError, KeyError, ValueError):
                pass  # a damaged cache file is rebuilt
        tab = cls.build(model, cfg)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".tmp.npz")
            np.savez(
                tmp, h=tab.heights_m, v=tab.speeds_m_s, S=tab.touchdown_m_s, gamma=tab.gamma_s, gen=tab.generation_s
            )
            os.replace(tmp, path)
        except OSError:
            pass  # no writable cache: the table still works for this process
        return tab

    # -- use ---------------------------------------------------------------------------------------------
    def gamma(self, h_m: float, descent_m_s: float, method: str | None = None) -> float:
        """Coast time (s) to the optimal ignition from height ``h_m`` (above standing) and descent speed."""
        f = self._near if (method or self.interpolant) == "nearest" else self._lin
        return float(f([[max(h_m, 0.0), max(descent_m_s, 0.0)]])[0])

    def optimal_gamma_ode(self, model: GuidanceModel, h0: float, v0: float) -> float:
        """γ by direct optimisation on the model itself (no table): the coast sampled every 2 ms and the burn's
        touchdown speed from every coast state (the paper's slower, accurate alternative; the reference)."""
        t, H, V = self.coast_paths(model, np.array([h0]), np.array([v0]), 20.0, dt=0.002)
        alive = H[:, 0] > 0.0
        if not alive.any():
            return 0.0
        s = self.touchdown_speeds(model, H[alive, 0], V[alive, 0])
        s = np.where(np.isfinite(s), s, 1e3)
        return float(t[alive][int(np.argmin(s))])

    def interpolation_error(self, model: GuidanceModel, points: np.ndarray) -> dict[str, dict[str, float]]:
        """γ error (s) and touchdown-speed penalty (m/s) of each interpolant at ``points`` (N, 2) of (h, V)."""
        out = {}
        ref = np.array([self.optimal_gamma_ode(model, h, v) for h, v in points])
        for meth in ("nearest", "linear"):
            g = np.array([self.gamma(h, v, meth) for h, v in points])
            err = g - ref
            out[meth] = {"gamma_rms_s": float(np.sqrt(np.mean(err**2))), "gamma_max_s": float(np.max(np.abs(err)))}
        return out

    def summary(self) -> dict[str, float]:
        fin = np.isfinite(self.touchdown_m_s)
        return {
            "generation_s": self.generation_s,
            "grid": [len(self.heights_m), len(self.speeds_m_s)],
            "best_touchdown_m_s": float(np.min(self.touchdown_m_s[fin])) if fin.any() else math.inf,
            "feasible_fraction": float(fin.mean()),
        }


def config_dict(cfg) -> dict:
    return asdict(cfg)

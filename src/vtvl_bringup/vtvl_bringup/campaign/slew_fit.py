"""The slew model's calibration (``scripts/slew_calibration.py``): the plans' swing predictions replayed against
the closed loop's own flight.

Every replan of the landing burn predicts, tick by tick, where the thrust will point
(:meth:`vtvl_guidance.trajectory.ConingRealiser.predict_swing`): the realiser's sweep, the attitude loop as an
:class:`~vtvl_guidance.trajectory.AxisFollower` (natural frequency ``wn``, damping ``zeta``, its angular acceleration
bounded by ``factor`` times the gimbal's authority) and the thrust the gimbal leans off the axis to turn it. A
shortfall of vertical thrust the plans did not predict is lost for good once they fly upright (a solid motor only
sheds), so the prediction that matters most is the return to upright from a cone.

:func:`capture` flies one mission in process and keeps, for every replan during the burn, what the prediction
started from (the realiser's state, the plan it ran on, the estimated axis and rate, the motor's authority law), and
the truth's thrust direction at every tick (the body attitude and the gimbal's deflection, from the plant).
:func:`replay` runs those predictions again with other follower parameters over ``horizon_ticks`` and returns, per
prediction, the vertical velocity it over-predicts at the horizon: ``Σ dt A (u_pred,z - u_true,z)`` (positive: the
plan expects more vertical thrust than the vehicle gets). :func:`fit_table` tabulates the bias and rms of that
error over a grid, over all predictions and over the returns to upright only.

Only the thrust's direction is compared (both sides use the plan's thrust ``A``), so the motor's estimate and the
navigation error do not enter. The predictions run on one plan over the horizon while the flight replans every
tick: the error of a cone's prediction includes the plans' own changes, which is why the returns are read apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vtvl_bringup import paths
from vtvl_bringup.campaign.mission import MissionSpec, mission_loop
from vtvl_common import verdict as vd
from vtvl_common.quaternion import to_rotmat

__all__ = ["Capture", "capture", "replay", "fit_table", "RETURN_FROM_DEG", "RETURN_TO_DEG", "SELECTIONS"]

#: the predictions :func:`replay` can be restricted to
SELECTIONS = ("all", "righting", "righted", "returns")

#: a prediction is a return to upright when the axis starts farther than this from upright ...
RETURN_FROM_DEG = 3.0
#: ... and the plan's command at the horizon's end is within this
RETURN_TO_DEG = 2.0


@dataclass
class Capture:
    """One flight's burn predictions and the truth's thrust direction (module docstring)."""

    seed: int
    verdict: str
    t_fire_s: float
    tick_s: float
    # the flight's realiser: (cone rate, tight_tol, lead_s, tilt rate, return rate, hold ticks)
    realiser_cfg: tuple[float, ...]
    calls: list[dict[str, Any]] = field(default_factory=list)
    t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))  # tick ends
    thrust_dir_n: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # over the tick ending at t_s
    thrust_n: np.ndarray = field(default_factory=lambda: np.zeros(0))  # landing thrust at the tick's end


def _thrust_dirs(res) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The landing thrust's direction (n) over each tick: the body's rotation and the gimbal's deflection, each the
    mean of the tick's two ends, applied to the body's z axis."""
    t = np.array([o.t_s for o in res.outputs], dtype=float)
    thrust = np.array([o.actuators.thrust_landing_n for o in res.outputs], dtype=float)
    g_b = np.array(
        [[math.tan(o.actuators.gimbal_y_rad), -math.tan(o.actuators.gimbal_x_rad), 1.0] for o in res.outputs]
    )
    g_b /= np.linalg.norm(g_b, axis=1)[:, None]
    R = np.array([to_rotmat(q) for q in res.q_nb])
    d = np.zeros((len(t), 3))
    d[0] = R[0] @ g_b[0]
    for k in range(1, len(t)):
        u = 0.5 * (R[k - 1] + R[k]) @ (0.5 * (g_b[k - 1] + g_b[k]))
        d[k] = u / np.linalg.norm(u)
    return t, d, thrust


def capture(spec: MissionSpec, nominal: bool = False) -> Capture:
    """Fly ``spec`` (or, with ``nominal``, the undispersed vehicle of its seed) in process and keep its burn's swing
    predictions and the truth's thrust direction."""
    from vtvl_bringup.campaign.runner import run_in_process

    cl, plant_v, _disp = mission_loop(spec, dispersed=not nominal)
    g = cl.guidance
    if g is None or spec.guidance != "trajectory":
        raise ValueError("slew_fit.capture: needs trajectory guidance (the swing predictions are its replans')")
    realiser = g.realiser
    inner = realiser.predict_swing
    calls: list[dict[str, Any]] = []
    seen: set[float] = set()

    def predict_swing(plan, t0_s, dt_s, tn, axis_n, lead_s, follower=None, authority=None, gimbal_loss=False):
        key = round(float(t0_s), 6)
        # the replans' own predictions (gimbal loss, the follower), once the motor is lit: the first one of each tick
        # (the fire decision's candidates, before it fires, predict from instants inside the tick)
        replan = g.fired and follower is not None and authority is not None and gimbal_loss and plan.ok
        if replan and key not in seen:
            seen.add(key)
            calls.append(
                {
                    "t_s": float(t0_s),
                    "realiser": realiser._st.copy(),
                    "plan": plan,
                    "axis_n": np.array(axis_n, dtype=float),
                    "lead_s": float(lead_s),
                    "follower": follower.state.copy(),
                    "t_ignition_s": float(authority.t_ignition_s),
                    "scale": float(authority.scale),
                    "righted": bool(g._righted),  # the axis has come onto the command since ignition
                }
            )
        return inner(plan, t0_s, dt_s, tn, axis_n, lead_s, follower, authority, gimbal_loss)

    realiser.predict_swing = predict_swing  # this flight's realiser only (an instance attribute)
    res = run_in_process(plant_v, spec.seed, cl, config_dir=paths.config_dir(), keep_outputs=True)
    end = next((e["values"] for e in res.summary["events"] if e["name"] == vd.END_EVENT), {})
    t, d, thrust = _thrust_dirs(res)
    return Capture(
        seed=spec.seed,
        verdict=str(end.get("verdict", "unknown")),
        t_fire_s=float(g.t_fire) if g.t_fire is not None else math.nan,
        tick_s=float(g.tick_s),
        realiser_cfg=(
            realiser.rate,
            realiser.tight_tol,
            realiser.lead_s,
            realiser.tilt_rate,
            realiser.down_rate,
            int(realiser.hold),
        ),
        calls=calls,
        t_s=t,
        thrust_dir_n=d,
        thrust_n=thrust,
    )


def _is_return(call: dict[str, Any], a_cmd: np.ndarray) -> bool:
    tilt0 = math.degrees(math.acos(min(1.0, max(-1.0, float(call["follower"][2])))))
    last = a_cmd[-1]
    tilt_end = math.degrees(math.acos(min(1.0, max(-1.0, float(last[2] / max(np.linalg.norm(last), 1e-12))))))
    return tilt0 > RETURN_FROM_DEG and tilt_end < RETURN_TO_DEG


def replay(
    cap: Capture,
    model,
    wn_rad_s: float,
    zeta: float,
    factor: float,
    horizon_ticks: int = 15,
    select: str = "all",
    every: int = 1,
) -> np.ndarray:
    """Per captured prediction (every ``every``-th), the vertical velocity (m/s) it over-predicts after
    ``horizon_ticks`` with the follower ``(wn_rad_s, zeta)`` bounded by ``factor`` times the gimbal's authority
    (module docstring). ``model`` is the guidance's :class:`~vtvl_guidance.model.GuidanceModel`. ``select``: every
    prediction (``all``), those made while the axis is being righted after ignition (``righting``), after it
    (``righted``), or the returns to upright (``returns``). Predictions whose horizon leaves the burn or the flight
    are skipped."""
    if select not in SELECTIONS:
        raise ValueError(f"slew_fit.replay: select {select!r} is not one of {SELECTIONS}")
    from vtvl_guidance.model import TurnAuthority
    from vtvl_guidance.trajectory import AxisFollower, ConingRealiser

    dt = cap.tick_s
    errs = []
    for call in cap.calls[::every]:
        t0 = call["t_s"]
        i0 = int(np.searchsorted(cap.t_s, t0 - 1e-6))
        if i0 + horizon_ticks >= len(cap.t_s) or abs(cap.t_s[i0] - t0) > 1e-6:
            continue
        if (cap.thrust_n[i0 : i0 + horizon_ticks + 1] < 0.5).any():
            continue  # not burning all through the horizon
        plan = call["plan"]
        tk = t0 + dt * np.arange(horizon_ticks)
        ka = np.clip(np.searchsorted(plan.t_s, tk + 0.5 * dt + call["lead_s"], side="right") - 1, 0, len(plan.a_n) - 1)
        a_cmd, a_max = plan.commands[ka], plan.a_max[ka]
        if select == "returns" and not _is_return(call, a_cmd):
            continue
        if select in ("righting", "righted") and call["righted"] != (select == "righted"):
            continue
        re = ConingRealiser(*cap.realiser_cfg)
        re._st = call["realiser"].copy()
        fol = AxisFollower([0.0, 0.0, 1.0], [0.0, 0.0, 0.0], wn_rad_s, zeta)
        fol.state = call["follower"].copy()
        auth = TurnAuthority(float(factor), call["t_ignition_s"], call["scale"], model)
        tn = t0 + dt * np.arange(horizon_ticks + 1)  # one interval per tick: the swing is then per tick
        sw = re.predict_swing(plan, t0, dt, tn, call["axis_n"], call["lead_s"], fol, auth, True)
        u_pred = (sw / dt + a_cmd) / a_max[:, None]
        u_true = cap.thrust_dir_n[i0 + 1 : i0 + horizon_ticks + 1]  # over the ticks ending at t0 + dt, ...
        errs.append(float(dt * np.sum(a_max * (u_pred[:, 2] - u_true[:, 2]))))
    return np.array(errs)


def fit_table(
    caps: list[Capture],
    model,
    grid: list[tuple[float, float, float]],
    horizon_ticks: int = 15,
    every: int = 1,
) -> list[dict[str, float]]:
    """Per ``(wn, zeta, factor)`` of ``grid``: the bias and rms of :func:`replay`'s error and their counts, over each
    of :data:`SELECTIONS`."""
    rows = []
    for wn, zeta, factor in grid:
        row: dict[str, float] = {"wn_rad_s": float(wn), "zeta": float(zeta), "factor": float(factor)}
        for name in SELECTIONS:
            e = np.concatenate(
                [replay(c, model, wn, zeta, factor, horizon_ticks, name, every) for c in caps] or [np.zeros(0)]
            )
            row[f"{name}_n"] = float(len(e))
            row[f"{name}_bias_m_s"] = float(e.mean()) if len(e) else math.nan
            row[f"{name}_rms_m_s"] = float(np.sqrt(np.mean(e * e))) if len(e) else math.nan
        rows.append(row)
    return rows

"""Benchmarks (not tests): real-time factors of the plant in-process and of flights through the graph.

Figures are ratios (sim seconds per wall second); tests never assert on them (CI machines are noisy).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from vtvl_bringup import paths
from vtvl_bringup.launch import sil
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_sim.plant import Plant


def plant_rtf(repeat: int = 5, aero: bool = True) -> dict[str, float]:
    """The plant alone on one core, ballistic default flight, zero command; numba compile excluded."""
    cfg = VehicleConfig(aero_enabled=aero)

    def once(seed: int) -> tuple[float, float, int]:
        plant = Plant.from_config(cfg, paths.config_dir(), seed)
        zero, n = np.zeros(3), 0
        t0 = time.perf_counter()
        while not plant.done:
            plant.step(zero, False)
            n += 1
        return plant.time_s, time.perf_counter() - t0, n

    once(0)  # warm-up: numba compile / cache load
    runs = [once(i + 1) for i in range(repeat)]
    rtf = [s / w for s, w, _ in runs]
    tick_ms = [w / n * 1e3 for _, w, n in runs]
    return {
        "sim_s": runs[-1][0],
        "ticks": runs[-1][2],
        "rtf_best": max(rtf),
        "rtf_median": statistics.median(rtf),
        "tick_ms_median": statistics.median(tick_ms),
    }


def controller_bench(name: str, nav: str = "riekf", seed: int = 1) -> dict[str, float]:
    """One windy flight (2 m/s, turbulence 0.2 m/s) in-process with ``nav`` and the controller ``name`` in the
    loop, pad to the end of the flight: the law's compute per tick (p50/p99/max, ms, over the powered
    ticks) and the whole flight's real-time factor (plant + nav + control; law construction excluded)."""
    from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process
    from vtvl_common.params import from_flat, load_params_file

    flat = load_params_file(paths.default_vehicle_config(), "vtvl_sim")
    flat.update({"wind.speed_m_s": 2.0, "wind.turbulence_intensity_m_s": 0.2, "integration.max_time_s": 8.0})
    v = from_flat(VehicleConfig, flat, source="bench")
    cl = ClosedLoop(v, nav, name, config_dir=paths.config_dir())
    t0 = time.perf_counter()
    res = run_in_process(v, seed, cl, config_dir=paths.config_dir())
    wall = time.perf_counter() - t0
    t_ign, burn = v.integration.pad_hold_s, 3.4
    ms = np.array([c.compute_s * 1e3 for c in cl.commands if t_ign <= c.t_s <= t_ign + burn])
    return {
        "p50_ms": float(np.percentile(ms, 50)),
        "p99_ms": float(np.percentile(ms, 99)),
        "max_ms": float(ms.max()),
        "rtf": float(res.t_s[-1] / wall),
        "fallbacks": int(cl.loop.counters.get("fallback", 0)),
    }


def graph_rtf(controller: str = "none", record: bool = True, repeat: int = 3, nav: str = "none") -> dict[str, float]:
    """A flight through the graph (separate processes over DDS)."""
    loop, total = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            rc, s = sil.run(
                sil.SilOptions(
                    seed=i, controller=controller, nav=nav, record=record, progress=False, run_dir=Path(tmp) / f"run{i}"
                )
            )
            if rc != 0:
                raise RuntimeError(f"graph run failed: {sil.format_summary(s)}")
            loop.append(s["real_time_factor"])
            total.append(s["real_time_factor_incl_startup"])
    return {
        "sim_s": s["sim_time_s"],
        "rtf_loop_median": statistics.median(loop),
        "rtf_incl_startup_median": statistics.median(total),
    }


def guidance_bench(
    scheme: str = "trajectory", nav: str = "riekf", seed: int = 0, dry_mass_kg: float | None = None
) -> dict:
    """One nominal guided mission in process (pad to rest): the landing-burn replan's time (the cone's swing
    predicted and the program solved; p50/p99/max, ms), the fire decision's time per descent tick, and the whole
    flight's real-time factor. The optimiser's one-off set-up (Guidance.warm_up, as the node does before it
    publishes) is excluded."""
    from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process
    from vtvl_common.params import from_flat, load_params_file

    flat = load_params_file(paths.default_vehicle_config(), "vtvl_sim")
    if dry_mass_kg is not None:  # a trade point; None: the reference vehicle
        flat["airframe.dry_mass_kg"] = dry_mass_kg
    v = from_flat(VehicleConfig, flat, source="bench")
    cl = ClosedLoop(v, nav, "lqr_d_td", config_dir=paths.config_dir(), guidance=scheme)
    cl.guidance.warm_up()
    g = cl.guidance
    decide, fire_ms = g._decide_fire, []

    def timed_decide(nav, axis):  # the fire decision, per descent tick until it fires
        t = time.perf_counter()
        out = decide(nav, axis)
        fire_ms.append((time.perf_counter() - t) * 1e3)
        return out

    g._decide_fire = timed_decide
    t0 = time.perf_counter()
    res = run_in_process(v, seed, cl, config_dir=paths.config_dir())
    wall = time.perf_counter() - t0
    # a whole replan: the cone's swing predicted, the parameters set and the program solved
    solve = np.array([p["replan_s"] * 1e3 for p in cl.guidance.plan_log]) if cl.guidance.plan_log else np.zeros(1)
    return {
        "replans": len(cl.guidance.plan_log),
        "p50_ms": float(np.percentile(solve, 50)),
        "p99_ms": float(np.percentile(solve, 99)),
        "max_ms": float(solve.max()),
        "fire_ticks": len(fire_ms),
        "fire_p50_ms": float(np.percentile(fire_ms, 50)) if fire_ms else 0.0,
        "fire_max_ms": float(max(fire_ms)) if fire_ms else 0.0,
        "rtf": float(res.t_s[-1] / wall),
        "verdict": res.summary.get("landing"),
    }

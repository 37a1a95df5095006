#!/usr/bin/env python3
"""Plot C_N, CP and C_m of the default airframe over 0..180 deg and print the stability numbers.

Usage: scripts/plot_aero.py [--out docs/img/aero_coefficients.png] [--speed 30]
The CG positions come from the current VehicleConfig defaults and the .eng motors (docs/aero.md).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from vtvl_common.atmosphere import isa  # noqa: E402
from vtvl_common.vehicle import aero  # noqa: E402
from vtvl_common.vehicle.config import VehicleConfig  # noqa: E402
from vtvl_common.vehicle.massprops import mass_properties, massprops_params  # noqa: E402
from vtvl_common.vehicle.motor import load_eng  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = ROOT / "src" / "vtvl_bringup" / "config"


def cg_cases(cfg: VehicleConfig) -> dict[str, float]:
    """CG (m from tail) loaded, after ascent burnout and after landing burnout."""
    asc = load_eng(CONFIG_DIR / cfg.ascent_motor.eng_file)
    lnd = load_eng(CONFIG_DIR / cfg.landing_motor.eng_file) if cfg.landing_motor.enabled else None
    mp = massprops_params(
        cfg.airframe, asc, cfg.ascent_motor.aft_end_from_tail_m, lnd, cfg.landing_motor.aft_end_from_tail_m
    )
    i_l = lnd.total_impulse_ns if lnd is not None else 0.0
    return {
        "loaded (ascent)": mass_properties(0.0, 0.0, mp)[1],
        "ascent burnout (descent)": mass_properties(asc.total_impulse_ns, 0.0, mp)[1],
        "landing burnout": mass_properties(asc.total_impulse_ns, i_l, mp)[1],
    }


def trim_angle(cg: float, p: np.ndarray) -> float:
    """Off-tail angle pi - alpha (rad) where the tail-first C_m changes sign (bisection), or nan."""
    f = lambda ap: aero.pitching_moment_coefficient(math.pi - ap, 0.0, cg, p)  # noqa: E731
    lo, hi = 1e-6, 0.5 * math.pi - 1e-6
    if f(lo) * f(hi) > 0:
        return float("nan")
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if f(lo) * f(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img" / "aero_coefficients.png"))
    ap.add_argument("--speed", type=float, default=30.0, help="airspeed for the drag numbers, m/s")
    args = ap.parse_args()

    cfg = VehicleConfig()
    p = aero.aero_params(cfg.airframe)
    p0 = aero.aero_params(cfg.airframe, base_lift_factor=0.0)
    d = p[aero.AP_D_REF]
    cgs = cg_cases(cfg)
    _, _, rho, a, mu = isa(
        cfg.atmosphere.pad_altitude_m, cfg.atmosphere.sea_level_pressure_pa, cfg.atmosphere.sea_level_temperature_k
    )

    print(f"A_ref = {p[aero.AP_A_REF]:.6f} m^2, d_ref = {d} m, length = {p[aero.AP_L_TOTAL]} m")
    print(f"nose CP (potential) = {p[aero.AP_X_NOSE_CP]:.4f} m from tail; planform {p[aero.AP_A_PLAN]:.5f} m^2")
    print(
        f"planform centroid = {p[aero.AP_X_PLAN]:.4f} m from tail; "
        f"K A_plan/A_ref = {1.1 * p[aero.AP_A_PLAN] / p[aero.AP_A_REF]:.3f}"
    )
    for name, cg in cgs.items():
        sm0 = (cg - aero.cp_from_tail_m(0.0, 0.0, p)) / d
        sm180 = (aero.cp_from_tail_m(math.pi, 0.0, p) - cg) / d
        sm180_0 = (aero.cp_from_tail_m(math.pi, 0.0, p0) - cg) / d
        tr = math.degrees(trim_angle(cg, p))
        print(
            f"CG {name:26s} {cg:.4f} m: static margin nose-first (a->0) {sm0:+.2f} cal; "
            f"tail-first (a->180) {sm180:+.2f} cal (base lift 0: {sm180_0:+.2f} cal); tail-first trim cone {tr:.1f} deg"
        )
    for deg in (0, 5, 10, 20, 45, 90, 135, 160, 170, 180):
        al = math.radians(deg)
        print(
            f"  alpha {deg:3d} deg: C_N {aero.normal_force_coefficient(al, 0.0, p):7.3f}  "
            f"CP {aero.cp_from_tail_m(al, 0.0, p):.4f} m"
            f"  C_D({args.speed:.0f} m/s) {aero.drag_coefficient(al, args.speed, rho, a, mu, p):6.3f}"
        )

    alphas = np.linspace(0.0, math.pi, 721)
    deg = np.degrees(alphas)
    fig, axs = plt.subplots(3, 1, figsize=(8, 10), sharex=True)
    axs[0].plot(deg, [aero.normal_force_coefficient(x, 0.0, p) for x in alphas], label="C_N")
    axs[0].plot(
        deg, [aero.drag_coefficient(x, args.speed, rho, a, mu, p) for x in alphas], label=f"C_D ({args.speed:.0f} m/s)"
    )
    mach, re = args.speed / a, rho * args.speed * p[aero.AP_L_TOTAL] / mu
    axs[0].plot(deg, [aero.axial_force_coefficient(x, mach, re, p) for x in alphas], label="C_A")
    axs[0].set_ylabel("coefficient (A_ref)")
    axs[0].legend()
    axs[1].plot(deg, [aero.cp_from_tail_m(x, 0.0, p) for x in alphas], "k", label="CP (base lift 1)")
    axs[1].plot(deg, [aero.cp_from_tail_m(x, 0.0, p0) for x in alphas], "k--", label="CP (base lift 0)")
    for name, cg in cgs.items():
        axs[1].axhline(cg, lw=0.8, ls=":", color="C3" if "loaded" in name else "C2", label=f"CG {name}")
    axs[1].set_ylabel("m from tail")
    axs[1].legend(fontsize=8)
    for name, cg in list(cgs.items())[:2]:
        axs[2].plot(deg, [aero.pitching_moment_coefficient(x, 0.0, cg, p) for x in alphas], label=f"C_m, CG {name}")
    cg_d = cgs["ascent burnout (descent)"]
    axs[2].plot(
        deg,
        [aero.pitching_moment_coefficient(x, 0.0, cg_d, p0) for x in alphas],
        "--",
        label="C_m descent CG, base lift 0",
    )
    axs[2].axhline(0.0, color="k", lw=0.5)
    axs[2].set_ylabel("C_m about CG (+: toward larger alpha)")
    axs[2].set_xlabel("angle of attack alpha (deg); 0 = nose-first, 180 = tail-first")
    axs[2].legend(fontsize=8)
    for ax in axs:
        ax.grid(True, alpha=0.3)
    axs[0].set_title("Finless VTVL airframe: aerodynamic coefficients (vtvl_common.vehicle.aero)")
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

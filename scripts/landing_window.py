#!/usr/bin/env python3
"""What the landing optimiser can absorb from one fire instant: the planned touchdown speed and ground violation
for landing motors of several impulses, fired at the nominal motor's best instant and a few ticks either side, on
an upright windless fall from the vehicle's apogee (vtvl_guidance.trajectory.landing_window, docs/guidance.md).

    scripts/landing_window.py                                   # the reference vehicle, apogee 33 m
    scripts/landing_window.py --apogee 30 --set airframe.dry_mass_kg=0.97 --guidance-set trajectory.max_tilt_rad=0.6

This is the plan model's best case (no tumble, no cone swing, no wind). A motor the flights cannot land but this
table can shows what the realisation loses. Prints the table and writes landing_window.png into --out.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_common.params import key_value  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    import numpy as np
    from vtvl_guidance.config import GuidanceConfig
    from vtvl_guidance.model import GuidanceModel
    from vtvl_guidance.trajectory import landing_window

    from vtvl_bringup import paths
    from vtvl_common.params import ConfigError, from_flat, load_params_file

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", type=key_value, action="append", default=[], metavar="KEY=VALUE", help="vehicle parameter")
    ap.add_argument(
        "--guidance-set", type=key_value, action="append", default=[], metavar="KEY=VALUE", help="guidance parameter"
    )
    ap.add_argument("--apogee", type=float, default=33.0, help="apogee of the fall, m (default 33: the reference)")
    ap.add_argument("--out", type=Path, default=Path("results/landing_window"))
    a = ap.parse_args(argv)
    from vtvl_common.vehicle.config import VehicleConfig

    flat = load_params_file(paths.default_vehicle_config(), "vtvl_sim")
    flat.update(dict(a.set))
    try:
        vehicle = from_flat(VehicleConfig, flat, source="--set")
        gcfg = from_flat(GuidanceConfig, dict(a.guidance_set), source="--guidance-set")
    except ConfigError as exc:
        print(f"landing_window: {exc}", file=sys.stderr)
        return 2
    model = GuidanceModel.from_config(vehicle, paths.config_dir())
    w = landing_window(model, gcfg.trajectory.to_trajectory_config(), apogee_m=a.apogee)
    aim = math.sqrt(2.0 * 9.80665 * gcfg.trajectory.aim_height_m)
    print(f"planned touchdown speed m/s / ground violation cm (a perfect plan: {aim:.2f} m/s, the fall from the aim)")
    print("fire at          " + " ".join(f"{s:>10.2f}" for s in w.scales))
    for i, (h, v) in enumerate(zip(w.fire_heights_m, w.fire_speeds_m_s, strict=True)):
        mark = " <- nominal best" if i == w.best else ""
        cells = " ".join(
            f"{t:5.2f}/{100 * g:4.0f}" for t, g in zip(w.touchdown_m_s[i], w.ground_violation_m[i], strict=True)
        )
        print(f"{h:5.2f} m {v:5.2f} m/s {cells}{mark}")
    a.out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = (w.ground_violation_m < 0.01) & (w.touchdown_m_s < 1.5)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    im = ax.pcolormesh(w.scales, w.fire_heights_m, np.minimum(w.touchdown_m_s, 3.0), shading="nearest", cmap="magma_r")
    fig.colorbar(im, label="planned touchdown speed, m/s (capped at 3)")
    ys, xs = np.nonzero(~ok)
    ax.scatter(w.scales[xs], w.fire_heights_m[ys], marker="x", c="w", label="dips below the floor or > 1.5 m/s")
    ax.axhline(w.fire_heights_m[w.best], color="c", lw=0.8, label="the nominal motor's best fire")
    ax.set(
        xlabel="landing motor impulse scale", ylabel="CG height at ignition, m", title="what one fire instant can land"
    )
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(a.out / "landing_window.png", dpi=110)
    plt.close(fig)
    print(f"written: {a.out}/landing_window.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())

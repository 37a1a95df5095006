#!/usr/bin/env python3
"""The §5.1 optimal-ignition tables of a vehicle: the touchdown speed over (height, descent speed) at ignition and
the coast time γ to the optimal ignition, with the interpolation error of the paper's nearest neighbour and of the
linear interpolant against direct optimisation (vtvl_guidance.ignition, docs/guidance.md).

    scripts/ignition_table.py --set airframe.dry_mass_kg=0.92 --out results/ignition

Prints the generation time (the table is cached per vehicle and motor) and the errors; writes
touchdown_surface.png (the paper's Fig. 5), touchdown_heatmap.png (Fig. 6), gamma.png and ignition.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_common.params import key_value  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    import numpy as np
    from vtvl_guidance.config import IgnitionSection
    from vtvl_guidance.ignition import IgnitionTable
    from vtvl_guidance.model import GuidanceModel

    from vtvl_bringup import paths
    from vtvl_common.params import ConfigError, from_flat, load_params_file
    from vtvl_common.vehicle.config import VehicleConfig

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", type=key_value, action="append", default=[], metavar="KEY=VALUE", help="vehicle parameter")
    ap.add_argument("--out", type=Path, default=Path("results/ignition"))
    ap.add_argument("--check-points", type=int, default=12, help="random states for the interpolation error")
    a = ap.parse_args(argv)
    flat = load_params_file(paths.default_vehicle_config(), "vtvl_sim")
    flat.update(dict(a.set))
    try:
        vehicle = from_flat(VehicleConfig, flat, source="--set")
    except ConfigError as exc:
        print(f"ignition_table: {exc}", file=sys.stderr)
        return 2
    model = GuidanceModel.from_config(vehicle, paths.config_dir())
    cfg = IgnitionSection()
    tab = IgnitionTable.cached(model, cfg)
    rng = np.random.default_rng(0)
    pts = np.column_stack(
        [rng.uniform(15.0, 0.8 * cfg.height_max_m, a.check_points), rng.uniform(0.0, 15.0, a.check_points)]
    )
    err = tab.interpolation_error(model, pts)
    info = {**tab.summary(), "interpolation_error": err}
    print(json.dumps(info, indent=2))
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "ignition.json").write_text(json.dumps(info, indent=2))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    H, V = np.meshgrid(tab.heights_m, tab.speeds_m_s, indexing="ij")
    S = np.where(np.isfinite(tab.touchdown_m_s), tab.touchdown_m_s, np.nan)
    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(V, H, np.minimum(S, 40.0), cmap="viridis")
    ax.set(xlabel="descent speed at ignition, m/s", ylabel="height at ignition, m", zlabel="touchdown speed, m/s")
    ax.set_title("touchdown speed of a vertical burn (contact before burnout: blank)")
    fig.savefig(a.out / "touchdown_surface.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 5))
    im = ax.pcolormesh(tab.speeds_m_s, tab.heights_m, np.minimum(S, 20.0), shading="auto", cmap="magma_r")
    fig.colorbar(im, label="touchdown speed, m/s (capped at 20)")
    ax.set(
        xlabel="descent speed at ignition, m/s", ylabel="height at ignition, m", title="touchdown speed (white: fail)"
    )
    fig.savefig(a.out / "touchdown_heatmap.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 5))
    im = ax.pcolormesh(tab.speeds_m_s, tab.heights_m, tab.gamma_s, shading="auto")
    fig.colorbar(im, label="γ, s")
    ax.set(xlabel="descent speed now, m/s", ylabel="height now, m", title="coast time to the optimal ignition (γ)")
    fig.savefig(a.out / "gamma.png", dpi=110)
    plt.close(fig)
    print(f"written: {a.out}/touchdown_surface.png, touchdown_heatmap.png, gamma.png, ignition.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())

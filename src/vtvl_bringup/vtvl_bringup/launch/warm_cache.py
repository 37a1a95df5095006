"""Fill numba's on-disk cache (``python -m vtvl_bringup.launch.warm_cache``; scripts/bootstrap runs it once).

Every hot kernel is ``@njit(cache=True)``: the first process that calls one compiles it (seconds) and
later processes load it (milliseconds). Compiling everything once at set-up keeps that cost out of the
first flight and out of the first lockstep ticks of every node.
"""

from __future__ import annotations

import time

import numpy as np


def main() -> None:
    t0 = time.monotonic()
    from vtvl_bringup import paths
    from vtvl_common.vehicle.config import VehicleConfig
    from vtvl_nav.config import NavConfig
    from vtvl_nav.ekf import QuaternionEKF
    from vtvl_nav.riekf import RIEKF
    from vtvl_nav.warmup import warm_up
    from vtvl_sim.plant import Plant

    for cfg in (VehicleConfig(), VehicleConfig(aero_enabled=False)):
        plant = Plant.from_config(cfg, paths.config_dir(), 0)
        for _ in range(3):
            plant.step(np.zeros(3), False)
    for core in (RIEKF, QuaternionEKF):
        warm_up(core, NavConfig())
    from vtvl_guidance.mission import Guidance
    from vtvl_guidance.model import GuidanceModel

    Guidance(GuidanceModel.from_config(VehicleConfig(), paths.config_dir())).warm_up()
    print(f"warm_cache: numba kernels compiled and cached in {time.monotonic() - t0:.1f} s")


if __name__ == "__main__":
    main()

"""The nav node's warm-up compiles every numba signature a real flight uses, so no kernel compiles inside
a lockstep tick (which would look like a dead node to the sim: a lockstep timeout)."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from vtvl_bringup import paths
from vtvl_bringup.campaign import nav as campaign
from vtvl_nav import ekf, inekf, measurements, navigator, riekf, se23, ukf
from vtvl_nav.navigator import Navigator
from vtvl_nav.registry import FILTERS, make_core
from vtvl_nav.warmup import warm_up
from vtvl_sim.plant import Plant


def _signatures() -> dict[str, int]:
    out = {}
    for mod in (riekf, ekf, inekf, se23, ukf, navigator, measurements):
        for name, obj in vars(mod).items():
            if isinstance(obj, numba.core.registry.CPUDispatcher):
                out[f"{mod.__name__}.{name}"] = len(obj.signatures)
    return out


@pytest.mark.parametrize("filter_name", list(FILTERS))
def test_warm_up_covers_a_real_flight_with_gnss(filter_name):
    def core(cfg):
        return make_core(filter_name, cfg)

    sc = campaign.scenario("default+gnss", {"integration.max_time_s": 4.0})
    vehicle = campaign.vehicle_for(sc)
    cfg = campaign.run_nav_config(sc, 3, vehicle)
    plant = Plant.from_config(vehicle, paths.config_dir(), 3)
    outputs = [plant.initial_output()]
    while not outputs[-1].done:
        outputs.append(plant.step(np.zeros(3), False))
    ticks = [t for ready, _t_ns, _out in campaign.plant_ticks(outputs, cfg, vehicle) for t in ready]
    warm_up(core, cfg)  # what the node does before it subscribes (the plant above compiled its own kernels)
    before = _signatures()
    nav = Navigator(cfg, core(cfg))
    modes = {nav.step(t).mode for t in ticks}
    assert {"aligning", "pad", "flight"} <= modes
    after = _signatures()
    new = {k: after[k] - before.get(k, 0) for k in after if after[k] != before.get(k, 0)}
    assert not new, f"compiled during the flight (warm-up misses these signatures): {new}"

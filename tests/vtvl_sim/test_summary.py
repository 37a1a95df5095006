"""The flight summary's landing-burn figures, from tick outputs with known actuator states."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from vtvl_common.vehicle.config import VehicleConfig
from vtvl_sim.plant import Actuators
from vtvl_sim.summary import FlightSummary


def _out(t: float, thrust_landing_n: float, gx: float, gy: float):
    truth = SimpleNamespace(t_s=t, p_n=np.array([0.0, 0.0, 5.0]), v_n=np.zeros(3), q_nb=np.array([1.0, 0, 0, 0]))
    act = Actuators(t, gx, gy, 0.0, 0.0, 0.0, thrust_landing_n, 0.0, 0.0)
    return SimpleNamespace(truth=truth, actuators=act, events=[])


def test_the_gimbal_loss_is_the_thrust_off_the_axis_over_the_landing_burn():
    """Thrust 10 N for 3 ticks at a 12° deflection about x (the limit), then 20 N for 1 tick at 8° about x and 8°
    about y (the thrust direction (tan 8°, -tan 8°, 1) normalised): the loss is 1 - (axial thrust) / thrust over
    the burn's ticks, computed here from the deflection's geometry, and 3 of 4 ticks are at the limit. Ticks
    without landing thrust (the ascent, the coast) do not count; no burn gives None."""
    cfg = VehicleConfig()
    lim = cfg.gimbal.limit_rad
    s = FlightSummary(cfg)
    s.update(_out(0.02, 0.0, 0.2, 0.2))  # not burning: ignored
    for k in range(3):
        s.update(_out(0.04 + 0.02 * k, 10.0, lim, 0.0))
    d8 = math.radians(8.0)
    s.update(_out(0.12, 20.0, d8, d8))
    axial_8 = 1.0 / np.linalg.norm([math.tan(d8), -math.tan(d8), 1.0])
    want = 1.0 - (30.0 * math.cos(lim) + 20.0 * axial_8) / 50.0
    res = s.finish(1.0)
    assert res["landing_gimbal_loss"] == pytest.approx(want, rel=1e-12)
    assert res["landing_gimbal_at_limit"] == pytest.approx(0.75)
    none = FlightSummary(cfg).finish(1.0)
    assert none["landing_gimbal_loss"] is None and none["landing_gimbal_at_limit"] is None

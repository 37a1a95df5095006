"""The control loop's warm-up (the node runs it before it publishes)."""

from __future__ import annotations

import numpy as np
import pytest
from _control_flights import _motors, _vehicle

from vtvl_control.config import ControlConfig
from vtvl_control.design import VehicleDesign
from vtvl_control.interface import NavInput
from vtvl_control.loop import DEFAULT_SETPOINT
from vtvl_control.registry import make_loop


@pytest.mark.parametrize("name", ["lqr_d_td", "mpc_d_td", "pid_d_td"])
def test_warm_up_leaves_no_trace(name):
    """After the warm-up (the law on the pad and under thrust) the loop is as new: it gives the same commands as a
    loop that never warmed up, and its counters and timings are empty."""
    v = _vehicle()
    design = VehicleDesign(v, *_motors(v))
    a = make_loop(name, design, ControlConfig(controller=name))
    b = make_loop(name, design, ControlConfig(controller=name))
    a.warm_up()
    assert not a.counters and not a.compute_s
    q = np.array([0.999, 0.02, -0.03, 0.0])
    q /= np.linalg.norm(q)
    for t in (2.0, 2.02, 2.04, 2.5):
        nav = NavInput(t, np.array([0.0, 0.0, 1.0]), np.zeros(3), q, np.array([0.1, -0.05, 0.0]))
        ua, ub = a.step(nav, DEFAULT_SETPOINT), b.step(nav, DEFAULT_SETPOINT)
        np.testing.assert_array_equal(ua.moment_b_nm, ub.moment_b_nm)

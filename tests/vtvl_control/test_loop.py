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


def test_a_lost_setpoint_is_an_upright_hold_that_remembers_the_landing_ignition():
    """Guidance gone in the landing burn (no setpoint, or a NaN one): the loop holds upright with the thrust it knows
    of — the same command as an upright setpoint with the last ignition time — not the coast's zero (no authority)."""
    from vtvl_control.interface import Setpoint

    v = _vehicle()
    design = VehicleDesign(v, *_motors(v))
    q = np.array([0.995, 0.06, -0.08, 0.0])
    q /= np.linalg.norm(q)
    t_ig = 7.0

    def nav(t):
        return NavInput(t, np.array([0.0, 0.0, 8.0]), np.array([0.0, 0.0, -6.0]), q, np.array([0.1, -0.05, 0.0]))

    tilted = Setpoint("attitude", q.copy(), landing_ignition_s=t_ig)
    out = {}
    for name, lost in [("none", None), ("nan", Setpoint("attitude", np.full(4, np.nan))), ("upright", None)]:
        loop = make_loop("lqr_d_td", design, ControlConfig(controller="lqr_d_td"))
        loop.step(nav(7.48), tilted)
        sp = Setpoint(landing_ignition_s=t_ig) if name == "upright" else lost
        out[name] = loop.step(nav(7.5), sp)
    never = make_loop("lqr_d_td", design, ControlConfig(controller="lqr_d_td")).step(nav(7.5), None)
    assert out["none"].status == "no_setpoint" and out["nan"].status == "bad_setpoint"
    np.testing.assert_array_equal(out["none"].moment_b_nm, out["upright"].moment_b_nm)
    np.testing.assert_array_equal(out["nan"].moment_b_nm, out["upright"].moment_b_nm)
    assert np.linalg.norm(out["none"].moment_b_nm[:2]) > 1e-3  # it rights the vehicle under thrust
    assert np.all(never.moment_b_nm[:2] == 0.0)  # a loop never told of an ignition knows no thrust

"""Loop margins (vtvl_control.margins) against analytic loops, and on the implemented coupled loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtvl_control.margins import gain_limit_db, margins, phase_margin


def test_pd_on_a_double_integrator_analytic_phase_margin():
    """L(s) = (kp + kd s)/s²: |L| = 1 at ω⁴ = kp² + kd² ω², PM = atan(kd ω / kp)."""
    kp, kd = 1.0, 1.0
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K = np.array([[kp, kd]])
    w = math.sqrt((kd**2 + math.sqrt(kd**4 + 4 * kp**2)) / 2)
    pm, wc = phase_margin(A, B, K, 0.0)
    assert wc == pytest.approx(w, rel=1e-6)
    assert pm == pytest.approx(math.degrees(math.atan(kd * w / kp)), rel=1e-6)


def test_gain_limits_of_a_discrete_unstable_loop():
    """x⁺ = a x + u, u = −k x: stable for a − 1 < k < a + 1, so the gain interval is known exactly."""
    a, k = 1.5, 1.2
    A, B, K = np.array([[a]]), np.array([[1.0]]), np.array([[k]])
    up = gain_limit_db(A, B, K, 0.1, True)
    down = gain_limit_db(A, B, K, 0.1, False)
    assert 10 ** (up / 20) * k == pytest.approx(a + 1, rel=1e-6)
    assert 10 ** (-down / 20) * k == pytest.approx(a - 1, rel=1e-6)
    assert margins(A, B, np.array([[0.2]]), 0.1)["stable"] == 0.0  # 0.2 < a - 1: unstable


def test_coupled_loop_margins_equal_the_single_axis_ones():
    """The pitch loop of the full 3-axis exact-delay model with the other axes closed is the single-axis
    loop (decoupled at the operating point): the same PID margins either way."""
    from _control_flights import _motors, _vehicle

    from vtvl_control.analysis import input_margins
    from vtvl_control.config import ControlConfig
    from vtvl_control.design import VehicleDesign
    from vtvl_control.registry import make_law

    v = _vehicle()
    d = VehicleDesign(v, *_motors(v))
    law = make_law("pid_d_td", d, ControlConfig())
    full = input_margins(law, d)
    g = law.gains
    assert full["pm_deg"] == pytest.approx(g.margins[2], abs=0.05)
    assert full["wc_rad_s"] == pytest.approx(g.margins[3], rel=1e-3)
    assert full["gm_up_db"] == pytest.approx(g.margins[0], abs=0.01)
    assert input_margins(make_law("mpc_d_td", d, ControlConfig()), d) is None  # dynamic: not reported

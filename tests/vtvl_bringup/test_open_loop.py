"""Open-loop command profile."""

from __future__ import annotations

import math

import numpy as np

from vtvl_bringup.launch.open_loop import OpenLoopCommander, OpenLoopConfig


def test_constant_sine_start_and_fire():
    c = OpenLoopCommander(
        OpenLoopConfig(moment_amplitude_nm=(0.1, 0.0, -0.2), moment_start_s=1.0, fire_landing_at_s=5.0)
    )
    u, fire = c.step(0.5)
    assert np.all(u == 0.0) and not fire
    u, fire = c.step(5.0)
    assert u.tolist() == [0.1, 0.0, -0.2] and fire
    s = OpenLoopCommander(OpenLoopConfig(moment_amplitude_nm=(1.0, 0.0, 0.0), moment_frequency_hz=2.0))
    assert s.step(0.125)[0][0] == math.sin(2 * math.pi * 2.0 * 0.125)
    assert not s.step(100.0)[1]  # fire_landing_at_s < 0: never

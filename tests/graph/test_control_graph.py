"""A controlled flight through the graph (sim, RIEKF, LQR controller, recorder) over DDS, against the
in-process runner calling the same cores in the same order: byte-identical truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process
from vtvl_bringup.launch import sil
from vtvl_bringup.record import bag as bagmod
from vtvl_common.quaternion import tilt_angle

pytestmark = pytest.mark.graph
#: a windy, turbulent short flight: the controller must work for the trajectory to stay upright
WINDY = {"integration.max_time_s": 4.5, "wind.speed_m_s": 2.0, "wind.turbulence_intensity_m_s": 0.2}


def test_controlled_flight_with_riekf_equals_in_process_and_stays_upright(tmp_path):
    opts = sil.SilOptions(
        run_dir=tmp_path / "lqr", progress=False, seed=3, overrides=WINDY, controller="lqr_d_td", nav="riekf"
    )
    rc, s = sil.run(opts)
    assert rc == 0, sil.format_summary(s)
    assert not s["faults"], s["faults"]
    counts = bagmod.message_counts(s["bag"])
    ticks = s["published"]["/clock"]
    # the recorder took the controller's topics without being told about them
    assert counts["/control/cmd"] == ticks and counts["/control/status"] == ticks
    assert counts["/wheel/encoder"] == ticks
    odo = bagmod.odometry_arrays(s["bag"])
    prep = sil.prepare(sil.SilOptions(seed=3, overrides=WINDY, controller="lqr_d_td", nav="riekf"))
    cl = ClosedLoop(prep.vehicle, "riekf", "lqr_d_td", nav_cfg=_nav_cfg(prep))
    res = run_in_process(prep.vehicle, 3, cl)
    np.testing.assert_array_equal(odo["p_n"], res.p_n)
    np.testing.assert_array_equal(odo["q_nb"], res.q_nb)
    np.testing.assert_array_equal(odo["omega_b"], res.omega_b)
    # and it is a controlled flight: upright through the burn in 2 m/s of wind (uncontrolled it tumbles)
    t = np.asarray(odo["t_s"])
    burn = (t > 2.5) & (t < 4.5)
    tilt = np.array([math.degrees(tilt_angle(q)) for q in odo["q_nb"][burn]])
    assert tilt.max() < 5.0


def _nav_cfg(prep):
    from vtvl_common.params import from_flat
    from vtvl_nav.config import NavConfig

    return from_flat(NavConfig, prep.params["vtvl_nav"], source="params")


SHORT = {"integration.max_time_s": 3.0, "wind.speed_m_s": 1.0, "wind.turbulence_intensity_m_s": 0.2}


@pytest.mark.parametrize("controller", ["pid_d_td", "mpc_d_td", "nmpc", "vtvl_control.examples:PdLaw"])
def test_every_family_node_flies_in_lockstep(tmp_path, controller):
    """Each family's executable (and a plug-in law) answers every tick: no lockstep fault, one command and
    one status per tick, and the graph's truth equals the in-process runner's."""
    opts = sil.SilOptions(
        run_dir=tmp_path / "c", progress=False, seed=1, overrides=SHORT, controller=controller, nav="truth"
    )
    rc, s = sil.run(opts)
    assert rc == 0, sil.format_summary(s)
    assert not s["faults"], s["faults"]
    counts = bagmod.message_counts(s["bag"])
    assert counts["/control/cmd"] == s["published"]["/clock"] == counts["/control/status"]
    prep = sil.prepare(sil.SilOptions(seed=1, overrides=SHORT, controller=controller, nav="truth"))
    res = run_in_process(prep.vehicle, 1, ClosedLoop(prep.vehicle, "truth", controller))
    odo = bagmod.odometry_arrays(s["bag"])
    np.testing.assert_array_equal(odo["q_nb"], res.q_nb)


def test_bad_controller_choices_are_refused_before_anything_starts(tmp_path):
    for kw, match in (
        ({"controller": "lqr_typo", "nav": "truth"}, "unknown controller"),
        ({"controller": "lqr_d_td"}, "--nav"),
        ({"controller": "no.such.module:Law", "nav": "truth"}, "cannot load controller"),
    ):
        rc, s = sil.run(sil.SilOptions(run_dir=tmp_path / "bad", progress=False, **kw))
        assert rc == sil.EXIT_CONFIG and match in s["error"], s

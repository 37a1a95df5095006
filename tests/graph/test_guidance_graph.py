"""The whole mission through the graph (sim, nav, guidance, control, recorder): lockstep with the guidance node,
its fire instant inside a tick, its phases recorded, and the same truth as the in-process runner."""

from __future__ import annotations

import numpy as np
import pytest

from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process
from vtvl_bringup.launch import sil
from vtvl_bringup.record import bag as bagmod

pytestmark = pytest.mark.graph

HEAVY = {"airframe.dry_mass_kg": 0.92}


def test_guided_mission_in_the_graph_equals_in_process(tmp_path):
    opts = sil.SilOptions(
        run_dir=tmp_path / "mission",
        progress=False,
        seed=0,
        overrides=HEAVY,
        controller="lqr_d_td",
        nav="truth",
        guidance="trajectory",
    )
    rc, s = sil.run(opts)
    assert rc == 0, sil.format_summary(s)
    assert not s["faults"], s["faults"]
    names = [e["name"] for e in s["events"]]
    assert names.count("landing_fire_command") == 1 and names[-1] == "flight_end"
    fire = next(e for e in s["events"] if e["name"] == "landing_fire_command")
    counts = bagmod.message_counts(s["bag"])
    ticks = s["published"]["/clock"]
    assert counts["/guidance/setpoint"] == ticks and counts["/guidance/status"] == ticks
    assert counts["/guidance/motor"] == ticks
    # the same cores in process give the same flight, to the bit, and the same fire instant
    prep = sil.prepare(
        sil.SilOptions(seed=0, overrides=HEAVY, controller="lqr_d_td", nav="truth", guidance="trajectory")
    )
    cl = ClosedLoop(prep.vehicle, "truth", "lqr_d_td", guidance="trajectory")
    res = run_in_process(prep.vehicle, 0, cl)
    odo = bagmod.odometry_arrays(s["bag"])
    np.testing.assert_array_equal(odo["p_n"], res.p_n)
    np.testing.assert_array_equal(odo["q_nb"], res.q_nb)
    assert fire["t_s"] == pytest.approx(cl.guidance.t_fire, abs=1e-9)
    assert s["landing"] == res.summary["landing"]

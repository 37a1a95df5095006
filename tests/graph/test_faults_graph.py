"""Injected faults through the graph (issue 9): a malformed spec is refused before anything starts (exit 2, named),
and a sensor fault in the graph records exactly the samples the in-process runner makes for the same seed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from vtvl_bringup.campaign.runner import run_in_process
from vtvl_bringup.launch import sil
from vtvl_bringup.record import bag as bagmod

ROOT = Path(__file__).resolve().parents[2]


def test_a_malformed_fault_is_refused_before_anything_starts(tmp_path):
    for args, words in [
        (["--fault", "baro:melt@1"], "baro has no fault 'melt'"),
        (["--fault", "gimbal:rate@1"], "not injected yet"),
    ]:
        p = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "run_sil.py"), *args, "--run-dir", str(tmp_path / "x")],
            capture_output=True,
            text=True,
            timeout=120,
            env={"VTVL_IN_VENV": "1", "PATH": "/usr/bin:/bin"},
        )
        assert p.returncode == 2, p.stderr
        assert words in p.stderr and args[1] in p.stderr
        assert not (tmp_path / "x").exists()  # nothing started, nothing written
    cfg = tmp_path / "run.yaml"
    cfg.write_text("faults:\n  - baro:stuck@apogee+0.5\n  - range:off@moonrise\n")
    rc, s = sil.run(sil.SilOptions(config_files=[cfg], run_dir=tmp_path / "y", progress=False))
    assert rc == sil.EXIT_CONFIG and str(cfg) in s["error"] and "unknown event 'moonrise'" in s["error"]


def test_a_sensor_fault_in_the_graph_equals_the_in_process_one(tmp_path):
    faults = ["baro:stuck@0.5+0.5", "gyro.z:bias=0.05@0.8"]
    over = {"integration.max_time_s": 2.0}
    rc, s = sil.run(sil.SilOptions(seed=4, overrides=over, faults=faults, run_dir=tmp_path / "g", progress=False))
    assert rc == 0, sil.format_summary(s)
    starts = [f["values"]["fault"] for f in s["injected_faults"] if f["name"] == "fault_start"]
    assert starts == faults
    bag = s["bag"]
    prep = sil.prepare(sil.SilOptions(seed=4, overrides=over))
    res = run_in_process(prep.vehicle, 4, None, keep_outputs=True, faults=faults)
    baro = bagmod.fluid_pressure_arrays(bag)
    ref = [x for o in res.outputs for x in o.baro]
    np.testing.assert_array_equal(baro["pressure_pa"], [x.pressure_pa for x in ref])
    stuck = baro["pressure_pa"][(baro["t_s"] >= 0.5) & (baro["t_s"] < 1.0)]
    assert stuck.size > 10 and np.all(stuck == stuck[0])
    imu = bagmod.imu_arrays(bag)
    np.testing.assert_array_equal(imu["gyro_rad_s"], [x.gyro_rad_s for o in res.outputs for x in o.imu])
    names = [e.name for e in bagmod.events(bag)]
    assert names.count("fault_start") == 2 and names.count("fault_end") == 1


def test_a_matrix_case_through_the_graph_keeps_every_published_message(tmp_path):
    from vtvl_bringup.campaign import faults as M

    r = M.run_graph_case(M.FaultCase("baro:stuck@apogee+0.5", "baro", "stuck", "descent", 0), tmp_path / "g")
    assert r["completed"] and r["exit_status"] == 0 and r["nan_commands"] == 0
    assert r["bag_incomplete"] is False and r["bag_missing"] == {}
    assert r["verdict"] == "landed"  # the navigation drops the frozen barometer (docs/faults.md)

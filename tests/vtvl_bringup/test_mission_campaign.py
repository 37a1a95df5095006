"""The landing campaign: dispersions from the run's own stream, the summary's keys, failures reproducible through
run_sil's --plant-set (the plant dispersed, guidance and control on the nominal vehicle)."""

from __future__ import annotations

import json
import math
import shlex

import numpy as np
import pytest

from vtvl_bringup.campaign import mission as M
from vtvl_bringup.launch import sil
from vtvl_common.vehicle.config import VehicleConfig

SUMMARY_KEYS = {
    "runs",
    "landed",
    "success_rate",
    "contact_speed_p50_m_s",
    "contact_speed_p95_m_s",
    "contact_tilt_p95_deg",
    "miss_p50_m",
    "miss_p95_m",
    "touchdown_before_burnout",
}


def test_dispersions_are_the_runs_own_and_within_their_bounds():
    spec = M.MissionSpec(7)
    flat = M._nominal(spec)
    a, b = M.dispersed_overrides(spec, flat), M.dispersed_overrides(M.MissionSpec(7), flat)
    assert a == b
    assert a != M.dispersed_overrides(M.MissionSpec(8), flat)
    d = spec.dispersions
    for seed in range(200):
        o = M.dispersed_overrides(M.MissionSpec(seed), flat)
        assert 0.0 <= o["wind.speed_m_s"] <= d.wind_max_m_s
        assert abs(o["landing_motor.thrust_scale"] - 1.0) <= 3 * d.impulse_sigma + 1e-12
        assert abs(o["landing_motor.ignition_delay_s"] - flat["landing_motor.ignition_delay_s"]) <= d.ignition_delay_s


def test_repro_command_gives_the_plant_its_dispersions_and_keeps_the_nominal_gnc():
    spec = M.MissionSpec(
        3, vehicle_overrides={"airframe.dry_mass_kg": 0.92}, control_overrides={"lqr.gimbal_scale": 0.5}
    )
    disp = M.dispersed_overrides(spec, M._nominal(spec))
    cmd = shlex.split(M.repro_command(spec, disp))
    assert cmd[0] == "./scripts/run_sil.py"
    plant = dict(cmd[i + 1].split("=", 1) for i, c in enumerate(cmd) if c == "--plant-set")
    nominal = dict(cmd[i + 1].split("=", 1) for i, c in enumerate(cmd) if c == "--set")
    control = dict(cmd[i + 1].split("=", 1) for i, c in enumerate(cmd) if c == "--control-set")
    opts = sil.SilOptions(
        seed=3,
        controller="lqr_d_td",
        nav="riekf",
        guidance="trajectory",
        overrides={k: json.loads(v) for k, v in nominal.items()},
        plant_overrides={k: json.loads(v) for k, v in plant.items()},
        control_overrides={k: json.loads(v) for k, v in control.items()},
    )
    prep = sil.prepare(opts)
    assert prep.params["vtvl_control"]["lqr.gimbal_scale"] == 0.5  # the campaign's control law settings
    assert prep.params["vtvl_sim"]["landing_motor.thrust_scale"] == disp["landing_motor.thrust_scale"]  # exact
    assert prep.params["vtvl_guidance"]["vehicle.landing_motor.thrust_scale"] == 1.0
    assert prep.params["vtvl_control"]["vehicle.airframe.dry_mass_kg"] == 0.92
    assert prep.params["vtvl_sim"]["airframe.dry_mass_kg"] == disp["airframe.dry_mass_kg"]


def _drawn(**over):
    from vtvl_bringup import paths
    from vtvl_common.params import from_flat
    from vtvl_common.vehicle.config import VehicleConfig

    flat = M._nominal(M.MissionSpec(0))
    flat.update(over)
    return from_flat(VehicleConfig, flat, source="test"), paths.config_dir()


def test_the_1d_surplus_follows_both_motors():
    """A stronger landing motor leaves more to shed, by about its extra Δv (rocket equation); a stronger ascent
    motor raises the apogee, so the fall is faster and leaves less."""
    import math

    from vtvl_common.vehicle.motor import load_eng

    nom = M.surplus_1d(*_drawn())
    strong_ascent = M.surplus_1d(*_drawn(**{"ascent_motor.thrust_scale": 1.01}))
    weak_ascent = M.surplus_1d(*_drawn(**{"ascent_motor.thrust_scale": 0.98}))
    assert strong_ascent < nom < weak_ascent
    # the rocket-equation check on a vehicle with a surplus either way (below zero the figure is a shortfall of
    # arrival speed, another measure)
    light = {"airframe.dry_mass_kg": 0.85}
    nom = M.surplus_1d(*_drawn(**light))
    strong_landing = M.surplus_1d(*_drawn(**light, **{"landing_motor.thrust_scale": 1.02}))
    assert 0.0 < nom < strong_landing
    v, cdir = _drawn(**light)
    lan = load_eng(cdir / v.landing_motor.eng_file)
    asc = load_eng(cdir / v.ascent_motor.eng_file)
    m0 = v.airframe.dry_mass_kg + asc.casing_mass_kg + lan.loaded_mass_kg
    dv = lan.total_impulse_ns / lan.propellant_mass_kg * math.log(m0 / (m0 - lan.propellant_mass_kg))
    assert 0.7 * 0.02 * dv < strong_landing - nom < 1.2 * 0.02 * dv


def test_runs_are_binned_by_their_surplus():
    runs = [
        {"verdict": "landed", "surplus_1d_m_s": -0.2},
        {"verdict": "relifted", "surplus_1d_m_s": 1.7},
        {"verdict": "crashed", "surplus_1d_m_s": -3.0},
        {"verdict": "landed", "surplus_1d_m_s": 9.0},
        {"verdict": "hard", "surplus_1d_m_s": None},
    ]
    rows = M.by_surplus(runs, edges=(-1.0, 0.0, 1.0))
    assert [r["runs"] for r in rows] == [1, 1, 0, 2]
    assert [r["landed"] for r in rows] == [0, 1, 0, 1]
    assert rows[3]["verdicts"]["relifted"] == 1 and rows[0]["verdicts"]["crashed"] == 1


@pytest.mark.slow
def test_two_runs_summary_and_outputs(tmp_path):
    res = M.run_mission_campaign(
        2, nav="truth", vehicle_overrides={"airframe.dry_mass_kg": 0.92}, workers=1, progress=False
    )
    assert [r["seed"] for r in res["runs"]] == [0, 1]
    files = M.write_outputs(res, tmp_path, plots=True)
    s = json.loads(files["summary"].read_text())
    assert SUMMARY_KEYS <= set(s)
    assert s["runs"] == 2 and 0 <= s["landed"] <= 2
    assert sum(s["verdicts"].values()) == 2
    assert files["distributions"].is_file()
    assert sum(b["runs"] for b in s["by_surplus"]) == 2
    touched = [r for r in res["runs"] if r["contact_after_burnout_s"] is not None]
    assert sum(b["runs"] for b in s["by_contact_instant"]["bins"]) == len(touched)
    fails = files["failures"].read_text()
    for r in res["runs"]:
        assert r["fired"] and r["phases"][:3] == ["PAD", "ASCENT", "COAST"]
        # the gimbal works during the burn, and can turn at most 1 - cos(limit) of the thrust off the axis
        lim = VehicleConfig().gimbal.limit_rad
        assert 0.0 < r["gimbal_loss_pct"] <= 100.0 * (1.0 - math.cos(lim)) + 1e-9
        assert 0.0 <= r["gimbal_at_limit_pct"] <= 100.0
        if r["verdict"] != "landed":
            assert r["command"] in fails


def test_the_default_run_flies_the_mission():
    """run_sil.py with no options: the best controller on the RIEKF with trajectory guidance; a run without a
    feedback law has no use for navigation or guidance; what is given explicitly is kept."""
    assert sil.DEFAULT_CONTROLLER in sil.CONTROLLERS
    assert sil.resolve_defaults(sil.DEFAULT_CONTROLLER, None, None) == ("riekf", "trajectory")
    assert sil.resolve_defaults("none", None, None) == ("none", "none")
    assert sil.resolve_defaults("open_loop", None, None) == ("none", "none")
    assert sil.resolve_defaults("pid_d_td", "truth", None) == ("truth", "trajectory")
    assert sil.resolve_defaults("lqr_d_td", None, "ignition") == ("riekf", "ignition")
    assert sil.resolve_defaults("lqr_d_td", "ekf", "none") == ("ekf", "none")
    # the options resolve to a graph the launcher accepts
    prep = sil.prepare(sil.SilOptions(controller=sil.DEFAULT_CONTROLLER, nav="riekf", guidance="trajectory"))
    assert prep.params["vtvl_guidance"]["scheme"] == "trajectory"


@pytest.mark.parametrize(
    ("kw", "key"),
    [
        ({"control_overrides": {"lqr.nonsense": 1.0}}, "lqr.nonsense"),
        ({"guidance_overrides": {"trajectory.no_such_key": 1.0}}, "trajectory.no_such_key"),
        ({"vehicle_overrides": {"airframe.dry_mass_kg": -1.0}}, "airframe.dry_mass_kg"),
    ],
)
def test_a_bad_setting_fails_before_any_flight_and_names_its_key(kw, key):
    """A bad --set / --guidance-set / --control-set key is refused up front with its name (not as a broken worker
    pool), and the error survives the trip from a worker process (pickled with its fields)."""
    import pickle

    from vtvl_common.params import ConfigError

    with pytest.raises(ConfigError) as exc:
        M.run_mission_campaign(1, workers=1, progress=False, **kw)
    assert key in str(exc.value)
    back = pickle.loads(pickle.dumps(exc.value))
    assert (back.source, back.key, back.reason, str(back)) == (
        exc.value.source,
        exc.value.key,
        exc.value.reason,
        str(exc.value),
    )


def _run(seed: int, verdict: str, motor: float) -> dict:
    return {"seed": seed, "verdict": verdict, "dispersions": {"landing_motor.thrust_scale": motor}}


def test_runs_are_binned_by_their_landing_motor_and_the_window_is_the_motors_that_landed():
    sigma = 0.02
    runs = [
        _run(0, "crashed", 0.94),  # -3σ: weaker than any that landed
        _run(1, "landed", 0.975),  # -1.25σ: the window's weak edge
        _run(2, "relifted", 0.995),  # inside the window: a precision failure
        _run(3, "landed", 1.002),
        _run(4, "landed", 1.03),  # +1.5σ (in [1.5, 2)): the strong edge
        _run(5, "hard", 1.05),  # +2.5σ: stronger than any that landed
        {"seed": 6, "verdict": "landed", "dispersions": {}},  # no motor drawn: not counted
    ]
    bm = M.by_landing_motor(runs, sigma)
    assert sum(b["runs"] for b in bm["bins"]) == 6
    at = {(b["lo_sigma"], b["hi_sigma"]): b for b in bm["bins"]}
    assert at[(-math.inf, -2.0)]["verdicts"]["crashed"] == 1
    assert at[(-1.5, -1.0)]["landed"] == 1
    assert at[(-0.5, 0.5)]["runs"] == 2 and at[(-0.5, 0.5)]["landed"] == 1
    assert at[(2.0, math.inf)]["verdicts"]["hard"] == 1
    w = bm["window"]
    assert w["weakest_landed"] == pytest.approx(-0.025) and w["strongest_landed"] == pytest.approx(0.03)
    assert (w["runs_inside"], w["failed_inside"]) == (4, [2])
    assert (w["failed_weaker"], w["failed_stronger"]) == ([0], [5])
    assert M.by_landing_motor([_run(0, "crashed", 1.0)], sigma)["window"] is None  # nothing landed: no window


def _contact(seed: int, verdict: str, t_s, h_m_s: float = 0.2) -> dict:
    return {"seed": seed, "verdict": verdict, "contact_after_burnout_s": t_s, "contact_horizontal_speed_m_s": h_m_s}


def test_runs_are_binned_by_their_contact_instant_and_the_window_is_the_contacts_that_landed():
    runs = [
        _contact(0, "crashed", -0.6),  # a weak motor: down before burnout, far earlier than any landing
        _contact(1, "landed", -0.15, 0.1),  # the window's early edge
        _contact(2, "relifted", -0.12, 1.2),  # inside it: lost to its horizontal speed and the thrust left
        _contact(3, "landed", 0.04, 0.3),
        _contact(4, "landed", 0.09, 0.5),  # the late edge
        _contact(5, "hard", 0.25),  # stopped high: fell after burnout
        _contact(6, "timeout", None),  # no contact: not counted
    ]
    bc = M.by_contact_instant(runs, edges=(-0.2, -0.1, 0.0, 0.1, 0.2))
    assert sum(b["runs"] for b in bc["bins"]) == 6
    at = {(b["lo_s"], b["hi_s"]): b for b in bc["bins"]}
    assert at[(-math.inf, -0.2)]["verdicts"]["crashed"] == 1
    assert at[(-0.2, -0.1)]["runs"] == 2 and at[(-0.2, -0.1)]["landed"] == 1
    assert at[(-0.2, -0.1)]["verdicts"]["relifted"] == 1
    assert at[(0.0, 0.1)]["landed"] == 2 and at[(0.2, math.inf)]["verdicts"]["hard"] == 1
    w = bc["window"]
    assert (w["earliest_landed_s"], w["latest_landed_s"]) == (-0.15, 0.09)
    assert (w["runs_inside"], w["failed_inside"]) == (4, [2])
    assert bc["median_s"] == pytest.approx(np.median([-0.6, -0.15, -0.12, 0.04, 0.09, 0.25]))
    assert bc["horizontal_speed_p50_m_s"] == pytest.approx(np.percentile([0.2, 0.1, 1.2, 0.3, 0.5, 0.2], 50))
    assert M.by_contact_instant([_contact(0, "hard", 0.3)])["window"] is None  # nothing landed: no window


def test_a_paired_comparison_counts_the_seeds_gained_and_lost():
    ref = [_run(0, "landed", 1.0), _run(1, "hard", 1.0), _run(2, "landed", 1.0), _run(3, "crashed", 1.0)]
    new = [_run(0, "landed", 1.0), _run(1, "landed", 1.0), _run(2, "relifted", 1.0), _run(3, "hard", 1.0)]
    new.append(_run(9, "landed", 1.0))  # a seed the reference did not fly: not compared
    cmp = M.compare_runs(ref, new)
    assert cmp["seeds"] == 4 and (cmp["landed_reference"], cmp["landed"]) == (2, 2)
    assert cmp["gained"] == [{"seed": 1, "was": "hard"}] and cmp["lost"] == [{"seed": 2, "now": "relifted"}]
    assert cmp["transitions"] == {"crashed -> hard": 1, "hard -> landed": 1, "landed -> relifted": 1}
    md = M.comparison_markdown(cmp, "ref")
    assert "**2** landed against 2 (1 gained, 1 lost)" in md and "1 (hard)" in md and "2 (relifted)" in md
    with pytest.raises(ValueError, match="share no seed"):
        M.compare_runs(ref, [_run(7, "landed", 1.0)])


def test_a_reference_that_is_not_a_campaign_is_refused_by_name(tmp_path):
    """--compare reads DIR/runs.json before any flight: a missing or foreign file is an error naming it, exit 2."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    with pytest.raises(ValueError, match="no such file"):
        M.load_runs(tmp_path)
    (tmp_path / "runs.json").write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        M.load_runs(tmp_path)
    (tmp_path / "runs.json").write_text(json.dumps({"runs": [{"seed": 0}]}))
    with pytest.raises(ValueError, match="not a campaign's runs"):
        M.load_runs(tmp_path)
    (tmp_path / "runs.json").write_text(json.dumps({"runs": [_run(0, "landed", 1.0)]}))
    assert M.load_runs(tmp_path)[0]["seed"] == 0

    # the script as a user runs it (in a process of its own: importing it would re-exec the interpreter into .venv)
    script = Path(__file__).resolve().parents[2] / "scripts" / "mission_campaign.py"
    missing = tmp_path / "nowhere"
    env = dict(os.environ, VTVL_IN_VENV="1")
    cmd = [sys.executable, str(script), "--runs", "1", "--compare", str(missing), "--out", str(tmp_path / "out")]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert "--compare" in proc.stderr and "runs.json" in proc.stderr and not (tmp_path / "out").exists()

"""The navigation under injected sensor faults (issue 9): a frozen sensor is recognised and dropped, a height sensor
that disagrees with a healthy one is rejected instead of forced, a frozen IMU degrades the ticks; the estimate stays
finite and, where another sensor holds it, accurate."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from vtvl_bringup.campaign import nav as campaign
from vtvl_nav.evaluation import compute_errors


def _fly(faults, name="default", seed=2, filters=("riekf",)):
    sc = replace(campaign.scenario(name), faults=tuple(faults))
    return campaign.fly(sc, seed, list(filters))


def _descent_height_error(r, f, z_max=10.0):
    """RMS of the height error over the descent below ``z_max`` (where the rangefinder reads)."""
    e = compute_errors(r["est"][f], r["truth"])
    z = r["truth"]["p_n"][:, 2]
    vz = r["truth"]["v_n"][:, 2]
    k = (z < z_max) & (vz < -0.5)
    return float(np.sqrt(np.mean(e.dp_n[k, 2] ** 2))), int(k.sum())


@pytest.mark.slow
def test_a_barometer_stuck_after_apogee_is_dropped_and_the_rangefinder_holds_the_height():
    r = _fly(["baro:stuck@apogee+0.5"])
    c = r["est"]["riekf"]["counters"]
    assert c["baro_frozen"] > 50  # every reading after the ninth repeat
    assert c["baro_forced"] == 0 and c["range_forced"] == 0  # nothing forced the estimate off
    rms, n = _descent_height_error(r, "riekf")
    assert n > 20 and rms < 0.05
    assert np.isfinite(r["est"]["riekf"]["p_n"]).all()


@pytest.mark.slow
def test_a_rangefinder_off_by_2_m_is_rejected_while_the_barometer_is_healthy():
    r = _fly(["range:bias=2.0@apogee"])
    c = r["est"]["riekf"]["counters"]
    assert c["range_rejected"] > 0 and c["range_forced"] == 0
    rms, n = _descent_height_error(r, "riekf")
    assert n > 20 and rms < 0.3  # the barometer's accuracy, not 2 m


@pytest.mark.slow
def test_a_frozen_imu_degrades_the_ticks_and_nothing_goes_nan():
    r = _fly(["gyro:stuck@apogee+0.2+0.3", "accel:stuck@apogee+0.2+0.3"])
    est = r["est"]["riekf"]
    c = est["counters"]
    assert c["imu_frozen"] > 0 and c["degraded_ticks"] >= 5
    assert "degraded" in set(est["mode"])
    assert np.isfinite(est["p_n"]).all() and np.isfinite(est["q_nb"]).all() and np.isfinite(est["P"]).all()


def test_nominal_sensors_never_read_frozen():
    """White noise makes identical consecutive readings practically impossible: a clean flight never trips it."""
    r = _fly([], seed=3)
    c = r["est"]["riekf"]["counters"]
    assert all(c[k] == 0 for k in ("imu_frozen", "baro_frozen", "range_frozen", "baro_rejected", "range_rejected"))


@pytest.mark.slow
def test_barometer_garbage_is_never_forced_in():
    """Outliers do not agree among themselves: the recovery rule (a drifted filter sees a steady offset) declines to
    force them, with or without the rangefinder's reading."""
    r = _fly(["baro:garbage@apogee+0.5"])
    c = r["est"]["riekf"]["counters"]
    assert c["baro_forced"] == 0 and c["baro_rejected"] > 0 and c["baro_gated"] > 25
    rms, n = _descent_height_error(r, "riekf")
    assert n > 20 and rms < 0.05


@pytest.mark.slow
def test_a_barometer_bias_forced_in_before_the_rangefinder_reads_is_corrected_by_it():
    """A 50 Pa (~4 m) bias after liftoff is a steady offset: with no other height sensor the recovery rule forces it
    in. The barometer is then on probation (PROBATION_S): when the rangefinder reads, its disagreement forces the
    height back, and the barometer is rejected from then on. Without the probation the rangefinder was rejected and
    the touchdown height was 0.95 m off."""
    r = _fly(["baro:bias@liftoff+0.5"])
    c = r["est"]["riekf"]["counters"]
    assert c["baro_forced"] > 0 and c["range_forced"] >= 1 and c["range_rejected"] == 0 and c["baro_rejected"] > 0
    e = compute_errors(r["est"]["riekf"], r["truth"])
    assert abs(e.dp_n[-2, 2]) < 0.5  # the last tick before the touchdown tick

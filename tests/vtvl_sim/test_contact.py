"""Ground contact: the legs as spring-dampers with friction, against analytic and independent references.

Each case starts the vehicle in the air or standing on its feet with no motor burning (vacuum, so only gravity,
the legs and, where a case needs it, the landing motor act), flies it with the real plant until its flight ends,
and checks the physics of the contact and the verdict (vtvl_common.verdict).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vtvl_common import verdict as vd
from vtvl_common.quaternion import from_axis_angle
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_sim import dynamics as dyn
from vtvl_sim.plant import G0, Plant

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"


def _plant(landing: bool = False, max_time_s: float = 8.0, **legs) -> Plant:
    cfg = VehicleConfig(aero_enabled=False)
    cfg = replace(
        cfg,
        legs=replace(cfg.legs, **legs),
        landing_motor=replace(cfg.landing_motor, enabled=landing),
        integration=replace(cfg.integration, pad_hold_s=0.0, max_time_s=max_time_s),
    )
    plant = Plant.from_config(cfg, CONFIG_DIR, seed=0)
    # the ascent motor burnt out long ago: only its empty casing is carried
    plant._P[dyn.P_T_IGN_A] = -1e3
    plant._pending = []
    plant._diag = plant._evaluate(0.0, plant.state, np.zeros(dyn.NU))  # mass properties without the propellant
    return plant


def _fly(plant: Plant, fire_at_s: float | None = None):
    outs = []
    while not plant.done:
        fire = fire_at_s is not None and plant.time_s >= fire_at_s - 1e-9
        outs.append(plant.step(np.zeros(3), fire))
    events = [e for o in outs for e in o.events]
    return outs, events


def _geometry(plant: Plant):
    """(mass, CG height standing on unloaded feet, feet radius, total leg stiffness, total damping)."""
    tr = plant.initial_output().truth
    legs = plant.cfg.legs
    return (
        tr.mass_kg,
        tr.cg_from_tail_m + legs.tip_below_tail_m,
        legs.tip_radius_m,
        legs.count * legs.stiffness_n_m,
        legs.count * legs.damping_n_s_m,
    )


@pytest.mark.parametrize("drop_m", [0.02, 0.1])
def test_upright_drop_matches_the_1d_spring_damper(drop_m):
    """Upright drop from rest: first contact at sqrt(2 h / g) and g t; then all feet act together, so the CG
    follows the 1-D oscillator m z'' = -m g + max(0, K d - C z') (d the compression), integrated independently
    here; it comes to rest at the static compression m g / K, upright, and the verdict is landed."""
    plant = _plant()
    m, z_feet0, _r, K, C = _geometry(plant)
    plant.set_state([0.0, 0.0, z_feet0 + drop_m], [0.0, 0.0, 0.0])
    outs, events = _fly(plant)
    td = [e for e in events if e.name == "touchdown"]
    assert len(td) == 1 and td[0].values["by"] == "legs"
    t_c = math.sqrt(2.0 * drop_m / G0)
    assert td[0].t_s == pytest.approx(t_c, abs=1e-6)
    assert td[0].values["speed_m_s"] == pytest.approx(G0 * t_c, rel=1e-6)

    def rhs(_t, y):
        d = z_feet0 - y[0]
        f = max(0.0, K * d - C * y[1]) if d > 0.0 else 0.0
        return [y[1], -G0 + f / m]

    t_out = np.array([o.truth.t_s for o in outs])
    ref = solve_ivp(rhs, (0.0, t_out[-1]), [z_feet0 + drop_m, 0.0], t_eval=t_out, rtol=1e-10, atol=1e-12, max_step=1e-3)
    z = np.array([o.truth.p_n[2] for o in outs])
    # the RK4 step (2 ms) across the kinks of the contact force (damper onset, the feet leaving the ground)
    # costs well under 0.1 mm; a wrong sign or a missing leg moves the curve by centimetres
    np.testing.assert_allclose(z, ref.y[0], atol=2e-4)
    end = events[-1]
    assert end.name == vd.END_EVENT and end.values["reason"] == "rest"
    assert end.values["verdict"] == vd.LANDED
    assert outs[-1].truth.p_n[2] == pytest.approx(z_feet0 - m * G0 / K, abs=1e-4)
    assert end.values["final_tilt_rad"] < 1e-9


def test_hard_landing_is_hard_and_a_fast_one_crashes():
    """Above the speed limit on the legs: hard; fast enough to compress the legs past the tail: the airframe strikes."""
    plant = _plant()
    _m, z0, _r, _K, _C = _geometry(plant)
    v_lim = plant.cfg.legs.touchdown_speed_limit_m_s
    plant.set_state([0.0, 0.0, z0 + 1e-3], [0.0, 0.0, -(v_lim + 0.5)])
    _outs, events = _fly(plant)
    assert events[-1].values["verdict"] == vd.HARD and events[-1].values["reason"] == "rest"

    plant = _plant()
    plant.set_state([0.0, 0.0, z0 + 1e-3], [0.0, 0.0, -8.0])
    _outs, events = _fly(plant)
    names = [e.name for e in events]
    assert names[-2:] == ["airframe_strike", vd.END_EVENT]
    assert events[-1].values["verdict"] == vd.CRASHED


@pytest.mark.parametrize("margin_deg,upright", [(-4.0, True), (4.0, False)])
def test_static_tip_over_angle(margin_deg, upright):
    """Released at rest standing on one foot (tilted toward it about body x): below the static tip-over angle
    atan(R / h) (CG over the foot) it falls back onto its feet and comes to rest upright; above it, it falls over
    and the airframe strikes the ground."""
    plant = _plant()
    _m, h, r, _K, _C = _geometry(plant)
    theta = math.atan2(r, h) + math.radians(margin_deg)
    # rotation about body x by -theta puts leg 3 (body -y) lowest; stand it 0.1 mm above the ground
    q = from_axis_angle(np.array([1.0, 0.0, 0.0]), theta)
    cg = plant.initial_output().truth.cg_from_tail_m
    foot_b = np.array([0.0, -r, -plant.cfg.legs.tip_below_tail_m - cg])
    from vtvl_common.quaternion import rotate

    z_cg = 1e-4 - rotate(q, foot_b)[2]
    plant.set_state([0.0, 0.0, z_cg], [0.0, 0.0, 0.0], q)
    assert dyn.foot_height(0.0, plant.state, plant._P, plant._MP, *plant._curves()) == pytest.approx(1e-4, abs=1e-9)
    _outs, events = _fly(plant)
    end = events[-1]
    if upright:
        assert end.values["reason"] == "rest" and end.values["final_tilt_rad"] < math.radians(1.0)
    else:
        assert end.values["reason"] == "strike" and math.degrees(end.values["final_tilt_rad"]) > 60.0


def test_sliding_stops_at_the_coulomb_distance():
    """Standing on its feet (static compression) and sliding at v0: friction mu N = mu m g decelerates it over
    v0^2 / (2 mu g), and it comes to rest upright (mu h < R: the friction moment does not tip it)."""
    plant = _plant()
    m, z0, r, K, _C = _geometry(plant)
    mu = plant.cfg.legs.friction_coefficient
    assert mu * z0 < r * math.cos(math.pi / plant.cfg.legs.count)  # the reference vehicle is sized for it
    v0 = 1.0
    plant.set_state([0.0, 0.0, z0 - m * G0 / K], [v0, 0.0, 0.0])
    # already standing: no first contact to come
    plant._contact = dict.fromkeys(
        ("speed_m_s", "vertical_speed_m_s", "horizontal_speed_m_s", "tilt_rad", "thrust_n", "after_landing_burnout_s"),
        0.0,
    ) | {"by": "legs"}
    plant._flags[dyn.FL_CONTACT_DONE] = 1
    outs, events = _fly(plant)
    assert events[-1].values["reason"] == "rest" and events[-1].values["final_tilt_rad"] < math.radians(0.5)
    x_end = outs[-1].truth.p_n[0]
    # the regularised friction (viscous below ~0.02 m/s) and the pitching on the legs move it by millimetres
    assert x_end == pytest.approx(v0 * v0 / (2.0 * mu * G0), rel=0.05)


def test_thrust_above_weight_on_the_ground_lifts_off_again():
    """Standing on its feet, the landing motor fired (thrust up to 2.5x weight): the vehicle leaves the ground
    (relift), falls after burnout, and whatever follows, the verdict is not 'landed'."""
    plant = _plant(landing=True, max_time_s=60.0)
    _m, z0, _r, _K, _C = _geometry(plant)
    plant.set_state([0.0, 0.0, z0 + 1e-3], [0.0, 0.0, -0.3])
    outs, events = _fly(plant, fire_at_s=0.2)
    names = [e.name for e in events]
    assert "relift" in names and names.index("relift") > names.index("landing_ignition")
    assert events[-1].values["relifts"] >= 1
    assert events[-1].values["verdict"] in (vd.RELIFTED, vd.CRASHED, vd.TIPPED)
    assert events[-1].values["verdict"] != vd.LANDED
    assert max(o.truth.p_n[2] for o in outs) > z0 + 1.0


def test_the_flight_ends_only_after_the_motors_are_out():
    """A vehicle on its feet with the landing motor burning is not at rest: the flight ends only after burnout."""
    plant = _plant(landing=True)
    _m, z0, _r, _K, _C = _geometry(plant)
    plant.set_state([0.0, 0.0, z0 + 5e-3], [0.0, 0.0, 0.0])
    _outs, events = _fly(plant, fire_at_s=0.0)
    burnout = next(e.t_s for e in events if e.name == "landing_burnout")
    assert events[-1].t_s >= burnout + plant.cfg.legs.rest_time_s - 1e-9


@pytest.mark.parametrize(
    "reason,kw,expect",
    [
        ("rest", dict(first_contact_by_legs=True, contact_speed_m_s=0.8, contact_tilt_rad=0.05, relifts=0), vd.LANDED),
        ("rest", dict(first_contact_by_legs=True, contact_speed_m_s=2.0, contact_tilt_rad=0.05, relifts=0), vd.HARD),
        ("rest", dict(first_contact_by_legs=True, contact_speed_m_s=0.8, contact_tilt_rad=0.3, relifts=0), vd.HARD),
        (
            "rest",
            dict(first_contact_by_legs=True, contact_speed_m_s=0.8, contact_tilt_rad=0.05, relifts=1),
            vd.RELIFTED,
        ),
        (
            "strike",
            dict(first_contact_by_legs=True, contact_speed_m_s=0.8, contact_tilt_rad=0.05, relifts=0),
            vd.TIPPED,
        ),
        (
            "strike",
            dict(first_contact_by_legs=False, contact_speed_m_s=0.8, contact_tilt_rad=0.05, relifts=0),
            vd.CRASHED,
        ),
        (
            "strike",
            dict(first_contact_by_legs=True, contact_speed_m_s=9.0, contact_tilt_rad=0.05, relifts=0),
            vd.CRASHED,
        ),
        (
            "timeout",
            dict(first_contact_by_legs=False, contact_speed_m_s=None, contact_tilt_rad=None, relifts=0),
            vd.TIMEOUT,
        ),
    ],
)
def test_verdict_words(reason, kw, expect):
    assert vd.decide(reason, final_tilt_rad=0.0, speed_limit_m_s=1.5, tilt_limit_rad=0.1745, **kw) == expect


def test_verdict_rejects_an_unknown_reason():
    with pytest.raises(ValueError, match="unknown end reason"):
        vd.decide(
            "bounced",
            first_contact_by_legs=True,
            contact_speed_m_s=1.0,
            contact_tilt_rad=0.0,
            relifts=0,
            final_tilt_rad=0.0,
            speed_limit_m_s=1.5,
            tilt_limit_rad=0.2,
        )

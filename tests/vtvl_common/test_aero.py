"""Aerodynamics of the finless body tube + nose cone (vtvl_common.vehicle.aero), docs/aero.md.

References are independent of the implementation: nose geometry by scipy quadrature of closed-form
profiles, Barrowman's analytic slopes and CP positions, the OpenRocket body-damping integral, symmetry
(roll invariance), convexity (dissipation) and a Lipschitz bound for continuity.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from vtvl_common.atmosphere import isa
from vtvl_common.vehicle import aero
from vtvl_common.vehicle.aero import aero_forces_moments, aero_params
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_common.vehicle.motor import load_eng

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"
RHO, A_SOUND, MU = isa(0.0, 101325.0, 288.15)[2:]
V = 30.0
Q = 0.5 * RHO * V * V
K = 1.1
ZERO = np.zeros(3)


def ogive_radius(x, length, radius):
    """Tangent-ogive radius at x from the tip (independent closed form)."""
    rho_o = (radius**2 + length**2) / (2 * radius)
    return math.sqrt(rho_o**2 - (length - x) ** 2) - (rho_o - radius)


@pytest.fixture(scope="module")
def cfg():
    return VehicleConfig()


@pytest.fixture(scope="module")
def params(cfg):
    return aero_params(cfg.airframe)


@pytest.fixture(scope="module")
def geometry(cfg):
    """Independent geometry of the default airframe (tangent ogive nose)."""
    af = cfg.airframe
    assert af.nose_shape == "ogive"
    r, ln, lb = af.body_diameter_m / 2, af.nose_length_m, af.body_length_m
    a_ref = math.pi * r * r
    vol = quad(lambda x: math.pi * ogive_radius(x, ln, r) ** 2, 0, ln)[0]
    x_ncp = lb + ln - (ln * a_ref - vol) / a_ref  # Barrowman nose CP, from the tail
    ap_nose = quad(lambda x: 2 * ogive_radius(x, ln, r), 0, ln)[0]
    mom_nose = quad(lambda x: 2 * ogive_radius(x, ln, r) * (lb + ln - x), 0, ln)[0]
    a_plan = 2 * r * lb + ap_nose
    x_plan = (2 * r * lb * lb / 2 + mom_nose) / a_plan
    return {"r": r, "d": 2 * r, "ln": ln, "lb": lb, "a_ref": a_ref, "x_ncp": x_ncp, "a_plan": a_plan, "x_plan": x_plan}


def _cg(cfg, ascent_burnt: bool, landing_burnt: bool) -> float:
    """CG from the config and the .eng motors (motors are cylinders, centre at aft end + L/2)."""
    af = cfg.airframe
    m_sum, mz_sum = af.dry_mass_kg, af.dry_mass_kg * af.dry_cg_from_tail_m
    for mc, burnt in ((cfg.ascent_motor, ascent_burnt), (cfg.landing_motor, landing_burnt)):
        mot = load_eng(CONFIG_DIR / mc.eng_file)
        m = mot.loaded_mass_kg - (mot.propellant_mass_kg if burnt else 0.0)
        m_sum += m
        mz_sum += m * (mc.aft_end_from_tail_m + 0.5 * mot.length_m)
    return mz_sum / m_sum


@pytest.fixture(scope="module")
def cg_loaded(cfg):
    return _cg(cfg, False, False)


@pytest.fixture(scope="module")
def cg_descent(cfg):
    """CG in the tail-first descent: ascent motor burnt out, landing motor loaded."""
    return _cg(cfg, True, False)


def v_at(alpha, speed=V):
    return np.array([0.0, speed * math.sin(alpha), speed * math.cos(alpha)])


def pitch_moment(alpha, cg, p, speed=V):
    """M_x for airspeed in the body y-z plane: positive turns the body toward larger alpha."""
    return aero_forces_moments(v_at(alpha, speed), ZERO, RHO, A_SOUND, MU, cg, p)[1][0]


def test_nose_cp_barrowman_shapes(cfg):
    """Barrowman nose CP: cone 2/3 l, ellipsoid 1/3 l from the tip (x = (l A - V)/A)."""
    af = cfg.airframe
    lt = af.body_length_m + af.nose_length_m
    for shape, frac in (("conical", 2 / 3), ("ellipsoid", 1 / 3)):
        p = aero_params(replace(af, nose_shape=shape))
        assert p[aero.AP_X_NOSE_CP] == pytest.approx(lt - frac * af.nose_length_m, abs=1e-6)


def test_geometry_against_quadrature(params, geometry):
    assert params[aero.AP_X_NOSE_CP] == pytest.approx(geometry["x_ncp"], abs=1e-6)
    assert params[aero.AP_A_PLAN] == pytest.approx(geometry["a_plan"], rel=1e-5)
    assert params[aero.AP_X_PLAN] == pytest.approx(geometry["x_plan"], abs=1e-5)


def test_ascent_statically_unstable(params, geometry, cg_loaded, cfg):
    """Nose-first, alpha -> 0: dCm/dalpha = 2 (x_ncp - x_cg)/d > 0 (CP ahead of the CG: destabilising)."""
    for cg in (cg_loaded, _cg(cfg, True, False)):
        da = 1e-4
        slope = (pitch_moment(da, cg, params) - pitch_moment(-da, cg, params)) / (2 * da) / (Q * geometry["a_ref"])
        expected = 2 * (geometry["x_ncp"] - cg)  # per rad, times d_ref
        assert expected > 0
        assert slope == pytest.approx(expected, rel=1e-3)


def test_tail_first_near_180_potential_lift_destabilises(params, geometry, cg_descent):
    """alpha -> pi with the slender-body base lift at the tail: dCm/dalpha = 2 x_cg/d > 0 (destabilising)."""
    da = 1e-4
    a0 = math.pi - da
    slope = (pitch_moment(a0 + da / 2, cg_descent, params) - pitch_moment(a0 - da / 2, cg_descent, params)) / da
    slope /= Q * geometry["a_ref"]
    # sin a cos a ~ -(pi - a): the base force at the tail (ahead of the CG in this flow) turns the body away
    assert slope == pytest.approx(2 * cg_descent, rel=2e-3)
    assert slope > 0


def test_tail_first_trim_cone(params, geometry, cg_descent):
    """The crossflow lift (CP at the planform centroid, above the CG) restores beyond the trim angle
    tan(a') = 2 x_cg / (K A_plan/A_ref (x_plan - x_cg)), a' = pi - alpha: restoring outside, not inside."""
    g = geometry
    trim = math.atan(2 * cg_descent / (K * g["a_plan"] / g["a_ref"] * (g["x_plan"] - cg_descent)))
    assert 0.05 < trim < 0.6
    m_in = pitch_moment(math.pi - 0.8 * trim, cg_descent, params)
    m_out = pitch_moment(math.pi - 1.2 * trim, cg_descent, params)
    assert m_in < 0  # pushes alpha down, away from pi
    assert m_out > 0  # pushes alpha up, toward pi
    assert pitch_moment(math.pi - trim, cg_descent, params) == pytest.approx(0.0, abs=1e-6)
    # secant slope across the trim angle is negative: a stable trim point
    assert (m_in - m_out) / (0.4 * trim) < 0


def test_tail_first_stable_without_base_lift(cfg, geometry, cg_descent):
    """With no potential lift on the leading flat base, only crossflow acts: Cm ~ sin^2, CP at the planform
    centroid above the CG -> restoring everywhere in the tail-first half."""
    p0 = aero_params(cfg.airframe, base_lift_factor=0.0)
    g = geometry
    for ap in (0.02, 0.1, 0.3, 0.6):
        m = pitch_moment(math.pi - ap, cg_descent, p0)
        expected = Q * g["a_ref"] * K * g["a_plan"] / g["a_ref"] * math.sin(ap) ** 2 * (g["x_plan"] - cg_descent)
        assert m == pytest.approx(expected, rel=1e-4)
        assert m > 0


def test_normal_force_broadside(params, geometry):
    """alpha = 90 deg: pure crossflow, F = q K A_plan opposing the lateral airspeed, no axial force."""
    f, _ = aero_forces_moments(v_at(math.pi / 2), ZERO, RHO, A_SOUND, MU, 0.25, params)
    assert f[1] == pytest.approx(-Q * K * geometry["a_plan"], rel=1e-5)
    assert abs(f[0]) < 1e-12 and abs(f[2]) < 1e-9


def test_roll_symmetry(params):
    """Rotating airspeed and rate about body z rotates force and moment identically."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        v = rng.normal(0, 15, 3)
        w = rng.normal(0, 3, 3)
        psi = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(psi), math.sin(psi)
        rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        f1, m1 = aero_forces_moments(v, w, RHO, A_SOUND, MU, 0.23, params)
        f2, m2 = aero_forces_moments(rz @ v, rz @ w, RHO, A_SOUND, MU, 0.23, params)
        np.testing.assert_allclose(f2, rz @ f1, atol=1e-12 * (1 + np.abs(f1).max()))
        np.testing.assert_allclose(m2, rz @ m1, atol=1e-12 * (1 + np.abs(m1).max()))


def test_no_lateral_force_along_axis(params):
    for vz in (V, -V):
        f, m = aero_forces_moments(np.array([0.0, 0.0, vz]), ZERO, RHO, A_SOUND, MU, 0.23, params)
        assert f[0] == 0.0 and f[1] == 0.0
        assert np.all(m == 0.0)
        assert f[2] * vz < 0


def test_axial_force_opposes_axial_airspeed(params):
    rng = np.random.default_rng(2)
    for _ in range(200):
        v = rng.normal(0, 20, 3)
        f, _ = aero_forces_moments(v, ZERO, RHO, A_SOUND, MU, 0.23, params)
        assert f[2] * v[2] < 0
        # lateral force opposes the lateral airspeed (both crossflow and potential terms do)
        assert f[0] * v[0] + f[1] * v[1] < 0


def test_damping_opposes_rate(params):
    """Adding a rate adds a moment that opposes it: (M(v, w) - M(v, 0)) . w < 0 (dissipative)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        v = rng.normal(0, 15, 3)
        w = rng.normal(0, 3, 3)
        w[2] = 0.0
        cg = rng.uniform(0.15, 0.35)
        m1 = aero_forces_moments(v, w, RHO, A_SOUND, MU, cg, params)[1]
        m0 = aero_forces_moments(v, ZERO, RHO, A_SOUND, MU, cg, params)[1]
        assert np.dot(m1 - m0, w) < 0


def test_damping_at_zero_airspeed_matches_crossflow_integral(params, geometry):
    """Rotating in still air: |M| = rho/2 K omega^2 int 2 r(z) |z - z_cg|^3 dz (OpenRocket body damping,
    0.275 d (z_cg^4 + (L - z_cg)^4) (omega/v)^2 q A_ref d_ref for a cylinder, without its x3 factor)."""
    g = geometry
    cg, om = 0.23, 2.0
    lt = g["lb"] + g["ln"]

    def width(z):
        return g["d"] if z <= g["lb"] else 2 * ogive_radius(lt - z, g["ln"], g["r"])

    integral = quad(lambda z: width(z) * abs(z - cg) ** 3, 0, lt, points=[cg, g["lb"]], limit=200)
    expected = -0.5 * RHO * K * om * abs(om) * integral[0]
    _, m = aero_forces_moments(ZERO, np.array([om, 0.0, 0.0]), RHO, A_SOUND, MU, cg, params)
    assert m[0] == pytest.approx(expected, rel=2e-3)


def test_continuity_in_alpha(params):
    """No jumps over alpha in [0, pi]: neighbour differences below a Lipschitz bound.

    |dF/dalpha| <= q A_ref (4 S/A_ref + 2 K A_plan/A_ref + 2 * 1.3 * C_D0,max); a jump of even 1 % of q A_ref
    at the 90 deg switch would exceed the bound by far."""
    n = 40001
    alphas = np.linspace(0.0, math.pi, n)
    da = alphas[1] - alphas[0]
    cg = 0.23
    fm = np.array([np.concatenate(aero_forces_moments(v_at(a), ZERO, RHO, A_SOUND, MU, cg, params)) for a in alphas])
    a_ref, a_plan = params[aero.AP_A_REF], params[aero.AP_A_PLAN]
    lip_f = Q * a_ref * (4 + 2 * K * a_plan / a_ref + 2 * 1.3 * 1.2 + 1.0)
    lip_m = lip_f * params[aero.AP_L_TOTAL]
    assert np.abs(np.diff(fm[:, :3], axis=0)).max() < lip_f * da
    assert np.abs(np.diff(fm[:, 3:], axis=0)).max() < lip_m * da
    assert np.all(np.isfinite(fm))


def test_zero_airspeed_no_nan(params):
    for v, w in ((ZERO, ZERO), (ZERO, np.array([1.0, -2.0, 3.0])), (np.array([0.0, 0.0, 1e-300]), ZERO)):
        f, m = aero_forces_moments(v, w, RHO, A_SOUND, MU, 0.23, params)
        assert np.all(np.isfinite(f)) and np.all(np.isfinite(m))
    f, m = aero_forces_moments(ZERO, ZERO, RHO, A_SOUND, MU, 0.23, params)
    assert np.all(f == 0.0) and np.all(m == 0.0)


def test_drag_coefficient_plausible(params, geometry, cfg):
    """alpha = 0 at 30 m/s: hand sum of eqs. 117-121 and the model-rocket range 0.3-0.8."""
    cd = aero.drag_coefficient(0.0, V, RHO, A_SOUND, MU, params)
    assert 0.3 <= cd <= 0.8
    g = geometry
    lt = g["lb"] + g["ln"]
    mach = V / A_SOUND
    re = RHO * V * lt / MU
    cf = max((1.5 * math.log(re) - 5.6) ** -2, 0.032 * (cfg.airframe.surface_roughness_m / lt) ** 0.2)
    cf *= 1 - 0.1 * mach**2

    def dr(x):
        h = 1e-7
        return (ogive_radius(min(x + h, g["ln"]), g["ln"], g["r"]) - ogive_radius(max(x - h, 0), g["ln"], g["r"])) / (
            2 * h
        )

    wet = (
        math.pi * g["d"] * g["lb"]
        + quad(lambda x: 2 * math.pi * ogive_radius(x, g["ln"], g["r"]) * math.hypot(1, dr(x)), 1e-9, g["ln"])[0]
    )
    friction = cf * (1 + 1 / (2 * lt / g["d"])) * wet / g["a_ref"]
    sin_phi = g["r"] / math.hypot(g["r"], g["ln"])
    expected = friction + 0.12 + 0.13 * mach**2 + 0.8 * sin_phi**2
    assert cd == pytest.approx(expected, rel=2e-3)
    f, _ = aero_forces_moments(v_at(0.0), ZERO, RHO, A_SOUND, MU, 0.23, params)
    assert f[2] == pytest.approx(-Q * g["a_ref"] * expected, rel=2e-3)


def test_tail_first_drag_higher(params):
    """Flat base leading: stagnation drag 0.85 replaces base + nose drag, so C_D(pi) > C_D(0) + 0.5."""
    cd0 = aero.drag_coefficient(0.0, V, RHO, A_SOUND, MU, params)
    cd180 = aero.drag_coefficient(math.pi, V, RHO, A_SOUND, MU, params)
    assert cd180 > cd0 + 0.5
    assert cd180 < 1.5


def test_axial_multiplier_shape():
    """OpenRocket's multiplier: 1 at 0, 1.3 at 17 deg (max), 0 at 90 deg, smooth."""
    assert aero.axial_multiplier(0.0) == pytest.approx(1.0)
    assert aero.axial_multiplier(math.radians(17)) == pytest.approx(1.3)
    assert aero.axial_multiplier(math.pi / 2) == pytest.approx(0.0, abs=1e-12)
    xs = np.linspace(0, math.pi / 2, 2001)
    ys = np.array([aero.axial_multiplier(x) for x in xs])
    assert ys.max() == pytest.approx(1.3, abs=1e-6)
    assert np.abs(np.diff(ys)).max() < 3.0 * (xs[1] - xs[0])


def test_helpers_consistent_with_forces(params):
    """Python helpers (C_N, CP, C_m) reproduce the njit force/moment with omega = 0."""
    cg = 0.23
    for deg in (3, 20, 60, 90, 120, 160, 177):
        a = math.radians(deg)
        f, m = aero_forces_moments(v_at(a), ZERO, RHO, A_SOUND, MU, cg, params)
        cn = aero.normal_force_coefficient(a, V / A_SOUND, params)
        assert -f[1] == pytest.approx(Q * params[aero.AP_A_REF] * cn, rel=1e-9)
        cm = aero.pitching_moment_coefficient(a, V / A_SOUND, cg, params)
        assert m[0] == pytest.approx(Q * params[aero.AP_A_REF] * params[aero.AP_D_REF] * cm, rel=1e-6, abs=1e-12)
        cp = aero.cp_from_tail_m(a, V / A_SOUND, params)
        assert m[0] == pytest.approx(-f[1] * (cp - cg), rel=1e-6, abs=1e-12)

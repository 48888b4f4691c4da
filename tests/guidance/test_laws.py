"""Guidance laws: one shared test for every law, then each law against the thesis's
printed equations (coefficients typed as the thesis prints them, e.g. 0.0108 = c1 c2)."""
import dataclasses
import itertools
import math
import pathlib
import sys

import numpy as np
import pytest

from guidance.design.tables import YAK54_AIRFRAME
from guidance.laws import (BUILTIN_LAWS, LAWS, PRESETS, SlidingSurface, airframe_fields,
                           law, make_params, register_law, resolve_law)
from guidance.laws.lateral import sat, wind_gamma
from guidance.messages import GuidanceCommand, MeasuredMotion, PathErrors

DEG = math.pi / 180
G = 9.80665
#: Equality of two evaluations of the same closed form in floating point.
EXACT = 1e-12

YE = [-5000.0, -800.0, -120.0, -1.0, 0.0, 0.5, 55.0, 400.0, 2500.0, 1e5]
CHIE = list(np.linspace(-math.pi, math.pi, 13)) + [1e-4, -1e-4]
KINDS = [("straight", math.nan, 0.0), ("loiter", 400.0, 35.0 / 400.0), ("turn", 400.0, -35.0 / 400.0)]
VERT = [(0.0, 0.0, 0.0), (150.0, -0.2, 0.05), (-300.0, 0.3, -0.1), (5.0, 1.2, 0.17)]  # ze, γe, γp


def _errors(ye, chie, kind, ze=0.0, ge=0.0, gp=0.0):
    name, r, chipdot = kind
    return PathErrors(ye_m=ye, chie_rad=chie, chip_rad=0.3, chipdot_rad_s=chipdot, ze_m=ze,
                      gammae_rad=ge, gammap_rad=gp, leg_kind=name, radius_m=r)


MOTIONS = [MeasuredMotion(vg_m_s=35.0, chi_rad=0.3, gamma_rad=0.05, va_m_s=36.0),
           MeasuredMotion(vg_m_s=22.0, chi_rad=-2.0, gamma_rad=-0.2, va_m_s=27.0, wind_e_m_s=5.0),
           MeasuredMotion(vg_m_s=0.0, chi_rad=0.0, va_m_s=math.nan)]


#: The worked example of docs/extending.md, a module outside the package.
EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "docs" / "examples"
USER_LAW = "mylaw:tanh_smc"


@pytest.fixture
def user_laws(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    yield
    sys.modules.pop("mylaw", None)


def _spec(name):
    return resolve_law(name)


def _params(spec):
    """Default parameters, with the YAK-54 airframe constants where the law declares them
    (a flight takes them from the aircraft model)."""
    air = airframe_fields(spec.params_type)
    return make_params(spec, {f: YAK54_AIRFRAME[k] for f, k in air.items()})


def _limits(p):
    return (getattr(p, "phi_max_rad", math.inf), getattr(p, "n_min", -math.inf),
            getattr(p, "n_max", math.inf))


@pytest.mark.parametrize("name", sorted(BUILTIN_LAWS) + [USER_LAW])
def test_every_law_finite_bounded_symmetric_deterministic(name, user_laws):
    spec = _spec(name)
    p = _params(spec)
    surface = spec.sliding_surface(p)
    phi_max, n_min, n_max = _limits(p)
    lat = "lateral" in spec.axes
    lon = "longitudinal" in spec.axes
    for ye, chie, kind, vert, m in itertools.product(YE, CHIE, KINDS, VERT, MOTIONS):
        e = _errors(ye, chie, kind, *vert)
        c = spec.fn(e, m, p)
        assert isinstance(c, GuidanceCommand)
        assert c == spec.fn(e, m, p)                                   # deterministic
        if lat:
            assert math.isfinite(c.phi_ref_rad) and abs(c.phi_ref_rad) <= phi_max + EXACT
            # mirror image of the lateral problem: (ye, χe, χ̇p) → −(ye, χe, χ̇p) gives −φ
            name_, r, cd = kind
            mirror = dataclasses.replace(e, ye_m=-ye, chie_rad=-chie, chipdot_rad_s=-cd)
            cm = spec.fn(mirror, m, p)
            assert cm.phi_ref_rad == pytest.approx(-c.phi_ref_rad, abs=1e-9)
            if not math.isnan(c.s1):
                assert cm.s1 == pytest.approx(-c.s1, abs=1e-9)
            if surface is not None:   # the declared surface is the one the law slides on
                assert c.s1 == pytest.approx(surface.s1(e.ye_m, e.chie_rad), abs=EXACT)
        else:
            assert math.isnan(c.phi_ref_rad)
        if lon:
            for v in (c.theta_ref_rad, c.lift_req_n, c.load_factor_req, c.s2):
                assert math.isfinite(v)
            assert n_min - EXACT <= c.load_factor_req <= n_max + EXACT
            assert p.theta_min_rad - EXACT <= c.theta_ref_rad <= p.theta_max_rad + EXACT
        else:
            assert math.isnan(c.theta_ref_rad) and math.isnan(c.load_factor_req)


def test_registry_and_presets():
    assert set(BUILTIN_LAWS) == {"smc_linear", "smc_piecewise", "smc_lateral", "park_l1", "pd_crosstrack",
                         "ardupilot_l1", "smc_longitudinal", "smc_3d"}
    assert LAWS["smc_3d"].axes == {"lateral", "longitudinal"}
    for preset, (law, values) in PRESETS.items():
        make_params(law, values, source=preset)
    p = make_params("smc_lateral", {})
    assert p.phi_max_rad == pytest.approx(35 * DEG)   # 35° default (section 6.3.2)


def test_make_params_rejects_bad_input_naming_source_and_field():
    with pytest.raises(ValueError, match=r"^scn\.toml: field 'c3': expected a known parameter .*, got unknown parameter"):
        make_params("smc_lateral", {"c3": 1.0}, source="scn.toml")
    with pytest.raises(ValueError, match=r"^scn\.toml: field 'c1': expected a value in .*, got 1\.5$"):
        make_params("smc_lateral", {"c1": 1.5}, source="scn.toml")
    with pytest.raises(ValueError, match=r"field 'feedforward': expected true or false"):
        make_params("smc_lateral", {"feedforward": "yes"})
    with pytest.raises(ValueError, match=r"field 'k': expected a number"):
        make_params("smc_lateral", {"k": "0.2"})
    with pytest.raises(ValueError, match=r"unknown guidance law"):
        make_params("smc_banana", {})
    with pytest.raises(ValueError, match=r"eps"):
        make_params("smc_3d", {**YAK54_AIRFRAME, "eps1": 0.0})
    # ints are accepted for floats
    assert make_params("park_l1", {"l1_m": 200}).l1_m == 200.0


# ----------------------------------------------------------------------------- equations
def _grid():
    for ye, chie in itertools.product([-700.0, -55.0, 0.0, 12.0, 300.0], [-1.2, -0.1, 0.0, 0.4, 1.5]):
        yield ye, chie


def test_straight_law_is_6_34_as_printed():
    p = make_params(*PRESETS["straight_6_34"])
    v, g = 33.0, 9.79
    for ye, chie in _grid():
        s = chie + 0.9 * math.atan(0.012 * ye)
        u = -0.0108 / (1 + 0.000144 * ye ** 2) * v ** 2 / g * math.sin(chie) - 0.24 * s / (abs(s) + 0.7)
        e = _errors(ye, chie, ("straight", math.nan, 0.0))
        c = LAWS["smc_lateral"].fn(e, MeasuredMotion(vg_m_s=v, g_m_s2=g), p)
        assert c.s1 == pytest.approx(s, abs=EXACT)
        assert c.phi_ref_rad == pytest.approx(max(-35 * DEG, min(35 * DEG, math.atan(u))), abs=1e-12)


def test_circle_law_is_6_35_as_printed():
    p = make_params(*PRESETS["circle_6_35"])
    v, g, chipdot = 35.0, 9.8, 35.0 / 800.0
    for ye, chie in _grid():
        s = chie + 0.7 * math.atan(0.002 * ye)
        u = (v / g * chipdot - 0.0014 / (1 + 0.000004 * ye ** 2) * v ** 2 / g * math.sin(chie)
             - 0.21 * s / (abs(s) + 0.7))
        e = _errors(ye, chie, ("loiter", 800.0, chipdot))
        c = LAWS["smc_lateral"].fn(e, MeasuredMotion(vg_m_s=v, g_m_s2=g), p)
        assert c.phi_ref_rad == pytest.approx(max(-35 * DEG, min(35 * DEG, math.atan(u))), abs=1e-12)


def test_wind_term_gamma():
    assert wind_gamma(MeasuredMotion(vg_m_s=35, chi_rad=0.0, va_m_s=35.0)) == 1.0
    # 5 m/s wind from the side of a northbound course: Γ = 1/cos(asin(5/35)) (6.6)
    m = MeasuredMotion(vg_m_s=35, chi_rad=0.0, va_m_s=35.0, wind_e_m_s=5.0)
    assert wind_gamma(m) == pytest.approx(1 / math.cos(math.asin(5 / 35)), abs=EXACT)
    p = make_params("smc_lateral", {"use_wind_gamma": True, "k": 0.0})
    q = make_params("smc_lateral", {"k": 0.0})
    e = _errors(80.0, -0.3, ("straight", math.nan, 0.0))
    u_w = math.tan(LAWS["smc_lateral"].fn(e, m, p).phi_ref_rad)
    u_0 = math.tan(LAWS["smc_lateral"].fn(e, m, q).phi_ref_rad)
    assert u_w == pytest.approx(wind_gamma(m) * u_0, rel=1e-9)
    with pytest.raises(ValueError, match="va_m_s"):
        LAWS["smc_lateral"].fn(e, MeasuredMotion(vg_m_s=35.0), p)


def test_linear_and_piecewise_laws_as_printed():
    v, g = 35.0, 9.80665
    p = make_params("smc_linear", {"lam_per_m": 0.002, "k": 0.7, "eps": 0.3})
    for ye, chie in _grid():
        s = chie + 0.002 * ye
        u = -0.002 * v ** 2 / g * math.sin(chie) - 0.7 * s / (abs(s) + 0.3)   # (4.4), χ̇p = 0
        c = LAWS["smc_linear"].fn(_errors(ye, chie, KINDS[0]), MeasuredMotion(vg_m_s=v), p)
        assert c.phi_ref_rad == pytest.approx(max(-35 * DEG, min(35 * DEG, math.atan(u))), abs=1e-12)
    p = make_params(*PRESETS["piecewise_4_27"])
    for ye, chie in _grid():
        if ye < -400:
            s = chie - 1.4
            u = -0.75 * s / (abs(s) + 0.3)                                     # (4.27a)
        elif ye > 400:
            s = chie + 1.4
            u = -0.75 * s / (abs(s) + 0.3)                                     # (4.27c)
        else:
            s = chie + 0.0035 * ye
            u = -0.0035 * v ** 2 / g * math.sin(chie) - 0.6 * s / (abs(s) + 0.3)   # (4.27b)
        c = LAWS["smc_piecewise"].fn(_errors(ye, chie, KINDS[0]), MeasuredMotion(vg_m_s=v), p)
        assert c.s1 == pytest.approx(s, abs=EXACT)
        assert c.phi_ref_rad == pytest.approx(max(-35 * DEG, min(35 * DEG, math.atan(u))), abs=1e-12)


def test_park_l1_geometry():
    p = make_params("park_l1", {"l1_m": 150.0})
    v = 35.0
    m = MeasuredMotion(vg_m_s=v)
    # on a circle, on track and on course: a = 2V²/L1 sin η = V²/R exactly (Park 2004)
    for r, sgn in ((400.0, 1.0), (800.0, -1.0)):
        c = LAWS["park_l1"].fn(_errors(0.0, 0.0, ("loiter", r, sgn * v / r)), m, p)
        assert c.phi_ref_rad == pytest.approx(sgn * math.atan(v * v / (G * r)), abs=1e-12)
    # straight line, small errors: a ≈ −2V²/L1² ye − 2V/L1 ẏe (PD with ζ = 0.707)
    ye, chie = 2.0, 0.01
    c = LAWS["park_l1"].fn(_errors(ye, chie, KINDS[0]), m, p)
    a_lin = -2 * v * v / 150.0 ** 2 * ye - 2 * v / 150.0 * v * math.sin(chie)
    assert math.tan(c.phi_ref_rad) * G == pytest.approx(a_lin, rel=1e-3)
    # far from the path it flies at right angles towards it, i.e. turns towards it
    assert LAWS["park_l1"].fn(_errors(5000.0, 0.0, KINDS[0]), m, p).phi_ref_rad < 0


def test_pd_law_and_its_feedforward():
    p = make_params("pd_crosstrack", {})
    m = MeasuredMotion(vg_m_s=35.0)
    c = LAWS["pd_crosstrack"].fn(_errors(10.0, 0.02, KINDS[0]), m, p)
    assert c.phi_ref_rad == pytest.approx(-(p.kp_rad_per_m * 10.0 + p.kd_rad_s_per_m * 35 * math.sin(0.02)))
    c = LAWS["pd_crosstrack"].fn(_errors(0.0, 0.0, ("loiter", 400.0, 35 / 400)), m, p)
    assert c.phi_ref_rad == pytest.approx(math.atan(35 ** 2 / (G * 400)))


def test_declared_surfaces_of_the_builtins():
    """Each law declares its own surface: (5.1)/(6.1) for the nonlinear SMC laws, (4.1) for
    the linear one, (4.7) for the piece-wise one, none for the baselines and the vertical law."""
    kinds = {n: _spec(n).sliding_surface(_params(_spec(n))) for n in BUILTIN_LAWS}
    assert kinds["smc_lateral"] == SlidingSurface(0.9, 0.012)
    assert kinds["smc_3d"] == SlidingSurface(0.7, 0.002)
    assert kinds["smc_linear"] == SlidingSurface(1.0, 0.003, "linear")
    pw = kinds["smc_piecewise"]
    assert (pw.chie_rad(-500.0), pw.chie_rad(500.0), pw.chie_rad(100.0)) == (
        1.4, -1.4, pytest.approx(-0.35, abs=EXACT))                       # (4.7a-c)
    assert kinds["park_l1"] is kinds["pd_crosstrack"] is kinds["smc_longitudinal"] is None
    # the chapter-6 straight law's surface at ye = 108 m: chi_e = -0.9 atan(1.296)
    assert kinds["smc_lateral"].chie_rad(108.0) == -0.9 * math.atan(0.012 * 108.0)


def test_vertical_laws_need_the_airframe_constants():
    """No vertical law defaults to the YAK-54: without m, S, CLα, CL0 its parameters are
    refused, naming the fields and who fills them."""
    assert set(airframe_fields(LAWS["smc_3d"].params_type)) == set(YAK54_AIRFRAME)
    with pytest.raises(ValueError, match=r"field '\w+': expected a value .*airframe constants.*mass_kg"):
        make_params("smc_longitudinal", {})


def test_user_law_by_import_path_by_registration_and_refusals(user_laws, monkeypatch):
    spec = resolve_law(USER_LAW)
    assert spec.name == "tanh_smc" and spec.axes == {"lateral"}
    assert spec.import_path == "mylaw:tanh_smc"
    assert spec.describe(_params(spec))["sliding_surface"]["equation"] == (
        "s1 = chi_e + 0.9 atan(0.012 y_e)")
    with pytest.raises(ValueError, match=r"field 'c1': expected a value in .*, got 1\.5"):
        make_params(USER_LAW, {"c1": 1.5}, source="scn.toml")
    # registered under a name (one process): same spec, found by name
    monkeypatch.setitem(LAWS, "tanh_smc", LAWS.get("tanh_smc", spec))
    del LAWS["tanh_smc"]
    register_law(spec)
    try:
        assert resolve_law("tanh_smc") is spec
        with pytest.raises(ValueError, match="already registered"):
            register_law(dataclasses.replace(spec, equation="other"))
    finally:
        del LAWS["tanh_smc"]
    with pytest.raises(ValueError, match="already registered"):
        register_law(dataclasses.replace(LAWS["smc_lateral"], equation="x"), replace=True)
    with pytest.raises(ValueError, match="cannot import 'no_such_mod'"):
        resolve_law("no_such_mod:f")
    with pytest.raises(ValueError, match="has no attribute 'nope'"):
        resolve_law("mylaw:nope")
    with pytest.raises(ValueError, match="not a guidance law"):
        resolve_law("mylaw:TanhSmcParams")
    with pytest.raises(ValueError, match="axes must be"):
        law(spec.params_type, axes={"sideways"})(lambda e, m, p: None)


def test_vertical_laws_on_path_fly_level_at_trim():
    """On the path and on course (all errors 0) the 3-D law asks for n = cos γ and φ = 0,
    and θ_ref is the trim α from the Appendix A lift model: at 35 m/s, 500 m,
    α = (m g / (q̄ S) − CL0) / CLα ≈ 0.0° (docs/thesis-readings.md: trim α ≈ 0.0°); at 25 m/s ≈ 1.8°."""
    rho = 1.1673
    mass_kg, s_ref_m2, cl0, cl_alpha = 11.0, 1.0126, 0.1470, 4.5465   # Table 6.1, App. A, Table 1
    for law in ("smc_3d", "smc_longitudinal"):
        p = make_params(law, dict(mass_kg=mass_kg, s_ref_m2=s_ref_m2, cl0=cl0,
                                  cl_alpha_per_rad=cl_alpha))
        for va in (35.0, 25.0):
            alpha = (mass_kg * G / (0.5 * rho * va ** 2 * s_ref_m2) - cl0) / cl_alpha
            m = MeasuredMotion(vg_m_s=va, va_m_s=va, rho_kg_m3=rho, g_m_s2=G)
            c = LAWS[law].fn(_errors(0.0, 0.0, KINDS[0]), m, p)
            assert c.load_factor_req == pytest.approx(1.0, abs=EXACT)
            assert c.lift_req_n == pytest.approx(mass_kg * G, rel=EXACT)
            assert c.theta_ref_rad == pytest.approx(alpha, abs=EXACT)   # γ = 0: θ_ref = α
            if va == 35.0:      # docs/thesis-readings.md's "α ≈ 0.0°", printed to one decimal
                assert abs(math.degrees(alpha)) < 0.05
            if law == "smc_3d":
                assert c.phi_ref_rad == 0.0


def test_3d_law_is_7_5_when_unsaturated():
    p = make_params(*PRESETS["mimo_7_5"])
    v, gam = 34.0, 0.05
    m = MeasuredMotion(vg_m_s=v, gamma_rad=gam, va_m_s=34.0, g_m_s2=G)
    ye, chie, ze, ge, chipdot = 40.0, -0.05, 0.3, 0.03, 34.0 / 800
    e = PathErrors(ye_m=ye, chie_rad=chie, chip_rad=0.0, chipdot_rad_s=chipdot, ze_m=ze,
                   gammae_rad=ge, leg_kind="loiter", radius_m=800.0)
    s1 = chie + 0.7 * math.atan(0.002 * ye)
    s2 = ge - 0.17 * math.atan(0.69 * ze)
    a_lat = v * math.cos(gam) * (-0.0014 / (1 + (0.002 * ye) ** 2) * v * math.cos(gam) * math.sin(chie)
                                 + chipdot - 0.05 * s1 / (abs(s1) + 0.7) - 0.02 * s1)
    a_ver = v * (G * math.cos(gam) / v - 0.1173 / (1 + (0.69 * ze) ** 2) * v * math.sin(ge)
                 - 1.2 * s2 / (abs(s2) + 0.4) - 0.5 * s2)
    c = LAWS["smc_3d"].fn(e, m, p)
    assert c.s1 == pytest.approx(s1) and c.s2 == pytest.approx(s2)
    assert c.phi_ref_rad == pytest.approx(math.atan2(a_lat, a_ver), abs=1e-12)
    assert c.lift_req_n == pytest.approx(11.0 * math.hypot(a_lat, a_ver), rel=1e-12)


def test_longitudinal_law_is_5_5_when_unsaturated():
    """(5.5) with the reaching law of section 7.5.1, written out here from the model (3.25):
    L/m = g cos γ − c3 c4/(1 + c4² z²) V² sin γe + V γ̇p − V (kΔ s2/(|s2| + ε) + k s2),
    n = L/(m g), θ_ref = γ + α(L) on the lift curve at the airspeed's q̄. The defaults are the thesis's
    (c3 0.17, c4 0.69: Table 7.1's chosen pair; kΔ2 1.2, k2 0.5, ε 0.4: section 7.5.1), typed
    here, not read from the law. Every term is exercised: a k × 0.7 or a dropped γ̇p fails."""
    mass_kg, s_ref_m2, cl0, cl_alpha = 11.0, 1.0126, 0.1470, 4.5465   # Table 6.1, App. A, Table 1
    p = make_params("smc_longitudinal", dict(mass_kg=mass_kg, s_ref_m2=s_ref_m2, cl0=cl0,
                                             cl_alpha_per_rad=cl_alpha))
    rho = 1.1673
    for v, gam, ze, ge, gpdot in ((34.0, 0.05, 0.3, 0.03, 0.0), (36.0, -0.02, 0.3, -0.01, 0.004),
                                  (31.0, 0.1, -0.4, 0.02, -0.003)):
        va = v / math.cos(gam)                  # still air: Vg is the horizontal speed
        m = MeasuredMotion(vg_m_s=v, gamma_rad=gam, va_m_s=va, rho_kg_m3=rho, g_m_s2=G)
        e = PathErrors(ye_m=0.0, chie_rad=0.0, chip_rad=0.0, chipdot_rad_s=0.0, ze_m=ze,
                       gammae_rad=ge, gammapdot_rad_s=gpdot, leg_kind="straight")
        s2 = ge - 0.17 * math.atan(0.69 * ze)
        a_ver = (G * math.cos(gam) - 0.17 * 0.69 / (1 + (0.69 * ze) ** 2) * v * v * math.sin(ge)
                 + v * gpdot - v * (1.2 * s2 / (abs(s2) + 0.4) + 0.5 * s2))
        n = a_ver / G
        assert 0.0 < n < 2.0                      # unsaturated: the formula, not a clamp
        c = LAWS["smc_longitudinal"].fn(e, m, p)
        assert c.s2 == pytest.approx(s2, abs=EXACT)
        assert c.load_factor_req == pytest.approx(n, rel=1e-12)
        assert c.nz_ref_g == pytest.approx(n, rel=1e-12)
        assert c.lift_req_n == pytest.approx(mass_kg * a_ver, rel=1e-12)
        alpha = (mass_kg * a_ver / (0.5 * rho * va * va * s_ref_m2) - cl0) / cl_alpha
        assert c.theta_ref_rad == pytest.approx(gam + alpha, abs=1e-12)   # still air: γa = γ
        # the same vertical line as the 3-D law (7.5) with φ = 0 (no lateral demand)
        c3d = LAWS["smc_3d"].fn(e, m, make_params(*PRESETS["mimo_7_5"]))
        assert c3d.lift_req_n == pytest.approx(c.lift_req_n, rel=1e-12)


def test_longitudinal_law_clamps_the_load_factor_to_0_and_2_g():
    """Section 7.3.1's structural bound: far below the path the demand is clamped to 2 g, far
    above to 0 g (the law's n_min / n_max defaults)."""
    p = make_params("smc_longitudinal", dict(YAK54_AIRFRAME))
    m = MeasuredMotion(vg_m_s=35.0, gamma_rad=0.0, va_m_s=35.0, g_m_s2=G)
    for ze, ge, n in ((200.0, -0.3, 2.0), (-200.0, 0.3, 0.0)):
        e = PathErrors(ye_m=0.0, chie_rad=0.0, chip_rad=0.0, chipdot_rad_s=0.0, ze_m=ze,
                       gammae_rad=ge, leg_kind="straight")
        assert LAWS["smc_longitudinal"].fn(e, m, p).load_factor_req == n


def test_sat_is_the_boundary_layer():
    assert sat(0.1, 0.3) == pytest.approx(0.25)   # the example of section 6.2.5
    assert sat(-0.1, 0.7) == pytest.approx(-0.125)  # one eighth, section 6.3.3

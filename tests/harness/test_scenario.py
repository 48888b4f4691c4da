"""Scenario files: the shipped ones load; bad ones are rejected naming file, field, expectation."""
import math
import re
from pathlib import Path

import pytest

from harness.config.scenario import (SCENARIO_DIR, ScenarioError, initial_course_error_rad,
                              list_scenarios, load_scenario, parse_override)

GOOD = (SCENARIO_DIR / "straight_108m.toml").read_text()


def test_every_shipped_scenario_loads_and_has_a_description():
    names = [n for n, _ in list_scenarios()]
    assert {"straight_500m", "straight_108m"} <= set(names)
    for name, desc in list_scenarios():
        sc = load_scenario(name)
        assert sc.name == name and desc


def test_straight_scenarios_are_the_thesis_law_6_34():
    for name, ye in (("straight_500m", 500.0), ("straight_108m", 108.0)):
        sc = load_scenario(name)
        p = dict(sc.guidance.params)
        assert (p["c1"], p["c2"], p["k"], p["eps"], p["feedforward"]) == (0.9, 0.012, 0.24, 0.7, False)
        assert sc.initial.ye_m == ye
        assert sc.guidance.phi_ref_limit_rad == pytest.approx(math.radians(35.0))
        # on the sliding surface: chi_e(0) = -c1 atan(c2 ye(0))  (docs/thesis-readings.md, (6.1))
        assert initial_course_error_rad(sc) == pytest.approx(-0.9 * math.atan(0.012 * ye))


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


def _edit(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new, 1)


@pytest.mark.parametrize("text, field, expected", [
    (_edit("[sim]\n", "[sim]\nfoo = 1\n"), "sim.foo", "known key"),
    (_edit("[sim]\n", "[simulation]\nx = 1\n[sim]\n"), "simulation", "known key"),
    (_edit("duration_s = 40.0", "duration_s = -1.0"), "sim.duration_s", "(0, 1e+06] s"),
    (_edit("duration_s = 40.0", 'duration_s = "long"'), "sim.duration_s", "a number"),
    (_edit("seed = 1", "seed = 1.5"), "sim.seed", "an integer"),
    (_edit("dt_s = 0.005", "dt_s = 0.007"), "rates.lateral_guidance_hz", "divides the base rate"),
    (_edit("ye_m = 108.0 ", "ye_m = [1, 2]"), "initial.ye_m", "a number"),
    (_edit("chie_on_sliding_surface = true    #", "chie_on_sliding_surface = false    #"),
     "initial.chie_deg", "exactly one"),
    (_edit("chie_on_sliding_surface = true    #", "chie_on_sliding_surface = true\nchie_deg = 3    #"),
     "initial.chie_deg", "exactly one"),
    (_edit("chie_on_sliding_surface = true    #", "chie_deg = 300    #"), "initial.chie_deg", "[-180, 180]"),
    (_edit("tas_m_s = 35.0 ", "tas_m_s = 5.0 "), "initial.tas_m_s", "[20.0, 45.0]"),
    (_edit('law = "smc_lateral"', 'law = "smc_nonsense"'), "guidance.law", "one of"),
    (_edit("phi_ref_limit_deg = 35.0", "phi_ref_limit_deg = 75.0"),
     "guidance.phi_ref_limit_deg", "(0, 60] deg"),
    (_edit("[[mission.waypoints]]\nnorth_m = 10000.0\neast_m = 0.0\nalt_msl_m = 500.0\n", ""),
     "mission.waypoints", "at least two waypoints"),
    (_edit("origin_lat_deg = 33.0", "origin_lat_deg = 95.0"), "mission.origin_lat_deg",
     "[-89.0, 89.0]"),
    (_edit('throttle_mode = "airspeed"', 'throttle_mode = "auto"'), "autopilot.throttle_mode",
     "'fixed', 'airspeed'"),
    (GOOD + "\n[sensors.gps]\nrate_hz = 3.0\n", "sensors.gps.rate_hz", "divides the base rate"),
    (GOOD + "\n[sensors.gps]\nbias_ned_m = [1.0, 2.0]\n", "sensors.gps.bias_ned_m", "3 values"),
    (GOOD + "\n[disturbances.turbulence]\nmodel = \"dryden\"\n",
     "disturbances.turbulence.model", "'milspec'"),
    (GOOD + "\n[[faults.actuators]]\nsurface = \"flap\"\nstart_s = 1.0\n",
     "faults.actuators.0.surface", "'aileron'"),
], ids=lambda v: v if isinstance(v, str) and len(v) < 40 else None)
def test_bad_field_is_named_with_file_and_expectation(tmp_path, text, field, expected):
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    msg = str(exc.value)
    assert str(p) in msg
    assert f"'{field}'" in msg
    assert expected in msg


def test_missing_required_table(tmp_path):
    text = GOOD[: GOOD.index("[guidance]")]
    with pytest.raises(ScenarioError, match=r"field 'guidance': expected a value"):
        load_scenario(_write(tmp_path, text))


def test_law_parameter_out_of_range_names_file_and_parameter(tmp_path):
    p = _write(tmp_path, _edit("\nk = 0.24\n", "\nk = -1.0\n"))
    with pytest.raises(ValueError, match=re.escape(str(p)) + r".*guidance\.params.*k"):
        load_scenario(p)


def test_not_toml(tmp_path):
    p = _write(tmp_path, "this is = = not toml")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(p)


def test_missing_scenario_name():
    with pytest.raises(ScenarioError, match="no such scenario"):
        load_scenario("no_such_scenario_here")


def test_overrides_apply_and_are_validated_like_the_file():
    sc = load_scenario("straight_108m", dict([parse_override("guidance.params.k=0.3"),
                                              parse_override("sim.seed=7"),
                                              parse_override("mission.waypoints.1.east_m=50"),
                                              parse_override("disturbances.turbulence.model=tustin")]))
    assert sc.guidance.params["k"] == 0.3 and sc.sim.seed == 7
    assert sc.mission.waypoints[1].east_m == 50.0
    assert sc.disturbances.turbulence.model == "tustin"
    with pytest.raises(ScenarioError, match="'sim.sede'.*known key"):
        load_scenario("straight_108m", {"sim.sede": 3})
    with pytest.raises(ScenarioError, match="not an index"):
        load_scenario("straight_108m", {"mission.waypoints.5.east_m": 3})
    with pytest.raises(ScenarioError, match="key=value"):
        parse_override("sim.seed")


def test_nested_table_changes_only_given_keys():
    sc = load_scenario("straight_108m", {"autopilot.loops.yaw.yaw_damper_gain_rad_per_rad_s":
                                         [0.2, 0.2, 0.2]})
    assert sc.autopilot.loops.yaw.yaw_damper_gain_rad_per_rad_s == (0.2, 0.2, 0.2)
    base = load_scenario("straight_108m")
    assert sc.autopilot.loops.yaw.mode == base.autopilot.loops.yaw.mode == "coordinated"
    base = load_scenario("straight_108m")
    assert sc.autopilot.loops.roll == base.autopilot.loops.roll


def test_degree_keys_become_radians():
    sc = load_scenario("straight_108m", {"sensors.ahrs.attitude_bias_deg": [1.0, 0.0, 0.0],
                                         "limits.alpha_max_deg": 12.0})
    assert sc.sensors.ahrs.attitude_bias_rad[0] == pytest.approx(math.radians(1.0))
    assert sc.limits.alpha_max_rad == pytest.approx(math.radians(12.0))


def test_schema_doc_names_every_key():
    import dataclasses
    from harness.config import scenario as S
    doc = (SCENARIO_DIR.parent / "docs" / "scenario-schema.md").read_text()
    own = [S.SimConfig, S.RatesConfig, S.WaypointSpec, S.LoiterSpec, S.MissionConfig,
           S.InitialConfig, S.GuidanceConfig, S.AutopilotConfig, S.TurbulenceSpec, S.GustSpec,
           S.DisturbancesConfig, S.AeroFactorsSpec, S.ActuatorFaultSpec, S.FaultsConfig,
           S.LimitsConfig, S.MetricsConfig, S.Scenario]
    for cls in own:
        for f in dataclasses.fields(cls):
            if f.metadata.get("internal"):
                continue
            key = re.escape(f.name.removesuffix("_rad"))   # _rad keys appear as `x_rad` / `x_deg`
            assert re.search(rf"[`.\[]{key}(_rad|_deg)?[`\]]", doc), \
                f"{cls.__name__}.{f.name} missing from docs/scenario-schema.md"


def test_a_scenario_path_that_does_not_exist_is_not_replaced_by_the_shipped_one(
        tmp_path, monkeypatch):
    # "my/straight_108m.toml" missing from the working directory fell back to
    # scenarios/straight_108m.toml by its file name: the shipped scenario flew in its place
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError, match=r"my/straight_108m.toml: no such scenario file "
                                            r"\(a path is taken as given"):
        load_scenario("my/straight_108m.toml")
    (tmp_path / "my").mkdir()
    src = (Path(__file__).resolve().parents[2] / "scenarios" / "straight_108m.toml").read_text()
    (tmp_path / "my" / "straight_108m.toml").write_text(src.replace(
        'description = "', 'description = "my copy: ', 1))
    assert load_scenario("my/straight_108m.toml").description.startswith("my copy: ")
    assert not load_scenario("straight_108m").description.startswith("my copy: ")


def test_numpy_values_from_a_notebook_are_taken_as_the_python_values_they_hold():
    # np.int64(3) for sim.seed was "expected an integer, got int64", np.float32 "expected a
    # number", np.bool_ "expected true or false, got bool np.True_", an array "expected an
    # array, got ndarray"
    import numpy as np
    from harness.config.scenario import load_scenario
    sc = load_scenario("3d_nominal", {
        "sim.seed": np.int64(3), "sim.duration_s": np.float32(5.0),
        "initial.chie_on_sliding_surface": np.bool_(False), "initial.chie_deg": np.float64(1),
        "sensors.gps.outages_s": np.array([[1.0, 2.0]]),
        "guidance.params": {"eps2": np.float32(2.0), "roll_on_weight": np.bool_(True)}})
    assert (sc.sim.seed, sc.sim.duration_s) == (3, 5.0) and type(sc.sim.seed) is int
    assert sc.sensors.gps.outages_s == ((1.0, 2.0),)
    assert sc.guidance.params["eps2"] == 2.0 and sc.guidance.params["roll_on_weight"] is True


def test_an_integer_too_large_for_a_float_and_a_key_that_is_no_name_are_said():
    from harness.config.scenario import ScenarioError, load_scenario
    with pytest.raises(ScenarioError, match=r"field 'initial\.ye_m': expected a number within "
                                            r"\+-1\.8e308, got an integer of 401 digits"):
        load_scenario("straight_108m", {"initial.ye_m": 10 ** 400})     # was OverflowError
    with pytest.raises(ScenarioError, match=r"override 1: expected a dotted field name"):
        load_scenario("straight_108m", {1: 2})                         # was AttributeError


def test_a_scenario_path_that_is_a_folder_or_not_toml_is_said_as_such(tmp_path, monkeypatch):
    # both said "no such scenario file" of a path that exists
    from harness.config.scenario import ScenarioError, load_scenario
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.py").write_text("x = 1\n")
    (tmp_path / "adir").mkdir()
    with pytest.raises(ScenarioError, match=r"notes\.py: not a scenario file \(expected a "
                                            r"\.toml file, got a \.py file\)"):
        load_scenario("notes.py")
    with pytest.raises(ScenarioError, match="adir: a folder, not a scenario file"):
        load_scenario("adir")


def test_a_scenario_saved_with_a_byte_order_mark_loads(tmp_path):
    # "not valid TOML: Invalid statement (at line 1, column 1)"
    from harness.config.scenario import SCENARIO_DIR, load_scenario
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + (SCENARIO_DIR / "straight_108m.toml").read_bytes())
    assert load_scenario(f).name == "straight_108m"


def test_a_folder_named_as_a_shipped_scenario_does_not_hide_it(tmp_path, monkeypatch):
    from harness.config.scenario import load_scenario
    monkeypatch.chdir(tmp_path)
    (tmp_path / "straight_108m").mkdir()          # e.g. an earlier --out straight_108m
    assert load_scenario("straight_108m").name == "straight_108m"


def test_events_after_the_end_of_the_run_are_warned_of_not_refused(tmp_path, caplog):
    # a fault at 100 s in a 5 s run, an outage after it, a steady window past it: accepted
    # in silence (every steady metric null, no note)
    import json
    import logging

    from harness.api import run_scenario
    ov = {"sim.duration_s": 5.0,
          "faults.actuators": [{"surface": "aileron", "mode": "stuck", "start_s": 100.0}],
          "sensors.gps.outages_s": [[1.0, 2.0], [100.0, 200.0]],
          "metrics.steady_window_s": [10.0, 20.0]}
    with caplog.at_level(logging.WARNING, logger="harness.sim.runner"):
        res = run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                           overrides=ov)
    assert res.status == "completed"
    warnings = json.loads((tmp_path / "run" / "run.json").read_text())["warnings"]
    assert [w.split(" at t = ")[0] for w in warnings] == [
        "faults.actuators.0", "sensors.gps.outages_s.1", "metrics.steady_window_s"]
    assert all(w.endswith("(sim.duration_s = 5 s): it never happens") for w in warnings)
    assert "faults.actuators.0 at t = 100 s" in caplog.text


def test_refusals_of_a_changed_law_name_the_setting_that_fixes_them():
    from harness.config.scenario import ScenarioError, load_scenario
    # the thesis's gains kept for another law: said, with the reset
    with pytest.raises(ScenarioError, match=r"--set 'guidance\.params=\{\}' starts from the "
                                            r"new law's defaults"):
        load_scenario("straight_108m", {"guidance.law": "park_l1"})
    # a law without a surface, started on one: the course to give instead
    with pytest.raises(ScenarioError, match=r"initial\.chie_on_sliding_surface=false --set "
                                            r"initial\.chie_deg=0"):
        load_scenario("straight_108m", {"guidance.law": "park_l1", "guidance.params": {}})

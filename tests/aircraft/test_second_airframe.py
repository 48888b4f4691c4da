"""docs/extending.md, 'Your own airframe': the YAK-54 folder copied with a 13 kg mass is
validated (trim table, dossier files) and flown; the law's airframe constants come from it."""
import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from guidance.units import G0_M_S2
from harness.jsbsim.airframe import (airframe_constants, default_aircraft_dir, new_fdm,
                                     trim_level)
from harness.jsbsim.validation.trim import isa_density_kg_m3

HEAVY_KG = 13.0
#: Δα of the trim against the lift balance ΔCL = Δm g / (q̄ S CLα): the elevator's own lift
#: (CLδe δe) and the thrust terms shift it by a few per cent of the 0.34° change.
LIFT_BALANCE_REL = 0.05


@pytest.fixture(scope="module")
def heavy(tmp_path_factory):
    d = tmp_path_factory.mktemp("ac") / "heavy54"
    shutil.copytree(default_aircraft_dir(), d)
    xml = (d / "yak54.xml").read_text()
    (d / "yak54.xml").unlink()
    new = xml.replace('<emptywt unit="KG"> 11.0 </emptywt>',
                      f'<emptywt unit="KG"> {HEAVY_KG} </emptywt>')
    assert new != xml
    (d / "heavy54.xml").write_text(new)
    return d


def test_model_constants_are_table_1_exactly():
    """The YAK-54's constants, read from the loaded model, are the typed Table 1 / 6.1 values
    to the bit (the 3-D laws fly with them; a ULP off would change their telemetry)."""
    c = airframe_constants()
    assert (c.mass_kg, c.s_ref_m2, c.cl_alpha_per_rad, c.cl0) == (11.0, 1.0126, 4.5465, 0.147)


def test_declared_lift_curve_is_the_one_the_model_flies():
    """aero/lift-model/* are used by aero/yak54/CL: changing the declared slope changes CL by
    Δslope·α (a declaration the aerodynamics ignored would not)."""
    fdm = new_fdm(0.005)
    trim_level(fdm, 35.0)
    cl, alpha = fdm["aero/yak54/CL"], fdm["aero/alpha-rad"]
    fdm["aero/lift-model/CLalpha-per-rad"] = 5.0
    fdm.run()
    assert fdm["aero/yak54/CL"] - cl == pytest.approx((5.0 - 4.5465) * alpha, rel=0.02)


def test_heavy_airframe_validates_and_flies(heavy, tmp_path):
    c = airframe_constants(heavy)
    assert c.mass_kg == HEAVY_KG and c.s_ref_m2 == 1.0126
    out = tmp_path / "dossier"
    r = subprocess.run([sys.executable, "-m", "harness.jsbsim.validation.cli", "--aircraft",
                        str(heavy), "--out", str(out)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    assert "heavy54" in report and "13 kg" in report
    assert {p.name for p in out.glob("*.png")} >= {"modes.png"}
    row = re.search(r"^\| 35 \| ([+-][0-9.]+) \|", report, re.M)
    alpha_heavy = math.radians(float(row.group(1)))
    alpha_yak = trim_level(new_fdm(0.005), 35.0).alpha_rad
    rho = isa_density_kg_m3(500.0)
    qbar_s = 0.5 * rho * 35.0 ** 2 * 1.0126
    want = (HEAVY_KG - 11.0) * G0_M_S2 / (qbar_s * 4.5465)     # ΔCL / CLα
    assert alpha_heavy - alpha_yak == pytest.approx(want, rel=LIFT_BALANCE_REL)

    # fly it: straight_108m with aircraft.path set; the 3-D law takes 13 kg from the model
    from harness.api import run_scenario
    res = run_scenario("straight_108m", plots=False, out_dir=tmp_path / "run", overrides={
        "aircraft.path": str(heavy), "sim.duration_s": 8.0})
    meta = json.loads((res.out_dir / "run.json").read_text())
    assert res.status == "completed"
    assert meta["aircraft"]["mass_kg"] == HEAVY_KG
    assert meta["trim"]["alpha_rad"] == pytest.approx(alpha_heavy, abs=1e-4)
    from harness.config.scenario import law_params, load_scenario
    sc = load_scenario("3d_nominal", {"aircraft.path": str(heavy)})
    assert law_params(sc).mass_kg == HEAVY_KG
    assert law_params(load_scenario("3d_nominal")).mass_kg == 11.0


def test_relative_aircraft_path_is_taken_from_the_scenario_folder(heavy, tmp_path):
    from harness.config.scenario import (SCENARIO_DIR, ScenarioError, aircraft_folder,
                                         load_scenario)
    scn = tmp_path / "mine.toml"
    text = (SCENARIO_DIR / "straight_108m.toml").read_text()
    scn.write_text(text.replace("[guidance]", f'[aircraft]\npath = "ac/heavy54"\n\n[guidance]'))
    (tmp_path / "ac").mkdir()
    shutil.copytree(heavy, tmp_path / "ac" / "heavy54")
    assert aircraft_folder(load_scenario(scn)) == (tmp_path / "ac" / "heavy54").resolve()
    with pytest.raises(ScenarioError, match=r"aircraft\.path.*does not exist"):
        load_scenario(scn, {"aircraft.path": "nowhere/x"})


def test_a_relative_aircraft_path_in_an_override_is_taken_from_the_current_folder(
        heavy, tmp_path, monkeypatch):
    # --set aircraft.path="ac/heavy54" with a shipped scenario was looked up beside the
    # installed scenario file; a command-line path is the folder it is typed in's
    from harness.config.scenario import SCENARIO_DIR, aircraft_folder, load_scenario
    shutil.copytree(heavy, tmp_path / "ac" / "heavy54")
    monkeypatch.chdir(tmp_path)
    want = (tmp_path / "ac" / "heavy54").resolve()
    assert aircraft_folder(load_scenario("straight_108m", {"aircraft.path": "ac/heavy54"})) \
        == want
    assert aircraft_folder(load_scenario("straight_108m",
                                         {"aircraft": {"path": "ac/heavy54"}})) == want
    # the file's own relative path is still the file's folder's
    scn = tmp_path / "elsewhere" / "mine.toml"
    scn.parent.mkdir()
    (scn.parent / "ac").mkdir()
    shutil.copytree(heavy, scn.parent / "ac" / "heavy54")
    text = (SCENARIO_DIR / "straight_108m.toml").read_text()
    scn.write_text(text.replace("[guidance]", f'[aircraft]\npath = "ac/heavy54"\n\n[guidance]'))
    assert aircraft_folder(load_scenario(scn)) == (scn.parent / "ac" / "heavy54").resolve()

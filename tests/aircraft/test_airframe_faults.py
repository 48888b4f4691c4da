"""An airframe of the user's own that the harness cannot fly says why, in one line, naming
aircraft.path, and a Python session survives it. Each case is the YAK-54 folder copied and
broken one way. Before: a model whose aerodynamics read a servo property nobody defines
aborted the whole process when its FDM was destroyed (SIGABRT, only a 'claimed' run.json
left); a model without aerodynamics was a traceback from run_ic; a 500 kg airframe's trim
failure named only the scenario's flight condition, never the aircraft."""
import gc
import shutil
import subprocess
import sys

import pytest

from harness.api import run_scenario
from harness.config.scenario import ScenarioError
from harness.jsbsim.airframe import default_aircraft_dir, fcs_properties

SERVOS = "Systems/hs5645mg-servos.xml"
SHORT = {"sim.duration_s": 2.0}


def _broken(tmp_path, name, edit):
    """The YAK-54 copied to ``tmp_path/name`` with ``edit(folder)`` applied."""
    d = tmp_path / name
    shutil.copytree(default_aircraft_dir(), d)
    (d / "yak54.xml").rename(d / f"{name}.xml")
    edit(d)
    return d


def _replace(path, old, new):
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new))


def _no_aileron_position(d):
    # the servo chain's last stage renamed: the aerodynamics still read fcs/aileron-pos-rad
    _replace(d / SERVOS, 'name="fcs/aileron-actuator"', 'name="fcs/aileron-actuator-x"')
    _replace(d / SERVOS, "fcs/aileron-pos-rad", "fcs/aileron-posx-rad")


def _no_aerodynamics(d):
    xml = d / f"{d.name}.xml"
    text = xml.read_text()
    start, end = text.index("<aerodynamics>"), text.index("</aerodynamics>")
    xml.write_text(text[:start] + text[end + len("</aerodynamics>"):])


def _heavy(d):
    _replace(d / f"{d.name}.xml", '<emptywt unit="KG"> 11.0 </emptywt>',
             '<emptywt unit="KG"> 500.0 </emptywt>')


@pytest.mark.parametrize("name, edit, said", [
    ("noailpos", _no_aileron_position, "but the model lacks fcs/aileron-pos-rad"),
    ("noaero", _no_aerodynamics, "expected a model JSBSim can initialise, but its run_ic "
                                 "failed: A proper axis type has NOT been selected"),
    ("heavy500", _heavy, "'aircraft.path': expected a flight condition the aircraft in "),
], ids=["servo-property-undefined", "no-aerodynamics", "500-kg"])
def test_an_airframe_that_cannot_fly_is_named(tmp_path, name, edit, said):
    d = _broken(tmp_path, name, edit)
    with pytest.raises(ScenarioError) as info:
        run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                     overrides={**SHORT, "aircraft.path": str(d)})
    assert "field 'aircraft.path'" in str(info.value) or "'aircraft.path':" in str(info.value)
    assert said in str(info.value)
    gc.collect()     # the FDM is destroyed here: it aborted the process for the first case


def test_the_cli_says_it_in_one_line_and_the_process_ends_by_itself(tmp_path):
    d = _broken(tmp_path, "noailpos", _no_aileron_position)
    # the API in a child, to its normal end (tear-down included): SIGABRT before
    code = ("import sys; from harness.api import run_scenario\n"
            "try:\n"
            f"    run_scenario('straight_108m', out_dir=sys.argv[1], plots=False, "
            f"overrides={{'aircraft.path': {str(d)!r}}})\n"
            "except ValueError as e:\n"
            "    print('refused', e)\n")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path / "api")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.startswith("refused"), (r.returncode, r.stderr)
    r = subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m", "--no-plots",
                        "--out", str(tmp_path / "cli"), "--set", f"aircraft.path='{d}'"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "fcs/aileron-pos-rad" in r.stderr


def test_the_yak54_defines_every_property_the_harness_needs():
    # the check cannot refuse the shipped airframe: each property exists once it is loaded
    from harness.jsbsim.airframe import new_fdm
    pm = new_fdm(0.005).get_property_manager()
    from harness.jsbsim.adapter import SURFACES
    # four per surface (command, servo input, servo filter, position) and the throttle
    assert all(pm.hasNode(p) for p in fcs_properties())
    assert len(set(fcs_properties())) == 4 * len(SURFACES) + 1


def _no_fault_hooks(d):
    # an airframe of one's own has none of the YAK-54's fault hooks (aero/Cy0 here)
    _replace(d / f"{d.name}.xml", "aero/Cy0", "aero/own-Cy0")


def test_an_airframe_without_the_fault_hooks_flies_until_a_fault_is_asked_of_it(tmp_path):
    d = _broken(tmp_path, "nohooks", _no_fault_hooks)
    res = run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                       overrides={**SHORT, "aircraft.path": str(d)})
    assert res.status == "completed"
    with pytest.raises(ValueError) as info:
        run_scenario("straight_108m", out_dir=tmp_path / "run2", plots=False,
                     overrides={**SHORT, "aircraft.path": str(d), "faults.cy0": -0.013})
    assert ("field 'faults.cy0': expected an aircraft whose model declares aero/Cy0 (as "
            "aircraft/yak54/yak54.xml does), got cy0 = -0.013 on one without it") in str(info.value)

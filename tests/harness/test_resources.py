"""Data files are found through harness.resources, from the checkout and from a built wheel."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from harness import resources
from harness.batch import sweep
from harness.config import scenario
from harness.jsbsim import airframe
from harness.sim import logs

REPO = Path(__file__).resolve().parents[2]


def _tracked(*folders: str) -> set[str]:
    """Files git tracks under the folders (the list the wheel must carry), else the tree's."""
    out = subprocess.run(["git", "ls-files", "--", *folders], cwd=REPO, capture_output=True,
                         text=True)
    if out.returncode == 0 and out.stdout.strip():
        return set(out.stdout.split())
    return {str(p.relative_to(REPO)) for f in folders for p in (REPO / f).rglob("*")
            if p.is_file() and "__pycache__" not in p.parts}


def test_checkout_paths_are_the_top_level_folders():
    # this test file lives in the checkout, so the package under test is the checkout's
    assert resources.source_checkout() == REPO
    assert resources.aircraft_root() == REPO / "aircraft"
    assert resources.scenario_dir() == REPO / "scenarios"
    assert resources.sweep_dir() == REPO / "scenarios" / "sweeps"
    assert (resources.aircraft_root() / airframe.AIRCRAFT_NAME / "yak54.xml").is_file()


def test_constants_come_from_the_one_lookup():
    assert scenario.SCENARIO_DIR == resources.scenario_dir()
    assert sweep.SWEEP_DIR == resources.sweep_dir()
    assert airframe.JSBSIM_ROOT / "aircraft" == resources.aircraft_root()


@pytest.mark.sweep
def test_wheel_carries_the_data_and_flies_without_the_checkout(tmp_path):
    """Build the wheel, unpack it outside the checkout and fly a short run from it."""
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "-q",
                    "-w", str(dist)], check=True, capture_output=True, text=True)
    (whl,) = dist.glob("yak54_smc_harness-*.whl")
    names = set(zipfile.ZipFile(whl).namelist())
    want = {f"harness/_data/{f}" for f in _tracked("aircraft", "scenarios")}
    assert want and want <= names, sorted(want - names)
    # nothing with a generic top-level name such as aircraft/ or scenarios/
    tops = {n.split("/")[0] for n in names}
    assert tops == {"guidance", "harness", whl.name.split("-py3")[0] + ".dist-info"}, tops

    site = tmp_path / "site"
    zipfile.ZipFile(whl).extractall(site)
    work = tmp_path / "elsewhere"
    work.mkdir()
    code = ("import harness, sys; from harness.cli import run_scenario_main as m; "
            "print(harness.__file__, file=sys.stderr); "
            "sys.exit(m(['straight_108m', '--set', 'sim.duration_s=4', '--no-plots', "
            "'--out', 'run']))")
    env = {**os.environ, "PYTHONPATH": str(site)}
    res = subprocess.run([sys.executable, "-c", code], cwd=work, env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert str(site) in res.stderr           # the unpacked wheel flew, not the checkout
    meta = json.loads((work / "run" / logs.RUN_FILE).read_text())
    assert meta["status"] == "completed"
    assert meta["code_commit"] == (f"installed {resources.DISTRIBUTION} "
                                   f"{resources.installed_version()} (no git checkout)")
    listed = subprocess.run([sys.executable, "-c", "from harness.cli import "
                             "run_scenario_main as m; m(['--list'])"], cwd=work, env=env,
                            capture_output=True, text=True, timeout=120)
    assert {ln.split()[0] for ln in listed.stdout.splitlines() if ln.strip()} == {
        Path(f).stem for f in _tracked("scenarios") if f.count("/") == 1}

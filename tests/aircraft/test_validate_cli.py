"""yak54-validate runs end to end and writes the report with its tables and figures."""
from harness.jsbsim.validation.cli import main


def test_cli_writes_report_and_figures(tmp_path, capsys):
    assert main(["--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    for heading in ("## 1. Coefficients", "## 2. Trim", "## 3. Modes", "## 4. Servo"):
        assert heading in report
    for fig in ("servo_step.png", "servo_bode.png", "modes.png"):
        assert (tmp_path / fig).stat().st_size > 10_000
    assert "Dutch roll" in capsys.readouterr().out


def test_the_dossier_replaces_only_its_own_files_and_refuses_the_users(tmp_path, capsys):
    """An earlier dossier is replaced, the user's files beside it kept; a folder of the
    user's, a dossier file edited by hand or a user's file of a dossier file's name are
    refused, one line, exit 2, nothing written. Before, --out was written over whatever it
    held (a user's notes/report.md replaced), and another airframe's dossier went to the
    YAK-54's docs/validation by default."""
    import json

    from harness.jsbsim.validation.cli import DOSSIER_FILES, MANIFEST
    out = tmp_path / "dossier"
    assert main(["--out", str(out)]) == 0
    listed = json.loads((out / MANIFEST).read_text())["files"]
    assert sorted(listed) == sorted(DOSSIER_FILES)
    (out / "mine.txt").write_text("the user's, beside the dossier")
    assert main(["--out", str(out)]) == 0                # replaced, not refused
    assert (out / "mine.txt").read_text() == "the user's, beside the dossier"
    capsys.readouterr()

    def refused(folder, *needles):
        snap = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
        assert main(["--out", str(folder)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and all(n in err for n in needles), err
        assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == snap

    report = out / "report.md"
    report.write_text(report.read_text() + "\nmy note\n")
    refused(out, "report.md changed since the earlier dossier wrote it", "nothing was written")
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "report.md").write_text("my own report\n")
    refused(notes, "not empty and holds no earlier validation dossier")
    lone = tmp_path / "lone"
    assert main(["--out", str(lone)]) == 0
    (lone / "servo_bode.png").unlink()
    manifest = json.loads((lone / MANIFEST).read_text())
    del manifest["files"]["servo_bode.png"]
    (lone / MANIFEST).write_text(json.dumps(manifest))
    (lone / "servo_bode.png").write_bytes(b"the user's own figure")
    refused(lone, "servo_bode.png is not the earlier dossier's")


def test_another_airframes_dossier_goes_beside_it_by_default(tmp_path):
    import shutil

    from harness.jsbsim.airframe import default_aircraft_dir
    ac = tmp_path / "copy54"
    shutil.copytree(default_aircraft_dir(), ac)
    (ac / "yak54.xml").rename(ac / "copy54.xml")
    assert main(["--aircraft", str(ac)]) == 0
    assert (ac / "validation" / "report.md").read_text().startswith(
        "# copy54 JSBSim model: validation report")


def test_a_model_that_cannot_be_trimmed_is_one_line_and_leaves_no_folder(tmp_path, capsys):
    import re
    import shutil

    from harness.jsbsim.airframe import default_aircraft_dir
    ac = tmp_path / "noaero"
    shutil.copytree(default_aircraft_dir(), ac)
    xml = ac / "yak54.xml"
    text = re.sub(r"<aerodynamics>.*</aerodynamics>", "<aerodynamics/>", xml.read_text(),
                  flags=re.S)
    (ac / "noaero.xml").write_text(text)
    xml.unlink()
    out = tmp_path / "dossier"
    assert main(["--aircraft", str(ac), "--out", str(out)]) == 2     # a TrimError traceback
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"--aircraft {ac}" in err and "trim" in err, err
    assert not out.exists()

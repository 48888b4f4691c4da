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

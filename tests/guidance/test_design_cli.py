"""smc-design accepts its options before and after the subcommand."""
from __future__ import annotations

import json

import pytest

from guidance.design import cli


def _json(capsys, argv) -> dict:
    assert cli.main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_json_after_the_subcommand_is_the_same_as_before(capsys):
    before = _json(capsys, ["--json", "lateral", "--y0", "2500"])
    after = _json(capsys, ["lateral", "--y0", "2500", "--json"])
    assert after == before
    # Table 6.2, y0 = 2500 m: the thesis's best pair (shared with test_design)
    assert after["lateral"]["rows"][0]["best"] == [0.97, 0.011]


def test_option_before_the_subcommand_is_not_reset_by_its_default(capsys):
    # the subparser's copy of --json must not put False back over the top-level True
    out = _json(capsys, ["--json", "--log-level", "info", "tables"])
    assert "table_4_1_km" in out["tables"]
    assert cli.main(["tables"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("== tables") and not text.lstrip().startswith("{")


def test_log_level_after_the_subcommand_and_bad_level_refused(capsys):
    assert cli.main(["gains", "--log-level", "debug", "--json"]) == 0
    assert "gains" in json.loads(capsys.readouterr().out)
    with pytest.raises(SystemExit) as exc:
        cli.main(["gains", "--log-level", "loud"])
    assert exc.value.code == 2


def test_plot_after_the_subcommand(capsys, tmp_path):
    out = _json(capsys, ["tables", "--plot", str(tmp_path), "--json"])
    assert out["figures"] and all(p.startswith(str(tmp_path)) for p in out["figures"])


@pytest.mark.parametrize("opt", ["--c1", "--c1c"])
def test_a_surface_coefficient_the_laws_refuse_is_refused(opt, capsys):
    # --c1 5 gave results (exit 0) for a surface the law itself refuses
    from guidance.design.cli import main
    with pytest.raises(SystemExit) as exc:
        code = main(["gains", opt, "5"])
        raise SystemExit(code)
    assert exc.value.code == 2
    assert f"{opt} 5: expected at most 1" in capsys.readouterr().err

"""The package boundaries, enforced on the source.

* JSBSim is spoken in one subpackage: no JSBSim property string, no ``import jsbsim`` and no
  foot/pound/slug factor outside ``harness/jsbsim/`` (the adapter, airframe loading and trim,
  linearisation, validation). Past it everything is SI.
* Each constant is defined once, in ``guidance/units.py``: no stray ``math.pi / 180``,
  ``180 / math.pi``, ``0.3048``, ``9.80665`` or WGS-84 literal anywhere else, and no module
  defines an ambiguous ``DEG`` (π/180 in some modules and 180/π in others, once).
* ``guidance/`` imports neither JSBSim nor the harness (``tests/guidance/test_package.py``).

Each check is tested against a planted violation too (``test_*_catches_*``), so that a
check that silently matches nothing fails.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("harness", "guidance")
JSBSIM_ROOM = ROOT / "harness" / "jsbsim"
UNITS = ROOT / "guidance" / "units.py"

#: First element of every JSBSim property path the project could touch (JSBSim's property
#: tree roots, FGFDMExec::Bind and the models' Bind methods).
PROPERTY_ROOTS = ("aero", "atmosphere", "fcs", "ic", "position", "velocities", "attitude",
                  "accelerations", "inertia", "simulation", "propulsion", "forces", "moments",
                  "flight-path", "systems", "metrics", "gear", "external_reactions", "output")
_PROPERTY_RE = re.compile(r"^(%s)/[A-Za-z0-9_\-\[\]/{}.]+$" % "|".join(
    re.escape(r) for r in PROPERTY_ROOTS))
#: Names of JSBSim's customary units: a name with one of these outside the JSBSim room means
#: something there speaks feet, pounds or slugs.
_IMPERIAL_NAMES = {"FT_M", "IN_M", "LB_KG", "LBF_N", "PSF_PA", "SLUG_FT3_KG_M3"}

#: Literals that only ``guidance/units.py`` may hold, with what they are.
_CONSTANT_LITERALS = {0.3048: "FT_M", 9.80665: "G0_M_S2", 6378137.0: "WGS84_A_M",
                      298.257223563: "1 / WGS84_F", 0.45359237: "LB_KG", 0.0254: "IN_M",
                      4.4482216152605: "LBF_N"}


def _sources(*roots: Path):
    for r in roots:
        for f in sorted(r.rglob("*.py")):
            yield f, ast.parse(f.read_text(encoding="utf-8"), filename=str(f))


def _strings(tree: ast.AST):
    """Every string constant, and every f-string's literal head (``f"fcs/{s}-cmd"`` → ``fcs/``)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            head = "".join(v.value for v in node.values
                           if isinstance(v, ast.Constant) and isinstance(v.value, str))
            first = node.values[0] if node.values else None
            if isinstance(first, ast.Constant) and isinstance(first.value, str):
                yield node.lineno, head.replace(" ", "") + "x"
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield node.lineno, node.value


def _docstring_lines(tree: ast.AST) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = getattr(node, "body", [])
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                lines.add(body[0].value.lineno)
    return lines


def property_strings(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, text) of every string that is a JSBSim property path (docstrings excepted)."""
    doc = _docstring_lines(tree)
    return [(ln, s) for ln, s in _strings(tree) if ln not in doc and _PROPERTY_RE.match(s)]


def jsbsim_speakers(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, what) of every ``import jsbsim`` and every customary-unit name used."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, f"import {a.name}") for a in node.names
                    if a.name.split(".")[0] == "jsbsim"]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] == "jsbsim":
                out.append((node.lineno, f"from {node.module} import"))
        elif isinstance(node, ast.Name) and node.id in _IMPERIAL_NAMES:
            out.append((node.lineno, node.id))
        elif isinstance(node, ast.alias) and node.name in _IMPERIAL_NAMES:
            out.append((getattr(node, "lineno", 0), node.name))
    return out


def stray_constants(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, what) of every unit-conversion literal and ``pi/180``-style expression."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, float) \
                and node.value in _CONSTANT_LITERALS:
            out.append((node.lineno, f"{node.value!r} (use guidance.units."
                                     f"{_CONSTANT_LITERALS[node.value]})"))
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
            def is_pi(n):
                return (isinstance(n, ast.Attribute) and n.attr == "pi") or (
                    isinstance(n, ast.Name) and n.id == "pi")

            def is_180(n):
                return isinstance(n, ast.Constant) and n.value in (180, 180.0)
            left, right = node.left, node.right
            # math.pi / 180, (x * math.pi) / 180, 180 / math.pi
            if (is_180(right) and (is_pi(left) or (isinstance(left, ast.BinOp)
                                                  and (is_pi(left.left) or is_pi(left.right))))
                    or (is_180(left) and is_pi(right))):
                out.append((node.lineno, "pi/180 written out (use guidance.units.DEG2RAD or "
                                         "RAD2DEG)"))
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, ast.Name) and t.id == "DEG":
                    out.append((node.lineno, "a module-level DEG (ambiguous: use DEG2RAD or "
                                             "RAD2DEG)"))
    return out


def _where(f: Path, hits) -> list[str]:
    return [f"{f.relative_to(ROOT)}:{ln}: {what}" for ln, what in hits]


# ------------------------------------------------------------------------------ the checks
def test_no_property_string_outside_the_jsbsim_subpackage():
    bad = []
    for f, tree in _sources(*(ROOT / p for p in PACKAGES), ROOT / "benchmarks"):
        if JSBSIM_ROOM in f.parents:
            continue
        bad += _where(f, property_strings(tree))
    assert not bad, "JSBSim property strings outside harness/jsbsim/:\n" + "\n".join(bad)


def test_no_jsbsim_import_or_feet_outside_the_jsbsim_subpackage():
    bad = []
    for f, tree in _sources(*(ROOT / p for p in PACKAGES)):
        if JSBSIM_ROOM in f.parents or f == UNITS:
            continue
        bad += _where(f, jsbsim_speakers(tree))
    assert not bad, "JSBSim or customary units outside harness/jsbsim/:\n" + "\n".join(bad)


def test_each_constant_is_defined_once():
    bad = []
    for f, tree in _sources(*(ROOT / p for p in PACKAGES), ROOT / "benchmarks"):
        if f == UNITS:
            continue
        bad += _where(f, stray_constants(tree))
    assert not bad, "constants written outside guidance/units.py:\n" + "\n".join(bad)


def test_wrap_pi_and_surfaces_are_defined_once():
    defs: dict[str, list[str]] = {"wrap_pi": [], "SURFACES": []}
    for f, tree in _sources(*(ROOT / p for p in PACKAGES)):
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and node.name in ("wrap_pi", "_wrap_pi"):
                defs["wrap_pi"].append(str(f.relative_to(ROOT)))
            if isinstance(node, ast.Assign) and any(
                    isinstance(t, ast.Name) and t.id == "SURFACES" for t in node.targets):
                defs["SURFACES"].append(str(f.relative_to(ROOT)))
    assert defs["wrap_pi"] == ["guidance/units.py"], defs["wrap_pi"]
    assert defs["SURFACES"] == ["harness/jsbsim/adapter.py"], defs["SURFACES"]


# ------------------------------------------------------------------- the checks can fail
@pytest.mark.parametrize("code", [
    'x = fdm["fcs/aileron-cmd-rad"]',
    'io.set("ic/terrain-elevation-ft", 3.0)',
    'n = f"fcs/{s}-actuator/malfunction/fail_stuck"',
])
def test_property_check_catches_a_planted_property_string(code):
    assert property_strings(ast.parse(code))


def test_property_check_ignores_plain_paths_and_docstrings():
    code = '"""Reads fcs/aileron-pos-rad."""\np = "runs/straight_500m"\nq = "a/b"\n'
    assert property_strings(ast.parse(code)) == []


@pytest.mark.parametrize("code", ["import jsbsim", "from jsbsim import FGFDMExec",
                                  "from guidance.units import FT_M", "h = alt / FT_M"])
def test_speaker_check_catches_a_planted_import_or_unit(code):
    assert jsbsim_speakers(ast.parse(code))


@pytest.mark.parametrize("code", ["d = math.pi / 180", "d = 180.0 / math.pi",
                                  "x = 3 * math.pi / 180", "h = 10 / 0.3048",
                                  "g = 9.80665", "DEG = 1.0"])
def test_constant_check_catches_a_planted_literal(code):
    assert stray_constants(ast.parse(code))

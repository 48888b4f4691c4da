"""Validation of law parameter sets: parameters are data, checked at the edge.

Every parameter dataclass declares its fields with :func:`param`, giving the allowed range;
:func:`validate` checks types and ranges and raises ValueError naming the source (file or
caller), the field and what was expected.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any



def param(default, lo=None, hi=None, *, lo_open=False, hi_open=False, doc=""):
    """A dataclass field with an allowed range ``[lo, hi]`` (ends open when asked)."""
    return dataclasses.field(default=default, metadata={
        "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "doc": doc})


#: Airframe constants a law may need, with their units: the harness reads them from the loaded
#: aircraft model (``harness.jsbsim.airframe.airframe_constants``) and fills the fields declared
#: with :func:`airframe_param` that a scenario does not set.
AIRFRAME_KEYS = {
    "mass_kg": "take-off mass, kg",
    "s_ref_m2": "wing reference area, m^2",
    "cl_alpha_per_rad": "lift-curve slope dCL/dalpha, 1/rad",
    "cl0": "lift coefficient at zero angle of attack",
}


def airframe_param(key: str, lo=None, hi=None, *, lo_open=False, hi_open=False, doc=""):
    """A dataclass field without a default, holding the airframe constant ``key``.

    ``key`` is one of :data:`AIRFRAME_KEYS`. A law's parameters never default to one
    airframe: the harness fills the field from the aircraft it flies (a direct caller of
    :func:`build` gives it). Use in a ``kw_only`` dataclass (the field has no default).
    """
    if key not in AIRFRAME_KEYS:
        raise ValueError(f"airframe_param: key must be one of {sorted(AIRFRAME_KEYS)}, got {key!r}")
    return dataclasses.field(metadata={
        "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open,
        "doc": doc or AIRFRAME_KEYS[key], "airframe": key})


def airframe_fields(params_type: type) -> dict[str, str]:
    """Field name -> airframe key of the fields declared with :func:`airframe_param`."""
    return {f.name: f.metadata["airframe"] for f in dataclasses.fields(params_type)
            if "airframe" in f.metadata}


def _range_text(md) -> str:
    lo, hi = md.get("lo"), md.get("hi")
    left = "(" if md.get("lo_open") else "["
    right = ")" if md.get("hi_open") else "]"
    return f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"


def _fail(source: str, field: str, expected: str, got: str) -> None:
    """Raise in the one error format of every file the project reads (the harness's config
    engine writes the same): ``<source>: field '<field>': expected <...>, got <...>``."""
    raise ValueError(f"{source}: field '{field}': expected {expected}, got {got}")


def validate(obj, source: str, table: str = "") -> None:
    """Check every field of a parameter dataclass instance; raise ValueError if one is bad.

    ``source`` names the file (or caller), ``table`` the dotted table the fields live in (e.g.
    ``guidance.params``); the message names ``table.field``.
    """
    name = type(obj).__name__
    prefix = f"{table}." if table else ""
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        where = f"{prefix}{f.name}"
        if isinstance(f.default, bool):
            if not isinstance(v, bool):
                _fail(source, where, f"true or false ({name}.{f.name})", repr(v))
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            _fail(source, where, f"a number ({name}.{f.name})", f"{type(v).__name__} {v!r}")
        if not math.isfinite(v):
            _fail(source, where, f"a finite number ({name}.{f.name})", repr(v))
        md = f.metadata
        lo, hi = md.get("lo"), md.get("hi")
        bad_lo = lo is not None and (v <= lo if md.get("lo_open") else v < lo)
        bad_hi = hi is not None and (v >= hi if md.get("hi_open") else v > hi)
        if bad_lo or bad_hi:
            _fail(source, where, f"a value in {_range_text(md)} ({name}.{f.name})", repr(v))
    check = getattr(obj, "check", None)
    if check is not None:
        msg = check()
        if msg:
            _fail(source, table or name, f"parameters {name} accepts", msg)


def build(params_type: type, values: dict, source: str, table: str = "") -> Any:
    """Build ``params_type`` from a mapping; unknown keys and bad values raise ValueError
    (``source`` the file, ``table`` the dotted table, as in :func:`validate`)."""
    prefix = f"{table}." if table else ""
    if not isinstance(values, dict):
        _fail(source, table or params_type.__name__, "a mapping of parameter name to value",
              type(values).__name__)
    names = {f.name: f for f in dataclasses.fields(params_type)}
    unknown = sorted(set(values) - set(names))
    if unknown:
        _fail(source, f"{prefix}{unknown[0]}", f"a known parameter of {params_type.__name__} "
              f"(one of {', '.join(sorted(names))})", f"unknown parameter(s) {unknown}"
              + (" (if they are another law's: with a new guidance.law, --set 'guidance.params={}' "
                 "starts from the new law's defaults)" if table.endswith("params") else ""))
    missing = [f.name for f in dataclasses.fields(params_type)
               if f.name not in values and f.default is dataclasses.MISSING
               and f.default_factory is dataclasses.MISSING]
    if missing:
        air = [m for m in missing if m in airframe_fields(params_type)]
        note = (f"; {', '.join(air)} are airframe constants, filled by the harness from the "
                "aircraft model (give them when building the parameters directly)" if air else "")
        _fail(source, f"{prefix}{missing[0]}", f"a value (a parameter of "
              f"{params_type.__name__} without a default){note}", f"nothing for {missing}")
    kw = {}
    for k, v in values.items():
        if isinstance(names[k].default, bool):
            kw[k] = v
        elif isinstance(v, int) and not isinstance(v, bool):
            kw[k] = float(v)
        else:
            kw[k] = v
    obj = params_type.__new__(params_type)
    # build without __post_init__ so that the error names the caller's source
    for f in dataclasses.fields(params_type):
        object.__setattr__(obj, f.name, kw.get(f.name, f.default))
    validate(obj, source, table)
    return params_type(**kw)


class Checked:
    """Mixin: validate on construction (source = the class name)."""

    def __post_init__(self):
        validate(self, f"<{type(self).__name__}>")

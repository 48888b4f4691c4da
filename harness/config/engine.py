"""The TOML-to-dataclass engine shared by scenario and sweep files.

A schema is a tree of frozen dataclasses; each field's type annotation says what the file may
hold and its metadata (:func:`check`, :func:`fpos`, :func:`frange`, ...) the range. :func:`build`
turns a parsed TOML table into the dataclass, rejecting unknown keys and out-of-range values
with a :class:`ConfigError` whose message names the file, the dotted field and what was
expected, in one format for every file the project reads::

    scenarios/x.toml: field 'initial.ye_m': expected a finite number, got str 'abc'

Angles: a field whose name ends in ``_rad`` (``_rad_s``) is written in the file either so or
with ``_deg`` (``_deg_s``) instead, and stored in radians; the message shows a degree value,
and its range, in degrees.
"""
from __future__ import annotations

import copy
import functools
import math
import os
import re
import tomllib
import types
import typing
from collections.abc import Mapping
from dataclasses import MISSING, field, fields, is_dataclass
from pathlib import Path
from typing import Any, Literal

from guidance.units import RAD2DEG


#: What ``--set key=value`` takes as a string when the value is not TOML.
_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-:/]*")


class ConfigError(ValueError):
    """A file or override is invalid; the message names file, field and expectation."""


def check(pred, expected: str) -> dict:
    """Field metadata: a predicate on the converted value and a description of what it wants."""
    return {"check": pred, "expected": expected}


def positive(v) -> bool:
    return v > 0


def nonneg(v) -> bool:
    return v >= 0


def finite(v) -> bool:
    return math.isfinite(v)


def fpos(default=MISSING, **kw):
    return field(default=default, metadata=check(lambda v: math.isfinite(v) and v > 0,
                                                   "a finite number > 0"), **kw)


def fnonneg(default=MISSING):
    return field(default=default, metadata=check(lambda v: math.isfinite(v) and v >= 0,
                                                   "a finite number >= 0"))


def ffinite(default=MISSING):
    return field(default=default, metadata=check(finite, "a finite number"))


def frange(lo: float, hi: float, default=MISSING):
    """A field in [lo, hi] (the range is kept, so that a degree field can show it in degrees)."""
    md = check(lambda v: lo <= v <= hi, f"a number in [{lo}, {hi}]")
    md["range"] = (lo, hi)
    return field(default=default, metadata=md)


def deg_key(rad_key: str) -> str | None:
    """The degree spelling of a radian field name (``chie_rad`` → ``chie_deg``), or None."""
    for suffix, deg in (("_rad_s", "_deg_s"), ("_rad", "_deg")):
        if rad_key.endswith(suffix):
            return rad_key[: -len(suffix)] + deg
    return None


class Ctx:
    """Where a table comes from, and the error class its failures raise."""

    def __init__(self, file: str, error: type[ConfigError] = ConfigError):
        self.file = file
        self.error = error

    def fail(self, path: str, expected: str, got: str) -> typing.NoReturn:
        """Raise the context's error: ``<file>: field '<path>': expected <..>, got <..>``."""
        raise self.error(f"{self.file}: field '{path}': expected {expected}, got {got}")


def _describe(v: Any) -> str:
    return f"{type(v).__name__} {v!r}"


def plain(v: Any) -> Any:
    """``v`` with numpy scalars and arrays (and tuples) made the Python values TOML gives:
    ``np.int64(3)`` -> 3, ``np.arange(3)`` -> [0, 1, 2], recursively through tables and
    arrays; anything else unchanged (a notebook's loop variables are numpy's)."""
    if type(v).__module__ == "numpy" and hasattr(v, "tolist"):
        return v.tolist()
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    return v


def convert(tp: Any, raw: Any, path: str, ctx: Ctx, base: Any = None) -> Any:
    """Convert one raw TOML value to the annotated type, or fail naming the field."""
    if type(raw).__module__ == "numpy":
        raw = plain(raw)
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        if raw is None:
            return None
        if len(inner) == 1:
            return convert(inner[0], raw, path, ctx, base)
        for alt in inner:      # the first alternative that accepts the value
            try:
                return convert(alt, raw, path, ctx, base)
            except ConfigError:
                continue
        ctx.fail(path, " or ".join(getattr(a, "__name__", str(a)) for a in inner), _describe(raw))
    if origin is Literal:
        if raw not in args:
            ctx.fail(path, "one of " + ", ".join(repr(a) for a in args), _describe(raw))
        return raw
    if origin is tuple:
        if not isinstance(raw, list):
            ctx.fail(path, "an array", _describe(raw))
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(convert(args[0], r, f"{path}.{i}", ctx) for i, r in enumerate(raw))
        if len(raw) != len(args):
            ctx.fail(path, f"an array of {len(args)} values", f"{len(raw)} values")
        return tuple(convert(a, r, f"{path}.{i}", ctx) for i, (a, r) in enumerate(zip(args, raw)))
    if origin in (Mapping, dict):
        if not isinstance(raw, dict):
            ctx.fail(path, "a table", _describe(raw))
        for k, v in raw.items():
            if isinstance(v, (dict, list)) or not isinstance(v, (int, float, bool, str)):
                ctx.fail(f"{path}.{k}", "a number, boolean or string", _describe(v))
            if isinstance(v, float) and not math.isfinite(v):
                ctx.fail(f"{path}.{k}", "a finite number", repr(v))
        return dict(raw)
    from_config = getattr(tp, "from_config", None)
    if from_config is not None:   # a table whose keys come from a registry (the sensors)
        if not isinstance(raw, dict):
            ctx.fail(path, f"a table ([{path}])", _describe(raw))
        return from_config(raw, path, ctx, base)
    if is_dataclass(tp):
        if not isinstance(raw, dict):
            ctx.fail(path, f"a table ([{path}])", _describe(raw))
        return build(tp, raw, path, ctx, base)
    if tp is float:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            ctx.fail(path, "a number", _describe(raw))
        try:
            return float(raw)
        except OverflowError:      # an integer of more digits than a float holds
            ctx.fail(path, "a number within +-1.8e308", f"an integer of {len(str(raw))} digits")
    if tp is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            ctx.fail(path, "an integer", _describe(raw))
        return raw
    if tp is bool:
        if not isinstance(raw, bool):
            ctx.fail(path, "true or false", _describe(raw))
        return raw
    if tp is str:
        if not isinstance(raw, str):
            ctx.fail(path, "a string", _describe(raw))
        return raw
    raise TypeError(f"schema type {tp!r} not handled")  # a bug in this module, not in a file


@functools.cache
def _type_hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints(cls)``, worked out once per class (it evaluates every
    annotation's string anew each call: 45 % of loading a scenario, which a sweep does for
    each of its runs before flying). The dict is shared: read it, never change it."""
    return typing.get_type_hints(cls)


def build(cls: type, raw: dict, prefix: str, ctx: Ctx, base: Any = None) -> Any:
    """Build dataclass ``cls`` from table ``raw``, validating every key.

    Keys the table does not give take their value from ``base`` (the default instance of a
    nested table) when there is one, else from the field's default.
    """
    hints = _type_hints(cls)
    flds = {f.name: f for f in fields(cls)}
    raw = dict(raw)

    shown_as: dict[str, str] = {}
    written_deg: dict[str, Any] = {}        # the degree value as the file wrote it
    # degree spelling: a _deg key becomes the _rad field
    for rad_key in flds:
        dk = deg_key(rad_key)
        if dk is None or dk not in raw or dk in flds:
            continue
        p = f"{prefix}.{dk}" if prefix else dk
        if rad_key in raw:
            ctx.fail(p, f"either {dk} or {rad_key}, not both", "both")
        v = raw.pop(dk)
        written_deg[rad_key] = v
        if isinstance(v, list) and all(isinstance(x, (int, float)) and
                                       not isinstance(x, bool) for x in v):
            raw[rad_key] = [math.radians(x) for x in v]
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            ctx.fail(p, "a number (or an array of numbers)", _describe(v))
        else:
            raw[rad_key] = math.radians(v)
        shown_as[rad_key] = dk
    unknown = sorted(set(raw) - set(flds))
    if unknown:
        k = unknown[0]
        p = f"{prefix}.{k}" if prefix else k
        known = sorted(set(flds) | {deg_key(n) for n in flds if deg_key(n)})
        ctx.fail(p, f"a known key (one of {', '.join(known)})", f"unknown key {k!r}")
    kwargs = {}
    for name, f in flds.items():
        key = shown_as.get(name, name)
        p = f"{prefix}.{key}" if prefix else key
        if name not in raw:
            if base is not None:
                kwargs[name] = getattr(base, name)
            elif f.default is MISSING and f.default_factory is MISSING:
                ctx.fail(p, "a value (this field is required)", "nothing")
            continue
        sub_base = None
        if base is not None:
            sub_base = getattr(base, name)
        elif f.default is not MISSING:
            sub_base = f.default
        elif f.default_factory is not MISSING:
            sub_base = f.default_factory()
        if not (is_dataclass(sub_base) or hasattr(sub_base, "config_table")):
            sub_base = None
        v = convert(hints[name], raw[name], p, ctx, sub_base)
        chk = f.metadata.get("check")
        if chk is not None and v is not None:
            if isinstance(v, float) and not math.isfinite(v):
                ctx.fail(p, f.metadata["expected"], repr(v))
            if not chk(v):
                expected = f.metadata["expected"]
                if name in shown_as and not isinstance(v, tuple):
                    # the file gave degrees: say the value and the range in degrees
                    shown = f"{v * RAD2DEG:.6g} deg"
                    rng = f.metadata.get("range")
                    if rng is not None:
                        expected = (f"a number in [{rng[0] * RAD2DEG:.6g}, "
                                    f"{rng[1] * RAD2DEG:.6g}] deg")
                elif name.endswith("_rad") and not isinstance(v, tuple):
                    shown = f"{v!r} rad ({v * RAD2DEG:.6g} deg)"
                else:
                    shown = v
                ctx.fail(p, expected, str(shown))
        kwargs[name] = v
    try:
        obj = cls(**kwargs)
    except (ValueError, TypeError) as exc:   # the component's own checks (e.g. a sensor's)
        # "Params.field must be ..." names one field: report it at that field's path. A
        # TypeError is a user component's check too (its __post_init__), said as one
        m = re.match(r"^\w+\.(\w+)[ :]", str(exc))
        where = prefix or "<top level>"
        said_deg = ""
        if m and (m.group(1) in flds or m.group(1) in kwargs):
            key = shown_as.get(m.group(1), m.group(1))
            where = f"{prefix}.{key}" if prefix else key
            if m.group(1) in written_deg:     # the component checks radians; the file wrote
                w = written_deg[m.group(1)]   # degrees: say what it wrote, in its unit
                said_deg = (f" (the file's {key} = {w!r} deg; the component checks its "
                            f"{m.group(1)} in rad)")
        got = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
        ctx.fail(where, "values the component accepts", got + said_deg)
    hook = getattr(obj, "_validate", None)
    if hook is not None:
        def err(sub: str, expected: str, got: str) -> None:
            full = sub if (not prefix or sub.startswith(prefix + ".")) else f"{prefix}.{sub}"
            ctx.fail(full, expected, got)
        hook(err)
    return obj


def parse_override(item: str, error: type[ConfigError] = ConfigError) -> tuple[str, Any]:
    """Parse ``key=value``: the value in TOML syntax, or a bare word taken as a string.

    A bare word is letters, digits and ``_ . - : /`` (``straight_108m``, ``milspec``,
    ``mypkg.mylaw:my_law``); anything else must be valid TOML (``[1, 2]``, ``"a b"``,
    ``{c1 = 0.9}``), so that a typo such as ``[1,`` is an error, not a string.
    """
    if "=" not in item:
        raise error(f"--set {item!r}: expected key=value")
    key, text = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise error(f"--set {item!r}: expected a dotted key such as sim.seed")
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError as exc:
        if not _BARE_WORD.fullmatch(text):
            raise error(f"--set {item!r}: expected a TOML value for {key!r} (a number, "
                        f"true/false, \"a string\", [an, array] or a bare word), got "
                        f"{text!r} ({exc})") from None
        value = text
    return key, value


def apply_overrides(raw: dict, overrides: Mapping[str, Any] | None, file: str,
                    error: type[ConfigError] = ConfigError) -> dict:
    """Return a copy of the raw table with dotted-path overrides applied.

    A path element that is an integer indexes an array (``mission.waypoints.1.east_m``).
    Whether the resulting key is valid is checked afterwards, exactly as for the file.
    """
    out = copy.deepcopy(raw)
    for key, value in (overrides or {}).items():
        if not isinstance(key, str):
            raise error(f"{file}: override {key!r}: expected a dotted field name "
                        f"(e.g. 'sim.seed'), got {type(key).__name__} {key!r}")
        value = plain(value)
        parts = key.split(".")
        node: Any = out
        for i, part in enumerate(parts[:-1]):
            where = ".".join(parts[: i + 1])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise error(f"{file}: override '{key}': '{where}' is not an index "
                                        f"of an array of {len(node)}")
                node = node[int(part)]
            elif isinstance(node, dict):
                node = node.setdefault(part, {})
                if not isinstance(node, (dict, list)):
                    raise error(f"{file}: override '{key}': '{where}' is a value, "
                                        f"not a table")
            else:
                raise error(f"{file}: override '{key}': '{where}' is not a table")
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise error(f"{file}: override '{key}': '{last}' is not an index of "
                                    f"an array of {len(node)}")
            node[int(last)] = value
        else:
            node[last] = value
    return out


def read_toml(path: Path, error: type[ValueError]) -> dict:
    """Read a TOML file; any failure raises ``error`` naming the file (scenarios, sweeps):
    a syntax error, bytes that are not UTF-8, or a file that cannot be read."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise error(f"{path}: cannot read the file: {exc.strerror or exc}") from None
    if data.startswith(b"\xef\xbb\xbf"):       # a UTF-8 byte-order mark (Windows editors):
        data = data[3:]                          # "Invalid statement (at line 1, column 1)"
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a UTF-8 text file (byte {exc.start}: "
                    f"{data[exc.start:exc.start + 1]!r}); expected a TOML file") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None


def to_plain(obj: Any) -> Any:
    """The scenario as plain JSON-able data (radians as stored), for ``run.json``."""
    table = getattr(obj, "config_table", None)
    if table is not None and not isinstance(obj, type):   # built by from_config
        return to_plain(table())
    if is_dataclass(obj):
        return {f.name: to_plain(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, Mapping):
        return {k: to_plain(v) for k, v in obj.items()}
    if isinstance(obj, tuple):
        return [to_plain(v) for v in obj]
    return obj


def path_argument(name: str, value: Any, *, optional: bool = False,
                  what: str = "a folder's path") -> Path | None:
    """``value`` as a Path with ``~`` expanded, or a TypeError naming the API argument
    ``name`` when it is not a path (str or ``os.PathLike``): Python's own "expected str,
    bytes or os.PathLike object" names neither the argument nor what it is for. A ``~`` left
    as it was made a folder named ``~`` in the working directory, and pyarrow, which does
    expand it, then wrote the telemetry elsewhere and failed."""
    if value is None and optional:
        return None
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name} is {what} (str or Path){' or None' if optional else ''}, "
                        f"got {type(value).__name__} {value!r}")
    return Path(value).expanduser()


_NAMED_FIELDS = re.compile(r"fields? ('[^']+'(?:, '[^']+')*)")


def overridden_fields(message: str, overrides: Mapping[str, Any] | None) -> list[str]:
    """The override keys behind the fields an error ``message`` names (``field 'a.b'``,
    ``fields 'a', 'b'``): a key equal to a named field, a table above it or a field inside it.

    A scenario's errors name the file and the field; a field given by ``--set`` (or an API or
    sweep override) is then the user's typing, not the file's, and the message should say so.
    """
    if not overrides:
        return []
    named = [f for m in _NAMED_FIELDS.finditer(message)
             for f in re.findall(r"'([^']+)'", m.group(1))]
    keys = [str(k) for k in overrides]
    return [k for k in keys
            if any(k == f or f.startswith(k + ".") or k.startswith(f + ".") for f in named)]


def overridden_note(message: str, overrides: Mapping[str, Any] | None, by: str) -> str:
    """" (k was given by <by>, not by the scenario file)" for the :func:`overridden_fields`
    of ``message``; "" when it names none."""
    given = overridden_fields(message, overrides)
    if not given:
        return ""
    return (f" ({', '.join(given)} {'was' if len(given) == 1 else 'were'} given by {by}, "
            "not by the scenario file)")

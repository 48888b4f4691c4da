"""One registry of guidance laws, and how a scenario's ``guidance.law`` string finds a law.

A law is a :class:`LawSpec`: its pure function, its parameter dataclass (validated by
:mod:`guidance.laws.params` as the built-ins are), the axes it commands, the thesis equation
and its sliding surface (or none). :func:`resolve_law` turns a name into a spec, in order:

1. a name in :data:`LAWS`: the built-ins and anything added with :func:`register_law`;
2. a name published by an installed distribution in the entry-point group
   :data:`ENTRY_POINT_GROUP` (``[project.entry-points."yak54_harness.laws"]``);
3. an import path ``"package.module:attr"`` of a :class:`LawSpec`, or of a function
   decorated with :func:`law`.

Registration with :func:`register_law` lives in one process only; a sweep's worker processes
load the scenario themselves, so a law that must fly in a sweep is named by import path or
entry point.
"""
from __future__ import annotations

import dataclasses
import functools
import importlib
from dataclasses import dataclass
from pathlib import Path
from importlib import metadata
from typing import Any, Callable

from .surface import SlidingSurface, VerticalSurface

#: Entry-point group through which installed packages publish laws.
ENTRY_POINT_GROUP = "yak54_harness.laws"
#: The axes a law may command.
AXES = frozenset({"lateral", "longitudinal"})


@dataclass(frozen=True)
class LawSpec:
    """A guidance law: the one contract every law, built-in or user, satisfies.

    Attributes
    ----------
    name : str
        Registry key (letters, digits, ``_``, ``-``, ``.``; no ``:``).
    params_type : type
        Frozen dataclass of the law's parameters, fields declared with
        :func:`guidance.laws.params.param` (ranges) and
        :func:`guidance.laws.params.airframe_param` (constants the harness fills from the
        aircraft model).
    fn : callable
        Pure function ``(PathErrors, MeasuredMotion, params) -> GuidanceCommand``.
    axes : frozenset of str
        ``{"lateral"}``, ``{"longitudinal"}`` or both.
    equation : str
        Equation(s) implemented, e.g. ``"(6.34)"``.
    surface : callable or None
        ``surface(params) -> SlidingSurface | None``: the lateral sliding surface s1 = 0 of the
        law with these parameters; None for a law without one (PD, Park's L1).
    memory : callable or None
        ``memory(errors, motion, params, dt_s) -> params``: for a law with an internal state
        (ArduPilot's cross-track integrator), the parameter set it flies at this step, the
        state advanced by the ``dt_s`` since its previous step (0 at the first); the state is
        a field of the parameter dataclass, so the law itself stays a pure function. None
        (most laws): the parameters never change in a run.
    vertical_surface : callable or None
        ``vertical_surface(params) -> VerticalSurface | None``: the vertical sliding surface
        s2 = 0 of (5.5) of the law with these parameters; None for a law without one.
    """

    name: str
    params_type: type
    fn: Callable[..., Any]
    axes: frozenset
    equation: str = ""
    surface: Callable[[Any], SlidingSurface | None] | None = None
    memory: Callable[..., Any] | None = None
    vertical_surface: Callable[[Any], VerticalSurface | None] | None = None

    def __post_init__(self):
        object.__setattr__(self, "axes", frozenset(self.axes))
        problem = _spec_problem(self)
        if problem:
            raise ValueError(f"LawSpec {self.name!r}: {problem}")

    @property
    def import_path(self) -> str:
        """``module:qualname`` of the law's function (where its code is)."""
        return f"{self.fn.__module__}:{self.fn.__qualname__}"

    def sliding_surface(self, params) -> SlidingSurface | None:
        """The declared lateral sliding surface for ``params``, or None."""
        return self._declared(self.surface, "surface", SlidingSurface, params)

    def vertical_sliding_surface(self, params) -> VerticalSurface | None:
        """The declared vertical sliding surface for ``params``, or None."""
        return self._declared(self.vertical_surface, "vertical_surface", VerticalSurface,
                              params)

    def _declared(self, fn, field: str, kind: type, params):
        """``fn(params)`` checked to be a ``kind`` or None (None when no ``fn``)."""
        if fn is None:
            return None
        s = fn(params)
        if s is not None and not isinstance(s, kind):
            raise ValueError(f"law {self.name!r}: {field}() must return a {kind.__name__} "
                             f"or None, got {type(s).__name__}")
        return s

    def describe(self, params=None) -> dict[str, Any]:
        """Plain description for run.json: name, import path, equation, axes, surfaces."""
        surf = self.sliding_surface(params) if params is not None else None
        vsurf = self.vertical_sliding_surface(params) if params is not None else None
        return {"name": self.name, "import_path": self.import_path, "equation": self.equation,
                "axes": sorted(self.axes), "params_type": (f"{self.params_type.__module__}."
                                                           f"{self.params_type.__qualname__}"),
                "sliding_surface": None if surf is None else surf.to_dict(),
                "vertical_sliding_surface": None if vsurf is None else vsurf.to_dict()}


def _spec_problem(spec: LawSpec) -> str:
    if not isinstance(spec.name, str) or not spec.name or ":" in spec.name:
        return "name must be a non-empty string without ':'"
    if not (isinstance(spec.params_type, type) and dataclasses.is_dataclass(spec.params_type)):
        return f"params_type must be a dataclass, got {spec.params_type!r}"
    if not callable(spec.fn):
        return f"fn must be callable, got {spec.fn!r}"
    if not spec.axes or not spec.axes <= AXES:
        return f"axes must be a non-empty subset of {sorted(AXES)}, got {sorted(spec.axes)}"
    if spec.surface is not None and not callable(spec.surface):
        return f"surface must be callable or None, got {spec.surface!r}"
    if spec.memory is not None and not callable(spec.memory):
        return f"memory must be callable or None, got {spec.memory!r}"
    if spec.vertical_surface is not None and not callable(spec.vertical_surface):
        return f"vertical_surface must be callable or None, got {spec.vertical_surface!r}"
    return ""


#: name -> spec: the built-ins (filled by :mod:`guidance.laws`) and registered laws.
LAWS: dict[str, LawSpec] = {}


def register_law(spec: LawSpec | Callable, *, replace: bool = False) -> LawSpec:
    """Add a law to :data:`LAWS` (a LawSpec, or a function decorated with :func:`law`).

    A name already registered is refused unless ``replace``; built-in names are never replaced.
    """
    spec = _as_spec(spec, where=repr(spec))
    old = LAWS.get(spec.name)
    if old is not None and old is not spec:
        if not replace or old.fn.__module__.startswith("guidance.laws."):
            raise ValueError(f"guidance law {spec.name!r} is already registered "
                             f"({old.import_path})")
    LAWS[spec.name] = spec
    return spec


def law(params_type: type, *, axes, equation: str = "",
        surface: Callable[[Any], SlidingSurface | None] | None = None,
        name: str | None = None,
        vertical_surface: Callable[[Any], VerticalSurface | None] | None = None,
        memory: Callable[..., Any] | None = None) -> Callable:
    """Decorator: declare a function as a guidance law (its spec is ``fn.law_spec``).

    >>> @law(MyParams, axes={"lateral"}, equation="my (1)", surface=None)   # doctest: +SKIP
    ... def my_law(errors, motion, params): ...

    The function can then be named by import path (``"mymod:my_law"``) in a scenario, or
    passed to :func:`register_law`. ``memory`` is :attr:`LawSpec.memory`: a law with a state
    (an integrator) keeps it in a field of its parameters, advanced by ``memory``.
    """
    def deco(fn):
        fn.law_spec = LawSpec(name or fn.__name__, params_type, fn, frozenset(axes), equation,
                              surface, memory=memory, vertical_surface=vertical_surface)
        return fn
    return deco


def _as_spec(obj: Any, *, where: str) -> LawSpec:
    if isinstance(obj, LawSpec):
        return obj
    spec = getattr(obj, "law_spec", None)
    if isinstance(spec, LawSpec):
        return spec
    raise ValueError(f"{where} is a {type(obj).__name__}, not a guidance law: expected a "
                     "guidance.laws.LawSpec or a function decorated with guidance.laws.law(...)")


@functools.lru_cache(maxsize=1)
def _entry_points() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def import_failure(exc: BaseException, mod_name: str) -> str:
    """Why importing the user's module ``mod_name`` failed, in one line: not found (its
    folder not on ``PYTHONPATH``), an import of its own that failed, or the error its code
    raised, with the file and line (a SyntaxError, a NameError, ...)."""
    if isinstance(exc, ImportError):
        missing = getattr(exc, "name", None)
        if missing and not (mod_name == missing or mod_name.startswith(missing + ".")):
            return (f"it imports {missing!r}, which cannot be imported ({exc}); install it, "
                    "or put its folder on PYTHONPATH")
        return f"cannot import {mod_name!r} ({exc}); is its folder on PYTHONPATH?"
    if isinstance(exc, SystemExit):      # the command ended silently with its code
        return f"importing {mod_name!r} called sys.exit({exc.code!r})"
    if isinstance(exc, SyntaxError):
        return (f"importing {mod_name!r} raised SyntaxError: {exc.msg} "
                f"[at {Path(exc.filename or '?').name}:{exc.lineno}]")
    import traceback
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if "importlib" not in f.filename]
    at = f" [at {Path(frames[-1].filename).name}:{frames[-1].lineno}]" if frames else ""
    return f"importing {mod_name!r} raised {type(exc).__name__}: {exc}{at}"


def _import(path: str, source: str) -> Any:
    mod_name, _, attr = path.partition(":")
    if not mod_name or not attr:
        raise ValueError(f"{source}: guidance law {path!r}: an import path is 'module:attribute'")
    try:
        obj = importlib.import_module(mod_name)
    except (Exception, SystemExit) as exc:    # noqa: BLE001 - the user's module, one line
        raise ValueError(f"{source}: guidance law {path!r}: "
                         f"{import_failure(exc, mod_name)}") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(f"{source}: guidance law {path!r}: module {mod_name!r} has no "
                             f"attribute {attr!r}") from None
    return obj


def resolve_law(name: str, *, source: str = "<law>") -> LawSpec:
    """The LawSpec a scenario's ``guidance.law`` names; ValueError naming ``source`` if none.

    See the module docstring for the order: registry, entry points, import path.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"{source}: guidance law must be a non-empty string, got {name!r}")
    if name in LAWS:
        return LAWS[name]
    eps = _entry_points()
    if name in eps:
        try:
            obj = eps[name].load()
        except (Exception, SystemExit) as exc:    # a broken plug-in: say which one
            raise ValueError(f"{source}: guidance law {name!r} (entry point "
                             f"{eps[name].value!r}) failed to load: {exc}") from None
        return _as_spec(obj, where=f"{source}: entry point {name!r} ({eps[name].value})")
    if ":" in name:
        return _as_spec(_import(name, source), where=f"{source}: guidance law {name!r}")
    raise ValueError(f"{source}: unknown guidance law {name!r}; expected one of {sorted(LAWS)}, "
                     f"an entry point of {ENTRY_POINT_GROUP!r} ({sorted(eps) or 'none installed'})"
                     ", or an import path 'module:function'")

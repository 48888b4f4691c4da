"""The decorator of the typed messages (:mod:`guidance.messages`, :mod:`harness.messages`).

``@message`` is ``@dataclass(frozen=True, slots=True)``: fields, defaults, ``repr``, ``eq``,
``hash``, ``dataclasses.replace`` and the refusal to set a field after construction are the
dataclass's own. Only its ``__init__`` is replaced by one with the same parameters and
defaults that stores each field through its slot's descriptor. The frozen dataclass's own
``__init__`` goes through ``object.__setattr__`` once per field, which costs 0.1 µs a field:
3.2 µs for the 31 fields of a :class:`~harness.messages.Truth`, built at 50 Hz, against 1.5 µs
this way (the same object, field for field). A class with a ``__post_init__``, a default
factory or a field outside ``__init__`` keeps the dataclass's ``__init__``.
"""
from __future__ import annotations

from dataclasses import MISSING, dataclass, fields


def message(cls):
    """``@dataclass(frozen=True, slots=True)`` with a faster, equivalent ``__init__``."""
    cls = dataclass(frozen=True, slots=True)(cls)
    fs = fields(cls)
    if (hasattr(cls, "__post_init__")
            or any(f.default_factory is not MISSING or not f.init or f.kw_only for f in fs)):
        return cls
    ns: dict[str, object] = {}
    params, body = [], []
    for f in fs:
        ns[f"_set_{f.name}"] = getattr(cls, f.name).__set__     # the slot's member descriptor
        if f.default is MISSING:
            params.append(f.name)
        else:
            ns[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
        body.append(f"    _set_{f.name}(self, {f.name})\n")
    exec(f"def __init__(self, {', '.join(params)}):\n{''.join(body)}", ns)
    init = ns["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__module__ = cls.__module__
    init.__annotations__ = {f.name: f.type for f in fs} | {"return": "None"}
    cls.__init__ = init
    return cls

"""@message (guidance.message): a frozen, slotted dataclass whose faster __init__ builds the
same object as the dataclass's own, for every message type of both packages."""
from __future__ import annotations

import dataclasses
import math
import pickle

import pytest

import guidance.messages as gm
import harness.messages as hm
from guidance.message import message

MESSAGES = [c for mod in (gm, hm) for c in vars(mod).values()
            if isinstance(c, type) and dataclasses.is_dataclass(c) and c.__module__ == mod.__name__]


def _reference(cls):
    """The same class built by the plain frozen, slotted dataclass (the expected object)."""
    ns = {"__annotations__": {f.name: f.type for f in dataclasses.fields(cls)}}
    ns.update({f.name: f.default for f in dataclasses.fields(cls)
               if f.default is not dataclasses.MISSING})
    return dataclasses.dataclass(frozen=True, slots=True)(type(cls.__name__, (), ns))


def test_every_message_type_is_a_frozen_slotted_dataclass():
    assert len(MESSAGES) >= 12
    for cls in MESSAGES:
        assert cls.__dataclass_params__.frozen and hasattr(cls, "__slots__"), cls


@pytest.mark.parametrize("cls", MESSAGES, ids=lambda c: c.__name__)
def test_the_fast_init_builds_what_the_dataclass_builds(cls):
    ref = _reference(cls)
    fs = dataclasses.fields(cls)
    required = [f for f in fs if f.default is dataclasses.MISSING]
    values = {f.name: 0.5 + i for i, f in enumerate(fs)}
    for kw in ({f.name: values[f.name] for f in required},            # defaults filled in
               values,                                                # every field by name
               ):
        a, b = cls(**kw), ref(**kw)
        for f in fs:
            x, y = getattr(a, f.name), getattr(b, f.name)
            assert x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)), f.name
    pos = cls(*values.values())                                       # positionally
    assert pos == cls(**values) and hash(pos) == hash(cls(**values))
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(pos, fs[0].name, 1.0)
    assert dataclasses.replace(pos, **{fs[0].name: -1.0}) == cls(**{**values, fs[0].name: -1.0})
    assert pickle.loads(pickle.dumps(pos)) == pos
    with pytest.raises(TypeError):
        cls(*values.values(), 1.0)                                    # one too many
    with pytest.raises(TypeError):
        cls(**values, not_a_field_m=1.0)
    if required:
        with pytest.raises(TypeError):
            cls()


def test_a_class_with_post_init_keeps_the_dataclass_init():
    @message
    class Checked:
        x_m: float

        def __post_init__(self):
            if self.x_m < 0.0:
                raise ValueError("x_m < 0")
    with pytest.raises(ValueError):
        Checked(-1.0)
    assert Checked(2.0).x_m == 2.0

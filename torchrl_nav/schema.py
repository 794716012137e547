"""Declared config keys: a type, a range or a set of choices per key, checked before any work.

Each module that reads keys declares them next to the code that uses them (an algorithm its
``algo.*`` keys, the training loop its run keys); ``check_section`` refuses an unknown key (naming
the nearest known one) and a value outside its declaration, in one sentence naming the key.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from torchrl_nav.errors import ConfigError


@dataclass(frozen=True)
class Key:
    """One key: ``kind`` is int, float, bool, str, list or dict; numbers may carry bounds
    (``gt``/``ge``/``lt``/``le``), strings ``choices``; ``nullable`` lets null through."""

    kind: str
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    choices: tuple = ()
    nullable: bool = False
    item: Key | None = None  # lists: every element is checked against it
    length: int | None = None  # lists of a fixed length
    doc: str = ""  # what null means, for the message

    def allowed(self) -> str:
        if self.kind == "bool":
            text = "it must be true or false"
        elif self.choices:
            text = f"choose one of {', '.join(map(str, self.choices))}"
        elif self.kind in ("int", "float"):
            what = "an integer" if self.kind == "int" else "a number"
            bounds = [
                f"{op} {_num(v)}"
                for op, v in ((">=", self.ge), (">", self.gt), ("<=", self.le), ("<", self.lt))
                if v is not None
            ]
            text = f"it must be {what}" + (f" {' and '.join(bounds)}" if bounds else "")
        elif self.kind == "list":
            what = " ".join(
                w for w in (str(self.length) if self.length else "", _plural(self.item) if self.item else "") if w
            )
            text = f"it must be a list of {what}" if what else "it must be a list"
        elif self.kind == "dict":
            text = "it must be a mapping {key: value}"
        else:
            text = "it must be a string"
        if self.nullable:
            text += f", or null{f' ({self.doc})' if self.doc else ''}"
        return text

    def check(self, name: str, value) -> None:
        if value is None:
            if not self.nullable:
                raise ConfigError(name, value, self.allowed())
            return
        if not self._fits(value):
            raise ConfigError(name, _plain(value), self.allowed())
        if self.kind == "list" and self.item is not None:
            for element in value:
                if element is None and not self.item.nullable or element is not None and not self.item._fits(element):
                    raise ConfigError(name, _plain(value), self.allowed())

    def _fits(self, value) -> bool:
        if self.kind == "bool":
            return isinstance(value, bool)
        if self.kind in ("int", "float"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return False
            if self.kind == "int" and not isinstance(value, int):
                return False
            if not math.isfinite(value):
                return False
            return (
                (self.ge is None or value >= self.ge)
                and (self.gt is None or value > self.gt)
                and (self.le is None or value <= self.le)
                and (self.lt is None or value < self.lt)
            )
        if self.kind == "str":
            return isinstance(value, str) and (not self.choices or value in self.choices)
        if self.kind == "list":
            return (
                isinstance(value, Sequence)
                and not isinstance(value, str)
                and (self.length is None or len(value) == self.length)
            )
        if self.kind == "dict":
            return isinstance(value, Mapping)
        if self.kind == "any":
            return True
        raise ValueError(f"unknown key kind {self.kind!r}")


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def _plural(item: Key) -> str:
    if item.kind == "int":
        return (
            "integers"
            + (f" >= {_num(item.ge)}" if item.ge is not None else "")
            + (f" > {_num(item.gt)}" if item.gt is not None else "")
        )
    if item.kind == "float":
        return (
            "numbers"
            + (f" >= {_num(item.ge)}" if item.ge is not None else "")
            + (f" > {_num(item.gt)}" if item.gt is not None else "")
        )
    if item.kind == "str" and item.choices:
        return f"{', '.join(item.choices)}"
    if item.kind == "list":
        return f"lists of {item.length or ''} {_plural(item.item) if item.item else 'values'}".replace("  ", " ")
    return f"{item.kind}s"


def _plain(value):
    """Lists and mappings from OmegaConf as plain Python, for a readable message."""
    try:
        from omegaconf import OmegaConf

        if OmegaConf.is_config(value):
            return OmegaConf.to_container(value, resolve=True)
    except ImportError:  # pragma: no cover
        pass
    return value


def Int(ge=None, gt=None, le=None, lt=None, nullable=False, doc="") -> Key:
    return Key("int", ge=ge, gt=gt, le=le, lt=lt, nullable=nullable, doc=doc)


def Float(ge=None, gt=None, le=None, lt=None, nullable=False, doc="") -> Key:
    return Key("float", ge=ge, gt=gt, le=le, lt=lt, nullable=nullable, doc=doc)


def Bool() -> Key:
    return Key("bool")


def Choice(*choices: str, nullable=False) -> Key:
    return Key("str", choices=tuple(choices), nullable=nullable)


def Str(nullable=False, doc="") -> Key:
    return Key("str", nullable=nullable, doc=doc)


def List(item: Key | None = None, length: int | None = None, nullable=False, doc="") -> Key:
    return Key("list", item=item, length=length, nullable=nullable, doc=doc)


def Dict(nullable=False, doc="") -> Key:
    return Key("dict", nullable=nullable, doc=doc)


def nearest(name: str, known, prefix: str = "") -> str:
    """'did you mean <prefix><X>?' for the closest known key, or the list of known keys."""
    match = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f"did you mean {prefix}{match[0]}?" if match else f"its keys are {', '.join(sorted(known))}"


def check_section(prefix: str, values: Mapping, schema: Mapping[str, Key], owner: str | None = None) -> None:
    """Every key of ``values`` must be declared in ``schema`` and hold a value it allows."""
    for key in values:
        if key not in schema:
            where = owner or prefix.rstrip(".") or "the config"
            raise ConfigError(
                f"{prefix}{key}", _plain(values[key]), f"{where} has no key {key}; {nearest(str(key), schema, prefix)}"
            )
        schema[key].check(f"{prefix}{key}", values[key])


def positive(*names: str) -> dict[str, Key]:
    """Numbers that must be > 0 (durations, lengths, speeds)."""
    return {n: Float(gt=0) for n in names}


def non_negative(*names: str) -> dict[str, Key]:
    return {n: Float(ge=0) for n in names}


def dataclass_keys(cls) -> dict[str, Key]:
    """The declaration of every field of a parameter dataclass: its annotation's type, narrowed by
    the class's ``limits`` (ranges, choices)."""
    import dataclasses
    import typing

    hints = typing.get_type_hints(cls)
    keys = {f.name: key_of_type(hints[f.name]) for f in dataclasses.fields(cls)}
    keys.update(getattr(cls, "limits", {}))
    return keys


def key_of_type(hint) -> Key:
    """The declaration a dataclass field's annotation implies (int, float, bool, str, dict, list, X | None)."""
    import types
    import typing

    args = typing.get_args(hint)
    if (typing.get_origin(hint) in (typing.Union, types.UnionType)) and type(None) in args:
        inner = key_of_type(next(a for a in args if a is not type(None)))
        return Key(inner.kind, nullable=True)
    kinds = {int: "int", float: "float", bool: "bool", str: "str", dict: "dict", list: "list", tuple: "list"}
    return Key(kinds.get(typing.get_origin(hint) or hint, "any"))

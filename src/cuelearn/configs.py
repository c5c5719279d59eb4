"""Typed configurations: each field states its help, default, allowed values
and bounds once, in its dataclass; everything else is derived from that.

* ``option(default, help, choices=, lo=, hi=, key=)`` declares a field.
* ``validate(obj)`` checks every field's type, choices and bounds with pydantic
  (the one validation library of the package, as for the nodes' and the
  browser game's messages; dataclasses call it from ``__post_init__``);
  ``from_dict(cls, d)`` builds a config from
  JSON-like data, refusing unknown keys, wrong types (``"16"`` for an int,
  ``0.5`` for a seed, ``5`` for a list) and, with ``complete=True``, missing
  keys, each with one sentence naming the field's path; ``to_dict`` writes it.
* Leaf keys: every leaf of a nested config has a key (its field name, or
  ``key=`` in its metadata) that is unique in the whole tree. Command-line
  flags are the keys (``--learning-rate``), ``leaf_overrides`` turns
  ``{key: value}`` into the nested form, ``add_flags`` / ``flags_given``
  generate and read the flags, ``parse_text`` reads a value typed as text
  (player specs, ``rank=2``).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import math
import typing
from dataclasses import MISSING, field, fields, is_dataclass
from typing import Any, Iterator

__all__ = ["ConfigError", "option", "validate", "from_dict", "to_dict", "leaves", "leaf_values", "leaf_overrides", "merge",
           "add_flags", "flags_given", "parse_text", "describe_value", "UINT32_MAX"]

UINT32_MAX = 2 ** 32 - 1  # seeds typed by people: any 32-bit unsigned integer


class ConfigError(ValueError):
    """A configuration value that does not fit its field: one sentence."""


def option(default: Any = MISSING, help: str = "", *, choices: tuple | None = None, lo: float | None = None,
           hi: float | None = None, lo_open: bool = False, key: str | None = None,
           default_factory: Any = MISSING, max_items: int | None = None):
    """A dataclass field with its help, allowed ``choices``, bounds ``[lo, hi]``
    (``lo_open``: lo itself excluded), leaf ``key`` and, for tuples, ``max_items``."""
    meta = {"help": help, "choices": choices, "lo": lo, "hi": hi, "lo_open": lo_open, "key": key,
            "max_items": max_items}
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


@functools.cache
def _hints(cls) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _is_tuple_of_int(tp) -> bool:
    return typing.get_origin(tp) is tuple and typing.get_args(tp)[:1] == (int,)


def _optional(tp):
    """(inner type, True) for ``X | None``, else (tp, False)."""
    args = typing.get_args(tp)
    if type(None) in args and len(args) == 2:
        return next(a for a in args if a is not type(None)), True
    return tp, False


def _num(v: float) -> str:
    """A bound as people read it: 4294967295, not 4.29497e+09."""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e16 else f"{v:g}"


def describe_value(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


# ---------------------------------------------------------------- validation (pydantic)
#
# pydantic checks every field's type, bounds and choices: each config dataclass gets TypeAdapters
# over a TypedDict built from its fields and their ``option`` metadata ("object": an object's
# fields, nested sections as instances; "partial" / "complete": JSON-like data, nested sections as
# nested dicts, unknown keys forbidden, every key required with "complete"). pydantic's first
# error is said as one sentence naming the field's path (``_sentence``). pydantic is imported on
# the first check, so importing the configs (the command-line parser) stays cheap.

_TYPE_ERRORS = {"bool_type": "must be true or false", "int_type": "must be an integer", "float_type": "must be a number",
                "string_type": "must be a string", "finite_number": "must be a finite number"}


def _leaf_type(tp, meta: dict):
    """The pydantic type of a leaf from its type and ``option`` metadata: strict (no "16" for an
    int, no 0.5 for a seed, no true for a number), finite, null only for ``X | None``, the bounds
    (on each entry of a tuple), ``choices`` and ``max_items``."""
    from typing import Annotated

    from pydantic import AfterValidator, BeforeValidator, Field, Strict, TypeAdapter, WrapValidator
    from pydantic_core import PydanticCustomError

    inner, nullable = _optional(tp)
    lo, hi = meta.get("lo"), meta.get("hi")
    bounds = {k: v for k, v in (("gt" if meta.get("lo_open") else "ge", lo), ("le", hi)) if v is not None}
    if inner is float:
        bounds["allow_inf_nan"] = False

    def refuse(test, kind):  # a check pydantic does not have, as a validator raising error type ``kind``
        def check(v):
            if not test(v):
                raise PydanticCustomError(kind, kind)
            return v
        return check

    if _is_tuple_of_int(inner):  # a JSON list or a tuple (pydantic's lax tuple also takes sets and generators),
        # in three stages, the order people are told in: the entries' type, the length, the entries' bounds
        def then(tp):
            return AfterValidator(TypeAdapter(tp).validate_python)
        out = Annotated[tuple[Annotated[int, Strict()], ...],
                        BeforeValidator(refuse(lambda v: isinstance(v, (list, tuple)), "tuple_type")),
                        then(Annotated[tuple[int, ...], Field(max_length=meta.get("max_items"))]),
                        then(tuple[Annotated[int, Field(**bounds)], ...])]
    elif inner in (bool, int, float, str):
        out = Annotated[inner, Strict(), Field(**bounds)]
    else:
        return typing.Any
    if meta.get("choices") is not None:
        out = Annotated[out, AfterValidator(refuse(lambda v: v in meta["choices"], "choice"))]
    if nullable:
        out = Annotated[out, WrapValidator(lambda v, handler: None if v is None else handler(v))]
    return out


@functools.cache
def _typed_dict(cls, kind: str):
    """The TypedDict of ``cls``'s fields for ``kind`` ("object", "partial" or "complete")."""
    from pydantic import ConfigDict, InstanceOf, with_config
    from typing_extensions import TypedDict

    hints = _hints(cls)
    spec = {f.name: (InstanceOf[hints[f.name]] if kind == "object" else _typed_dict(hints[f.name], kind))
            if is_dataclass(hints[f.name]) else _leaf_type(hints[f.name], dict(f.metadata)) for f in fields(cls)}
    return with_config(ConfigDict(extra="forbid"))(TypedDict(cls.__name__, spec, total=kind != "partial"))


@functools.cache
def _adapter(cls, kind: str):
    from pydantic import TypeAdapter

    return TypeAdapter(_typed_dict(cls, kind))


def _checked(cls, kind: str, data: Any, path: str) -> dict:
    """``data`` checked against ``cls``'s fields and converted (int -> float, list -> tuple), or
    ConfigError with the first of pydantic's errors as one sentence."""
    from pydantic import ValidationError

    try:
        return _adapter(cls, kind).validate_python(data)
    except ValidationError as exc:
        errors = [(*_located(cls, e["loc"]), e) for e in exc.errors()]
        first = min(errors, key=lambda e: (e[0], e[4]["loc"][e[1]:]))  # (a tuple's entries in order)
        raise ConfigError(_sentence(*first[1:], data, path)) from None


def _located(cls, loc: tuple) -> tuple:
    """(the order in which an error is told, the depth of its field, the config class at that
    depth, the field or None): at each level an unknown key first, then the fields in their order;
    a field has one kind of error at a time (its type, length, choice or bounds: ``_leaf_type``)."""
    order = []
    for depth, part in enumerate(loc):
        names = {f.name: (i, f) for i, f in enumerate(fields(cls))}
        if part not in names:
            return (*order, (0, str(part))), depth, cls, None
        order.append((1, names[part][0]))
        if not is_dataclass(_hints(cls)[part]):
            return tuple(order), depth + 1, cls, names[part][1]
        cls = _hints(cls)[part]
    return tuple(order), len(loc), cls, None


def _sentence(depth: int, cls, f, err: dict, data: Any, path: str) -> str:
    """One of pydantic's errors as the sentence people read, naming the field's path."""
    loc, kind = err["loc"], err["type"]
    cls_path = path + "".join(f"{p}." for p in loc[:depth - (f is not None)])
    if f is None:  # the data, a section or a key of it
        if depth < len(loc):
            known = ", ".join(x.name for x in fields(cls))
            return f"unknown key {cls_path}{loc[depth]!s:.60}; known: {known}"
        if kind == "missing":
            return f"{cls_path.rstrip('.')} is missing"
        if kind == "is_instance_of":
            return f"{cls_path.rstrip('.')} must be a {err['ctx']['class']}"
        return f"{cls_path.rstrip('.') or 'the configuration'} must be a JSON object, got {describe_value(err['input'])}"
    name, meta = cls_path + f.name, dict(f.metadata)
    if kind == "missing":
        return f"{name} is missing"
    value = data  # the field's whole value (an error inside a tuple names one entry)
    for part in loc[:depth]:
        value = value[part]
    if value is None:
        return f"{name} must not be null"
    if kind == "float_type" and isinstance(value, int) and not isinstance(value, bool):
        return f"{name} is too large a number"
    if kind in _TYPE_ERRORS and depth == len(loc):
        return f"{name} {_TYPE_ERRORS[kind]}, got {describe_value(value)}"
    if kind in ("tuple_type", "int_type"):
        return f"{name} must be a list of integers, got {describe_value(value)}"
    if kind == "too_long":
        return f"{name} may have at most {meta['max_items']} entries, got {len(value)}"
    if kind == "choice":
        return f"{name} must be one of {', '.join(map(str, meta['choices']))}; got {describe_value(value)}"
    lo, hi = meta.get("lo"), meta.get("hi")
    bounds = ([f"{'>' if meta.get('lo_open') else '>='} {_num(lo)}"] if lo is not None else []) + \
        ([f"<= {_num(hi)}"] if hi is not None else [])
    if kind in ("greater_than_equal", "greater_than", "less_than_equal") and bounds:
        shown = tuple(value) if isinstance(value, list) else float(value) if \
            _optional(_hints(cls)[f.name])[0] is float else value  # (as the field holds it)
        what = "entries" if isinstance(shown, tuple) else "a value"
        return f"{name} must have {what} {' and '.join(bounds)}, got {describe_value(shown)}"
    return f"{name} is not valid: {err['msg']}"


def validate(obj, path: str = "") -> None:
    """Check (and normalise: int -> float, list -> tuple) every field of ``obj`` in place."""
    values = {f.name: getattr(obj, f.name) for f in fields(obj)}
    for name, v in _checked(type(obj), "object", values, path).items():
        if v is not values[name]:
            object.__setattr__(obj, name, v)


def from_dict(cls, data: Any, *, where: str = "config", complete: bool = False, path: str = ""):
    """``cls`` from JSON-like ``data`` (module docstring); ConfigError naming
    ``where`` and the field's path."""
    try:
        values = _checked(cls, "complete" if complete else "partial", data, path)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return _built(cls, values, where, path)


def _built(cls, values: dict, where: str, path: str):
    """``cls`` from checked ``values``, its sections first; a section's own checks (``__post_init__``)
    name ``where`` and its path."""
    hints = _hints(cls)
    kwargs = {k: _built(hints[k], v, where, f"{path}{k}.") if is_dataclass(hints[k]) else v for k, v in values.items()}
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {path}{exc}") from None


def to_dict(obj) -> dict:
    """JSON-ready nested dict (tuples as lists)."""
    out = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        out[f.name] = to_dict(v) if is_dataclass(v) else (list(v) if isinstance(v, tuple) else v)
    return out


def leaves(cls, path: tuple[str, ...] = ()) -> Iterator[tuple[str, tuple[str, ...], Any, dataclasses.Field]]:
    """(key, path, type, field) of every leaf field of ``cls``, depth first."""
    hints = _hints(cls)
    for f in fields(cls):
        tp = hints[f.name]
        if is_dataclass(tp):
            yield from leaves(tp, path + (f.name,))
        else:
            yield (f.metadata.get("key") or f.name), path + (f.name,), tp, f


def _leaf_index(cls) -> dict[str, tuple[tuple[str, ...], Any, dataclasses.Field]]:
    index: dict = {}
    for key, path, tp, f in leaves(cls):
        if key in index:
            raise TypeError(f"{cls.__name__}: leaf key {key!r} is used twice ({'.'.join(index[key][0])}, "
                            f"{'.'.join(path)})")
        index[key] = (path, tp, f)
    return index


def leaf_values(obj) -> dict[str, Any]:
    """``{leaf key: value}`` of a config object."""
    out = {}
    for key, path, _, _ in leaves(type(obj)):
        v = obj
        for p in path:
            v = getattr(v, p)
        out[key] = v
    return out


def leaf_overrides(cls, values: dict[str, Any]) -> dict:
    """``{leaf key: value}`` as the nested dict ``from_dict``/``merge`` take."""
    index = _leaf_index(cls)
    out: dict = {}
    for key, v in values.items():
        if key not in index:
            raise ConfigError(f"unknown setting {key!r}; known: {', '.join(index)}")
        node = out
        path = index[key][0]
        for p in path[:-1]:
            node = node.setdefault(p, {})
        node[path[-1]] = v
    return out


def merge(base: dict, over: dict) -> dict:
    """``base`` with ``over`` laid on top, nested dicts merged."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _default_of(f: dataclasses.Field):
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    return None


def _fmt(v) -> str:
    if isinstance(v, tuple):
        return ",".join(map(str, v))
    if isinstance(v, bool):
        return "on" if v else "off"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _int_list(text: str) -> tuple[int, ...]:
    """Integers separated by commas, every item one integer: an empty item
    (``1,,2``, ``,,``, a trailing comma) is a typo, refused, not dropped."""
    items = text.split(",")
    if any(not x.strip() for x in items):
        raise argparse.ArgumentTypeError(f"expected integers separated by commas (no empty item), got {text!r}")
    try:
        return tuple(int(x) for x in items)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers separated by commas, got {text!r}") from None


def _text_type(tp):
    """The converter of text to ``tp`` (argparse's ``type``)."""
    tp, _ = _optional(tp)
    if _is_tuple_of_int(tp):
        return _int_list
    if tp is int:
        def to_int(text: str) -> int:
            try:
                return int(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        return to_int
    if tp is float:
        def to_float(text: str) -> float:
            try:
                v = float(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
            if not math.isfinite(v):
                raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
            return v
        return to_float
    if tp is bool:
        def to_bool(text: str) -> bool:
            t = text.strip().lower()
            if t in ("true", "yes", "on", "1"):
                return True
            if t in ("false", "no", "off", "0"):
                return False
            raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")
        return to_bool
    return str


def parse_text(tp, text: str):
    """A value of type ``tp`` typed as text; ConfigError (one sentence) if it is not one."""
    try:
        return _text_type(tp)(text)
    except argparse.ArgumentTypeError as exc:
        raise ConfigError(str(exc)) from None


def add_flags(parser: argparse.ArgumentParser, cls, *, skip: tuple[str, ...] = (),
              presets: dict[str, dict[str, Any]] | None = None) -> None:
    """One flag per leaf of ``cls`` (``--key``), help and default from the
    field, and what each preset sets; argparse defaults are None, so
    ``flags_given`` sees only the flags typed."""
    for key, _, tp, f in leaves(cls):
        if key in skip:
            continue
        meta = f.metadata
        notes = [f"default {_fmt(_default_of(f))}"]
        for name, preset in (presets or {}).items():
            if key in preset:
                notes.append(f"{name} preset {_fmt(preset[key])}")
        help_ = f"{meta.get('help', '')} ({'; '.join(notes)})".replace("%", "%%")
        flag = "--" + key.replace("_", "-")
        if _optional(tp)[0] is bool:
            parser.add_argument(flag, dest=key, action=argparse.BooleanOptionalAction, default=None, help=help_)
        elif meta.get("choices") is not None:
            parser.add_argument(flag, dest=key, choices=meta["choices"], default=None, help=help_)
        else:
            parser.add_argument(flag, dest=key, type=_text_type(tp), default=None, help=help_,
                                metavar=key.upper())


def flags_given(args: argparse.Namespace, cls, *, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """``{leaf key: value}`` of the flags from ``add_flags`` that were given."""
    return {key: getattr(args, key) for key, *_ in leaves(cls)
            if key not in skip and getattr(args, key, None) is not None}

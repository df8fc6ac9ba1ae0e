"""Frozen-dataclass configuration: YAML in, ``key=value`` overrides, unknown keys rejected.

A config class is a frozen dataclass whose fields are scalars, tuples, ``None``-able scalars
or nested config dataclasses. A class may name keys it no longer has: ``moved_keys`` (old key
-> its new dotted place) and ``removed_keys`` (old key -> why), refused with that message. A class may define ``validate(self) -> None`` that raises
:class:`ConfigError` with the key (relative to that class) and value it rejects; the loader
prefixes the key with its path and the file name, so every error names file, key and value.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """A user's configuration is wrong: names the file (if any), the dotted key and the value."""

    def __init__(self, key: str, value: Any, reason: str, source: str | None = None):
        self.key, self.value, self.reason, self.source = key, value, reason, source
        where = f"{source}: " if source else ""
        if key:
            super().__init__(f"{where}key '{key}' = {value!r}: {reason}")
        else:  # about the file itself
            super().__init__(f"{where or str(value) + ': '}{reason}")

    def __reduce__(self):  # picklable, so errors raised in worker processes arrive intact
        return (ConfigError, (self.key, self.value, self.reason, self.source))

    def located(self, prefix: str = "", source: str | None = None) -> ConfigError:
        key = f"{prefix}.{self.key}" if prefix and self.key else (prefix or self.key)
        return ConfigError(key, self.value, self.reason, source or self.source)


# a number YAML 1.1 leaves as text: exponent without a dot (1e-3, -2E+4)
FLOAT_TEXT = re.compile(r"^[-+]?\d+(\.\d*)?[eE][-+]?\d+$")


def _strip_optional(tp):
    """``Optional[X]`` / ``X | None`` -> ``(X, True)``; anything else -> ``(tp, False)``."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _coerce(value: Any, tp, key: str):
    tp, optional = _strip_optional(tp)
    if value is None:
        if optional:
            return None
        raise ConfigError(key, value, "must not be empty")
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(key, value, f"expected a mapping for section '{tp.__name__}'")
        return from_dict(tp, value, prefix=key)
    origin = typing.get_origin(tp)
    if origin is tuple:
        args = typing.get_args(tp)
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            # A scalar where a range is expected means a fixed value: (v, v).
            if len(args) == 2 and args[1] is not Ellipsis:
                value = [value, value]
            else:
                value = [value]
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(key, value, f"expected {len(args)} values")
        return tuple(_coerce(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(key, value, "expected true or false")
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(key, value, "expected an integer")
        return value
    if tp is float:
        if isinstance(value, str) and FLOAT_TEXT.match(value.strip()):
            return float(value)  # YAML 1.1 reads 1e-3 (no dot) as a string
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(key, value, "expected a number")
        if not math.isfinite(value):
            raise ConfigError(key, value, "must be a finite number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(key, value, "expected a string")
        return value
    if tp is Any:
        return value
    raise TypeError(f"unsupported config field type {tp!r} at {key}")  # programming error


def from_dict(cls, data: dict, prefix: str = ""):
    """Builds config dataclass ``cls`` from a nested dict, rejecting unknown keys by name."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    moved, removed = getattr(cls, "moved_keys", {}), getattr(cls, "removed_keys", ())
    for k in data:
        if k not in names:
            key = f"{prefix}.{k}" if prefix else str(k)
            if k in moved:
                new = f"{prefix}.{moved[k]}" if prefix else moved[k]
                raise ConfigError(key, data[k], f"this key moved: it is now '{new}'")
            if k in removed:
                raise ConfigError(key, data[k], f"this setting was removed ({removed[k]})")
            raise ConfigError(key, data[k], f"unknown key (known: {', '.join(sorted(names))})")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name in data:
            key = f"{prefix}.{f.name}" if prefix else f.name
            kwargs[f.name] = _coerce(data[f.name], hints[f.name], key)
    try:  # checks in __post_init__ raise ConfigError with the field's own name: locate it
        obj = cls(**kwargs)
    except ConfigError as err:
        raise err.located(prefix) from None
    if hasattr(obj, "validate"):
        try:
            obj.validate()
        except ConfigError as err:
            raise err.located(prefix) from None
    return obj


def to_dict(cfg) -> dict:
    """Plain nested dict (tuples as lists), suitable for YAML/JSON and round-trips."""

    def conv(v):
        if dataclasses.is_dataclass(v):
            return {f.name: conv(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, tuple):
            return [conv(x) for x in v]
        return v

    return conv(cfg)


def set_dotted(data: dict, dotted: str, value: Any) -> None:
    """Sets ``data['a']['b'] = value`` for ``dotted == 'a.b'``, creating sections."""
    parts = dotted.split(".")
    node = data
    for p in parts[:-1]:
        child = node.get(p)
        if child is None:
            child = node[p] = {}
        if not isinstance(child, dict):
            raise ConfigError(dotted, value, f"'{p}' is a value, not a section")
        node = child
    node[parts[-1]] = value


def parse_overrides(items: list[str]) -> list[tuple[str, Any]]:
    """``["a.b=3", "c=[1, 2]"]`` -> ``[("a.b", 3), ("c", [1, 2])]``; values parsed as YAML."""
    out = []
    for item in items:
        if "=" not in item:
            raise ConfigError(item, None, "override must look like key=value")
        key, raw = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ConfigError(item, raw, "override has an empty key")
        try:
            out.append((key, yaml.safe_load(raw)))
        except yaml.YAMLError as err:
            raise ConfigError(key, raw, f"cannot parse value: {err}") from None
    return out


BASE_KEY = "base"


def merge_configs(base: dict, child: dict) -> dict:
    """``child`` over ``base``, recursively: a section (mapping) in both is merged key by key;
    any other value of ``child`` (a scalar, a list, ``None``) replaces the base's."""
    out = dict(base)
    for k, v in child.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge_configs(out[k], v)
        else:
            out[k] = v
    return out


def base_path(name: str, path: Path, search: tuple[Path, ...] = ()) -> Path:
    """Where ``base: NAME`` of the file ``path`` points: ``NAME`` (or ``NAME.yaml``) relative to
    that file's folder, else in each folder of ``search`` in order (a file is never its own
    base: ``mine/ossid.yaml`` with ``base: ossid`` extends the ``ossid`` of ``search``);
    ConfigError when none."""
    tried = []
    for folder in (path.parent, *search):
        for cand in (folder / name, folder / f"{name}.yaml"):
            tried.append(cand)
            if cand.is_file() and cand.resolve() != path.resolve():
                return cand
    raise ConfigError(
        BASE_KEY, name, f"no such config (looked for {', '.join(map(str, tried))})", str(path)
    )


def read_yaml(path: str | Path) -> dict:
    """Reads one YAML mapping as written (``base:`` not followed); a missing, unreadable or
    malformed file raises ConfigError."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError("", str(path), f"cannot read config file: {err.strerror}") from None
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as err:
        raise ConfigError("", str(path), f"malformed YAML: {err}", source=str(path)) from None
    if not isinstance(data, dict):
        raise ConfigError("", type(data).__name__, "top level must be a mapping", str(path))
    return data


def load_yaml(path: str | Path, search: tuple[Path, ...] = ()) -> dict:
    """Reads a YAML mapping with its ``base:`` chain resolved: a file with ``base: NAME``
    extends that config (:func:`base_path`; deep merge, :func:`merge_configs`), which may
    extend another; a cycle raises ConfigError naming the files. The result has no ``base``."""
    chain: list[Path] = []
    path = Path(path)
    layers = []
    while True:
        here = path.resolve()
        if here in chain:
            names = " -> ".join(str(p) for p in [*chain, here])
            raise ConfigError(BASE_KEY, str(path), f"configs extend each other in a cycle: {names}")
        chain.append(here)
        data = read_yaml(path)
        layers.append(data)
        name = data.pop(BASE_KEY, None)
        if name is None:
            break
        if not isinstance(name, str) or not name:
            raise ConfigError(BASE_KEY, name, "expected the name or path of a config", str(path))
        path = base_path(name, path, search)
    merged: dict = {}
    for data in reversed(layers):
        merged = merge_configs(merged, data)
    return merged


def load_config(
    cls,
    path: str | Path | None = None,
    overrides: list[str] | None = None,
    base: dict | None = None,
    search: tuple[Path, ...] = (),
):
    """Loads ``cls`` from a YAML file (its ``base:`` chain resolved, ``search``: folders
    where a base named without a path is looked for after the file's own) or ``base`` dict,
    applying ``key=value`` overrides.

    Errors name the file, the dotted key and the value.
    """
    source = str(path) if path is not None else None
    data = load_yaml(path, search) if path is not None else dict(base or {})
    try:
        for key, value in parse_overrides(overrides or []):
            set_dotted(data, key, value)
        return from_dict(cls, data)
    except ConfigError as err:
        raise err.located(source=source if err.source is None else err.source) from None

"""Parameter dataclasses from ROS 2 parameter YAML (``node: ros__parameters: {...}``).

The same YAML file feeds ``ros2 launch`` and the ROS-free CLI. Nested
dataclass fields are written as dotted names (``envelope.max_turn_rate``), the
way ROS 2 flattens nested YAML maps. Unknown names and wrong types are errors;
range checks live in each dataclass's ``__post_init__``.
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


def load_node_params(path: str | Path, node: str) -> dict[str, Any]:
    """The flattened ``ros__parameters`` of ``node`` in a parameter file ({} if absent)."""
    data = yaml.safe_load(Path(path).read_text()) or {}
    for key, section in data.items():
        if key.strip("/").split("/")[-1] == node:
            return flatten(section.get("ros__parameters", {}) or {})
    return {}


def flatten(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def from_params(cls: type[T], params: dict[str, Any], prefix: str = "") -> T:
    """Build dataclass ``cls`` from flattened params, defaults for what is missing."""
    hints = typing.get_type_hints(cls)
    known = {f.name for f in dataclasses.fields(cls)}
    mine = {k[len(prefix):]: v for k, v in params.items() if k.startswith(prefix)}
    unknown = {k.split(".")[0] for k in mine} - known
    if unknown:
        raise ValueError(f"unknown parameter(s) for {cls.__name__}: {sorted(prefix + u for u in unknown)}")
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            if any(k.startswith(f.name + ".") for k in mine):
                kwargs[f.name] = from_params(hint, mine, f.name + ".")
        elif f.name in mine:
            kwargs[f.name] = _coerce(mine[f.name], hint, prefix + f.name)
    return cls(**kwargs)


def to_params(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Flattened parameters of a dataclass instance (inverse of ``from_params``)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out.update(to_params(value, f"{prefix}{f.name}."))
        else:
            out[prefix + f.name] = list(value) if isinstance(value, tuple) else value
    return out


def _coerce(value: Any, hint: Any, name: str) -> Any:
    origin = typing.get_origin(hint)
    if hint is bool:
        if not isinstance(value, bool):
            raise ValueError(f"parameter {name} must be a bool, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"parameter {name} must be a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"parameter {name} must be an integer, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ValueError(f"parameter {name} must be a string, got {value!r}")
        return value
    if origin is tuple:
        (item,) = {a for a in typing.get_args(hint) if a is not Ellipsis}
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"parameter {name} must be a list, got {value!r}")
        return tuple(_coerce(v, item, name) for v in value)
    raise TypeError(f"unsupported parameter type {hint} for {name}")

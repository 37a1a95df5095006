"""Typed, validated parameter schemas that map onto ROS 2 parameter YAML files.

A configuration is a tree of frozen dataclasses. Each leaf field is declared with :func:`spec`, which
records its unit, valid range and meaning. The same schema is used

* to refuse a bad file before any process starts (:func:`load_params_file` + :func:`from_flat`), with a
  :class:`ConfigError` naming file, key and reason;
* by the node to declare its ROS parameters with descriptors (:func:`describe`);
* to write a complete, documented default file (:func:`flatten`).

ROS 2 parameter files look like ``node_name: {ros__parameters: {group: {key: value}}}``; nested groups
become dotted parameter names (``group.key``), exactly as rclpy flattens them.

This module is ROS-free.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "ConfigError",
    "ParamSpec",
    "spec",
    "from_flat",
    "flatten",
    "describe",
    "load_params_file",
    "load_config",
]


class ConfigError(ValueError):
    """A configuration value or file is unusable.

    Parameters
    ----------
    source : str
        File (or other origin) of the configuration.
    key : str
        Dotted parameter name, or ``""`` for a whole-file problem.
    reason : str
        What is wrong, in words a user can act on.
    """

    def __init__(self, source: str, key: str, reason: str):
        self.source = str(source)
        self.key = key
        self.reason = reason
        where = f"{self.source}: {key}" if key else self.source
        super().__init__(f"{where}: {reason}")

    def __reduce__(self):  # picklable with its three fields: a campaign's worker process raises it to the parent
        return (type(self), (self.source, self.key, self.reason))


@dataclass(frozen=True)
class ParamSpec:
    """Metadata of one leaf parameter."""

    unit: str
    lo: float | None
    hi: float | None
    doc: str
    choices: tuple[str, ...] | None = None
    lo_open: bool = False


def spec(
    default: Any,
    unit: str,
    lo: float | None = None,
    hi: float | None = None,
    doc: str = "",
    *,
    choices: tuple[str, ...] | None = None,
    lo_open: bool = False,
) -> Any:
    """Declare a leaf parameter of a config dataclass.

    Parameters
    ----------
    default : float | int | bool | str | tuple
        Default value. Tuples are fixed-length float vectors (each element range-checked).
    unit : str
        SI unit (``"kg"``, ``"m"``, ``"rad/s"``, ``"-"`` for dimensionless, ``""`` for strings).
    lo, hi : float, optional
        Inclusive valid range (``lo`` exclusive when ``lo_open``).
    doc : str
        One-line meaning, shown in errors, parameter descriptors and docs.
    choices : tuple of str, optional
        Allowed values of a string parameter.
    """
    meta = {"param": ParamSpec(unit, lo, hi, doc, choices, lo_open)}
    if isinstance(default, (list, tuple)):
        default = tuple(default)
    return field(default=default, metadata=meta)


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _check_leaf(source: str, key: str, value: Any, ftype: Any, ps: ParamSpec, default: Any) -> Any:
    def bad(reason: str) -> ConfigError:
        rng = ""
        if ps.lo is not None or ps.hi is not None:
            lo = "-inf" if ps.lo is None else f"{ps.lo:g}"
            hi = "inf" if ps.hi is None else f"{ps.hi:g}"
            rng = f" (valid: {'(' if ps.lo_open else '['}{lo}, {hi}] {ps.unit})"
        return ConfigError(source, key, reason + rng)

    def num(v: Any, what: str) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise bad(f"{what} must be a number, got {v!r}")
        x = float(v)
        if not math.isfinite(x):
            raise bad(f"{what} must be finite, got {v!r}")
        if ps.lo is not None and (x < ps.lo or (ps.lo_open and x == ps.lo)):
            raise bad(f"{what} = {x:g} is below the valid range")
        if ps.hi is not None and x > ps.hi:
            raise bad(f"{what} = {x:g} is above the valid range")
        return x

    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise bad(f"must be true or false, got {value!r}")
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise bad(f"must be a string, got {value!r}")
        if ps.choices is not None and value not in ps.choices:
            raise bad(f"must be one of {', '.join(ps.choices)}; got {value!r}")
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise bad(f"must be a list of {len(default)} numbers, got {value!r}")
        if len(value) != len(default):
            raise bad(f"must have {len(default)} elements, got {len(value)}")
        return tuple(num(v, f"element {i}") for i, v in enumerate(value))
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad(f"must be an integer, got {value!r}")
        num(value, "value")
        return int(value)
    return num(value, "value")


def from_flat(cls: type, flat: dict[str, Any], *, source: str = "<config>", prefix: str = "") -> Any:
    """Build a (nested) config dataclass from dotted keys, validating every value.

    Parameters
    ----------
    cls : type
        Frozen dataclass whose leaves were declared with :func:`spec`.
    flat : dict
        ``{"group.key": value}``; missing keys take their defaults.
    source : str
        Origin named in errors.
    prefix : str
        Dotted prefix of ``cls`` inside ``flat`` (used in recursion).

    Raises
    ------
    ConfigError
        On an unknown key, a wrong type or a value out of range.
    """
    if not prefix:
        known = set(flatten(cls()).keys()) if _all_default(cls) else None
        if known is not None:
            for key in flat:
                if key not in known:
                    hint = _near(key, known)
                    raise ConfigError(source, key, "unknown key" + (f" (did you mean {hint}?)" if hint else ""))
    hints = _hints(cls)
    kwargs: dict[str, Any] = {}
    for f in fields(cls):
        key = f"{prefix}{f.name}"
        ftype = hints[f.name]
        if is_dataclass(ftype):
            kwargs[f.name] = from_flat(ftype, flat, source=source, prefix=key + ".")
            continue
        ps: ParamSpec = f.metadata["param"]
        default = f.default if f.default is not MISSING else f.default_factory()  # type: ignore[misc]
        if key in flat:
            kwargs[f.name] = _check_leaf(source, key, flat[key], ftype, ps, default)
    try:
        obj = cls(**kwargs)
    except ConfigError:
        raise
    except ValueError as exc:  # cross-field checks in __post_init__
        raise ConfigError(source, prefix.rstrip("."), str(exc)) from None
    return obj


def _all_default(cls: type) -> bool:
    try:
        cls()
    except TypeError:
        return False
    return True


def _near(key: str, known: set[str]) -> str | None:
    import difflib

    m = difflib.get_close_matches(key, sorted(known), n=1, cutoff=0.6)
    return m[0] if m else None


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Dotted-key dict of a config instance (tuples become lists)."""
    out: dict[str, Any] = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        key = f"{prefix}{f.name}"
        if is_dataclass(v):
            out.update(flatten(v, key + "."))
        else:
            out[key] = list(v) if isinstance(v, tuple) else v
    return out


def describe(cls: type, prefix: str = "") -> list[tuple[str, Any, ParamSpec]]:
    """``(dotted name, default, spec)`` for every leaf of a schema (for ROS parameter descriptors)."""
    hints = _hints(cls)
    out: list[tuple[str, Any, ParamSpec]] = []
    for f in fields(cls):
        ftype = hints[f.name]
        key = f"{prefix}{f.name}"
        if is_dataclass(ftype):
            out.extend(describe(ftype, key + "."))
        else:
            default = f.default if f.default is not MISSING else f.default_factory()  # type: ignore[misc]
            out.append((key, default, f.metadata["param"]))
    return out


def _flatten_dict(d: dict[str, Any], prefix: str, source: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if not isinstance(k, str):
            raise ConfigError(source, f"{prefix}{k}", "keys must be strings")
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten_dict(v, key + ".", source))
        else:
            out[key] = v
    return out


def load_params_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """Read one node's parameters from a ROS 2 parameter YAML file as dotted keys.

    Parameters
    ----------
    path : str or Path
        The YAML file (``node_name: {ros__parameters: {...}}``; ``/**`` also applies to every node).
    node_name : str
        Node whose parameters are wanted.

    Raises
    ------
    ConfigError
        Missing or unreadable file, malformed YAML, or a file without ``ros__parameters``.
    """
    p = Path(path)
    source = str(p)
    if not p.is_file():
        raise ConfigError(source, "", "file not found")
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(source, "", f"malformed YAML{where}: {getattr(exc, 'problem', exc)}") from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ConfigError(source, "", "top level must be a mapping of node names")
    flat: dict[str, Any] = {}
    for node_key in ("/**", node_name, "/" + node_name):
        if node_key in doc:
            section = doc[node_key]
            if not isinstance(section, dict) or "ros__parameters" not in section:
                raise ConfigError(source, node_key, "expected a 'ros__parameters' mapping under the node name")
            params = section["ros__parameters"] or {}
            if not isinstance(params, dict):
                raise ConfigError(source, f"{node_key}.ros__parameters", "must be a mapping")
            flat.update(_flatten_dict(params, "", source))
    return flat


def load_config(
    cls: type, paths: list[str | Path] | tuple[str | Path, ...], node_name: str, overrides: dict[str, Any] | None = None
) -> Any:
    """Load and validate ``cls`` from one or more parameter files (later files win), then overrides.

    Each file is validated on its own so that an error names the file that holds the bad key.
    """
    flat: dict[str, Any] = {}
    for p in paths:
        part = load_params_file(p, node_name)
        from_flat(cls, {**flat, **part}, source=str(p))
        flat.update(part)
    if overrides:
        from_flat(cls, {**flat, **overrides}, source="command line")
        flat.update(overrides)
    return from_flat(cls, flat, source=str(paths[-1]) if paths else "<defaults>")


def replace(obj: Any, **changes: Any) -> Any:
    """``dataclasses.replace`` re-exported for convenience."""
    return dataclasses.replace(obj, **changes)


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """Dotted keys back into nested dicts (the layout of a ROS 2 parameter file)."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        d = out
        *groups, leaf = key.split(".")
        for g in groups:
            d = d.setdefault(g, {})
        d[leaf] = list(value) if isinstance(value, tuple) else value
    return out


def params_yaml(nodes: dict[str, dict[str, Any]]) -> str:
    """A ROS 2 parameter file for several nodes: ``{node: {dotted key: value}}`` -> YAML text."""
    doc = {node: {"ros__parameters": nest(flat)} for node, flat in nodes.items()}
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def key_value(text: str) -> tuple[str, Any]:
    """``"KEY=VALUE"`` -> ``(KEY, VALUE)`` with the value read as YAML (numbers, booleans, lists, strings), for
    command-line overrides (``--set``, ``--control-set``, ...). Raises ValueError on a missing ``=`` or key
    (argparse reports it as an invalid argument)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"expected KEY=VALUE, got {text!r}")
    return key.strip(), yaml.safe_load(value)

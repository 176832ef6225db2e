"""Experiment configurations: TOML files (the packaged ones sit beside this module, one per
experiment) whose packaged version is both the defaults and the schema. A user's file or a
command-line override may only set fields the packaged file has; anything else is refused with
the field's dotted name and the fields there are."""

from __future__ import annotations

import copy
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from agonist.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

CONFIG_DIRECTORY = Path(__file__).resolve().parent


def read_toml(path) -> dict:
    """Parses a TOML file; a missing or malformed file is a ConfigError naming it."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file '{path}' does not exist")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"config file '{path}' is not valid TOML: {error}") from error


#: Defaults that stand for a value chosen later (the plant's preset, the law's sizing, the full
#: run's duration): a field with one of these accepts any value here, and the schema
#: (:mod:`agonist.app.config.schema`) checks it.
DEFERRED = ("auto", "preset", "full", "none")


def _coerce(value: Any, default: Any, field: str, source: str) -> Any:
    """``value`` converted to the type of ``default``, or a ConfigError naming the field."""
    if default is None or isinstance(default, dict) or default in DEFERRED:
        return value
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(default, (int, float)):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value) if isinstance(default, float) else value
    elif isinstance(default, str):
        if isinstance(value, str):
            return value
    elif isinstance(default, list):
        if isinstance(value, list):
            return value
    raise ConfigError(f"{source}: field '{field}' must be {type(default).__name__}, got {value!r}")


def merge(defaults: Mapping, overrides: Mapping, source: str, prefix: str = "") -> dict:
    """A deep copy of ``defaults`` with ``overrides`` applied; every overridden field must exist
    in ``defaults`` (tables recursively) and keep its type (ints may stand for floats)."""
    merged = copy.deepcopy(dict(defaults))
    for key, value in overrides.items():
        field = f"{prefix}{key}"
        if key not in merged:
            known = ", ".join(f"{prefix}{name}" for name in merged)
            raise ConfigError(f"{source}: unknown field '{field}'; fields here: {known}")
        if isinstance(merged[key], dict):
            if not isinstance(value, dict):
                raise ConfigError(f"{source}: field '{field}' must be a table, got {value!r}")
            merged[key] = merge(merged[key], value, source, prefix=f"{field}.")
        else:
            merged[key] = _coerce(value, merged[key], field, source)
    return merged


def flatten(config: Mapping, prefix: str = "") -> dict:
    """{"a": {"b": 1}} -> {"a.b": 1}: a configuration as the dotted overrides that rebuild it."""
    flat = {}
    for key, value in config.items():
        if isinstance(value, Mapping):
            flat.update(flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def dotted(overrides: Mapping[str, Any]) -> dict:
    """{"a.b": 1} -> {"a": {"b": 1}}: command-line and sweep overrides as nested tables."""
    nested: dict = {}
    for key, value in overrides.items():
        parts = key.split(".")
        table = nested
        for part in parts[:-1]:
            table = table.setdefault(part, {})
            if not isinstance(table, dict):
                raise ConfigError(f"override '{key}': '{part}' is both a value and a table")
        table[parts[-1]] = value
    return nested


def packaged(name: str) -> dict:
    """The packaged configuration of an experiment (its defaults)."""
    return read_toml(CONFIG_DIRECTORY / f"{name}.toml")


def parse_value(text: str):
    """A command-line value read as a TOML value (1, 2.5, true, "x", [1, 2]); bare words are
    strings."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text

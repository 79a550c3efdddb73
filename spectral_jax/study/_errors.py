"""Config validation errors that name the bad key and the closest valid one."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping

from .._limits import shown


class ConfigError(ValueError):
    """A run config is invalid; the message names the key path (e.g. ``scenarios[2].filter``)."""


def check_keys(mapping: Mapping, valid: Iterable[str], where: str) -> None:
    """Raise ConfigError for the first unknown key, naming the closest valid key."""
    valid = list(valid)
    if not isinstance(mapping, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(mapping).__name__}")
    for key in mapping:
        if key not in valid:
            close = difflib.get_close_matches(str(key), valid, n=1, cutoff=0.0)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(
                f"{where}: unknown key {key!r}{hint} (valid keys: {', '.join(valid)})"
            )


def expect_type(value, types, where: str, what: str):
    """Raise ConfigError unless ``value`` is an instance of ``types``; return it."""
    if isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,)):
        raise ConfigError(f"{where}: expected {what}, got {shown(value)}")
    if not isinstance(value, types):
        raise ConfigError(f"{where}: expected {what}, got {type(value).__name__} {shown(value)}")
    return value

"""Config validation errors that name the bad key and the closest valid one."""

from __future__ import annotations

import contextlib
import difflib
from collections.abc import Iterable, Iterator

from .._limits import shown


class ConfigError(ValueError):
    """A run config is invalid; the message names the key path (e.g. ``scenarios[2].filter``)."""


class Invalid(ValueError):
    """Raised inside a schema validator: the reason, and ``at``, the key path below the
    field it was raised for (``"[2]"``, ``".grid"``); :mod:`._models` prefixes the path."""

    def __init__(self, message: str, at: str = ""):
        super().__init__(message)
        self.at = at


def did_you_mean(value, valid: Iterable[str], cutoff: float = 0.6) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``valid``, or ``""``."""
    close = difflib.get_close_matches(str(value), list(valid), n=1, cutoff=cutoff)
    return f"; did you mean {close[0]!r}?" if close else ""


def choice(value, valid: Iterable[str], what: str, cutoff: float = 0.5, listed: bool = True):
    """``value`` if it is one of ``valid``, else :class:`Invalid` with a did-you-mean (and
    the valid values if ``listed``)."""
    valid = list(valid)
    if value in valid:
        return value
    hint = did_you_mean(value, valid, cutoff)
    raise Invalid(f"unknown {what} {value!r}{hint}" + (f" (valid: {', '.join(valid)})" * listed))


def expect(value, types, what: str):
    """``value`` if it is an instance of ``types`` (a bool only if ``bool`` is named), else
    :class:`Invalid` naming what was expected and what came."""
    named = types if isinstance(types, tuple) else (types,)
    if isinstance(value, bool) and bool not in named:
        raise Invalid(f"expected {what}, got {shown(value)}")
    if not isinstance(value, types):
        raise Invalid(f"expected {what}, got {type(value).__name__} {shown(value)}")
    return value


@contextlib.contextmanager
def below(path: str) -> Iterator[None]:
    """:class:`Invalid` raised inside is at ``path`` (followed by its own ``at``)."""
    try:
        yield
    except Invalid as e:
        raise Invalid(str(e), path + e.at) from None

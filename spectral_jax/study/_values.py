"""Parameter values in a config: a scalar, a list, or ``{grid: [start, stop, step]}``.

Every value spec becomes a plain list, so expansion is one cartesian product over lists.
Grids include ``stop`` and are rounded to the decimals of ``start`` and ``step`` so that
``{grid: [-3, 3, 0.2]}`` gives exactly ``-3.0, -2.8, …, 0.0, …, 3.0`` (no ``4.4e-16``).
"""

from __future__ import annotations

import decimal
import math
from collections.abc import Mapping
from typing import Any

from .._limits import DEFAULT_LIMITS, check_limit, finite_number, shown
from ._errors import ConfigError, check_keys

#: Default largest number of values one grid may produce (guards against a mistyped step);
#: the cap in force is ``limits.grid_values`` (:mod:`spectral_jax._limits`).
MAX_GRID_VALUES = int(DEFAULT_LIMITS["grid_values"])


def is_number(x: Any) -> bool:
    """True for int and float (not bool)."""
    return isinstance(x, int | float) and not isinstance(x, bool)


def _decimals(x: float) -> int:
    """Digits after the point in the shortest repr of ``x`` (0 for integers)."""
    exp = decimal.Decimal(repr(float(x))).normalize().as_tuple().exponent
    return max(0, -int(exp)) if isinstance(exp, int) else 0


def grid_values(spec: Any, where: str) -> list[float]:
    """``[start, stop, step]`` → start, start+step, …, stop (inclusive, round-off safe)."""
    if not (isinstance(spec, list | tuple) and len(spec) == 3 and all(map(is_number, spec))):
        raise ConfigError(
            f"{where}.grid: expected [start, stop, step] (three numbers), got {shown(spec)}"
        )
    if not all(map(finite_number, spec)):
        raise ConfigError(f"{where}.grid: start, stop and step must be finite, got {shown(spec)}")
    start, stop, step = (float(v) for v in spec)
    if step == 0 or (stop - start) * step < 0:
        raise ConfigError(f"{where}.grid: step {step:g} does not lead from {start:g} to {stop:g}")
    ratio = (stop - start) / step  # inf for a denormal step such as 5e-324
    count = math.floor(ratio + 1e-9) + 1 if math.isfinite(ratio) else math.inf
    check_limit("grid_values", count, f"{where}.grid (step {step:g})", ConfigError)
    ndigits = max(_decimals(start), _decimals(step)) + 2
    return [round(start + i * step, ndigits) + 0.0 for i in range(count)]


def value_list(spec: Any, where: str, check, what: str) -> list:
    """A scalar, a list or a ``{grid: …}`` mapping → a non-empty list of checked values.

    ``check(value) -> bool`` accepts one element; ``what`` names the element type in errors.
    """
    if isinstance(spec, Mapping):
        check_keys(spec, ["grid"], where)
        if "grid" not in spec:
            raise ConfigError(f"{where}: a mapping value must be {{grid: [start, stop, step]}}")
        values: list = grid_values(spec["grid"], where)
    elif isinstance(spec, list | tuple):
        values = list(spec)
        if not values:
            raise ConfigError(f"{where}: empty list")
    else:
        values = [spec]
    for i, v in enumerate(values):
        if not check(v):
            at = (
                where
                if len(values) == 1 and not isinstance(spec, list | tuple)
                else f"{where}[{i}]"
            )
            raise ConfigError(f"{at}: expected {what}, got {type(v).__name__} {shown(v)}{_hint(v)}")
    return values


def _hint(v: Any) -> str:
    """Numbers are read per YAML 1.2: ``1_0`` is text (YAML 1.1 read it as ten); say so."""
    if isinstance(v, str) and "_" in v:
        try:
            float(v)
        except ValueError:
            return ""
        return f" (YAML 1.2 numbers have no underscores: write {v.replace('_', '')}, not {v})"
    return ""


def unique(values: list) -> list:
    """Values in first-seen order without repeats (repeats would duplicate scenarios)."""
    seen, out = set(), []
    for v in values:
        key = (type(v).__name__ if not is_number(v) else "num", v)
        if key not in seen:
            seen.add(key)
            out.append(v)
    return out


def format_number(v: Any) -> str:
    """Short stable text of a number for scenario names: 2.5 → "2.5", -1.0 → "-1"."""
    if isinstance(v, bool) or not is_number(v):
        return str(v)
    f = float(v)
    return str(int(f)) if f.is_integer() and abs(f) < 1e15 else repr(f)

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

from .._limits import finite_number, over_cap, shown
from ._errors import Invalid, did_you_mean


def is_number(x: Any) -> bool:
    """True for int and float (not bool)."""
    return isinstance(x, int | float) and not isinstance(x, bool)


def _decimals(x: float) -> int:
    """Digits after the point in the shortest repr of ``x`` (0 for integers)."""
    exp = decimal.Decimal(repr(float(x))).normalize().as_tuple().exponent
    return max(0, -int(exp)) if isinstance(exp, int) else 0


def grid_values(spec: Any, where: str = "") -> list[float]:
    """``[start, stop, step]`` → start, start+step, …, stop (inclusive, round-off safe).

    Errors are :class:`Invalid` at ``.grid`` below the key holding the grid."""
    if not (isinstance(spec, list | tuple) and len(spec) == 3 and all(map(is_number, spec))):
        raise Invalid(f"expected [start, stop, step] (three numbers), got {shown(spec)}", ".grid")
    if not all(map(finite_number, spec)):
        raise Invalid(f"start, stop and step must be finite, got {shown(spec)}", ".grid")
    start, stop, step = (float(v) for v in spec)
    if step == 0 or (stop - start) * step < 0:
        raise Invalid(f"step {step:g} does not lead from {start:g} to {stop:g}", ".grid")
    ratio = (stop - start) / step  # inf for a denormal step such as 5e-324
    count = math.floor(ratio + 1e-9) + 1 if math.isfinite(ratio) else math.inf
    if (reason := over_cap("grid_values", count)) is not None:
        raise Invalid(reason, f".grid (step {step:g})")
    ndigits = max(_decimals(start), _decimals(step)) + 2
    return [round(start + i * step, ndigits) + 0.0 for i in range(count)]


def value_list(spec: Any, check, what: str) -> list:
    """A scalar, a list or a ``{grid: …}`` mapping → a non-empty list of checked values.

    ``check(value) -> bool`` accepts one element; ``what`` names the element type in errors
    (:class:`Invalid` at the element's index when the spec is a list or a grid)."""
    if isinstance(spec, Mapping):
        for key in spec:
            if key != "grid":
                hint = did_you_mean(key, ["grid"], 0.0)
                raise Invalid(f"unknown key {key!r}{hint} (valid keys: grid)")
        if "grid" not in spec:
            raise Invalid("a mapping value must be {grid: [start, stop, step]}")
        values: list = grid_values(spec["grid"])
    elif isinstance(spec, list | tuple):
        values = list(spec)
        if not values:
            raise Invalid("empty list")
    else:
        values = [spec]
    for i, v in enumerate(values):
        if not check(v):
            at = "" if len(values) == 1 and not isinstance(spec, list | tuple) else f"[{i}]"
            raise Invalid(f"expected {what}, got {type(v).__name__} {shown(v)}{_hint(v)}", at)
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

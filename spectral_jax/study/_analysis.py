"""Pure summaries of results rows for the report and figures (no I/O, no plotting).

A row's *variant* is what its ``params`` say besides the filter parameters (e.g. CS
``basis``, PS ``product`` and ``edge``) plus a non-default white: rows are only compared
within one variant, so ``product: interpolants`` never competes with ``samples``.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from ..filters import SHAPE_PARAMETERS, radius_to_extent
from ..representations import REPRESENTATION_METHODS
from . import _thesis

#: The filter parameters of a row's ``params`` (the radius and every kind's shape
#: parameters, from the registry ``filters.FILTER_SPECS``).
FILTER_PARAMS = ("radius", *SHAPE_PARAMETERS)


@functools.cache
def _defaults(method: str) -> dict[str, Any]:
    """Option defaults of a method (cached: called once per row of 10⁵-row sweeps)."""
    cls = REPRESENTATION_METHODS.get(method)
    if cls is None:
        return {}
    return {f.name: f.default for f in dataclasses.fields(cls)}


_FILTER_PARAM_SET = frozenset(FILTER_PARAMS)


def variant(row: Mapping[str, Any], drop: Iterable[str] = ()) -> str:
    """Options of a row other than filter parameters and defaults, as ``k=v`` ("" if none)."""
    params, white, drop = row["params"], row.get("white", "reference"), tuple(drop)
    # the value's type is part of the key: 1, 1.0 and True are equal but print differently
    items = tuple((k, v, type(v)) for k, v in params.items() if k not in _FILTER_PARAM_SET)
    try:  # asked several times per row of sweeps with very many rows, which share a few option sets
        return _variant(row["method"], white, items, drop)
    except TypeError:  # an unhashable option value (a list of wavelengths)
        return _variant.__wrapped__(row["method"], white, items, drop)


@functools.lru_cache(maxsize=4096)
def _variant(method: str, white: str, items: tuple, drop: tuple) -> str:
    defaults = _defaults(method)
    parts = [
        f"{k}={v}" for k, v, _ in items if k not in drop and (k not in defaults or defaults[k] != v)
    ]
    if white != "reference":
        parts.append(f"white={white}")
    return ",".join(parts)


def filter_params(row: Mapping[str, Any]) -> dict[str, float]:
    return {k: v for k, v in row["params"].items() if k in FILTER_PARAMS}


def group_key(row: Mapping[str, Any]) -> tuple:
    """Rows with one key came from one Evaluator group (they differ in filter parameters)."""
    return (
        row["label"],
        row["method"],
        row["samples"],
        row["filter"],
        variant(row),
        row["name"].split("/", 1)[0],
    )


def headline_rows(rows: list[Mapping]) -> list[Mapping]:
    """Rows outside parameter sweeps (group keys with one row) plus the lowest-mean row of
    each sweep, in row order."""
    keys = [group_key(r) for r in rows]
    count: dict[tuple, int] = {}
    best: dict[tuple, int] = {}
    for i, (k, r) in enumerate(zip(keys, rows, strict=True)):
        count[k] = count.get(k, 0) + 1
        if k not in best or r["mean"] < rows[best[k]]["mean"]:
            best[k] = i
    keep = set(best.values())
    return [
        r for i, (k, r) in enumerate(zip(keys, rows, strict=True)) if count[k] == 1 or i in keep
    ]


def labels(rows: Iterable[Mapping]) -> list[str]:
    """Labels in first-seen order."""
    return list(dict.fromkeys(r["label"] for r in rows))


def best_per_filter(rows: Iterable[Mapping]) -> dict[tuple, Mapping]:
    """(label, samples, variant, kind) → the lowest-mean filtered PS row."""
    best: dict[tuple, Mapping] = {}
    for r in rows:
        if r["method"] != "PS" or not r["filter"]:
            continue
        key = (r["label"], r["samples"], variant(r), r["filter"])
        if key not in best or r["mean"] < best[key]["mean"]:
            best[key] = r
    return best


def sweep_ranges(rows: Iterable[Mapping]) -> dict[tuple, dict[str, tuple[float, float, int]]]:
    """(label, samples, variant, kind) → {filter parameter: (first, last, count)}: the
    smallest and largest value each parameter took over the filtered PS rows of that key (its
    swept grid, radius included) and how many distinct values."""
    seen: dict[tuple, dict[str, set]] = {}
    for r in rows:
        if r["method"] != "PS" or not r["filter"]:
            continue
        key = (r["label"], r["samples"], variant(r), r["filter"])
        per = seen.setdefault(key, {})
        for k, v in filter_params(r).items():
            per.setdefault(k, set()).add(round(float(v), 12))
    return {
        key: {k: (min(vs), max(vs), len(vs)) for k, vs in per.items()} for key, per in seen.items()
    }


def grid_edges(
    best: Mapping[tuple, Mapping], ranges: Mapping[tuple, Mapping]
) -> dict[tuple, dict[str, str]]:
    """For each best row of :func:`best_per_filter`, the swept parameters (more than one
    value) whose best value is the first or last of its grid: ``{name: "first" | "last"}``.
    Such a winner is on the grid's edge: the true optimum may lie beyond it."""
    out: dict[tuple, dict[str, str]] = {}
    for key, row in best.items():
        flags = {}
        for k, v in filter_params(row).items():
            lo, hi, count = ranges.get(key, {}).get(k, (None, None, 1))
            if count < 2:
                continue
            v = round(float(v), 12)
            if v == lo:
                flags[k] = "first"
            elif v == hi:
                flags[k] = "last"
        if flags:
            out[key] = flags
    return out


def improvements(rows: list[Mapping]) -> list[dict]:
    """Best filtered PS vs unfiltered PS at the same label, N and variant (edge ignored).

    Returns dicts with label, samples, variant, unfiltered (row), best (row), reduction (%).
    """
    plain = {
        (r["label"], r["samples"], variant(r, ["edge"])): r
        for r in rows
        if r["method"] == "PS" and not r["filter"]
    }
    best: dict[tuple, Mapping] = {}
    for r in rows:
        if r["method"] == "PS" and r["filter"]:
            key = (r["label"], r["samples"], variant(r, ["edge"]))
            if key not in best or r["mean"] < best[key]["mean"]:
                best[key] = r
    out = []
    for key, b in best.items():
        if key in plain:
            u = plain[key]
            red = 100.0 * (u["mean"] - b["mean"]) / u["mean"] if u["mean"] else float("nan")
            out.append(
                {
                    "label": key[0],
                    "samples": key[1],
                    "variant": key[2],
                    "unfiltered": u,
                    "best": b,
                    "reduction": red,
                }
            )
    order = labels(rows)
    return sorted(out, key=lambda d: (order.index(d["label"]), d["samples"]))


def row_extent(row: Mapping) -> float:
    """The thesis extent e of a filtered PS row: ``radius · Δ_N / 2.5`` (SPEC §4), rounded
    to 6 decimals so grid extents come out as the integers they are."""
    return round(float(radius_to_extent(float(row["params"]["radius"]), int(row["samples"]))), 6)


def extent_text(row_or_radius, samples: int | None = None) -> str:
    """``e=7`` for a grid extent, ``e=27.3`` otherwise (from a row, or a radius and N)."""
    if isinstance(row_or_radius, Mapping):
        e = row_extent(row_or_radius)
    else:
        e = round(float(radius_to_extent(float(row_or_radius), int(samples))), 6)
    return f"{e:.0f}" if float(e).is_integer() else f"{e:.1f}"


def extent_curves(rows: Iterable[Mapping]) -> dict[tuple, dict[float, float]]:
    """(label, samples, variant, kind) → {thesis extent e: lowest mean over shape parameters}."""
    curves: dict[tuple, dict[float, float]] = {}
    for r in rows:
        if r["method"] != "PS" or not r["filter"]:
            continue
        c = curves.setdefault((r["label"], r["samples"], variant(r), r["filter"]), {})
        e = row_extent(r)
        c[e] = min(c.get(e, float("inf")), r["mean"])
    return {k: dict(sorted(v.items())) for k, v in curves.items() if len(v) > 1}


def unfiltered_means(rows: Iterable[Mapping]) -> dict[tuple, float]:
    """(label, samples, variant without edge) → mean of the unfiltered PS row."""
    return {
        (r["label"], r["samples"], variant(r, ["edge"])): r["mean"]
        for r in rows
        if r["method"] == "PS" and not r["filter"]
    }


def thesis_class(row: Mapping) -> str | None:
    """``"NF"``/``"F"`` when the row's illuminants are exactly the thesis's set of that class
    (CIE A, B, C / F2, F7, F11), else None: only then has a row a thesis counterpart."""
    return _thesis.illuminant_class(str(row.get("illuminants", "")))


def label_classes(rows: Iterable[Mapping]) -> dict[str, str | None]:
    """Label → thesis class of its rows' illuminants (first row of each label)."""
    out: dict[str, str | None] = {}
    for r in rows:
        if r["label"] not in out:
            out[r["label"]] = thesis_class(r)
    return out


def is_thesis_variant(row: Mapping) -> bool:
    """The thesis's set-up: reference white, ``product: samples``, CS with Sun's periodic
    Fourier basis (other PS options, e.g. edge, left at their defaults)."""
    if row.get("white", "reference") != "reference":
        return False
    if row["params"].get("product", "samples") != "samples":
        return False
    drop = ["basis"] if row["method"] == "CS" else []
    if row["method"] == "CS" and row["params"].get("basis") != "fourier":
        return False
    return variant(row, drop) == ""


def thesis_method_value(row: Mapping) -> Mapping | None:
    """Table 6.1/6.2 entry of an unfiltered row (PS4 from Table A.1/A.2's ``none`` row)."""
    klass = thesis_class(row)
    if klass is None or row["filter"] or not is_thesis_variant(row):
        return None
    value = _thesis.methods_table(klass).get((row["method"], int(row["samples"])))
    if value is None and row["method"] == "PS":
        value = _thesis.filters_table(klass).get((int(row["samples"]), "none"))
    return value


def thesis_filter_value(klass: str | None, samples: int, kind: str | None) -> Mapping | None:
    """Table A.1/A.2 cell for PS-``samples`` with filter ``kind`` (None: unfiltered)."""
    if klass is None:
        return None
    return _thesis.filters_table(klass).get((int(samples), kind or "none"))


def thesis_best(klass: str | None, samples: int) -> tuple[str, Mapping] | None:
    """The thesis's best filter at PS-N of a class (lowest legible mean in Table A.1/A.2)."""
    if klass is None:
        return None
    cells = [
        (kind, c)
        for (n, kind), c in _thesis.filters_table(klass).items()
        if n == samples and kind != "none" and c.get("mean") is not None
    ]
    return min(cells, key=lambda kc: kc[1]["mean"]) if cells else None


def segmentation_counts(scenarios, reflectances: Mapping, illuminants: Mapping) -> list[dict]:
    """How many spectra each distinct spike rule (CS/RE scenarios) segments (SPEC §3 a).

    One row per (method, spike options) and reflectance subset (``set:`` label prefix) or
    illuminant group: ``{"rule", "data", "spectra", "segmented"}``.
    """
    rules = {}
    for s in scenarios:
        if s.method in ("CS", "RE"):
            rep = s.representation()
            key = (s.method, rep.threshold, rep.spikes, rep.min_height, rep.min_energy, rep.min_abs)
            rules.setdefault(key, rep)
    out = []
    for (method, threshold, *_), rep in rules.items():
        rule = f"{method} ({threshold:g})" + ("" if rep.spikes else ", spikes off")
        for set_name, (labels, arr) in reflectances.items():
            flagged = np.asarray(rep.mask(arr)).any(axis=-1)
            subsets: dict[str, list[int]] = {}
            for i, lab in enumerate(labels):
                prefix = str(lab).split(":", 1)[0] if ":" in str(lab) else set_name
                subsets.setdefault(prefix, []).append(i)
            for prefix, idx in subsets.items():
                out.append(
                    {
                        "rule": rule,
                        "data": prefix,
                        "spectra": len(idx),
                        "segmented": int(flagged[idx].sum()),
                    }
                )
        for label, arr in illuminants.items():
            flagged = np.asarray(rep.mask(arr)).any(axis=-1)
            out.append(
                {
                    "rule": rule,
                    "data": f"illuminants {label}",
                    "spectra": len(flagged),
                    "segmented": int(flagged.sum()),
                }
            )
    return out

"""The schema of the ``optimise:`` section: :func:`validate_optimise` → a frozen
:class:`~._schema.OptimiseSection` (the keys and defaults are listed in
:mod:`.optimise`'s docstring). No JAX is imported here, so a misspelt key in the section is
answered at once; the tuning loop that runs the section is :mod:`.optimise`.
"""

from __future__ import annotations

import difflib
import pathlib
from collections.abc import Mapping

import numpy as np

from .._limits import check_count, check_limit, check_seed, finite_number, shown
from ..datasets import REFLECTANCE_SETS, is_csv_path, reflectances
from ..filters import (
    EDGE_MODES,
    FILTER_SPECS,
    MAX_RADIUS,
    SHAPE_PARAMETERS,
    THESIS_GRID,
    check_tuning_domain,
    default_radius_bounds,
    extent_to_radius,
    filter_parameter_names,
    filter_spec,
    min_radius,
)
from ..representations import PRODUCT_MODES
from . import _beyond
from ._errors import ConfigError, check_keys, expect_type
from ._schema import (
    TUNED_FILTER_KEYS,
    BeyondEntry,
    FrozenDict,
    Generalise,
    GridAxis,
    OptimiseSection,
    TunedFilter,
    freeze,
)

#: The solvers' names (the keys of :data:`spectral_jax.solvers.SOLVERS`, whose module imports
#: JAX; a test checks that the two agree).
SOLVER_NAMES = ("optimistix-bfgs", "optimistix-lbfgs", "scipy-lbfgsb", "jaxopt-lbfgsb", "grid")

#: Default bounds of the shape parameters: a view of the registry
#: (``filters.FILTER_SPECS[kind].bounds``, their one home); the radius default depends on N
#: (:func:`default_radius_bounds`).
DEFAULT_BOUNDS = {p: b for spec in FILTER_SPECS.values() for p, b in spec.bounds.items()}
SECTION_KEYS = (
    "samples",
    "product",
    "edge",
    "filters",
    "per",
    "solvers",
    "starts",
    "seed",
    "max_steps",
    "rtol",
    "atol",
    "gtol",
    "screen",
    "tail",
    "grid",
    "heatmap",
    "generalise",
)
FILTER_KEYS = TUNED_FILTER_KEYS

PER_VALUES = ("label", "illuminant")
GRID_KEYS = ("extent", "radius", *SHAPE_PARAMETERS)
_NUMBER = (int, float)


def _closest(value, valid) -> str:
    close = difflib.get_close_matches(str(value), list(valid), n=1, cutoff=0.0)
    return f"; did you mean {close[0]!r}?" if close else ""


def _choice(value, valid, where: str) -> str:
    if value not in valid:
        raise ConfigError(
            f"{where}: unknown value {value!r}{_closest(value, valid)} (valid: {', '.join(valid)})"
        )
    return value


def _set_or_csv(value, where: str) -> str:
    """A built-in set name or an existing .csv/.csv.gz path (relative to the config file)."""
    if is_csv_path(value):
        if not pathlib.Path(value).is_file():
            raise ConfigError(f"{where}: no such file {value!r}")
        try:  # read now: a NaN cell or a NUL is refused before run.json, by its key
            reflectances(str(value))
        except ValueError as e:
            raise ConfigError(f"{where}: {e}") from None
        return value
    return _choice(value, REFLECTANCE_SETS, where)


def _as_list(value, where: str) -> list:
    if isinstance(value, str | int | float) and not isinstance(value, bool):
        return [value]
    return list(expect_type(value, list | tuple, where, "a value or a list"))


def _number(value, where: str, positive: bool = False) -> float:
    expect_type(value, _NUMBER, where, "a number")
    if not finite_number(value) or (positive and value <= 0):
        raise ConfigError(
            f"{where}: expected a {'positive ' if positive else ''}finite number, "
            f"got {shown(value)}"
        )
    return float(value)


def _integer(value, where: str, minimum: int) -> int:
    expect_type(value, int, where, "an integer")
    if value < minimum:
        raise ConfigError(f"{where}: expected an integer ≥ {minimum}, got {shown(value)}")
    return int(value)


def _validate_filter(kind: str, spec, where: str, samples: list[int]) -> dict:
    """One ``filters.<kind>`` entry; a radius without given bounds gets
    :func:`default_radius_bounds` per N at run time (left out of ``bounds`` here)."""
    spec = {} if spec is None else spec
    check_keys(spec, FILTER_KEYS, where)
    names = filter_parameter_names(kind)
    tuned = _as_list(spec.get("tune", list(names)), f"{where}.tune")
    if not tuned:
        raise ConfigError(f"{where}.tune: at least one parameter")
    for name in tuned:
        if name not in names:
            raise ConfigError(
                f"{where}.tune: unknown parameter {name!r} of {kind}{_closest(name, names)} "
                f"(valid: {', '.join(names)})"
            )
    bounds = dict(spec.get("bounds") or {})
    check_keys(bounds, tuned, f"{where}.bounds")
    out_bounds = {}
    for name in tuned:
        if name == "radius" and name not in bounds:
            continue  # per N: default_radius_bounds
        b = bounds.get(name, filter_spec(kind).bounds.get(name))
        w = f"{where}.bounds.{name}"
        if b is None:
            raise ConfigError(f"{w}: no default bounds; give [lo, hi]")
        if not isinstance(b, list | tuple) or len(b) != 2:
            raise ConfigError(f"{w}: expected [lo, hi], got {shown(b)}")
        lo, hi = (_number(x, w) for x in b)
        if lo >= hi:
            raise ConfigError(f"{w}: lo must be < hi, got [{lo}, {hi}]")
        if name == "radius" and (lo <= 0 or hi > MAX_RADIUS):
            raise ConfigError(f"{w}: radius bounds must lie in (0, {MAX_RADIUS}], got {shown(b)}")
        out_bounds[name] = (lo, hi)
    start = dict(spec.get("start") or {})
    check_keys(start, tuned, f"{where}.start")
    for name, v in start.items():
        v = _number(v, f"{where}.start.{name}")
        boxes = (
            [out_bounds[name]]
            if name in out_bounds
            else [default_radius_bounds(n) for n in samples]
        )
        for lo, hi in boxes:
            if not lo <= v <= hi:
                raise ConfigError(
                    f"{where}.start.{name}: {v} is outside the bounds [{lo:g}, {hi:g}]"
                )
        start[name] = v
    fixed = dict(spec.get("fixed") or {})
    check_keys(fixed, [n for n in names if n not in tuned], f"{where}.fixed")
    fixed = {k: _number(v, f"{where}.fixed.{k}") for k, v in fixed.items()}
    if "radius" in fixed and fixed["radius"] <= 0:
        raise ConfigError(f"{where}.fixed.radius: must be > 0")
    if "radius" in names and "radius" not in tuned and "radius" not in fixed:
        raise ConfigError(  # the objective needs every radius free or fixed
            f"{where}.tune: {shown(tuned)} leaves the radius unset; tune it too or give "
            "fixed: {radius: …}"
        )
    return {"tune": tuned, "bounds": out_bounds, "start": start, "fixed": fixed}


def _validate_grid(grid, where: str) -> dict[str, GridAxis]:
    grid = {} if grid is None else grid
    check_keys(grid, GRID_KEYS, where)
    out = {}
    for key, v in grid.items():
        w = f"{where}.{key}"
        if isinstance(v, Mapping):
            check_keys(v, ["values"], w)
            v = v.get("values")
            if not isinstance(v, list | tuple) or not v:
                raise ConfigError(f"{w}.values: expected a non-empty list of numbers")
            out[key] = GridAxis("values", tuple(_number(x, w) for x in v))
            continue
        if not isinstance(v, list | tuple) or not v:
            raise ConfigError(f"{w}: expected [start, stop, step] or a list of values")
        vals = tuple(_number(x, w) for x in v)
        if len(v) == 3 and (vals[2] <= 0 or vals[1] < vals[0]):
            raise ConfigError(f"{w}: [start, stop, step] needs step > 0 and stop ≥ start")
        out[key] = GridAxis("range" if len(v) == 3 else "list", vals)
    return out


#: The thesis's grid (:data:`spectral_jax.filters.THESIS_GRID`) as axes.
_THESIS_AXES = {k: GridAxis("range", tuple(float(x) for x in v)) for k, v in THESIS_GRID.items()}


def _tail(spec, where: str) -> FrozenDict | None:
    """The ``tail`` option (checked by :func:`spectral_jax.solvers.validate_tail`, imported
    only when a tail is given: the solvers import JAX)."""
    if spec is None:
        return None
    from ..solvers import validate_tail

    try:
        return FrozenDict(validate_tail(spec))
    except ValueError as e:
        raise ConfigError(f"{where}: {e}") from None


def _heatmap(spec, where: str) -> int | None:
    if spec is True:
        spec = {"resolution": 41}
    if spec in (False, None):
        return None
    check_keys(spec, ["resolution"], where)
    return _integer(spec.get("resolution", 41), f"{where}.resolution", 2)


def _generalise(gen, where: str) -> Generalise | None:
    if gen is None:
        return None
    check_keys(gen, ["train", "test"], where)
    if "train" not in gen or "test" not in gen:
        raise ConfigError(f"{where}: needs 'train' and 'test'")
    train = _set_or_csv(gen["train"], f"{where}.train")
    tests = [_set_or_csv(t, f"{where}.test") for t in _as_list(gen["test"], f"{where}.test")]
    return Generalise(train, tuple(tests))


def _warp_entry(name: str, spec: Mapping, where: str, given, starts) -> BeyondEntry:
    """``tune: [warp]`` (issue 23): MESE-N with its warp learned (the 7 gap logits; z = 0
    is the linear warp), a :class:`BeyondEntry` without a filter. Keys: ``tune``,
    ``bounds: {warp: [lo, hi]}`` (the logits' box), ``starts``."""
    check_keys(spec, ["tune", "bounds"], where)
    tuned = _as_list(spec["tune"], f"{where}.tune")
    if tuned != ["warp"]:
        raise ConfigError(f"{where}.tune: a MESE warp is tuned alone (tune: [warp])")
    bounds = dict(expect_type(spec.get("bounds") or {}, Mapping, f"{where}.bounds", "a mapping"))
    check_keys(bounds, ["warp"], f"{where}.bounds")
    b = bounds.get("warp", _beyond.WARP_BOUNDS)
    if not isinstance(b, list | tuple) or len(b) != 2:
        raise ConfigError(f"{where}.bounds.warp: expected [lo, hi], got {shown(b)}")
    lo, hi = (_number(x, f"{where}.bounds.warp") for x in b)
    if not lo < 0 < hi:
        raise ConfigError(f"{where}.bounds.warp: [lo, hi] must hold 0 (the linear warp)")
    return BeyondEntry(
        name=name,
        wavelengths="uniform",
        endpoints="fixed",
        separate=None,
        kind=None,
        weights="sampled",
        tune=("warp",),
        bounds=FrozenDict({"warp": (lo, hi)}),
        start=FrozenDict(),
        fixed=FrozenDict(),
        given=freeze(given),
        starts=starts,
    )


def _entry(kind: str, spec, where: str, samples: list[int]) -> TunedFilter | BeyondEntry:
    """One ``filters`` entry: the thesis schema, or one beyond it (:mod:`._beyond`); either
    may set its own ``starts`` (else the section's), e.g. for a kernel with several basins."""
    given, starts = spec, None
    if isinstance(spec, Mapping) and "starts" in spec:
        starts = check_count("starts", spec["starts"], f"{where}.starts", ConfigError)
        spec = {k: v for k, v in spec.items() if k != "starts"}
    if _beyond.is_warp(spec):
        return _warp_entry(kind, spec, where, given, starts)
    if _beyond.is_beyond(kind, spec):
        e = _beyond.validate_entry(kind, spec, where, samples, _validate_filter)
        return BeyondEntry(
            name=kind,
            wavelengths=e["wavelengths"],
            endpoints=e["endpoints"],
            separate=e["separate"],
            kind=e["kind"],
            weights=e["weights"],
            tune=tuple(e["tune"]),
            bounds=FrozenDict(e["bounds"]),
            start=FrozenDict(e["start"]),
            fixed=FrozenDict(e["fixed"]),
            given=freeze(given),
            starts=starts,
        )
    _choice(kind, list(FILTER_SPECS), where.rsplit(".", 1)[0])
    f = _validate_filter(kind, spec, where, samples)
    return TunedFilter(
        kind,
        tuple(f["tune"]),
        FrozenDict(f["bounds"]),
        FrozenDict(f["start"]),
        FrozenDict(f["fixed"]),
        starts,
    )


def validate_optimise(section: Mapping, where: str = "optimise") -> OptimiseSection:
    """Check an ``optimise:`` section; return it typed, with the defaults filled in.

    Raises :class:`ConfigError` naming the bad key (and the closest valid key or value).
    The section's own ``to_dict()`` validates again to an equal section.
    """
    expect_type(section, Mapping, where, "a mapping")
    section = {k: v for k, v in section.items() if k != "_beyond"}  # our own output
    check_keys(section, SECTION_KEYS, where)
    if "filters" not in section:
        raise ConfigError(f"{where}: missing key 'filters'")
    samples = [
        _integer(n, f"{where}.samples", 2)
        for n in _as_list(section.get("samples", [16]), f"{where}.samples")
    ]
    product = _choice(section.get("product", "samples"), PRODUCT_MODES, f"{where}.product")
    edge = _choice(section.get("edge", "zero"), EDGE_MODES, f"{where}.edge")
    filters = section["filters"]
    if not isinstance(filters, Mapping) or not filters:
        raise ConfigError(f"{where}.filters: expected a non-empty mapping kind → settings")
    entries = {k: _entry(k, v, f"{where}.filters.{k}", samples) for k, v in filters.items()}
    per = [
        _choice(p, PER_VALUES, f"{where}.per")
        for p in _as_list(section.get("per", ["label"]), f"{where}.per")
    ]
    solvers = [
        _choice(s, SOLVER_NAMES, f"{where}.solvers")
        for s in _as_list(section.get("solvers", list(SOLVER_NAMES)), f"{where}.solvers")
    ]
    if not per or not solvers:
        raise ConfigError(f"{where}: 'per' and 'solvers' need at least one entry")
    tol = {
        key: _number(section.get(key, default), f"{where}.{key}", positive=True)
        for key, default in (("rtol", 1e-6), ("atol", 1e-8), ("gtol", 1e-6))
    }
    out = OptimiseSection(
        samples=tuple(samples),
        product=product,
        edge=edge,
        filters=FrozenDict(entries),
        per=tuple(per),
        solvers=tuple(solvers),
        starts=check_count("starts", section.get("starts", 8), f"{where}.starts", ConfigError),
        seed=check_seed(section.get("seed", 0), f"{where}.seed", ConfigError),
        max_steps=_integer(section.get("max_steps", 200), f"{where}.max_steps", 1),
        screen=check_count("screen", section.get("screen", 4), f"{where}.screen", ConfigError),
        **tol,
        tail=_tail(section.get("tail"), f"{where}.tail"),
        grid=FrozenDict(_validate_grid(section.get("grid"), f"{where}.grid")),
        heatmap=_heatmap(section.get("heatmap", {"resolution": 41}), f"{where}.heatmap"),
        generalise=_generalise(section.get("generalise"), f"{where}.generalise"),
    )
    axes = {**_THESIS_AXES, **out.grid}
    for kind, f in out.tuned.items():
        for name in f.tune:
            if name != "radius" and name not in axes:
                raise ConfigError(f"{where}.grid: no grid for {kind} parameter {name!r}")
    _check_budgets_and_domains(out, where)
    return out


def _check_budgets_and_domains(out: OptimiseSection, where: str) -> None:
    """Sizes against :mod:`spectral_jax._limits` and parameters against the kernels' domains
    (``filters.FILTER_DOMAINS``; PS-N's smallest usable radius), before anything runs."""
    check_limit("samples", max(out.samples), f"{where}.samples", ConfigError)
    if out.heatmap:
        res = out.heatmap
        check_limit("heatmap_cells", res * res, f"{where}.heatmap.resolution", ConfigError)
    axes = {**_THESIS_AXES, **out.grid}
    for kind, f in out.tuned.items():
        at = f"{where}.filters.{kind}"
        try:
            check_tuning_domain(kind, f.bounds, f.fixed, at)
        except ValueError as e:
            raise ConfigError(str(e)) from None
        lo_r = f.bounds["radius"][0] if "radius" in f.bounds else f.fixed.get("radius")
        for n in out.samples:
            if lo_r is not None and not lo_r > min_radius(n):
                raise ConfigError(
                    f"{at}: radius {lo_r:g} on PS{n} leaves target samples with no dense "
                    f"node in the support; PS{n} needs radius > {min_radius(n):.4g}"
                )
        if "grid" in out.solvers:
            points = 1.0
            for name in f.tune:
                key = name if name != "radius" or "radius" in axes else "extent"
                points *= axes[key].count()
            check_limit("grid_points", points, f"{where}.grid ({kind})", ConfigError)
            _check_grid_in_bounds(f, axes, out.samples, where, at)


def _axis_values(axis: GridAxis) -> np.ndarray:
    """The values of a grid axis as ``solvers.grid_axes`` builds them (jax-free here)."""
    if axis.form != "range":
        return np.asarray(axis.values, float)
    start, stop, step = axis.values
    return np.round(start + step * np.arange(int(axis.count())), 10)


def _check_grid_in_bounds(f: TunedFilter, axes: Mapping, samples, where: str, at: str) -> None:
    """Every tuned parameter keeps at least one grid value inside its bounds on every PS-N
    (the grid solver sweeps only those), else a ConfigError naming both keys."""
    for name in f.tune:
        key = name if name != "radius" or "radius" in axes else "extent"
        values = _axis_values(axes[key])
        for n in samples:
            v = extent_to_radius(values, n) if key == "extent" else values
            lo, hi = f.bounds.get(name) or default_radius_bounds(n)
            if not np.any((v >= lo - 1e-12) & (v <= hi + 1e-12)):
                given = "" if name in f.bounds else " (the default)"
                grid = ", ".join(f"{x:g}" for x in v[:4]) + (", …" if v.size > 4 else "")
                raise ConfigError(
                    f"{at}.bounds.{name}: [{lo:g}, {hi:g}]{given} holds no value "
                    f"of the grid's {key} axis on PS{n} ({where}.grid.{key}: {grid})"
                )

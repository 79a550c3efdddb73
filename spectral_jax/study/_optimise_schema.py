"""The schema of the ``optimise:`` section: its models (:class:`Optimise`; the keys and
defaults are also listed in :mod:`.optimise`'s docstring) and :func:`validate_optimise` →
a frozen :class:`~._schema.OptimiseSection`. No JAX is imported for the models, so a
misspelt key in the section is answered at once; the tuning loop is :mod:`.optimise`.

A ``filters`` entry is one of two forms (a union told apart by its keys): the thesis's
(:class:`TunedEntry`, its name is the filter kind) or one beyond it (:class:`BeyondEntry`,
:mod:`._beyond`: integrated weights, separate filters, learned or Meyer wavelengths).
"""

import dataclasses
import pathlib
from collections.abc import Mapping
from typing import Annotated, Any

import numpy as np
from pydantic import Discriminator, Tag, create_model, model_validator

from .._limits import check_limit, check_seed, finite_number, shown
from ..datasets import REFLECTANCE_SETS, is_csv_path, reflectances
from ..filters import (
    EDGE_MODES,
    FILTER_SPECS,
    FREE,
    MAX_RADIUS,
    SHAPE_PARAMETERS,
    THESIS_GRID,
    WEIGHT_MODES,
    check_tuning_domain,
    default_radius_bounds,
    extent_to_radius,
    filter_parameter_names,
    filter_spec,
    min_radius,
)
from ..representations import PRODUCT_MODES
from ._beyond import WARP_BOUNDS, is_warp
from ._errors import ConfigError, Invalid, below, choice, did_you_mean, expect
from ._models import Model, _v, _validate, capped, first_error, lifted, within_cap
from ._schema import (
    BeyondEntry,
    FreeEntry,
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
PER_VALUES = ("label", "illuminant")
ROLES = ("illuminants", "reflectances")
#: Wavelength modes that need no quadrature (:func:`._beyond.wavelength_modes` adds Meyer's).
PLAIN_MODES = ("uniform", "learned")
ENDPOINT_MODES = ("fixed", "free")
#: Default box of the wavelength gap logits: gaps may differ by a factor e⁸ ≈ 3000.
WAVELENGTH_BOUNDS = (-4.0, 4.0)


# -- value types ------------------------------------------------------------------------------


def _number(v: Any, positive: bool = False) -> float:
    expect(v, int | float, "a number")
    if not finite_number(v) or (positive and v <= 0):
        raise Invalid(f"expected a {'positive ' if positive else ''}finite number, got {shown(v)}")
    return float(v)


def _integer(v: Any, minimum: int) -> int:
    expect(v, int, "an integer")
    if v < minimum:
        raise Invalid(f"expected an integer ≥ {minimum}, got {shown(v)}")
    return int(v)


def _as_list(v: Any) -> list:
    if isinstance(v, str | int | float) and not isinstance(v, bool):
        return [v]
    return list(expect(v, list | tuple, "a value or a list"))


def _box(v: Any) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise Invalid(f"expected [lo, hi], got {shown(v)}")
    lo, hi = (_number(x) for x in v)
    if lo >= hi:
        raise Invalid(f"lo must be < hi, got [{lo}, {hi}]")
    return lo, hi


def _mapping_of(check):
    """A mapping name → value (None: empty), each value checked by ``check``."""

    def parse(v: Any) -> dict:
        out = {}
        for k, x in dict(expect(v, Mapping, "a mapping") if v else {}).items():
            with below(f".{k}"):
                out[k] = check(x)
        return out

    return _v(parse, dict)


def names_of(valid):
    """A value or a list, each one of ``valid``."""
    return _v(lambda v: tuple(choice(x, valid, "value", 0.0) for x in _as_list(v)), tuple)


def value_of(valid, cutoff: float = 0.0):
    return _v(lambda v: choice(v, valid, "value", cutoff), str)


Positive = _v(lambda v: _number(v, True), float)


class _Entry(Model):
    """What a ``filters`` entry tunes (default: radius and every shape parameter), in which
    box (``name: [lo, hi]``; defaults: the kind's, the radius's per N), from where (the
    first start; else the centre) and the values of the parameters not tuned."""

    tune: _v(_as_list, list) | None = None
    bounds: _mapping_of(_box) = {}
    start: _mapping_of(_number) = {}
    fixed: _mapping_of(_number) = {}

    @classmethod
    def prepare(cls, data: Any) -> Any:
        return {} if data is None else data


class TunedEntry(_Entry):
    """A thesis ``filters.<kind>`` entry; ``starts``: its own number of starts."""

    starts: capped("starts") | None = None


class Side(_Entry):
    """One side of separate filters (the lights' or the materials'): a filter kind."""

    kind: Any
    weights: value_of(WEIGHT_MODES, 1.0) = "sampled"


def _side(v: Any) -> Side | None:
    if _none(v):
        return None
    if not isinstance(v, Mapping) or "kind" not in v:
        raise Invalid("expected none or a mapping with 'kind'")
    return _validate(Side, v)


class BeyondEntry_(TunedEntry):  # noqa: N801 - the schema of _schema.BeyondEntry
    """An entry beyond the thesis (:mod:`._beyond`), of any name: a ``kind`` (or none;
    default: the entry's name) with ``weights``, learned or Meyer ``wavelengths``
    (``endpoints``: learned only), or separate ``illuminants`` / ``reflectances`` filters."""

    kind: Any = None
    weights: value_of(WEIGHT_MODES, 1.0) = "sampled"
    wavelengths: Any = "uniform"
    endpoints: Any = "fixed"
    illuminants: _v(_side) = None
    reflectances: _v(_side) = None

    @classmethod
    def prepare(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and data.get("endpoints", "fixed") not in ENDPOINT_MODES:
            raise Invalid(f"expected fixed or free, got {data['endpoints']!r}", ".endpoints")
        return data


def is_beyond(name: str, spec: Any) -> bool:
    """True if a ``filters`` entry is one beyond the thesis: it uses one of ``kind``,
    ``weights``, ``wavelengths``, ``endpoints``, ``illuminants``, ``reflectances``."""
    return isinstance(spec, Mapping) and bool(
        set(spec) & (set(BeyondEntry_.model_fields) - set(TunedEntry.model_fields))
    )


def _nonneg(v: Any) -> float:
    expect(v, int | float, "a number")
    if not finite_number(v) or v < 0:
        raise Invalid(f"expected a finite number ≥ 0, got {shown(v)}")
    return float(v)


#: How a free entry treats its rows' sums (``spectral_jax.solvers.tune_free``'s ``rows``).
FREE_ROW_MODES = ("penalty", "sum")

#: A free-form prefilter entry (issue 24; ``kind: free``, any name): PS-N's (N, 81) matrix
#: tuned by L-BFGS from the weights of the entry named in ``from`` (a Python keyword, so
#: the model is built by name); ``smoothness``, ``rows``, ``rows_weight``, ``bandwidth``
#: as ``tune_free`` takes them; ``max_steps`` (L-BFGS iterations; else the section's).
FreeEntry_ = create_model(  # noqa: N816 - the schema of _schema.FreeEntry
    "FreeEntry_",
    __base__=Model,
    __doc__="A ``kind: free`` entry: the free-form prefilter learned from another entry.",
    **{
        "kind": (_v(lambda v: choice(v, (FREE,), "value", 0.0), str), ...),
        "from": (_v(lambda v: expect(v, str, "the name of another filters entry"), str), ...),
        "smoothness": (_v(_nonneg, float), 0.0),
        "rows": (_v(lambda v: None if v is None else choice(v, FREE_ROW_MODES, "value")), None),
        "rows_weight": (_v(_nonneg, float), 1.0),
        "bandwidth": (_v(lambda v: None if v is None else _nonneg(v)), None),
        "max_steps": (_v(lambda v: None if v is None else _integer(v, 1)), None),
    },
)


def is_free(spec: Any) -> bool:
    """True for a ``filters`` entry with ``kind: free`` (the free-form prefilter)."""
    return isinstance(spec, Mapping) and spec.get("kind") == FREE


def entry_model(spec: Any) -> type:
    """The model of a ``filters`` entry as written: :data:`FreeEntry_`,
    :class:`BeyondEntry_` or :class:`TunedEntry`."""
    if is_free(spec):
        return FreeEntry_
    return BeyondEntry_ if is_beyond("", spec) else TunedEntry


def _form(v: Any) -> str:
    return "<free>" if is_free(v) else "<beyond>" if is_beyond("", v) else "<thesis>"


#: The three forms of an entry, told apart by its keys.
FilterEntry = Annotated[
    Annotated[TunedEntry, Tag("<thesis>")]
    | Annotated[BeyondEntry_, Tag("<beyond>")]
    | Annotated[FreeEntry_, Tag("<free>")],
    Discriminator(_form),
]


def _axis(v: Any) -> GridAxis:
    if isinstance(v, Mapping):
        if set(v) - {"values"}:
            key = next(iter(set(v) - {"values"}))
            hint = did_you_mean(key, ["values"], 0.0)
            raise Invalid(f"unknown key {key!r}{hint} (valid keys: values)")
        v = v.get("values")
        if not isinstance(v, list | tuple) or not v:
            raise Invalid("expected a non-empty list of numbers", ".values")
        return GridAxis("values", tuple(_number(x) for x in v))
    if not isinstance(v, list | tuple) or not v:
        raise Invalid("expected [start, stop, step] or a list of values")
    values = tuple(_number(x) for x in v)
    if len(v) == 3 and (values[2] <= 0 or values[1] < values[0]):
        raise Invalid("[start, stop, step] needs step > 0 and stop ≥ start")
    return GridAxis("range" if len(v) == 3 else "list", values)


#: The grid solver's axes: [start, stop, step] (stop included), a list of values (not
#: three) or {values: [...]}; the thesis's resolution for the axes not given.
Grid = create_model(
    "Grid",
    __base__=Model,
    **{k: (_v(_axis), None) for k in ("extent", "radius", *SHAPE_PARAMETERS)},
)


class Heatmap(Model):
    """The Mitchell (b, c) heat maps; ``true``: the default resolution, ``false``: none."""

    resolution: _v(lambda v: _integer(v, 2), int) = 41


def _heatmap(v: Any) -> Heatmap | None:
    if v in (False, None):
        return None
    heat = Heatmap() if v is True else _validate(Heatmap, v)
    within_cap("heatmap_cells", [heat.resolution**2], ".resolution")
    return heat


class GeneraliseModel(Model):
    """Tune on ``train`` (a set name, a CSV path, or the labels ``train:…``), score on each
    of ``test``."""

    train: Any = None
    test: _v(_as_list, list) = None

    @model_validator(mode="after")
    def _both(self):
        if self.train is None or self.test is None:
            raise Invalid("needs 'train' and 'test'")
        return self


class Optimise(Model):
    """The ``optimise:`` section: gradient tuning of PS-N filter parameters beside the
    thesis's grid search (docs/config.md lists what each key does)."""

    samples: _v(lambda v: tuple(_integer(n, 2) for n in _as_list(v)), tuple) = (16,)
    product: value_of(PRODUCT_MODES) = "samples"
    edge: value_of(EDGE_MODES) = "zero"
    filters: dict[str, FilterEntry] = None
    per: names_of(PER_VALUES) = ("label",)
    solvers: names_of(SOLVER_NAMES) = SOLVER_NAMES
    starts: capped("starts") = 8
    seed: _v(lambda v: lifted(check_seed, v), int) = 0
    max_steps: _v(lambda v: _integer(v, 1), int) = 200
    rtol: Positive = 1e-6
    atol: Positive = 1e-8
    gtol: Positive = 1e-6
    screen: capped("screen") = 4
    tail: Any = None  # checked by the solvers (they import JAX) when the section resolves
    grid: _v(lambda v: _validate(Grid, v or {})) = Grid()
    heatmap: _v(_heatmap) = Heatmap()
    generalise: _v(lambda v: None if v is None else _validate(GeneraliseModel, v)) = None

    @classmethod
    def prepare(cls, data: Any) -> Any:
        if isinstance(data, Mapping):  # our own output validates again
            data = {k: v for k, v in data.items() if k != "_beyond"}
            if "filters" not in data:
                raise Invalid("missing key 'filters'")
            if not isinstance(data["filters"], Mapping) or not data["filters"]:
                raise Invalid("expected a non-empty mapping kind → settings", ".filters")
        return data

    @model_validator(mode="after")
    def _rules(self):
        if not self.per or not self.solvers:
            raise Invalid("'per' and 'solvers' need at least one entry")
        within_cap("samples", self.samples, ".samples")
        return self


# -- the section's resolution: defaults per kind, the rules between its keys ------------------


def _keys(mapping: Mapping, valid, at: str) -> None:
    """Keys of ``mapping`` within ``valid`` (a set the entry's other keys decide)."""
    valid = list(valid)
    for key in mapping:
        if key not in valid:
            hint = did_you_mean(key, valid, 0.0)
            raise Invalid(f"unknown key {key!r}{hint} (valid keys: {', '.join(valid)})", at)


def _filter(kind: str, e: _Entry, samples: list[int]) -> dict:
    """One filter's tuning (a thesis entry or a side): the tuned names, their boxes (a
    radius without given bounds gets :func:`default_radius_bounds` per N at run time, left
    out here), the first start and the fixed values."""
    names = filter_parameter_names(kind)
    tuned = list(names) if e.tune is None else e.tune
    if not tuned:
        raise Invalid("at least one parameter", ".tune")
    for n in tuned:
        if n not in names:
            hint = did_you_mean(n, names, 0.0)
            raise Invalid(
                f"unknown parameter {n!r} of {kind}{hint} (valid: {', '.join(names)})", ".tune"
            )
    _keys(e.bounds, tuned, ".bounds")
    bounds = {}
    for n in (n for n in tuned if n != "radius" or n in e.bounds):  # else per N
        box, at = e.bounds.get(n, filter_spec(kind).bounds.get(n)), f".bounds.{n}"
        if box is None:
            raise Invalid("no default bounds; give [lo, hi]", at)
        if n == "radius" and (box[0] <= 0 or box[1] > MAX_RADIUS):
            raise Invalid(
                f"radius bounds must lie in (0, {MAX_RADIUS}], got {shown(list(box))}", at
            )
        bounds[n] = (float(box[0]), float(box[1]))
    _keys(e.start, tuned, ".start")
    for n, v in e.start.items():
        for lo, hi in [bounds[n]] if n in bounds else map(default_radius_bounds, samples):
            if not lo <= v <= hi:
                raise Invalid(f"{v} is outside the bounds [{lo:g}, {hi:g}]", f".start.{n}")
    _keys(e.fixed, [n for n in names if n not in tuned], ".fixed")
    if e.fixed.get("radius", 1) <= 0:
        raise Invalid("must be > 0", ".fixed.radius")
    if "radius" in names and "radius" not in tuned and "radius" not in e.fixed:
        raise Invalid(  # the objective needs every radius free or fixed
            f"{shown(tuned)} leaves the radius unset; tune it too or give fixed: {{radius: …}}",
            ".tune",
        )
    return {"tune": tuned, "bounds": bounds, "start": e.start, "fixed": e.fixed}


def _side_filter(kind: Any, e: _Entry, weights: str, samples: list[int]) -> dict:
    """One filter of a beyond entry: a thesis filter plus ``weights``, inside its domain."""
    if kind not in FILTER_SPECS:
        valid = ", ".join(FILTER_SPECS)
        raise Invalid(f"unknown filter {kind!r} (valid: {valid}, none)", ".kind")
    out = _filter(kind, e, samples)
    lifted(check_tuning_domain, kind, out["bounds"], out["fixed"])
    return {"kind": kind, "weights": weights, **out}


def _none(v: Any) -> bool:
    return v is None or (isinstance(v, str) and v.lower() == "none")


def _beyond(name: str, e: BeyondEntry_, given: Mapping, samples: list[int]) -> dict:
    """A beyond entry → the fields of :class:`~._schema.BeyondEntry`; names of separate
    filters' parameters are ``illuminants.<p>`` / ``reflectances.<p>``."""
    mode = e.wavelengths
    if mode not in PLAIN_MODES:
        from ._beyond import wavelength_modes  # Meyer's modes: the quadrature module (JAX)

        if mode not in (modes := wavelength_modes()):
            raise Invalid(f"unknown value {mode!r} (valid: {', '.join(modes)})", ".wavelengths")
    if "endpoints" in given and mode != "learned":
        raise Invalid("applies to wavelengths: learned only", ".endpoints")
    bounds = dict(e.bounds)
    wl = bounds.pop("wavelengths", WAVELENGTH_BOUNDS)
    if "wavelengths" in e.bounds and mode != "learned":
        raise Invalid("applies to wavelengths: learned only", ".bounds.wavelengths")
    out = {"wavelengths": mode, "endpoints": e.endpoints, "separate": None, "kind": None}
    out |= {"weights": "sampled", "tune": [], "bounds": {}, "start": {}, "fixed": {}}
    if set(given) & set(ROLES):
        clash = set(given) & {"kind", "weights", "tune", "start", "fixed"} | (
            {"bounds"} if bounds else set()
        )
        if clash:
            raise Invalid(
                f"with separate filters give {sorted(clash)} inside illuminants / reflectances"
            )
        sides = []
        for role, side in ((r, getattr(e, r)) for r in ROLES):
            if side is None:
                sides.append((None, "sampled"))
                continue
            with below(f".{role}"):
                v = _side_filter(side.kind, side, side.weights, samples)
            sides.append((v["kind"], v["weights"]))
            for key in ("bounds", "start", "fixed"):
                out[key].update({f"{role}.{k}": x for k, x in v[key].items()})
            out["tune"] += [f"{role}.{k}" for k in v["tune"]]
        out["separate"] = tuple(sides)
        if all(k is None for k, _ in sides) and mode != "learned":
            raise Invalid("both sides unfiltered and nothing learned")
    else:
        if "kind" not in given and name not in FILTER_SPECS:
            raise Invalid("give 'kind' (a filter kind or none)")
        kind = e.kind if "kind" in given else name
        if _none(kind):
            if mode != "learned":
                raise Invalid("kind none needs wavelengths: learned")
            if set(given) & {"tune", "start", "fixed"} or bounds:
                raise Invalid("kind none has no filter parameters")
        else:
            v = _side_filter(kind, e.model_copy(update={"bounds": bounds}), e.weights, samples)
            out |= {k: v[k] for k in ("kind", "weights", "tune", "bounds", "start", "fixed")}
    if mode == "learned":
        key = "wavelengths" if e.endpoints == "fixed" else "wavelengths+ends"
        out["tune"] = [*out["tune"], key]
        out["bounds"][key] = tuple(wl)
    return out


def _warp_entry(name: str, e: TunedEntry, given: Mapping) -> BeyondEntry:
    """``tune: [warp]`` (issue 23): MESE-N with its warp learned (the 7 gap logits; z = 0
    is the linear warp), a :class:`~._schema.BeyondEntry` without a filter. Keys: ``tune``,
    ``bounds: {warp: [lo, hi]}`` (the logits' box, holding 0), ``starts``."""
    if e.tune != ["warp"]:
        raise Invalid("a MESE warp is tuned alone (tune: [warp])", ".tune")
    _keys(given, ["tune", "bounds", "starts"], "")
    _keys(e.bounds, ["warp"], ".bounds")
    lo, hi = e.bounds.get("warp", WARP_BOUNDS)
    if not lo < 0 < hi:
        raise Invalid("[lo, hi] must hold 0 (the linear warp)", ".bounds.warp")
    return BeyondEntry(
        name=name,
        wavelengths="uniform",
        endpoints="fixed",
        separate=None,
        kind=None,
        weights="sampled",
        tune=("warp",),
        bounds=FrozenDict({"warp": (float(lo), float(hi))}),
        start=FrozenDict(),
        fixed=FrozenDict(),
        given=freeze(given),
        starts=e.starts,
    )


def _entry(name: str, e, given: Any, samples: list[int]) -> TunedFilter | BeyondEntry:
    """One ``filters`` entry, typed; either form may set its own ``starts``."""
    if isinstance(e, BeyondEntry_):
        f = _beyond(name, e, given, samples)
        f |= {"name": name, "given": freeze(given)}
    else:
        f = {"kind": name, **_filter(name, e, samples)}
    f |= {k: FrozenDict(f[k]) for k in ("bounds", "start", "fixed")} | {"tune": tuple(f["tune"])}
    return (BeyondEntry if isinstance(e, BeyondEntry_) else TunedFilter)(**f, starts=e.starts)


def _free_entry(name: str, e: Any, entries: Mapping) -> FreeEntry:
    """A ``kind: free`` entry: its ``from`` names another entry whose representation is
    PS-N with one kernel filter at uniform wavelengths (the matrix starts at its tuned
    weights, :func:`spectral_jax.filters.free_weights_from`)."""
    source = getattr(e, "from")
    others = [k for k in entries if k != name]
    if source not in others:
        hint = did_you_mean(source, others, 0.0)
        raise Invalid(
            f"unknown entry {source!r}{hint} (valid: {', '.join(others) or 'none'})", ".from"
        )
    target = entries[source]
    why = None
    if target is None or isinstance(target, FreeEntry):
        why = "is itself a free-form prefilter"
    elif isinstance(target, BeyondEntry):
        if tuple(target.tune) == ("warp",):
            why = "is a MESE warp"
        elif target.separate is not None:
            why = "has separate filters"
        elif target.kind is None:
            why = "has no filter"
        elif target.wavelengths != "uniform":
            why = f"has {target.wavelengths} wavelengths"
    if why is not None:
        raise Invalid(
            f"{source!r} {why}; name an entry with one kernel filter at uniform wavelengths",
            ".from",
        )
    return FreeEntry(
        name=name,
        source=source,
        smoothness=e.smoothness,
        rows=e.rows,
        rows_weight=e.rows_weight,
        bandwidth=e.bandwidth,
        max_steps=e.max_steps,
    )


def _set_or_csv(value: Any, where: str) -> str:
    """A built-in set name or an existing .csv/.csv.gz path (relative to the config file)."""
    if is_csv_path(value):
        if not pathlib.Path(value).is_file():
            raise ConfigError(f"{where}: no such file {value!r}")
        try:  # read now: a NaN cell or a NUL is refused before run.json, by its key
            reflectances(str(value))
        except ValueError as e:
            raise ConfigError(f"{where}: {e}") from None
        return value
    try:
        return choice(value, REFLECTANCE_SETS, "value", 0.0)
    except Invalid as e:
        raise ConfigError(f"{where}: {e}") from None


def validate_optimise(section: Any, where: str = "optimise") -> OptimiseSection:
    """Check an ``optimise:`` section; return it typed, with the defaults filled in.

    Raises :class:`ConfigError` naming the bad key (and the closest valid key or value).
    The section's own ``to_dict()`` validates again to an equal section."""
    from pydantic import ValidationError

    try:
        model = Optimise.model_validate(section)
    except ValidationError as e:
        raise first_error(e, where) from None
    return resolve_optimise(model, section, where)


def resolve_optimise(m: Optimise, given: Mapping, where: str = "optimise") -> OptimiseSection:
    """The validated section (``given``: as written) → the typed section, with every rule
    between its keys checked (defaults per kind, the grid against the bounds, budgets)."""
    samples = list(m.samples)
    entries = {}
    for name, e in m.filters.items():
        at = f"{where}.filters.{name}"
        if isinstance(e, FreeEntry_):  # after the loop: its source may come later
            entries[name] = None
            continue
        warp = isinstance(e, TunedEntry) and is_warp(given["filters"][name])
        try:
            if not isinstance(e, BeyondEntry_) and not warp:
                choice(name, list(FILTER_SPECS), "value", 0.0)
        except Invalid as x:
            raise ConfigError(f"{where}.filters: {x}") from None
        try:
            if warp:  # MESE-N's warp (issue 23), any name
                entries[name] = _warp_entry(name, e, given["filters"][name])
                continue
            entries[name] = _entry(name, e, given["filters"][name], samples)
        except Invalid as x:
            raise ConfigError(f"{at}{x.at}: {x}") from None
    for name, e in m.filters.items():
        if isinstance(e, FreeEntry_):
            try:
                entries[name] = _free_entry(name, e, entries)
            except Invalid as x:
                raise ConfigError(f"{where}.filters.{name}{x.at}: {x}") from None
    tail = None
    if m.tail is not None:  # checked by the solvers (they import JAX): only when given
        from ..solvers import validate_tail

        try:
            tail = FrozenDict(validate_tail(m.tail))
        except ValueError as e:
            raise ConfigError(f"{where}.tail: {e}") from None
    gen = None
    if m.generalise is not None:
        w, g = f"{where}.generalise", m.generalise
        train = _set_or_csv(g.train, f"{w}.train")
        gen = Generalise(train, tuple(_set_or_csv(t, f"{w}.test") for t in g.test))
    grid = {k: getattr(m.grid, k) for k in given.get("grid") or {}}  # in the order given
    resolved = {
        "filters": FrozenDict(entries),
        "tail": tail,
        "grid": FrozenDict(grid),
        "heatmap": None if m.heatmap is None else m.heatmap.resolution,
        "generalise": gen,
    }  # the other keys are the section's as validated
    same = {f.name for f in dataclasses.fields(OptimiseSection)} - set(resolved)
    out = OptimiseSection(**resolved, **{k: getattr(m, k) for k in same})
    axes = {**_THESIS_AXES, **out.grid}
    for kind, f in out.tuned.items():
        for n in f.tune:
            if n != "radius" and n not in axes:
                raise ConfigError(f"{where}.grid: no grid for {kind} parameter {n!r}")
    _check_budgets_and_domains(out, where)
    return out


#: The thesis's grid (:data:`spectral_jax.filters.THESIS_GRID`) as axes.
_THESIS_AXES = {k: GridAxis("range", tuple(float(x) for x in v)) for k, v in THESIS_GRID.items()}


def _check_budgets_and_domains(out: OptimiseSection, where: str) -> None:
    """Sizes against :mod:`spectral_jax._limits` and parameters against the kernels' domains
    (``filters.FILTER_DOMAINS``; PS-N's smallest usable radius), before anything runs."""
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

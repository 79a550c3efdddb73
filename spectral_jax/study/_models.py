"""The study config's schema: pydantic models of the YAML as written.

Each model is one mapping of the config; its fields are the mapping's keys (in the order
error messages list them), their types and defaults, and their ``description`` is the key's
documentation (docs/config.md's key reference is generated from them:
``python -m spectral_jax.study._models``). A key is added by adding one field to one model.

Validation is in two steps. The models check the structure: unknown keys (with the closest
valid one), types, choices from the jax-free registries (filter kinds and domains,
methods and their options, white modes), caps of :mod:`spectral_jax._limits` and the
cross-key rules of a mapping. :func:`spectral_jax.study.config.validate_config` then turns
the validated models into the frozen :class:`~._schema.StudyConfig` and checks what needs
data (illuminant names, CSV files, a render's representations). Every error is one line,
``<key path>: <reason>`` (:func:`first_error`).

Values given as "a scalar, a list or ``{grid: [start, stop, step]}``" (:func:`sweep`) are
expanded here. Imports pydantic and no JAX.
"""

import dataclasses
import functools
import operator
from collections.abc import Callable, Mapping
from typing import Annotated, Any, ClassVar

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PlainValidator,
    Tag,
    ValidationError,
    create_model,
    model_validator,
)

from .._limits import check_count, finite_number, over_cap, shown
from ..evaluation import WHITE_MODES
from ..filters import (
    EDGE_MODES,
    FILTER_SPECS,
    MAX_RADIUS,
    SHAPE_TAKERS,
    check_filter_params,
    extent_to_radius,
    min_radius,
    radius_to_extent,
)
from ..render import DEFAULT_SEEDS, DEFAULT_SPP
from ..representations import BASES, FITS, METHOD_OPTIONS, PRODUCT_MODES
from ._errors import ConfigError, Invalid, choice, did_you_mean, expect
from ._values import is_number, unique, value_list

# -- the base model and the one-line error ----------------------------------------------------


class Model(BaseModel):
    """A config mapping: unknown keys are refused naming the closest valid key."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)
    #: what the mapping is, for "expected …, got …"
    what: ClassVar[str] = "a mapping"

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        data = cls.prepare(data)
        expect(data, Mapping, cls.what)
        valid = list(cls.model_fields)
        for key in data:
            if key not in valid:
                cls.misplaced(key)
                hint = did_you_mean(key, valid, 0.0)
                raise Invalid(f"unknown key {key!r}{hint} (valid keys: {', '.join(valid)})")
        return data

    @classmethod
    def prepare(cls, data: Any) -> Any:
        """The input before its keys are checked (hook)."""
        return data

    @classmethod
    def misplaced(cls, key: Any) -> None:
        """Raise a clearer :class:`Invalid` for a key that belongs elsewhere (hook)."""


def _below(loc) -> str:
    """A pydantic location → the key path below the validated mapping: ``.filter[1].b``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not str(part).startswith("<"):  # a union's tag, not a key
            out += f".{part}"
    return out


def locate(e: ValidationError) -> tuple[str, str]:
    """The first error of a validation: (key path below the mapping, reason)."""
    err = e.errors(include_url=False)[0]
    loc, kind = err["loc"], err["type"]
    if kind == "missing":
        return _below(loc[:-1]), f"missing required key {loc[-1]!r}"
    exc = (err.get("ctx") or {}).get("error")
    if isinstance(exc, Invalid):
        return _below(loc) + exc.at, str(exc)
    return _below(loc), str(exc) if isinstance(exc, ValueError) else err["msg"]


def first_error(e: ValidationError, root: str = "") -> ConfigError:
    """The first error of a validation as one line naming its key path (``root`` is the
    path of the mapping validated; the top level is ``config``)."""
    at, reason = locate(e)
    return ConfigError(f"{(root + at).lstrip('.') or 'config'}: {reason}")


def _v(fn: Callable[[Any], Any], annotation: Any = Any) -> Any:
    """A field type checked (and converted) by ``fn``, which raises :class:`Invalid`."""
    return Annotated[annotation, PlainValidator(fn)]


def lifted(fn: Callable, *args, at: str = "") -> Any:
    """Call a library check whose message starts with the key path it is given (``at``):
    its ValueError becomes :class:`Invalid` at that path."""
    try:
        return fn(*args, at)
    except ValueError as e:
        where, _, reason = str(e).partition(": ")
        raise Invalid(reason, where) from None


# -- value types -----------------------------------------------------------------------------


def _is_str(x: Any) -> bool:
    return isinstance(x, str)


def _is_count(x: Any) -> bool:
    return is_number(x) and finite_number(x) and float(x).is_integer() and x >= 1


def sweep(check: Callable[[Any], bool], what: str, then: Callable[[list], list] | None = None):
    """A scalar, a list or ``{grid: [start, stop, step]}`` of values accepted by ``check``
    → a tuple without repeats (``then`` converts or checks the list)."""

    def parse(spec: Any) -> tuple:
        values = value_list(spec, check, what)
        return tuple(unique(then(values) if then else values))

    return _v(parse, tuple)


def numbers(positive: bool = False):
    """A sweep of finite numbers (floats), > 0 if ``positive``."""

    def then(values: list) -> list[float]:
        bad = [v for v in values if not finite_number(v)]
        if bad:
            raise Invalid(f"values must be finite numbers, got {shown(bad[0])}")
        if positive and any(v <= 0 for v in values):
            raise Invalid(f"values must be > 0, got {shown(values)}")
        return [float(v) for v in values]

    return sweep(is_number, "a number", then)


def choices(valid, what: str, element: str = "a string", upper: bool = False):
    """A sweep of names (each ``element``), each one of ``valid`` (did-you-mean otherwise)."""
    fix = str.upper if upper else (lambda s: s)
    return sweep(_is_str, element, lambda vs: [choice(fix(v), valid, what) for v in vs])


def one_of(valid, what: str, cutoff: float = 0.5):
    """One name of ``valid``."""
    return _v(lambda v: choice(v, valid, what, cutoff), str)


def capped(key: str):
    """A count (an integer ≥ 1, an integral float too) within the cap ``limits.<key>``."""
    return _v(lambda v: lifted(check_count, key, v), int)


def text(what: str = "a string"):
    return _v(lambda v: expect(v, str, what), str)


def key_name(what: str = "a string"):
    """A non-empty string without '/' (it names rows and folders)."""

    def check(v: Any) -> str:
        if not expect(v, str, what) or "/" in v:
            raise Invalid("must be a non-empty string without '/'")
        return v

    return _v(check, str)


def _nonempty(v: Any) -> str:
    if not isinstance(v, str) or not v:
        raise Invalid("expected a non-empty string")
    return v


def positive_int(v: Any) -> int:
    if not _is_count(v):
        raise Invalid(f"expected a positive integer, got {shown(v)}")
    return int(v)


def within_cap(key: str, values, at: str = "") -> None:
    """:class:`Invalid` at ``at`` if the largest of ``values`` is over ``limits.<key>``."""
    if (reason := over_cap(key, max(values))) is not None:
        raise Invalid(reason, at)


# -- scenarios and their filters ----------------------------------------------------------------

#: Options with a closed set of values (the key and its choices are named in errors).
OPTION_CHOICES: dict[str, tuple[str, ...]] = {
    "edge": tuple(EDGE_MODES),
    "product": tuple(PRODUCT_MODES),
    "basis": tuple(BASES),
    "fit": tuple(FITS),
}


def _option_table() -> dict[str, tuple[type, tuple[str, ...]]]:
    """Representation option → (value type, methods taking it), from the options' fields
    (:data:`spectral_jax.representations.METHOD_OPTIONS`)."""
    table: dict[str, tuple[type, list[str]]] = {}
    for method, cls in METHOD_OPTIONS.items():
        for f in dataclasses.fields(cls):
            # separate filters (PS) are an optimise entry, not a scenario option
            if f.name in ("samples", "filter", "separate") or f.default is dataclasses.MISSING:
                continue
            table.setdefault(f.name, (type(f.default), []))[1].append(method)
    return {k: (t, tuple(ms)) for k, (t, ms) in table.items()}


#: scenario option → (value type, the methods that take it): a view of the registry.
OPTIONS = _option_table()


def _option_type(key: str, kind: type):
    if key in OPTION_CHOICES:
        return choices(OPTION_CHOICES[key], key)
    if kind is float:
        return numbers()
    if kind is bool:
        return sweep(lambda x: isinstance(x, bool), "true or false")
    if kind is int:
        return sweep(lambda x: is_number(x) and float(x).is_integer(), "an integer",
                     lambda vs: [int(v) for v in vs])  # fmt: skip
    return sweep(_is_str, "a string")


class _FilterSweep(Model):
    """One ``filter`` mapping of a scenario: kinds × parameter values. Several kinds share
    the parameter axes (``kind: [box, tent]`` with one ``extent`` grid), each kind takes the
    shape parameters it has (the others keep their defaults)."""

    what: ClassVar[str] = "a mapping with 'kind' and 'extent' or 'radius'"
    kind: choices(FILTER_SPECS, "filter", "a name") | None = Field(
        None, description="filter kind(s): " + ", ".join(FILTER_SPECS) + " (required)"
    )
    extent: numbers(positive=True) | None = Field(
        None,
        description="the thesis's extent e > 0 (dense 5 nm samples the window covers): "
        "radius r = 2.5·e/Δ_N per N",
    )
    radius: numbers(positive=True) | None = Field(
        None, description="r > 0 in target sample spacings (give `extent` or `radius`)"
    )

    @model_validator(mode="after")
    def _rules(self):
        if self.kind is None:
            raise Invalid(f"missing 'kind' (valid: {', '.join(FILTER_SPECS)})")
        if (self.extent is None) == (self.radius is None):
            raise Invalid(
                "give exactly one of 'extent' (thesis extent e in dense 5 nm samples, "
                "radius 2.5·e/Δ_N) or 'radius' (in target sample spacings)"
            )
        for key, takers in SHAPE_TAKERS.items():
            values = getattr(self, key)
            if values is None:
                continue
            if not set(takers) & set(self.kind):
                raise Invalid(
                    f"none of the kinds {list(self.kind)} takes {key!r} "
                    f"(kinds that do: {', '.join(takers)})",
                    f".{key}",
                )
            for kind in set(takers) & set(self.kind):  # the domain declared with the kernel
                lifted(check_filter_params, kind, {key: list(values)}, at=f".{key}")
        return self

    @property
    def params(self) -> dict[str, tuple]:
        """``extent`` or ``radius``, then the shape parameters given."""
        keys = ("extent", "radius", *SHAPE_TAKERS)
        return {k: getattr(self, k) for k in keys if getattr(self, k) is not None}


FilterSweep = create_model(
    "FilterSweep",
    __base__=_FilterSweep,
    __doc__=_FilterSweep.__doc__,
    **{
        p: (numbers() | None, Field(None, description=f"shape parameter of {', '.join(ks)}"))
        for p, ks in SHAPE_TAKERS.items()
    },
)


def _validate(model, spec: Any, at: str = ""):
    """``model`` validated inside a field's validator: its error keeps its key path."""
    try:
        return model.model_validate(spec)
    except ValidationError as e:
        below, reason = locate(e)
        raise Invalid(reason, at + below) from None


def _one_or_list(model):
    """A mapping or a non-empty list of them → a tuple of ``model``."""

    def parse(spec: Any) -> tuple:
        if not isinstance(spec, list):
            return (_validate(model, spec),)
        if not spec:
            raise Invalid("empty list")
        return tuple(_validate(model, item, f"[{i}]") for i, item in enumerate(spec))

    return _v(parse, tuple)


class _Scenario(Model):
    """One config scenario: methods × samples × options × white × filters."""

    name: key_name() = Field(description="scenario name, unique, without `/` (required)")
    method: choices(METHOD_OPTIONS, "method", "a method name", upper=True) = Field(
        description=", ".join(METHOD_OPTIONS) + " (case-insensitive; required)"
    )
    samples: sweep(_is_count, "a positive integer", lambda vs: [int(v) for v in vs]) = Field(
        description="integer ≥ 1, the stored size N (required)"
    )
    white: choices(WHITE_MODES, "white") | None = Field(
        None, description="`reference` | `represented` (default: the top-level `white`)"
    )
    filter: _one_or_list(FilterSweep) | None = Field(
        None, description="PS: a filter mapping or a list of them; absent: no filter"
    )

    @model_validator(mode="after")
    def _rules(self):
        within_cap("samples", self.samples, ".samples")
        methods = list(self.method)
        for key, (_, takers) in OPTIONS.items():
            if getattr(self, key) is not None and not set(takers) & set(methods):
                raise Invalid(
                    f"none of the methods {methods} takes {key!r} "
                    f"(methods that do: {', '.join(takers)})",
                    f".{key}",
                )
        if self.max_radius is not None:
            if min(self.max_radius) <= 0:
                raise Invalid(f"must be > 0, got {list(self.max_radius)}", ".max_radius")
            within_cap("max_radius", self.max_radius, ".max_radius")
        if self.filter is not None:
            if methods != ["PS"]:
                raise Invalid(
                    f"a filter applies to point sampling only; use method: PS (got {methods})",
                    ".filter",
                )
            for f in self.filter:
                _check_reach(f, self.samples, min(self.max_radius or [MAX_RADIUS]))
        return self

    @property
    def options(self) -> dict[str, tuple]:
        return {k: getattr(self, k) for k in OPTIONS if getattr(self, k) is not None}


def _check_reach(f, samples, reach: float) -> None:
    """A filter's widest radius within the extended grid's reach, its narrowest holding a
    dense 5 nm node in every target sample's support."""
    p = f.params
    wide = [n for n in samples if n >= 2]
    if "extent" in p:
        widest = max((extent_to_radius(max(p["extent"]), n) for n in wide), default=0.0)
    else:
        widest = max(p["radius"])
    if widest > reach:
        what = "2.5·extent/Δ_N" if "extent" in p else "radius"
        raise Invalid(
            f"radius {widest:g} ({what}) exceeds max_radius {reach:g} target spacings, "
            "the reach of the extended grid",
            ".filter",
        )
    for n in wide:  # every sample's support needs a node
        narrow = float(extent_to_radius(min(p["extent"]), n)) if "extent" in p else min(p["radius"])
        if not narrow > min_radius(n):
            e_min = float(radius_to_extent(min_radius(n), n))
            raise Invalid(
                f"radius {narrow:g} on PS{n} leaves target samples with no dense 5 nm node in "
                f"the support; PS{n} needs radius > {min_radius(n):.4g} (extent > {e_min:.3g});"
                " for no filter leave 'filter' out (linear interpolation)",
                ".filter",
            )


Scenario = create_model(
    "Scenario",
    __base__=_Scenario,
    __doc__=_Scenario.__doc__,
    **{
        k: (_option_type(k, kind) | None, Field(None, description=f"option of {', '.join(ms)}"))
        for k, (kind, ms) in OPTIONS.items()
    },
)


def _scenario_list(spec: Any) -> list:
    expect(spec, list, "a list of scenarios")
    within_cap("scenarios", [len(spec)])
    return spec


# -- render ------------------------------------------------------------------------------------

PRODUCTS = ("interpolants", "samples")


def _names(spec: Any) -> tuple[str, ...]:
    items = spec if isinstance(spec, list) else [spec]
    if not items or not all(isinstance(x, str) and x for x in items):
        raise Invalid(f"expected a name or a non-empty list of names, got {spec!r}")
    if len(set(items)) != len(items):
        raise Invalid(f"names repeat in {items}")
    return tuple(items)


def _named(valid, what: str):
    def check(spec: Any) -> tuple[str, ...]:
        names = _names(spec)
        for i, n in enumerate(names):
            try:
                choice(n, valid, what)
            except Invalid as e:
                raise Invalid(str(e).split(" (valid")[0], f"[{i}]") from None
        return names

    return _v(check, tuple)


def _power_of_two(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1 or v & (v - 1):
        raise Invalid(f"expected a power of two (ldsampler), got {v!r}")
    return v


def _seeds(v: Any) -> tuple[int, ...]:
    if (
        not isinstance(v, list | tuple)
        or not v
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in v)
    ):
        raise Invalid("expected a non-empty list of non-negative integers")
    return tuple(int(s) for s in v)


def _plain(x: Any) -> Any:
    """JSON-able copy of YAML data (mappings, lists, numbers, strings)."""
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    return x


def _render_samples(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise Invalid(f"expected a positive integer, got {shown(v)}")
    within_cap("samples", [v])
    return v


def _wavelengths(v: Any) -> list[float] | None:
    if v is None:
        return None
    if not (isinstance(v, list) and all(is_number(x) for x in v)):
        raise Invalid("expected a list of numbers (nm)")
    return [float(x) for x in v]


def _filter_mapping(v: Any) -> dict | None:
    if v is not None and not isinstance(v, Mapping):
        raise Invalid("expected a mapping such as {kind: mitchell, radius: 2.5}")
    return None if v is None else _plain(v)


class _Representation(Model):
    """One rendered representation: its method, size and options (the method's own:
    :data:`spectral_jax.representations.METHOD_OPTIONS`)."""

    what: ClassVar[str] = "a mapping with 'method' and 'samples'"
    name: _v(_nonempty, str) | None = Field(
        None, description="label (default: method and samples, e.g. `PS16`)"
    )
    method: _v(lambda v: str(v).upper(), str) = Field(description="the method (required)")
    samples: _v(_render_samples, int) = Field(description="integer ≥ 1 (required)")

    @classmethod
    def misplaced(cls, key: Any) -> None:
        if key in ("filter", "wavelengths"):
            raise Invalid("applies to point sampling (PS) only", f".{key}")

    @property
    def options(self) -> dict[str, Any]:
        fixed = ("name", "method", "samples", "filter", "wavelengths")
        return {k: _plain(getattr(self, k)) for k in self.model_fields_set if k not in fixed}


#: Representation fields an entry does not set as options (``filter`` resolves them).
_NOT_OPTIONS = ("samples", "filter", "weights", "separate")


def _representation_model(method: str, cls) -> type[Model]:
    fields: dict[str, Any] = {}
    if method == "PS":
        fields["filter"] = (
            _v(_filter_mapping) | None,
            Field(None, description="any `sj.evaluate` filter (PS only)"),
        )
        fields["wavelengths"] = (
            _v(_wavelengths) | None,
            Field(None, description="non-uniform sample positions in nm (PS only)"),
        )
    for f in dataclasses.fields(cls):
        if f.name not in _NOT_OPTIONS:
            fields[f.name] = (Any, Field(None, description=f"{method} option"))
    return create_model(f"Render{method}", __base__=_Representation, **fields)


RENDER_REPRESENTATIONS = {m: _representation_model(m, c) for m, c in METHOD_OPTIONS.items()}


def _method_of(v: Any) -> str:
    method = str(v.get("method")).upper() if isinstance(v, Mapping) else ""
    return f"<{method}>" if method in RENDER_REPRESENTATIONS else "<unknown>"


class _UnknownMethod(Model):
    @model_validator(mode="before")
    @classmethod
    def _refuse(cls, data: Any) -> Any:
        expect(data, Mapping, "a mapping with 'method' and 'samples'")
        for key in ("method", "samples"):
            if key not in data:
                raise Invalid(f"missing required key {key!r}")
        choice(str(data["method"]).upper(), METHOD_OPTIONS, "method")
        return data  # pragma: no cover


#: The union of representation models, one per method, chosen by ``method``.
RenderRepresentation = Annotated[
    functools.reduce(
        operator.or_,
        [Annotated[m, Tag(f"<{k}>")] for k, m in RENDER_REPRESENTATIONS.items()]
        + [Annotated[_UnknownMethod, Tag("<unknown>")]],
    ),
    Discriminator(_method_of),
]


def _representations(spec: Any) -> list:
    if not isinstance(spec, list) or not spec:
        raise Invalid("expected a non-empty list of representations")
    return spec


class Render(Model):
    """The ``render:`` section: Mitsuba renders against ``sj.evaluate`` (:mod:`._render`)."""

    what: ClassVar[str] = "a mapping (see docs/config.md)"
    reflectances: text("a set name or a CSV path") = Field(
        "ohta24", description="a set name or a CSV path (relative to the config)"
    )
    illuminants: _v(_names, tuple) | None = Field(
        None, description="default: every illuminant of the top-level groups, in order"
    )
    products: _named(PRODUCTS, "product") = Field(
        PRODUCTS, description="products predicted for PS (the others: `samples` only)"
    )
    spp: _v(_power_of_two, int) = Field(
        DEFAULT_SPP, description="ldsampler samples per pixel (a power of two)"
    )
    seeds: _v(_seeds, tuple) = Field(DEFAULT_SEEDS, description="renders averaged")
    representations: Annotated[list[RenderRepresentation], BeforeValidator(_representations)] = (
        Field(description="required; each: method, samples, optional name and options")
    )
    figure: _v(_names, tuple) | None = Field(
        None, description="names in the ColorChecker figure (default: the first three)"
    )

    @model_validator(mode="after")
    def _rules(self):
        names = self.names
        for i, n in enumerate(names):
            if n in names[:i]:
                raise Invalid(f"{n!r} is used by an earlier entry", f".representations[{i}].name")
        for i, n in enumerate(self.figure or ()):
            try:
                choice(n, names, "representation name")
            except Invalid as e:
                raise Invalid(str(e).split(" (valid")[0], f".figure[{i}]") from None
        return self

    @property
    def names(self) -> list[str]:
        return [r.name or label(r) for r in self.representations]


def label(r) -> str:
    """A representation's default name: ``PS16``, ``PS16 mitchell``."""
    filt = getattr(r, "filter", None)
    return f"{r.method}{r.samples}" + (f" {filter_label(filt)}" if filt else "")


def filter_label(spec: Mapping | None) -> str:
    """A filter's kind, or ``illuminants:<kind>/reflectances:<kind>`` for separate ones."""
    if spec is None:
        return ""
    if "kind" in spec:
        return str(spec["kind"])
    return "/".join(f"{role}:{(spec.get(role) or {}).get('kind', 'none')}" for role in spec)

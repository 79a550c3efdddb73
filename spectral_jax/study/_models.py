"""The study config's schema: pydantic models of the YAML as written.

Each model is one mapping of the config; its fields are the mapping's keys (in the order
error messages list them), their types and defaults. A key is added by adding one field to
one model and its row to docs/config.md (tests/test_config_models.py checks that the docs
and the fields name the same keys). The models: :class:`Scenario` and :class:`FilterSweep`
here, :class:`~.config.Study` (the top level), :class:`~._optimise_schema.Optimise` and
:class:`~._render.Render` (each imported only for a config with that section).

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
from collections.abc import Callable, Mapping
from typing import Annotated, Any, ClassVar

from pydantic import (
    BaseModel,
    ConfigDict,
    PlainValidator,
    ValidationError,
    create_model,
    model_validator,
)

from .._limits import check_count, finite_number, over_cap, shown
from ..evaluation import WHITE_MODES
from ..filters import (
    EDGE_MODES,
    FILTER_PARAMS,
    FILTER_SPECS,
    MAX_RADIUS,
    SHAPE_TAKERS,
    extent_to_radius,
    min_radius,
    radius_to_extent,
)
from ..representations import BASES, FITS, METHOD_OPTIONS, PRODUCT_MODES
from ._errors import ConfigError, Invalid, choice, did_you_mean, expect
from ._values import is_number, unique, value_list

# -- the base model and the one-line error ----------------------------------------------------


class Model(BaseModel):
    """A config mapping: unknown keys are refused naming the closest valid key."""

    # built on first use: a config without a section does not pay for the section's models
    model_config = ConfigDict(
        extra="forbid", frozen=True, arbitrary_types_allowed=True, defer_build=True
    )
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
    kind: choices(FILTER_SPECS, "filter", "a name") | None = None
    extent: numbers(positive=True) | None = None
    radius: numbers(positive=True) | None = None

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
                lifted(FILTER_PARAMS[kind].check_fields, {key: list(values)}, at=f".{key}")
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
    **{p: (numbers() | None, None) for p, ks in SHAPE_TAKERS.items()},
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

    name: key_name()
    method: choices(METHOD_OPTIONS, "method", "a method name", upper=True)
    samples: sweep(_is_count, "a positive integer", lambda vs: [int(v) for v in vs])
    white: choices(WHITE_MODES, "white") | None = None
    filter: _one_or_list(FilterSweep) | None = None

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
    **{k: (_option_type(k, kind) | None, None) for k, (kind, ms) in OPTIONS.items()},
)


def _scenario_list(spec: Any) -> list:
    expect(spec, list, "a list of scenarios")
    within_cap("scenarios", [len(spec)])
    return spec

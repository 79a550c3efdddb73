"""Expand a typed config into scenarios, and plan them into batched evaluation groups.

Expansion is a cartesian product over method × samples × the options that method takes ×
white × filter kind × the parameters that kind takes. Options and filter parameters that a
method or kind does not take are ignored for it (they never multiply its count). Each
scenario has a stable name such as ``filtered/PS16/mitchell/r=2.5,b=-1,c=0.5``: the config
scenario's name, method and samples, the options (and white) that vary within that config
scenario, and for a filter its kind and every parameter (defaults filled in).

A group is everything that shares one :class:`~spectral_jax.evaluation.Evaluator`: the
reflectance set, the illuminant label, the representation (method, samples, options,
filter kind) and the white. Its scenarios differ only in filter parameters, so the whole
group is one batched, once-compiled computation.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ..filters import FilterParams, filter_class, filter_defaults
from ..representations import METHOD_OPTIONS, check_options
from ._errors import ConfigError
from ._schema import FilterEntry, ScenarioEntry, StudyConfig
from ._values import format_number

if TYPE_CHECKING:
    from ..representations import Representation

#: Short names of filter parameters in scenario names.
PARAM_ABBREV = {"radius": "r"}


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One expanded scenario (evaluated once per reflectance set and illuminant label)."""

    name: str
    entry: str
    method: str
    samples: int
    options: tuple[tuple[str, Any], ...] = ()
    white: str = "reference"
    filter: str | None = None
    #: the filter's parameters (``filters.Mitchell(radius, b, c)``, …), None unfiltered
    params: FilterParams | None = None

    @property
    def rep_key(self) -> tuple:
        """Everything that fixes the representation and the Evaluator (not the params)."""
        return (self.method, self.samples, self.options, self.filter, self.white)

    def representation(self) -> Representation:
        return build_representation(self.method, self.samples, dict(self.options), self.filter)

    def params_dict(self) -> dict[str, Any]:
        """Options and filter parameters as the ``params`` JSON of a results row."""
        return {**dict(self.options), **(self.params.named() if self.params else {})}


def build_representation(
    method: str, samples: int, options: Mapping[str, Any], kind: str | None
) -> Representation:
    """The representation of a scenario (``filter`` only for PS)."""
    from ..representations import representation

    extra = {"filter": kind} if method == "PS" else {}
    return representation(method, samples, **options, **extra)


def _takes(method: str) -> set[str]:
    return {f.name for f in dataclasses.fields(METHOD_OPTIONS[method])}


def _product(names: list[str], lists: list[list]) -> Iterator[dict[str, Any]]:
    for combo in itertools.product(*lists):
        yield dict(zip(names, combo, strict=True))


def _name_part(values: Mapping[str, Any], abbrev: Mapping[str, str] | None = None) -> str:
    abbrev = abbrev or {}
    return ",".join(f"{abbrev.get(k, k)}={format_number(v)}" for k, v in values.items())


def _filter_variants(filters: Sequence[FilterEntry], samples: int) -> Iterator[FilterParams | None]:
    """The parameter object of every filter kind × the parameters that kind takes, at N
    (None: no filter)."""
    if not filters:
        yield None
        return
    for f in filters:
        for kind in f.kinds:
            cls, defaults = filter_class(kind), filter_defaults(kind)
            given = {**f.params, "radius": f.radii(samples)}
            lists = [given.get(n, [defaults.get(n)]) for n in cls.names]
            for params in _product(list(cls.names), lists):
                yield cls(**params)


def expand_entry(entry: ScenarioEntry) -> list[Scenario]:
    """All scenarios of one config scenario, in expansion order."""
    out = []
    varying = {k for k, v in entry.options.items() if len(v) > 1}
    white_varies = len(entry.white) > 1
    for method in entry.methods:
        takes = _takes(method)
        opt_names = [k for k in entry.options if k in takes]
        opt_lists = [entry.options[k] for k in opt_names]
        for samples in entry.samples:
            for opts in _product(opt_names, opt_lists):
                for white in entry.white:
                    shown = {k: v for k, v in opts.items() if k in varying}
                    if white_varies:
                        shown["white"] = white
                    base = f"{entry.name}/{method}{samples}"
                    if shown:
                        base += "/" + _name_part(shown)
                    for params in _filter_variants(entry.filters, samples):
                        kind = None if params is None else params.kind
                        name = (
                            base
                            if params is None
                            else (f"{base}/{kind}/{_name_part(params.named(), PARAM_ABBREV)}")
                        )
                        out.append(
                            Scenario(
                                name=name,
                                entry=entry.name,
                                method=method,
                                samples=samples,
                                options=tuple(opts.items()),
                                white=white,
                                filter=kind,
                                params=params,
                            )
                        )
    return out


def expand_scenarios(config: StudyConfig) -> list[Scenario]:
    """Every scenario of a typed config, in config order."""
    return [s for entry in config.scenarios for s in expand_entry(entry)]


def _entries(config: StudyConfig | Sequence[ScenarioEntry]) -> Sequence[ScenarioEntry]:
    return config.scenarios if isinstance(config, StudyConfig) else config


def count_scenarios(config: StudyConfig | Sequence[ScenarioEntry]) -> int:
    """Number of expanded scenarios of a config (or of its scenario entries) without
    building them."""
    total = 0
    for entry in _entries(config):
        per_filter = 0
        for f in entry.filters or [None]:
            if f is None:
                per_filter = 1
                break
            for kind in f.kinds:
                n = len(f.params.get("radius", f.params.get("extent", ())))
                for p in filter_defaults(kind):
                    n *= len(f.params.get(p, (0,)))
                per_filter += n
        for method in entry.methods:
            takes = _takes(method)
            n = len(entry.samples) * len(entry.white) * per_filter
            for k, v in entry.options.items():
                n *= len(v) if k in takes else 1
            total += n
    return total


def check_representations(config: StudyConfig | Sequence[ScenarioEntry]) -> None:
    """Check each distinct representation's arguments once (its options' own checks,
    :func:`spectral_jax.representations.check_options`, without building it or importing
    JAX), so bad combinations fail at validation."""
    for i, entry in enumerate(_entries(config)):
        kinds = [k for f in entry.filters for k in f.kinds] or [None]
        for method in entry.methods:
            takes = _takes(method)
            names = [k for k in entry.options if k in takes]
            for samples in entry.samples:
                for opts in _product(names, [entry.options[k] for k in names]):
                    for kind in kinds:
                        extra = {"filter": kind} if method == "PS" else {}
                        try:
                            check_options(method, samples, **opts, **extra)
                        except ValueError as e:
                            raise ConfigError(f"scenarios[{i}] ({method}{samples}): {e}") from None


def check_unique_names(config: StudyConfig) -> None:
    """Two expanded scenarios with one name (e.g. a filter listed twice) are an error:
    their rows could not be told apart, nor resumed."""
    seen: set[str] = set()
    for s in expand_scenarios(config):
        if s.name in seen:
            raise ConfigError(f"scenarios: {s.name!r} is expanded twice (a value listed twice?)")
        seen.add(s.name)


@dataclasses.dataclass
class Group:
    """Scenarios sharing one Evaluator; ``unique`` maps distinct params → scenarios."""

    set_name: str
    label: str
    row_label: str
    rep_key: tuple
    scenarios: list[Scenario]

    @functools.cached_property
    def unique_params(self) -> dict[FilterParams | None, list[Scenario]]:
        """Distinct parameter sets → their scenarios (computed once, after planning)."""
        out: dict[tuple, list[Scenario]] = {}
        for s in self.scenarios:
            out.setdefault(s.params, []).append(s)
        return out


def row_label(set_name: str, label: str, n_sets: int) -> str:
    """The ``label`` column: the illuminant label, prefixed ``<set>/`` with several sets."""
    return label if n_sets == 1 else f"{set_name}/{label}"


def plan_groups(scenarios: list[Scenario], config: StudyConfig) -> list[Group]:
    """Groups in first-appearance order: per reflectance set, label and representation."""
    sets = config.set_names
    groups: dict[tuple, Group] = {}
    for set_name in sets:
        for label in config.illuminants:
            for s in scenarios:
                key = (set_name, label, s.rep_key)
                if key not in groups:
                    groups[key] = Group(
                        set_name, label, row_label(set_name, label, len(sets)), s.rep_key, []
                    )
                groups[key].scenarios.append(s)
    return list(groups.values())

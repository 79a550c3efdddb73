"""The typed study config: frozen objects that the YAML is parsed into once.

:func:`~.config.validate_config` checks a parsed YAML mapping and returns a
:class:`StudyConfig`; every layer below (scenario expansion, the runner, the optimise
section, the report) takes these objects as they are: grids are expanded, defaults filled
in and the optimise section validated here, once. Each object is a frozen dataclass of
tuples and :class:`FrozenDict` (assigning a field raises), and ``to_dict()`` gives the
resolved JSON-able dict whose canonical JSON is the config hash (:func:`~.config.config_hash`,
unchanged from the dict-based config so run directories keep resuming).

This module imports no JAX (nor NumPy).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from typing import Any

from ..filters import extent_to_radius


class FrozenDict(Mapping):
    """An immutable, hashable mapping (insertion order kept) for the typed config."""

    __slots__ = ("_items", "_map")

    def __init__(self, items: Mapping | Any = ()):
        pairs = tuple(items.items()) if isinstance(items, Mapping) else tuple(items)
        object.__setattr__(self, "_items", pairs)
        object.__setattr__(self, "_map", dict(pairs))

    def __getitem__(self, key):
        return self._map[key]

    def __iter__(self) -> Iterator:
        return iter(self._map)

    def __len__(self) -> int:
        return len(self._map)

    def __hash__(self) -> int:  # equal mappings (in any order) hash equal
        return hash(frozenset(self._map.items()))

    def __eq__(self, other) -> bool:
        if isinstance(other, Mapping):
            return dict(self._map) == dict(other)
        return NotImplemented

    def __setattr__(self, name, value):
        raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")

    def __repr__(self) -> str:
        return f"FrozenDict({self._map!r})"


def freeze(x: Any) -> Any:
    """JSON-like data → the same data with mappings as :class:`FrozenDict`, lists as tuples."""
    if isinstance(x, Mapping):
        return FrozenDict((k, freeze(v)) for k, v in x.items())
    if isinstance(x, list | tuple):
        return tuple(freeze(v) for v in x)
    return x


def thaw(x: Any) -> Any:
    """Inverse of :func:`freeze` (and ``to_dict()`` of typed objects): plain dicts and lists."""
    if hasattr(x, "to_dict"):
        return x.to_dict()
    if isinstance(x, Mapping):
        return {k: thaw(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [thaw(v) for v in x]
    return x


@dataclasses.dataclass(frozen=True)
class ReflectanceSource:
    """One reflectance set: a built-in name, or a CSV (absolute path and its sha256)."""

    name: str
    source: str
    sha256: str | None = None

    def to_dict(self) -> dict:
        out = {"name": self.name, "source": self.source}
        if self.sha256 is not None:
            out["sha256"] = self.sha256
        return out


@dataclasses.dataclass(frozen=True)
class FilterEntry:
    """One ``filter`` mapping of a scenario: kinds × parameter values (grids expanded).

    ``params`` holds ``extent`` (the thesis's e, dense 5 nm samples) or ``radius`` (target
    spacings), then the shape parameters given (b, c, τ, α); kinds that do not take a
    shape parameter ignore it, missing ones take the kind's default."""

    kinds: tuple[str, ...]
    params: FrozenDict

    def radii(self, samples: int) -> tuple[float, ...]:
        """The radii at PS-``samples``: ``radius`` as given, or ``r = 2.5·e/Δ_N`` (SPEC §4)."""
        if "extent" in self.params:
            return tuple(float(extent_to_radius(e, samples)) for e in self.params["extent"])
        return tuple(self.params["radius"])

    def to_dict(self) -> dict:
        return {"kind": list(self.kinds), "params": {k: list(v) for k, v in self.params.items()}}


@dataclasses.dataclass(frozen=True)
class ScenarioEntry:
    """One config scenario: methods × samples × options × white × filters (expanded by
    :func:`~.scenarios.expand_entry`)."""

    name: str
    methods: tuple[str, ...]
    samples: tuple[int, ...]
    white: tuple[str, ...]
    options: FrozenDict  # option name → tuple of values
    filters: tuple[FilterEntry, ...] = ()

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "method": list(self.methods),
            "samples": list(self.samples),
            "white": list(self.white),
            "options": {k: list(v) for k, v in self.options.items()},
            "filters": [f.to_dict() for f in self.filters],
        }


@dataclasses.dataclass(frozen=True)
class TunedFilter:
    """A thesis-schema ``optimise.filters.<kind>`` entry: what is tuned, in which box, from
    where, and the values of the parameters not tuned. A tuned radius without ``bounds``
    takes :func:`spectral_jax.filters.default_radius_bounds` per N (it is not in ``bounds``)."""

    kind: str
    tune: tuple[str, ...]
    bounds: FrozenDict  # name → (lo, hi)
    start: FrozenDict
    fixed: FrozenDict
    starts: int | None = None  # the entry's own number of starts (None: the section's)

    def to_dict(self) -> dict:
        out = {
            "tune": list(self.tune),
            "bounds": dict(self.bounds),
            "start": dict(self.start),
            "fixed": dict(self.fixed),
        }
        if self.starts is not None:  # only when given: configs without it hash as before
            out["starts"] = self.starts
        return out


@dataclasses.dataclass(frozen=True)
class BeyondEntry:
    """An ``optimise.filters`` entry beyond the thesis (:mod:`._beyond`): integrated
    weights, separate filters for lights and materials, learned or Meyer wavelengths.

    ``given`` is the entry as written (frozen), kept so the resolved config validates again
    and hashes as before."""

    name: str
    wavelengths: str
    endpoints: str
    separate: tuple | None
    kind: str | None
    weights: str
    tune: tuple[str, ...]
    bounds: FrozenDict
    start: FrozenDict
    fixed: FrozenDict
    given: Any = None
    starts: int | None = None  # the entry's own number of starts (None: the section's)

    def to_dict(self) -> dict:
        return {
            "wavelengths": self.wavelengths,
            "endpoints": self.endpoints,
            "separate": self.separate,
            "kind": self.kind,
            "weights": self.weights,
            "tune": list(self.tune),
            "bounds": dict(self.bounds),
            "start": dict(self.start),
            "fixed": dict(self.fixed),
        }


@dataclasses.dataclass(frozen=True)
class FreeEntry:
    """An ``optimise.filters`` entry with ``kind: free`` (issue 24): PS-N's free-form
    prefilter, its (N, 81) matrix tuned by :func:`spectral_jax.solvers.tune_free` from the
    weights of the entry named ``source`` (the config's ``from``; tuned first), on the
    section's own data. ``max_steps`` None: the section's. Its stored values stay N."""

    name: str
    source: str
    smoothness: float = 0.0
    rows: str | None = None
    rows_weight: float = 1.0
    bandwidth: float | None = None
    max_steps: int | None = None

    def to_dict(self) -> dict:
        return {
            "kind": "free",
            "from": self.source,
            "smoothness": self.smoothness,
            "rows": self.rows,
            "rows_weight": self.rows_weight,
            "bandwidth": self.bandwidth,
            "max_steps": self.max_steps,
        }


@dataclasses.dataclass(frozen=True)
class GridAxis:
    """One ``optimise.grid`` axis: ``range`` (start, stop, step; stop included), ``list``
    (explicit values, not three) or ``values`` (``{values: [...]}``, any length)."""

    form: str
    values: tuple[float, ...]

    def spec(self) -> Any:
        """The form :func:`spectral_jax.solvers.grid_axes` reads."""
        if self.form == "range":
            return tuple(self.values)
        if self.form == "values":
            return {"values": list(self.values)}
        return list(self.values)

    def count(self) -> float:
        """Number of values, without building them."""
        if self.form != "range":
            return len(self.values)

        start, stop, step = self.values
        ratio = (stop - start) / step
        return math.floor(ratio + 1e-9) + 1 if math.isfinite(ratio) else math.inf

    def to_dict(self) -> Any:
        return self.spec()


@dataclasses.dataclass(frozen=True)
class Generalise:
    """Tune on ``train`` (a set name, a CSV path, or the labels ``train:…``), score on
    each of ``test``."""

    train: str
    test: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"train": self.train, "test": list(self.test)}


@dataclasses.dataclass(frozen=True)
class OptimiseSection:
    """The ``optimise:`` section, validated (:func:`~._optimise_schema.validate_optimise`)."""

    samples: tuple[int, ...]
    product: str
    edge: str
    filters: FrozenDict  # entry name → TunedFilter | BeyondEntry | FreeEntry
    per: tuple[str, ...]
    solvers: tuple[str, ...]
    starts: int
    seed: int
    max_steps: int
    screen: int
    rtol: float
    atol: float
    gtol: float
    tail: FrozenDict | None
    grid: FrozenDict  # name → GridAxis
    heatmap: int | None  # resolution of the Mitchell heat maps, None: none
    generalise: Generalise | None

    @property
    def beyond(self) -> dict[str, BeyondEntry]:
        """The entries beyond the thesis schema, by name."""
        return {k: v for k, v in self.filters.items() if isinstance(v, BeyondEntry)}

    @property
    def free(self) -> dict[str, FreeEntry]:
        """The free-form prefilter entries (``kind: free``), by name."""
        return {k: v for k, v in self.filters.items() if isinstance(v, FreeEntry)}

    @property
    def tuned(self) -> dict[str, TunedFilter]:
        """The thesis-schema entries, by kind."""
        return {k: v for k, v in self.filters.items() if isinstance(v, TunedFilter)}

    def grid_spec(self) -> dict[str, Any]:
        """The configured grid axes in the form the grid solver reads (thesis defaults not
        included)."""
        return {k: a.spec() for k, a in self.grid.items()}

    def tail_dict(self) -> dict | None:
        return None if self.tail is None else dict(self.tail)

    def to_dict(self) -> dict:
        return {
            "samples": list(self.samples),
            "product": self.product,
            "edge": self.edge,
            "filters": {
                k: thaw(v.given) if isinstance(v, BeyondEntry) else v.to_dict()
                for k, v in self.filters.items()
            },
            "_beyond": {k: v.to_dict() for k, v in self.beyond.items()},
            "per": list(self.per),
            "solvers": list(self.solvers),
            "starts": self.starts,
            "seed": self.seed,
            "max_steps": self.max_steps,
            "screen": self.screen,
            "rtol": self.rtol,
            "atol": self.atol,
            "gtol": self.gtol,
            "tail": self.tail_dict(),
            "grid": self.grid_spec(),
            "heatmap": None if self.heatmap is None else {"resolution": self.heatmap},
            "generalise": None if self.generalise is None else self.generalise.to_dict(),
        }


@dataclasses.dataclass(frozen=True)
class StudyConfig:
    """A whole validated study config (:func:`~.config.validate_config`).

    ``render`` is the resolved ``render:`` section (frozen JSON; :func:`thaw` gives the dict
    :func:`spectral_jax.study._render.run_render` reads), ``limits`` the caps in force (an
    execution key, not hashed)."""

    name: str
    description: str
    reflectances: tuple[ReflectanceSource, ...]
    illuminants: FrozenDict  # label → tuple of illuminant names
    white: str
    scenarios: tuple[ScenarioEntry, ...]
    optimise: OptimiseSection | None
    chunk: int
    batch_size: int
    render: FrozenDict | None = None
    #: the resolved ``learned:`` section (:func:`~._learned.resolve_learned`), frozen (out
    #: of the repr, so the repr of a config without it is what it was; to_dict has it)
    learned: FrozenDict | None = dataclasses.field(default=None, repr=False)
    limits: FrozenDict = dataclasses.field(default_factory=FrozenDict)
    #: "auto", "float32" or "float64": what parameter sweeps compute in (runner).
    sweep_dtype: str = "auto"

    @property
    def set_names(self) -> list[str]:
        """The reflectance sets' names, in config order."""
        return [r.name for r in self.reflectances]

    def illuminant_groups(self) -> dict[str, list[str]]:
        """label → illuminant names (plain lists)."""
        return {k: list(v) for k, v in self.illuminants.items()}

    def to_dict(self) -> dict:
        """The resolved config as JSON-able data (what ``run.json`` records and the hash
        covers, less the execution keys)."""
        out = {
            "name": self.name,
            "description": self.description,
            "reflectances": [r.to_dict() for r in self.reflectances],
            "illuminants": self.illuminant_groups(),
            "white": self.white,
            "scenarios": [s.to_dict() for s in self.scenarios],
            "optimise": None if self.optimise is None else self.optimise.to_dict(),
            "chunk": self.chunk,
            "batch_size": self.batch_size,
        }
        if self.render is not None:  # only when present: other configs keep their hash
            out["render"] = thaw(self.render)
        if self.learned is not None:  # likewise
            out["learned"] = thaw(self.learned)
        if self.sweep_dtype != "auto":  # likewise: only when set
            out["sweep_dtype"] = self.sweep_dtype
        out["limits"] = dict(self.limits)
        return out

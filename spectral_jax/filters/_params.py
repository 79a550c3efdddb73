"""One parameter form per filter kind: an immutable pytree with named, traced fields.

Every kind of :data:`~._spec.FILTER_SPECS` has a class here, generated from its registry
entry (a new filter is still one entry): ``Mitchell(radius, b, c)``, ``Lanczos(radius,
tau)``, ``Gaussian(radius, alpha)``, ``Tent(radius)``, … Each is a frozen dataclass and a
JAX pytree whose leaves are its fields (radius first, then the shape parameters in the
registry's order, missing ones at their defaults), so the same class holds one parameter
set (scalars) or a batch (``(P,)`` arrays: :func:`stack_filters`), and passes through
``jax.jit``/``vmap``/``grad`` unchanged. The kind is the class (static).

:meth:`FilterParams.check` is the one home of the domain check (``0 < radius ≤
max_radius`` and each shape parameter's closed interval, ``FILTER_DOMAINS``): the config
models, the Python API and the evaluator call it. The kind-as-data layout that lets one
compiled program serve every kind (``lax.switch`` over the registry) is built from these
objects inside the evaluator and stays private.

This module imports NumPy only (validating a config does not import JAX); the classes are
registered as pytrees when JAX is imported by the library (:func:`register_pytrees`, called
from :mod:`._kernels`) or when one is built with JAX already imported.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import numpy as np

from ._spec import FILTER_SPECS, MAX_RADIUS, SLACK, filter_spec, is_tracer


def _domain_text(lo: float, hi: float, lo_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"


@dataclasses.dataclass(frozen=True)
class FilterParams:
    """Base of the per-kind parameter classes (``Mitchell``, ``Lanczos``, …): ``radius``
    (target sample spacings, > 0) and the kind's shape parameters as fields."""

    #: the filter kind (a key of ``FILTER_SPECS``)
    kind: ClassVar[str] = ""
    #: field names: ``("radius", *shape parameters)``
    names: ClassVar[tuple[str, ...]] = ("radius",)

    def __post_init__(self) -> None:
        if not _REGISTERED.get(type(self)) and "jax" in sys.modules:
            register_pytrees()

    # -- the one domain check --------------------------------------------------------------

    @classmethod
    def check_fields(
        cls, values: Mapping, where: str = "filter", max_radius: float | None = None
    ) -> None:
        """Raise a one-line ValueError naming the field, its value and its domain when a
        concrete value of ``values`` (any subset of the fields; scalars or arrays) lies
        outside it. Traced values are skipped: the compiled program flags those
        (:func:`~spectral_jax.filters.resampling_matrix`)."""
        domains = FILTER_SPECS[cls.kind].domain
        for name, value in values.items():
            if name == "kind" or is_tracer(value):
                continue
            if name == "radius":
                lo, hi, lo_open = 0.0, float(MAX_RADIUS if max_radius is None else max_radius), True
            elif name in domains:
                (lo, hi), lo_open = domains[name], False
            else:
                raise ValueError(f"filter {cls.kind!r} has no parameter {name!r}")
            v = np.asarray(value, dtype=float)
            lo_t, hi_t = lo - SLACK * abs(lo), hi + SLACK * abs(hi)  # a bound in float32
            ok = np.isfinite(v) & (v <= hi_t) & ((v > lo) if lo_open else (v >= lo_t))
            if not np.all(ok):
                bad = v[~ok].ravel()[0] if v.ndim else float(v)
                raise ValueError(
                    f"{where}: {cls.kind} {name}={float(bad):g} is outside its domain "
                    f"{_domain_text(lo, hi, lo_open)}"
                    + (
                        " (filters.MAX_RADIUS / max_radius: the extended grid's reach)"
                        if name == "radius"
                        else f" (filters.FILTER_DOMAINS[{cls.kind!r}])"
                    )
                )

    def check(self, where: str = "filter", max_radius: float | None = None):
        """This parameter set (or batch) checked by :meth:`check_fields`; returns itself."""
        self.check_fields(self.named(), where, max_radius)
        return self

    # -- views -----------------------------------------------------------------------------

    def named(self) -> dict[str, Any]:
        """``{"radius": r, <shape parameter>: value, …}`` in field order."""
        return {n: getattr(self, n) for n in self.names}

    def shape_params(self) -> dict[str, Any]:
        """The shape parameters alone (``named()`` without the radius)."""
        return {n: getattr(self, n) for n in self.names[1:]}

    def replace(self, **values):
        """A copy with some fields replaced."""
        return dataclasses.replace(self, **values)


def _class_name(kind: str) -> str:
    return kind.capitalize()


def _make(kind: str) -> type[FilterParams]:
    spec = FILTER_SPECS[kind]
    fields = [("radius", Any)]
    fields += [(n, Any, dataclasses.field(default=d)) for n, d in spec.defaults.items()]
    doc = (
        f"Parameters of the {kind!r} filter (``FILTER_SPECS[{kind!r}]``): "
        + ", ".join(
            ["radius (target sample spacings, > 0)"]
            + [f"{n}={d:g}" for n, d in spec.defaults.items()]
        )
        + ". Scalars for one set, (P,) arrays for a batch; a JAX pytree."
    )
    cls = dataclasses.make_dataclass(
        _class_name(kind),
        fields,
        bases=(FilterParams,),
        frozen=True,
        namespace={
            "kind": kind,
            "names": ("radius", *spec.defaults),
            "__doc__": doc,
            "__module__": "spectral_jax.filters",
        },
    )
    return cls


#: kind → its parameter class, in registry order (a view of ``FILTER_SPECS``).
FILTER_PARAMS: dict[str, type[FilterParams]] = {k: _make(k) for k in FILTER_SPECS}
globals().update({cls.__name__: cls for cls in FILTER_PARAMS.values()})
#: The public class names (``Box``, ``Tent``, …, ``Mitchell``, …).
PARAM_CLASS_NAMES: tuple[str, ...] = tuple(cls.__name__ for cls in FILTER_PARAMS.values())

_REGISTERED: dict[type, bool] = {}


def register_pytrees() -> None:
    """Register every parameter class as a JAX pytree (its fields the leaves; idempotent)."""
    import jax

    for cls in FILTER_PARAMS.values():
        if not _REGISTERED.get(cls):
            jax.tree_util.register_dataclass(cls, data_fields=list(cls.names), meta_fields=[])
            _REGISTERED[cls] = True


if "jax" in sys.modules:
    register_pytrees()


def filter_class(kind: str) -> type[FilterParams]:
    """The parameter class of ``kind`` (ValueError naming the valid kinds)."""
    filter_spec(kind)
    return FILTER_PARAMS[kind]


def make_filter(kind: str, values: Mapping) -> FilterParams:
    """``values`` (``{"radius": r, "b": …}``; missing shape parameters at their defaults) as
    the parameter object of ``kind``: unknown names and a missing radius are a one-line
    ValueError (the domains are :meth:`FilterParams.check`'s)."""
    cls = filter_class(kind)
    unknown = set(values) - set(cls.names)
    if unknown:
        raise ValueError(
            f"filter {kind!r}: unknown parameter(s) {sorted(unknown)}; valid: {sorted(cls.names)}"
        )
    if "radius" not in values:
        raise ValueError(f"filter {kind!r}: parameters need a 'radius'")
    return cls(**values)


def stack_filters(sets: Iterable[FilterParams]) -> FilterParams:
    """Parameter sets of one kind → one object of that kind whose fields are (P,) float
    arrays (NumPy): the batch form :meth:`Evaluator.batch` takes."""
    sets = list(sets)
    if not sets:
        raise ValueError("stack_filters: no parameter sets")
    cls = type(sets[0])
    if any(type(s) is not cls for s in sets):
        kinds = sorted({type(s).kind for s in sets})
        raise ValueError(f"stack_filters: one kind per batch, got {kinds}")
    return cls(**{n: np.array([getattr(s, n) for s in sets], dtype=float) for n in cls.names})


def check_filter_params(
    kind: str, params: Mapping, where: str = "filter", max_radius: float | None = None
) -> None:
    """:meth:`FilterParams.check_fields` of ``kind``'s class: a one-line ValueError naming
    the parameter, its value and its domain when a concrete value lies outside it."""
    filter_class(kind).check_fields(params, where, max_radius)


def check_tuning_domain(kind: str, bounds: Mapping, fixed: Mapping, where: str) -> None:
    """A tuning box (``name → (lo, hi)``) and fixed values of ``kind`` inside the kernel's
    domain, else a ValueError naming ``<where>.bounds.<name>`` or ``<where>.fixed``."""
    cls = filter_class(kind)
    for name, (lo, hi) in bounds.items():
        cls.check_fields({name: lo}, f"{where}.bounds.{name}")
        cls.check_fields({name: hi}, f"{where}.bounds.{name}")
    cls.check_fields(dict(fixed), f"{where}.fixed")

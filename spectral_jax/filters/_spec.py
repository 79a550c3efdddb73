"""What the library knows about each filter kind, and the PS-N grid facts, without JAX.

This module is the one home of the filter registry (:data:`FILTER_SPECS`: defaults,
domains, tuning bounds, thesis grids, continuity) and of the grid facts of SPEC §4 that a
config needs (edge and weight modes, :data:`MAX_RADIUS`, the extent ↔ radius map, the
smallest usable radius). It imports NumPy only, so validating a study config (and
answering a misspelt key) does not pay for importing JAX; :class:`KernelSpec` names its
kernel function, which :mod:`._kernels` (JAX) binds when it is imported.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from collections.abc import Mapping

import numpy as np

from .._grid import WAVELENGTH_MAX, WAVELENGTH_MIN, WAVELENGTH_STEP, WAVELENGTHS

#: Largest |shape parameter| accepted (b, c, τ, α): beyond it the normalised weights lose
#: every digit to cancellation (Mitchell) or the kernel is a delta/box to machine precision.
SHAPE_CAP = 1e3
#: The thesis's extents e (dense 5 nm samples; radius 2.5·e/Δ_N, SPEC §4): (start, stop,
#: step), stop included — the same for every kind.
THESIS_EXTENTS = (3, 21, 2)
#: How the filter weights meet the grid's ends (SPEC §4).
EDGE_MODES = ("zero", "renormalize")
#: How a filter's weights are formed: kernel values at the dense nodes (the thesis) or the
#: kernel integrated over each node's cell (SPEC §4, :mod:`._integrated`).
WEIGHT_MODES = ("sampled", "integrated")
#: Largest radius (target spacings) the extended grid covers. The thesis's widest extent,
#: e = 21, is r = 2.5·21/Δ_N: 0.39 (PS4), 0.92 (PS8), 1.97 (PS16), 4.07 (PS32), far inside.
MAX_RADIUS = 12.0


@dataclasses.dataclass(frozen=True)
class KernelSpec:
    """What the library knows about one filter kind (SPEC §4), declared once.

    Attributes
    ----------
    function : name of the kernel ``fn(x, r, **shape)`` in :mod:`._kernels` (``x`` and
        ``r`` in target spacings); :attr:`fn` is the function itself.
    defaults : shape parameters in order, with their defaults (their order is the kind's
        slot order in :func:`~._kernels.kernel_indexed`).
    domain : closed interval [lo, hi] of each shape parameter; the radius domain is common
        to all kinds, ``0 < r ≤ max_radius`` (:func:`parameter_domain`).
    bounds : default tuning box of each shape parameter (the radius box depends on N).
    thesis_grid : the thesis's grid of each shape parameter, (start, stop, step).
    continuous : the kernel tends to 0 at its cut-off (a radius change moves the weights
        continuously); False for box, Lanczos and Hamming, whose objective is piecewise
        constant in the radius with sampled weights (:mod:`spectral_jax.solvers._tune`).
    polynomial : a polynomial of degree ≤ 3 between its breakpoints (3-point Gauss–Legendre
        is then exact for the integrated weights, :mod:`._integrated`).
    weight_function : name of a function proportional to the kernel (by a factor of the
        parameters alone, so the normalised weights are the same) whose parameter
        derivatives do not cancel in the weights' quotient rule; None: the kernel itself.
        The Gaussian's kernel is ≈ α·(r² − x²) at small α: normalising it divides two
        numbers ~1/α apart in d/dα, which float32 cannot resolve at small α.
    """

    function: str
    defaults: Mapping[str, float]
    domain: Mapping[str, tuple[float, float]]
    bounds: Mapping[str, tuple[float, float]]
    thesis_grid: Mapping[str, tuple[float, float, float]]
    continuous: bool
    polynomial: bool = False
    weight_function: str | None = None


_BC_DOMAIN = (-SHAPE_CAP, SHAPE_CAP)
_POSITIVE_DOMAIN = (1e-6, SHAPE_CAP)

#: kind → :class:`KernelSpec`. Order is the thesis's. A new filter: one function in
#: :mod:`._kernels` and one entry here (plus its test).
FILTER_SPECS: dict[str, KernelSpec] = {
    "box": KernelSpec("kernel_box", {}, {}, {}, {}, continuous=False, polynomial=True),
    "tent": KernelSpec("kernel_tent", {}, {}, {}, {}, continuous=True, polynomial=True),
    "welch": KernelSpec("kernel_welch", {}, {}, {}, {}, continuous=True, polynomial=True),
    "gaussian": KernelSpec(
        "kernel_gaussian",
        {"alpha": 1.0},
        {"alpha": _POSITIVE_DOMAIN},
        {"alpha": (1e-4, 5.0)},
        {"alpha": (0.05, 5, 0.05)},
        continuous=True,
        weight_function="kernel_gaussian_weights",
    ),
    "mitchell": KernelSpec(
        "kernel_mitchell",
        {"b": 1.0 / 3.0, "c": 1.0 / 3.0},
        {"b": _BC_DOMAIN, "c": _BC_DOMAIN},
        {"b": (-3.0, 3.0), "c": (-3.0, 3.0)},
        {"b": (-3, 3, 0.2), "c": (-3, 3, 0.2)},
        continuous=True,
        polynomial=True,
    ),
    "lanczos": KernelSpec(
        "kernel_lanczos",
        {"tau": 2.0},
        {"tau": _POSITIVE_DOMAIN},
        {"tau": (0.05, 5.0)},
        {"tau": (0.05, 5, 0.05)},
        continuous=False,
    ),
    "hann": KernelSpec("kernel_hann", {}, {}, {}, {}, continuous=True),
    "hamming": KernelSpec("kernel_hamming", {}, {}, {}, {}, continuous=False),
}

# Views of the registry (derived here, never declared twice).
#: kind → {shape parameter: (lo, hi)}.
FILTER_DOMAINS: dict[str, dict[str, tuple[float, float]]] = {
    k: dict(s.domain) for k, s in FILTER_SPECS.items()
}
#: Every shape parameter name, in registry order (b, c, τ, α …).
SHAPE_PARAMETERS: tuple[str, ...] = tuple(
    dict.fromkeys(p for s in FILTER_SPECS.values() for p in s.defaults)
)
#: shape parameter → the kinds that take it (registry order).
SHAPE_TAKERS: dict[str, tuple[str, ...]] = {
    p: tuple(k for k, s in FILTER_SPECS.items() if p in s.defaults) for p in SHAPE_PARAMETERS
}
#: The thesis's grid search resolution: ``extent`` and each shape parameter's
#: (start, stop, step), stop included (:mod:`spectral_jax.solvers._grid`).
THESIS_GRID: dict[str, tuple[float, float, float]] = {
    "extent": THESIS_EXTENTS,
    **{n: g for spec in FILTER_SPECS.values() for n, g in spec.thesis_grid.items()},
}
#: Pseudo-kind of a filter whose kind is data (see :mod:`._kernels`).
INDEXED = "indexed"
#: Kind of the free-form prefilter: the (N, 81) weight matrix itself is the parameter
#: (SPEC §4, :mod:`._free`); no kernel, so not in :data:`FILTER_SPECS`.
FREE = "free"
KINDS: tuple[str, ...] = tuple(FILTER_SPECS)
#: Shape-parameter slots of the kind-as-data form (the most any kind has).
SHAPE_SLOTS = max(len(s.defaults) for s in FILTER_SPECS.values())


def filter_spec(kind: str) -> KernelSpec:
    """The :class:`KernelSpec` of ``kind`` (ValueError naming the valid kinds)."""
    try:
        return FILTER_SPECS[kind]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown filter kind {kind!r}; valid kinds: {', '.join(FILTER_SPECS)}"
        ) from None


def filter_parameter_names(kind: str) -> tuple[str, ...]:
    """Continuous parameters of a filter kind: ``("radius", *shape parameters)``."""
    return ("radius", *filter_spec(kind).defaults)


def filter_defaults(kind: str) -> dict[str, float]:
    """Default shape parameters of a filter kind."""
    return dict(filter_spec(kind).defaults)


def kind_index(kind: str) -> int:
    """Position of ``kind`` in :data:`FILTER_SPECS` (its ``kind_index``)."""
    filter_spec(kind)
    return KINDS.index(kind)


# -- parameter domains ----------------------------------------------------------------------

#: Relative tolerance at the closed ends of a domain (a bound rounded to float32 is inside).
SLACK = 1e-6


def is_tracer(x) -> bool:
    """True for a JAX tracer (never when JAX is not imported: then nothing is traced)."""
    jax = sys.modules.get("jax")
    return jax is not None and isinstance(x, jax.core.Tracer)


# -- PS-N grid facts (SPEC §4) ------------------------------------------------------------


def target_spacing(n: int) -> float:
    """Δ_N = 400 / (N − 1) nm."""
    return (WAVELENGTH_MAX - WAVELENGTH_MIN) / (n - 1)


def extent_to_radius(extent, n: int):
    """The thesis's extent e (dense 5 nm samples the window covers) → radius in target
    spacings of PS-``n``: ``r = 2.5 · e / Δ_N`` (SPEC §4; PS16: e = 3 → 0.28, e = 21 → 1.97).

    The window's half-width is 2.5·e nm; dividing by Δ_N expresses it in target spacings.
    Works on scalars and arrays (traceable); ``n`` is static.
    """
    if int(n) < 2:
        raise ValueError(f"extent_to_radius: PS-N needs N ≥ 2, got {n}")
    return extent * (WAVELENGTH_STEP / 2) * (int(n) - 1) / (WAVELENGTH_MAX - WAVELENGTH_MIN)


def radius_to_extent(radius, n: int):
    """Inverse of :func:`extent_to_radius`: ``e = r · Δ_N / 2.5`` (continuous; the thesis's
    grid has the odd integers 3…21)."""
    if int(n) < 2:
        raise ValueError(f"radius_to_extent: PS-N needs N ≥ 2, got {n}")
    return radius * (WAVELENGTH_MAX - WAVELENGTH_MIN) / ((int(n) - 1) * (WAVELENGTH_STEP / 2))


#: Upper end of the default radius bounds (target spacings).
DEFAULT_RADIUS_MAX = 10.5


def default_radius_bounds(samples: int) -> tuple[float, float]:
    """Default radius bounds at PS-``samples``: from the thesis grid's narrowest radius
    (extent e = 3, r = 2.5·3/Δ_N) or 0.5 if that is smaller, to 10.5 target spacings. They
    contain the whole thesis grid (e = 3…21 is r = 0.06…0.39 at PS4, 0.28…1.97 at PS16) and
    the continuous optima, several of which lie beyond e = 21. Not lower: at e = 2 a target
    sample on a dense node sees that node alone (its neighbours sit on the support's edge),
    so Mitchell at its bound b = 3 (k(0) = 0) would have no weights at all."""
    return (min(0.5, float(extent_to_radius(3, samples))), DEFAULT_RADIUS_MAX)


@functools.cache
def min_radius(n: int) -> float:
    """Smallest radius (target spacings) whose open support reaches a dense node from every
    target sample of PS-``n``: max over samples of the distance to the nearest node / Δ_N."""
    lam = np.linspace(WAVELENGTH_MIN, WAVELENGTH_MAX, int(n))
    d = np.abs(lam[:, None] - WAVELENGTHS[None, :]).min(axis=1)
    return float(d.max() / target_spacing(int(n)))

"""Resampling kernels of SPEC §4, one small pure function each, and their registry.

The argument ``x`` is in target sample spacings, the radius ``r > 0`` too (continuous).
Every kernel is zero outside its support and safe to differentiate with respect to ``r``
and its shape parameter (double-``where`` on every division by ``r``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ._params import (  # noqa: F401 - check_* re-exported (their home is ._params)
    FilterParams,
    check_filter_params,
    check_tuning_domain,
    register_pytrees,
)
from ._spec import (  # noqa: F401 - the registry's home (jax-free), re-exported here
    FILTER_DOMAINS,
    FILTER_SPECS,
    INDEXED,
    KINDS,
    SHAPE_CAP,
    SHAPE_PARAMETERS,
    SHAPE_SLOTS,
    SLACK,
    THESIS_EXTENTS,
    KernelSpec,
    filter_defaults,
    filter_parameter_names,
    filter_spec,
    is_tracer,
    kind_index,
)

register_pytrees()  # the parameter classes are pytrees wherever the kernels run


def _safe_r(r):
    r = jnp.asarray(r)
    ok = r > 0
    return ok, jnp.where(ok, r, 1.0)


def kernel_box(x, r):
    """1 for |x| ≤ r."""
    return jnp.where(jnp.abs(x) <= r, jnp.ones_like(x), jnp.zeros_like(x))


def kernel_tent(x, r):
    """max(0, 1 − |x|/r)."""
    ok, rs = _safe_r(r)
    return jnp.where(ok, jnp.maximum(0.0, 1.0 - jnp.abs(x) / rs), 0.0)


def kernel_welch(x, r):
    """1 − (x/r)² for |x| < r."""
    ok, rs = _safe_r(r)
    u = x / rs
    return jnp.where(ok & (jnp.abs(x) < r), 1.0 - u * u, 0.0)


def kernel_gaussian(x, r, alpha=1.0):
    """max(0, exp(−αx²) − exp(−αr²)), written as −exp(−αx²)·expm1(−α(r²−x²)) so that small
    α keeps its digits (α → 0 tends to α·Welch)."""
    d = r * r - x * x
    inside = d > 0
    # clamp outside the support: expm1(α(x² − r²)) overflows there for large α·x², and the
    # masked inf would still turn the gradient into NaN (0 · inf)
    v = -jnp.exp(-alpha * x * x) * jnp.expm1(-alpha * jnp.where(inside, d, 0.0))
    return jnp.where(inside, jnp.maximum(v, 0.0), 0.0)


def _one_minus_exp_over(z):
    """φ(z) = (1 − e^{−z})/z for z ≥ 0, φ(0) = 1, with value *and* derivative accurate to
    the last digits: its Taylor series below 0.1 (the closed form's derivative cancels
    there, z e^{−z} against 1 − e^{−z}), the closed form with expm1 above."""
    small = z < 0.1
    zs = jnp.where(small, 1.0, z)  # double where: no 0/0 in the unused branch
    closed = -jnp.expm1(-zs) / zs
    t = jnp.where(small, z, 0.0)
    series = 1.0 - t * (1 / 2 - t * (1 / 6 - t * (1 / 24 - t * (1 / 120 - t / 720))))
    return jnp.where(small, series, closed)


def kernel_gaussian_weights(x, r, alpha=1.0):
    """The Gaussian kernel divided by α: (r² − x²)·exp(−αx²)·φ(α(r² − x²)), φ(z) =
    (1 − e^{−z})/z, so the α → 0 limit r² − x² (Welch) carries no factor α. The resampling
    weights normalise this form (the same weights), and its d/dα stays well conditioned in
    float32 where the kernel's own would cancel in the quotient rule."""
    d = r * r - x * x
    inside = d > 0
    ds = jnp.where(inside, d, 0.0)
    v = ds * jnp.exp(-alpha * x * x) * _one_minus_exp_over(alpha * ds)
    return jnp.where(inside, jnp.maximum(v, 0.0), 0.0)


def _mitchell_t(t, b, c):
    t = jnp.abs(t)
    t2, t3 = t * t, t * t * t
    near = (12 - 9 * b - 6 * c) * t3 + (-18 + 12 * b + 6 * c) * t2 + (6 - 2 * b)
    far = (-b - 6 * c) * t3 + (6 * b + 30 * c) * t2 + (-12 * b - 48 * c) * t + (8 * b + 24 * c)
    return jnp.where(t < 1, near, jnp.where(t < 2, far, 0.0)) / 6


def kernel_mitchell(x, r, b=1.0 / 3.0, c=1.0 / 3.0):
    """Mitchell–Netravali cubic (BC-spline) at t = 2|x|/r (support |x| < r).

    The piecewise cubic of Mitchell & Netravali (1988) in their two parameters:
    (b, c) = (1, 0) is the cubic B-spline, (0, 1/2) Catmull–Rom, (1/3, 1/3) their
    recommended compromise (the default). The paper's support |t| < 2 is scaled to the
    radius ``r``.

    Parameters
    ----------
    x : array_like
        Positions in target sample spacings.
    r : array_like
        Radius (> 0; traced, so a new radius never recompiles). A non-positive radius gives
        0 with a finite gradient.
    b, c : array_like
        The shape parameters B and C of the paper.

    Returns
    -------
    jax.Array
        The (unnormalised) kernel value at ``x``.

    References
    ----------
    D. P. Mitchell and A. N. Netravali (1988), "Reconstruction filters in computer
    graphics", Computer Graphics (Proc. SIGGRAPH '88) 22(4), 221–228.
    doi:10.1145/378456.378514

    Examples
    --------
    Catmull–Rom interpolates: 1 at the centre, 0 one sample away (r = 2, t = 1).

    >>> [round(float(kernel_mitchell(x, 2.0, b=0.0, c=0.5)), 6) for x in (0.0, 1.0)]
    [1.0, 0.0]
    """
    ok, rs = _safe_r(r)
    return jnp.where(ok, _mitchell_t(2.0 * x / rs, b, c), 0.0)


def kernel_lanczos(x, r, tau=2.0):
    """sinc(x)·sinc(x/τ) for |x| < r, sinc(x) = sin(πx)/(πx)."""
    ok = tau > 0
    ts = jnp.where(ok, tau, 1.0)
    return jnp.where(ok & (jnp.abs(x) < r), jnp.sinc(x) * jnp.sinc(x / ts), 0.0)


def kernel_hann(x, r):
    """0.5 + 0.5 cos(πx/r) for |x| < r."""
    ok, rs = _safe_r(r)
    return jnp.where(ok & (jnp.abs(x) < r), 0.5 + 0.5 * jnp.cos(jnp.pi * x / rs), 0.0)


def kernel_hamming(x, r):
    """0.54 + 0.46 cos(πx/r) for |x| < r."""
    ok, rs = _safe_r(r)
    return jnp.where(ok & (jnp.abs(x) < r), 0.54 + 0.46 * jnp.cos(jnp.pi * x / rs), 0.0)


# -- the registry ------------------------------------------------------------------------
# Every fact about a filter kind lives in :mod:`._spec` (jax-free); re-exported here.

#: kind → its kernel function: the registry's ``function`` names one function of this module
#: (a name the registry gives that is not defined here fails at import).
_FUNCTIONS: dict[str, Callable[..., Any]] = {
    k: globals()[s.function] for k, s in FILTER_SPECS.items()
}

#: kind → what its resampling weights normalise (the registry's ``weight_function``, else
#: the kernel itself).
_WEIGHT_FUNCTIONS: dict[str, Callable[..., Any]] = {
    k: globals()[s.weight_function or s.function] for k, s in FILTER_SPECS.items()
}

#: kind → (kernel, default shape parameters): a view of the registry.
FILTER_KERNELS: dict[str, tuple[Callable[..., Any], dict[str, float]]] = {
    k: (_FUNCTIONS[k], dict(s.defaults)) for k, s in FILTER_SPECS.items()
}


def _entry(kind: str):
    spec = filter_spec(kind)
    return FILTER_KERNELS[kind][0], spec.defaults


def kernel(kind: str, x, radius, **params):
    """Evaluate the kernel ``kind`` at ``x`` (target spacings) with the given radius.

    >>> round(float(kernel("mitchell", 0.0, 2.0, b=1.0, c=0.0)), 6)  # cubic B-spline peak 2/3
    0.666667
    """
    fn, defaults = _entry(kind)
    unknown = set(params) - set(defaults)
    if unknown:
        raise ValueError(
            f"filter {kind!r} takes parameters {sorted(defaults) or 'none'} besides radius; "
            f"got unknown {sorted(unknown)}"
        )
    x = jnp.asarray(x)
    return fn(x, jnp.asarray(radius), **{**defaults, **params})


# -- parameter domains (checked on the host in :mod:`._spec`) ----------------------------


def domain_violation(kind: str, radius, params: dict, max_radius: float):
    """Traced boolean: some parameter is NaN or outside its domain (for ``eqx.error_if``):
    :func:`domain_violation_indexed` of the kind's slots (missing parameters at their
    in-domain defaults), so the traced check reads the registry's domains in one place."""
    spec = filter_spec(kind)
    slots = [jnp.asarray(params.get(n, d)) for n, d in spec.defaults.items()]
    slots += [jnp.zeros((), jnp.asarray(radius).dtype)] * (SHAPE_SLOTS - len(slots))
    shape = jnp.stack(jnp.broadcast_arrays(*slots), axis=-1)
    return domain_violation_indexed(kind_index(kind), radius, shape, max_radius)


# -- the kind as data --------------------------------------------------------------------------
# A filter whose kind is data (pseudo-kind :data:`INDEXED`), so one compiled program serves
# every kind: ``params["kind_index"]`` (int, the kind's position in :data:`FILTER_SPECS`)
# and ``params["shape"]`` (:data:`SHAPE_SLOTS` values in the kind's ``defaults`` order,
# unused slots 0). :func:`indexed_params` converts named parameters.


def _slot_array(field: str, fill: float) -> np.ndarray:
    """(kinds, slots) table of each kind's shape-parameter domain ends (``fill`` if unused)."""
    out = np.full((len(KINDS), SHAPE_SLOTS), fill)
    for i, spec in enumerate(FILTER_SPECS.values()):
        for j, name in enumerate(spec.defaults):
            out[i, j] = spec.domain[name][0 if field == "lo" else 1]
    return out


_SLOT_LO, _SLOT_HI = _slot_array("lo", -np.inf), _slot_array("hi", np.inf)


def indexed_params(kind: str, params: Mapping) -> dict:
    """Named parameters of ``kind`` (``{"radius": r, "b": …}``; missing shape parameters take
    their defaults) → the kind-as-data form ``{"radius", "kind_index", "shape"}``.

    Values may be scalars or (P,) batches (then ``shape`` is (P, SHAPE_SLOTS)); concrete
    values stay NumPy (host side), traced ones JAX.
    """
    spec = filter_spec(kind)
    unknown = set(params) - {"radius", *spec.defaults}
    if unknown:
        raise ValueError(f"filter {kind!r}: unknown parameter(s) {sorted(unknown)}")
    xp = jnp if any(is_tracer(v) for v in params.values()) else np
    radius = xp.asarray(params["radius"])
    slots = [params.get(n, d) for n, d in spec.defaults.items()]
    slots += [0.0] * (SHAPE_SLOTS - len(slots))
    shape = xp.stack(
        [xp.broadcast_to(xp.asarray(v, radius.dtype), radius.shape) for v in slots], axis=-1
    )
    index = xp.full(radius.shape, kind_index(kind), dtype=np.int32)
    return {"radius": radius, "kind_index": index, "shape": shape}


def named_params(index: int, shape) -> tuple[str, dict[str, float]]:
    """Inverse of :func:`indexed_params` for one concrete set: (kind, shape parameters)."""
    kind = KINDS[int(index)]
    values = np.asarray(shape, dtype=float).reshape(-1)
    return kind, {n: float(values[j]) for j, n in enumerate(FILTER_SPECS[kind].defaults)}


def _branch(kind: str, spec: KernelSpec, weights: bool = False):
    names = tuple(spec.defaults)
    fn = (_WEIGHT_FUNCTIONS if weights else _FUNCTIONS)[kind]

    def call(x, r, shape):
        return fn(x, r, **{n: shape[j] for j, n in enumerate(names)})

    return call


_BRANCHES = tuple(_branch(k, s) for k, s in FILTER_SPECS.items())
_WEIGHT_BRANCHES = tuple(_branch(k, s, weights=True) for k, s in FILTER_SPECS.items())


def weight_kernel(kind: str, x, radius, **params):
    """What the resampling weights of ``kind`` normalise: the kernel, or a form proportional
    to it whose parameter gradients survive the normalisation in float32
    (:attr:`KernelSpec.weight_function`)."""
    spec = filter_spec(kind)
    unknown = set(params) - set(spec.defaults)
    if unknown:
        raise ValueError(
            f"filter {kind!r} takes parameters {sorted(spec.defaults) or 'none'} besides "
            f"radius; got unknown {sorted(unknown)}"
        )
    fn = _WEIGHT_FUNCTIONS[kind]
    return fn(jnp.asarray(x), jnp.asarray(radius), **{**spec.defaults, **params})


def _switch(branches, index, x, radius, shape):
    x = jnp.asarray(x)
    dtype = x.dtype
    return jax.lax.switch(
        jnp.asarray(index, jnp.int32),
        branches,
        x,
        jnp.asarray(radius, dtype),
        jnp.asarray(shape, dtype),
    )


def weight_kernel_indexed(index, x, radius, shape):
    """:func:`weight_kernel` with the kind as data (:func:`kernel_indexed`'s arguments)."""
    return _switch(_WEIGHT_BRANCHES, index, x, radius, shape)


def kernel_indexed(index, x, radius, shape):
    """The kernel of kind ``KINDS[index]`` (``index`` traced: ``lax.switch`` over the
    registry; under ``vmap`` over mixed kinds every branch is computed and selected)."""
    return _switch(_BRANCHES, index, x, radius, shape)


def domain_violation_indexed(index, radius, shape, max_radius: float):
    """Traced boolean: the kind-as-data parameters are NaN or outside the kind's domain."""
    radius, shape = jnp.asarray(radius), jnp.asarray(shape)
    bad = ~((radius > 0) & (radius <= max_radius * (1 + SLACK)))
    lo = jnp.asarray(_SLOT_LO, shape.dtype)[index]
    hi = jnp.asarray(_SLOT_HI, shape.dtype)[index]
    inside = (shape >= lo - SLACK * jnp.abs(lo)) & (shape <= hi + SLACK * jnp.abs(hi))
    return jnp.any(bad) | ~jnp.all(inside)


@jax.jit
def _kernel_as_data(index, x, radius, shape):
    return kernel_indexed(index, x, radius, shape)


def kernel_of(params: FilterParams, x):
    """The kernel of a parameter object (``Mitchell(radius, b, c)``, …) at ``x`` (target
    spacings): every kind and every value through one compiled program (the kind as data,
    :func:`kernel_indexed`), so plotting all kinds compiles once."""
    q = indexed_params(params.kind, params.named())
    return _kernel_as_data(q["kind_index"], x, q["radius"], q["shape"])

"""Resampling kernels of SPEC §4, one small pure function each, and their registry.

The argument ``x`` is in target sample spacings, the radius ``r > 0`` too (continuous).
Every kernel is zero outside its support and safe to differentiate with respect to ``r``
and its shape parameter (double-``where`` on every division by ``r``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax.numpy as jnp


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


def _mitchell_t(t, b, c):
    t = jnp.abs(t)
    t2, t3 = t * t, t * t * t
    near = (12 - 9 * b - 6 * c) * t3 + (-18 + 12 * b + 6 * c) * t2 + (6 - 2 * b)
    far = (-b - 6 * c) * t3 + (6 * b + 30 * c) * t2 + (-12 * b - 48 * c) * t + (8 * b + 24 * c)
    return jnp.where(t < 1, near, jnp.where(t < 2, far, 0.0)) / 6


def kernel_mitchell(x, r, b=1.0 / 3.0, c=1.0 / 3.0):
    """Mitchell–Netravali (1988) cubic at t = 2|x|/r (support |x| < r)."""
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


#: kind → (kernel, default shape parameters). Order is the thesis's.
FILTER_KERNELS: dict[str, tuple[Callable[..., Any], dict[str, float]]] = {
    "box": (kernel_box, {}),
    "tent": (kernel_tent, {}),
    "welch": (kernel_welch, {}),
    "gaussian": (kernel_gaussian, {"alpha": 1.0}),
    "mitchell": (kernel_mitchell, {"b": 1.0 / 3.0, "c": 1.0 / 3.0}),
    "lanczos": (kernel_lanczos, {"tau": 2.0}),
    "hann": (kernel_hann, {}),
    "hamming": (kernel_hamming, {}),
}


def filter_parameter_names(kind: str) -> tuple[str, ...]:
    """Continuous parameters of a filter kind: ``("radius", *shape parameters)``."""
    return ("radius", *_entry(kind)[1])


def _entry(kind: str):
    try:
        return FILTER_KERNELS[kind]
    except KeyError:
        raise ValueError(
            f"unknown filter kind {kind!r}; valid kinds: {', '.join(FILTER_KERNELS)}"
        ) from None


def filter_defaults(kind: str) -> dict[str, float]:
    """Default shape parameters of a filter kind."""
    return dict(_entry(kind)[1])


def kernel(kind: str, x, radius, **params):
    """Evaluate the kernel ``kind`` at ``x`` (target spacings) with the given radius.

    >>> kernel("mitchell", 0.0, 2.0, b=1.0, c=0.0)  # cubic B-spline peak 2/3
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


# -- parameter domains ----------------------------------------------------------------------

#: Largest |shape parameter| accepted (b, c, τ, α): beyond it the normalised weights lose
#: every digit to cancellation (Mitchell) or the kernel is a delta/box to machine precision.
SHAPE_CAP = 1e3

#: Closed interval [lo, hi] of each shape parameter, per kind (declared once, next to
#: FILTER_KERNELS; every entry point checks values through :func:`check_filter_params`).
#: The radius is common to all kinds: ``0 < radius ≤ max_radius`` (the extended grid's reach,
#: ``filters.MAX_RADIUS`` by default), and its support must hold a dense node for every target
#: sample (checked with N, in :func:`spectral_jax.filters.check_support`).
FILTER_DOMAINS: dict[str, dict[str, tuple[float, float]]] = {
    "box": {},
    "tent": {},
    "welch": {},
    "gaussian": {"alpha": (1e-6, SHAPE_CAP)},
    "mitchell": {"b": (-SHAPE_CAP, SHAPE_CAP), "c": (-SHAPE_CAP, SHAPE_CAP)},
    "lanczos": {"tau": (1e-6, SHAPE_CAP)},
    "hann": {},
    "hamming": {},
}
assert set(FILTER_DOMAINS) == set(FILTER_KERNELS)  # one domain entry per kernel
#: Relative tolerance at the closed ends of a domain (a bound rounded to float32 is inside).
_SLACK = 1e-6


def parameter_domain(kind: str, name: str, max_radius: float | None = None) -> tuple:
    """``(lo, hi, lo_open)`` of parameter ``name`` of filter ``kind``."""
    _entry(kind)
    if name == "radius":
        from ._resample import MAX_RADIUS

        return 0.0, float(MAX_RADIUS if max_radius is None else max_radius), True
    try:
        lo, hi = FILTER_DOMAINS[kind][name]
    except KeyError:
        raise ValueError(f"filter {kind!r} has no parameter {name!r}") from None
    return lo, hi, False


def _domain_text(lo: float, hi: float, lo_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"


def check_filter_params(
    kind: str, params: dict, where: str = "filter", max_radius: float | None = None
) -> None:
    """Raise ValueError naming the parameter, its value and its domain when a concrete value
    lies outside it (traced values are skipped: :func:`domain_violation` checks those)."""
    import numpy as np

    for name, value in params.items():
        if name == "kind" or _is_tracer(value):
            continue
        lo, hi, lo_open = parameter_domain(kind, name, max_radius)
        v = np.asarray(value, dtype=float)
        lo_t, hi_t = lo - _SLACK * abs(lo), hi + _SLACK * abs(hi)  # float32 rounding of a bound
        ok = np.isfinite(v) & (v <= hi_t) & ((v > lo) if lo_open else (v >= lo_t))
        if not np.all(ok):
            bad = v[~ok].ravel()[0] if v.ndim else float(v)
            raise ValueError(
                f"{where}: {kind} {name}={float(bad):g} is outside its domain "
                f"{_domain_text(lo, hi, lo_open)}"
                + (
                    " (filters.MAX_RADIUS / max_radius: the extended grid's reach)"
                    if name == "radius"
                    else f" (filters.FILTER_DOMAINS[{kind!r}])"
                )
            )


def domain_violation(kind: str, radius, params: dict, max_radius: float):
    """Traced boolean: some parameter is NaN or outside its domain (for ``eqx.error_if``)."""
    bad = ~((radius > 0) & (radius <= max_radius * (1 + _SLACK)))
    for name, (lo, hi) in FILTER_DOMAINS[kind].items():
        if name in params:
            v = jnp.asarray(params[name])
            bad = bad | ~((v >= lo - _SLACK * abs(lo)) & (v <= hi + _SLACK * abs(hi)))
    return jnp.any(bad)


def _is_tracer(x) -> bool:
    import jax

    return isinstance(x, jax.core.Tracer)

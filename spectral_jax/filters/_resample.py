"""Sample-rate conversion of dense spectra to PS-N through a filter (SPEC §4).

Weights of target sample i are the kernel at ``x = (λ − λ_i) / Δ_N`` on the 5 nm grid
extended with zeros beyond 380–780 nm, divided by the kernel's sum over that extended grid
(``edge="zero"``) or over the in-range nodes only (``edge="renormalize"``). The extended grid
has a static size (``max_radius`` target spacings either side), so radius and shape
parameters are traced values: changing them never recompiles.
"""

from __future__ import annotations

import functools
import math

import jax.numpy as jnp
import numpy as np

from .._grid import N_DENSE, WAVELENGTH_MAX, WAVELENGTH_MIN, WAVELENGTH_STEP, WAVELENGTHS
from ._kernels import kernel

EDGE_MODES = ("zero", "renormalize")
#: Largest radius (target spacings) the extended grid covers. The thesis's widest extent,
#: e = 21, is r = 2.5·21/Δ_N: 0.39 (PS4), 0.92 (PS8), 1.97 (PS16), 4.07 (PS32), far inside.
MAX_RADIUS = 12.0
#: A kernel sum below this counts as empty; the weights then fall back to linear interpolation.
_TINY = 1e-12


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


@functools.cache
def _offsets(n: int, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Kernel arguments on the extended grid (n, E) and the in-range mask (E,)."""
    pad = math.ceil(max_radius * target_spacing(n) / WAVELENGTH_STEP) + 1
    ext = WAVELENGTH_MIN + WAVELENGTH_STEP * np.arange(-pad, N_DENSE + pad)
    lam = np.linspace(WAVELENGTH_MIN, WAVELENGTH_MAX, n)
    x = (ext[None, :] - lam[:, None]) / target_spacing(n)
    inside = np.zeros(ext.size, dtype=bool)
    inside[pad : pad + N_DENSE] = True
    return x, inside


@functools.cache
def linear_sampling_matrix(n: int) -> np.ndarray:
    """PS-N without a filter: linear interpolation of the dense spectrum, (n, 81)."""
    from ..colorimetry import hat_matrix

    return hat_matrix(WAVELENGTHS, np.linspace(WAVELENGTH_MIN, WAVELENGTH_MAX, n))


def resampling_matrix(
    kind: str,
    n: int,
    radius,
    edge: str = "zero",
    max_radius: float = MAX_RADIUS,
    dtype=None,
    **params,
):
    """The (n, 81) weight matrix converting dense spectra to PS-n through filter ``kind``.

    ``radius`` and ``params`` may be traced. A radius beyond ``max_radius`` is truncated at
    ``max_radius`` (static grid size); should no dense node fall inside the support the
    weights fall back to plain linear interpolation (the r → 0 limit of a point sample).
    """
    if edge not in EDGE_MODES:
        raise ValueError(f"unknown edge mode {edge!r}; valid: {', '.join(EDGE_MODES)}")
    x, inside = _offsets(int(n), float(max_radius))
    if dtype is None:
        # Python scalars are weak: they take the default float (float64 under x64), arrays
        # keep their dtype; at least float32.
        dtype = jnp.promote_types(jnp.result_type(radius, *params.values(), 1.0), jnp.float32)
    k = kernel(kind, jnp.asarray(x, dtype), jnp.asarray(radius, dtype), **params)
    k_in = k[:, inside]
    total = jnp.sum(k_in if edge == "renormalize" else k, axis=1, keepdims=True)
    ok = jnp.abs(total) > _TINY
    weights = k_in / jnp.where(ok, total, 1.0)
    return jnp.where(ok, weights, jnp.asarray(linear_sampling_matrix(int(n)), dtype))


def resample(spectra, n: int, kind: str | None = None, radius=None, edge: str = "zero", **params):
    """Dense spectra (..., 81) → PS-n samples (..., n); ``kind=None`` is linear interpolation."""
    spectra = jnp.asarray(spectra)
    if kind is None:
        m = jnp.asarray(linear_sampling_matrix(int(n)), jnp.result_type(spectra, jnp.float32))
    else:
        dtype = jnp.promote_types(
            jnp.result_type(spectra, radius, *params.values(), 1.0), jnp.float32
        )
        m = resampling_matrix(kind, n, radius, edge=edge, dtype=dtype, **params)
    return spectra @ m.T

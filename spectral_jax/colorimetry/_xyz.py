"""Spectra to CIE XYZ on the dense grid (SPEC §1) and the exact interpolant integral (§3).

``samples`` convention: ``XYZ = k Σ S R [x̄ ȳ z̄]``, ``k = 100 / Σ S ȳ`` (plain sums on the
5 nm grid; Δλ cancels). ``interpolants`` convention: the same with each sum replaced by the
exact integral over 380–780 nm of the product of the piecewise-linear interpolants, a
bilinear form with a precomputed tensor ``T[i, j, :] = ∫ φ_i φ_j lin(x̄ȳz̄) dλ``.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .._grid import WAVELENGTH_MAX, WAVELENGTH_MIN, WAVELENGTHS
from ..datasets import cmfs


def _safe_div(num, den):
    ok = den != 0
    return jnp.where(ok, num / jnp.where(ok, den, 1.0), 0.0)


def normalising_factor(illuminant: ArrayLike) -> jax.Array:
    """``k = 100 / Σ S ȳ`` for illuminants (..., 81) → (...)."""
    ybar = jnp.asarray(cmfs()[:, 1], dtype=jnp.result_type(illuminant, jnp.float32))
    return _safe_div(100.0, jnp.einsum("...i,i->...", illuminant, ybar))


def spectra_to_xyz(
    reflectances: ArrayLike, illuminant: ArrayLike, k: ArrayLike | None = None
) -> jax.Array:
    """XYZ of reflectances (..., 81) under an illuminant (..., 81), broadcasting → (..., 3).

    ``k`` defaults to the illuminant's own :func:`normalising_factor` (Y of a perfect white
    is 100).
    """
    illuminant = jnp.asarray(illuminant)
    dtype = jnp.result_type(reflectances, illuminant, jnp.float32)
    if k is None:
        k = normalising_factor(illuminant)
    c = jnp.asarray(cmfs(), dtype=dtype)
    # leading axes broadcast explicitly (rank promotion is an error in the tests)
    reflectances, illuminant = jnp.broadcast_arrays(reflectances, illuminant)
    xyz = (reflectances * illuminant) @ c
    k = jnp.broadcast_to(jnp.asarray(k), xyz.shape[:-1])
    return k[..., None] * xyz


def white_xyz(illuminant: ArrayLike) -> jax.Array:
    """Reference white ``XYZ_n = k Σ S [x̄ ȳ z̄]`` (Y_n = 100) of illuminants (..., 81)."""
    return spectra_to_xyz(jnp.ones_like(jnp.asarray(illuminant)), illuminant)


def hat_matrix(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Linear-interpolation weights (len(x), len(nodes)); x inside [nodes[0], nodes[-1]]."""
    nodes = np.asarray(nodes, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    idx = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2)
    t = (x - nodes[idx]) / (nodes[idx + 1] - nodes[idx])
    m = np.zeros((len(x), len(nodes)))
    rows = np.arange(len(x))
    m[rows, idx] = 1.0 - t
    m[rows, idx + 1] = t
    return m


def sample_wavelengths(n: int) -> np.ndarray:
    """PS-N sample positions ``linspace(380, 780, N)`` (ends included)."""
    if n < 2:
        raise ValueError(f"point sampling needs at least 2 samples, got {n}")
    return np.linspace(WAVELENGTH_MIN, WAVELENGTH_MAX, n)


@functools.cache
def interpolant_tensor(n: int) -> np.ndarray:
    """Exact ``T[i, j, :] = ∫ φ_i(λ) φ_j(λ) lin(x̄ȳz̄)(λ) dλ`` over 380–780 nm, (n, n, 3).

    φ are the hat functions of the PS-N nodes; the CMFs are linear between the 5 nm nodes.
    The integrand is a cubic on every interval between consecutive breakpoints of both node
    sets, so 3-point Gauss–Legendre per interval is exact (to round-off).
    """
    nodes = sample_wavelengths(n)
    breaks = np.unique(np.concatenate([WAVELENGTHS, nodes]))
    gx, gw = np.polynomial.legendre.leggauss(3)
    a, b = breaks[:-1, None], breaks[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * gx).ravel()
    w = ((b - a) / 2 * gw).ravel()
    phi = hat_matrix(nodes, x)
    cmf = hat_matrix(WAVELENGTHS, x) @ cmfs()
    t = np.einsum("q,qi,qj,qk->ijk", w, phi, phi, cmf)
    t.setflags(write=False)
    return t


def bilinear_xyz(a: ArrayLike, b: ArrayLike, tensor: ArrayLike) -> jax.Array:
    """``Σ_ij a_i b_j T_ij`` for coefficient vectors (..., n), (..., n) → (..., 3)."""
    tensor = jnp.asarray(tensor, dtype=jnp.result_type(a, b, jnp.float32))
    return jnp.einsum("...i,...j,ijk->...k", a, b, tensor)


def reference_xyz(
    reflectances: ArrayLike, illuminant: ArrayLike, product: str = "samples"
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Reference XYZ (..., 3), white (..., 3) and k (...) in a product convention (SPEC §1, §3).

    Broadcasting: reflectances (..., 81) against illuminant (..., 81).
    """
    illuminant = jnp.asarray(illuminant)
    if product == "samples":
        k = normalising_factor(illuminant)
        white = spectra_to_xyz(jnp.ones_like(illuminant), illuminant, k)
        return spectra_to_xyz(reflectances, illuminant, k), white, k
    if product == "interpolants":
        t = interpolant_tensor(WAVELENGTHS.size)
        raw_white = bilinear_xyz(illuminant, jnp.ones_like(illuminant), t)
        k = _safe_div(100.0, raw_white[..., 1])
        xyz = bilinear_xyz(illuminant, reflectances, t)
        return k[..., None] * xyz, k[..., None] * raw_white, k
    raise ValueError(f"unknown product {product!r}; valid: 'samples', 'interpolants'")


def _safe_ratio(num, den):
    ok = den > 0
    return jnp.where(ok, num / jnp.where(ok, den, 1.0), 0.0)


def hat_functions(nodes: ArrayLike, x: ArrayLike) -> jax.Array:
    """Hat functions of increasing ``nodes`` (N,) at points ``x`` (Q,) → (Q, N), in JAX.

    Traceable in ``nodes`` (learned wavelengths): linear between consecutive nodes, zero
    outside [nodes[0], nodes[-1]] (a point on the last node belongs to the last interval).
    For nodes covering ``x`` it equals :func:`hat_matrix`.
    """
    nodes = jnp.asarray(nodes)
    x = jnp.asarray(x, nodes.dtype)[:, None]
    left, right = nodes[None, :-1], nodes[None, 1:]
    last = (jnp.arange(nodes.shape[0] - 1) == nodes.shape[0] - 2)[None, :]
    inside = (x >= left) & ((x < right) | (last & (x == right)))
    t = jnp.where(inside, _safe_ratio(x - left, right - left), 0.0)
    lo = jnp.where(inside, 1.0 - t, 0.0)
    zero = jnp.zeros_like(x)
    return jnp.concatenate([lo, zero], axis=1) + jnp.concatenate([zero, t], axis=1)


def interpolant_tensor_at(nodes: ArrayLike) -> jax.Array:
    """:func:`interpolant_tensor` for arbitrary increasing PS nodes (N,) in 380–780 nm,
    computed in JAX (traceable and differentiable in ``nodes``), (N, N, 3).

    Breakpoints are the sorted union of the nodes and the 5 nm grid (static count N + 81);
    the integrand is a cubic on each interval, so 3-point Gauss–Legendre is exact. Outside
    [nodes[0], nodes[-1]] the hats are zero.
    """
    nodes = jnp.asarray(nodes)
    dtype = jnp.result_type(nodes, jnp.float32)
    grid = jnp.asarray(WAVELENGTHS, dtype)
    breaks = jnp.sort(jnp.concatenate([grid, nodes.astype(dtype)]))
    gx, gw = (jnp.asarray(v, dtype)[None, :] for v in np.polynomial.legendre.leggauss(3))
    a, b = breaks[:-1, None], breaks[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * gx).ravel()
    w = ((b - a) / 2 * gw).ravel()
    phi = hat_functions(nodes.astype(dtype), x)
    cmf = hat_functions(grid, x) @ jnp.asarray(cmfs(), dtype)
    return jnp.einsum("q,qi,qj,qk->ijk", w, phi, phi, cmf)


def reconstruction_xyz_at(nodes: ArrayLike) -> jax.Array:
    """(N, 3) ``Σ_λ lin_nodes(λ)·cmf(λ)`` on the 5 nm grid for arbitrary increasing nodes
    (zero outside [nodes[0], nodes[-1]]), in JAX: the ``samples``-product to-XYZ matrix of
    non-uniform PS."""
    nodes = jnp.asarray(nodes)
    dtype = jnp.result_type(nodes, jnp.float32)
    phi = hat_functions(nodes.astype(dtype), jnp.asarray(WAVELENGTHS, dtype))
    return phi.T @ jnp.asarray(cmfs(), dtype)

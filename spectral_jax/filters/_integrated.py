"""Integrated filter weights (SPEC §4, ``weights: integrated``).

The weight of dense node j for target i is ``∫ k((λ − λ_i)/Δ_N) h_j(λ) dλ``: the kernel
applied to the continuous, linearly interpolated spectrum (h_j the hat of node j on the
zero-extended 5 nm grid). In target spacings (``u = (λ − λ_i)/Δ_N``) the hat of node j is
``max(0, 1 − |u − x_j| / s)`` with ``s = 5 nm / Δ_N``; the common factor Δ_N cancels in the
normalisation, so it is left out here.

Exactness. Each hat is split into its two linear halves, and each half is cut at the
kernel's breakpoints ``−r, −r/2, 0, r/2, r`` (the support ends — where box, Lanczos and
Hamming jump — and the internal kinks: tent at 0, Mitchell–Netravali at |t| = 0, 1, i.e.
|x| = 0, r/2). Clipping these monotone breakpoints into a half-cell keeps them sorted, so
every half-cell becomes 6 pieces (some of zero width) on which the integrand is smooth.

- Polynomial kernels (box, tent, Welch, Mitchell: degree ≤ 3, times the linear hat ≤ 4):
  3-point Gauss–Legendre on each piece is the closed-form integral (exact to round-off).
- Gaussian, Lanczos, Hann, Hamming (analytic on each piece, piece width ≤ 5 nm): 8-point
  Gauss–Legendre, error ~1e-13 for the shape parameters used in practice (tested against a
  0.001 nm brute-force quadrature).

The piece ends move with ``r``, so differentiating the rule gives the Leibniz boundary
terms (the jump of box/Lanczos/Hamming at the cut-off times the hat there): value and
radius derivative are continuous and exact for every kernel.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ._kernels import weight_kernel
from ._spec import FILTER_SPECS, WEIGHT_MODES  # noqa: F401 - WEIGHT_MODES re-exported

#: Kernels that are polynomials of degree ≤ 3 between their breakpoints (the registry's
#: ``KernelSpec.polynomial``).
POLYNOMIAL_KINDS = frozenset(k for k, s in FILTER_SPECS.items() if s.polynomial)


def _gauss_legendre(kind: str) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(3 if kind in POLYNOMIAL_KINDS else 8)


def _half_cell(kind, a, b, node, s, radius, params, gx, gw):
    """∫_a^b k(u) (1 − |u − node|/s) du over a half-cell [a, b] of node's hat (broadcast)."""
    breaks = [jnp.clip(p, a, b) for p in (-radius, -radius / 2, 0.0 * radius, radius / 2, radius)]
    ends = jnp.stack([a, *breaks, b], axis=-1)  # (..., 7), sorted
    lo, hi = ends[..., :-1], ends[..., 1:]
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    nodes_shape = (1,) * mid.ndim + (-1,)  # the G quadrature nodes on a last axis
    u = mid[..., None] + half[..., None] * gx.reshape(nodes_shape)  # (..., 6, G)
    hat = 1.0 - jnp.abs(u - node[..., None, None]) / s
    f = weight_kernel(kind, u, radius, **params) * hat
    return jnp.sum(half * jnp.sum(gw.reshape(nodes_shape) * f, axis=-1), axis=-1)


def integrated_weights(kind: str, x, step, radius, **params):
    """Unnormalised integrated weights ``∫ k(u) ĥ_j(u) du`` in target spacings.

    Parameters
    ----------
    kind : filter kind (static).
    x : (..., E) offsets of the extended 5 nm nodes from each target, in target spacings
        (may be traced, e.g. for learned wavelengths).
    step : the 5 nm node spacing in target spacings (``5 / Δ_N``, static, > 0).
    radius, params : kernel radius and shape parameters (may be traced).

    Returns
    -------
    (..., E) array; summed over a grid whose hats cover the support it is ``∫ k(x) dx``.
    """
    x = jnp.asarray(x)
    radius = jnp.asarray(radius, x.dtype)
    gx, gw = (jnp.asarray(v, x.dtype) for v in _gauss_legendre(kind))
    s = float(step)
    left = _half_cell(kind, x - s, x, x, s, radius, params, gx, gw)
    right = _half_cell(kind, x, x + s, x, s, radius, params, gx, gw)
    return left + right

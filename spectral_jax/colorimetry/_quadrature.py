"""Meyer's (1988) wavelength selection: Gaussian-quadrature nodes for a CMF weight.

Meyer chose the sample wavelengths of a spectral renderer as the nodes of the Gaussian
quadrature rule whose weight function is the visual response, so that N samples integrate
(weight × polynomial of degree ≤ 2N − 1) exactly. Here the weight is a CIE 1931 function on
380–780 nm, linear between its 5 nm values:

- ``"ybar"``: ȳ(λ) (the luminance response; Meyer's one-weight variant),
- ``"cmf_sum"``: x̄ + ȳ + z̄ (all three responses with equal weight; default: it also covers
  the blue end, where ȳ is nearly zero and z̄ is large).

Nodes: the eigenvalues of the Jacobi matrix of the weight's orthogonal polynomials
(Golub–Welsch), whose recurrence is built by the discretised Stieltjes procedure on a fine
(0.05 nm) midpoint discretisation of the piecewise-linear weight — exact to ~1e-9 nm for the
N ≤ 32 used here. The nodes lie strictly inside (380, 780).
"""

from __future__ import annotations

import functools

import numpy as np

from .._grid import WAVELENGTHS
from ..datasets import cmfs

QUADRATURE_WEIGHTS = ("cmf_sum", "ybar")


@functools.cache
def gauss_wavelengths(n: int, weight: str = "cmf_sum") -> tuple[float, ...]:
    """The n Gauss nodes (nm, increasing) for ``weight`` on 380–780 nm (see module doc)."""
    if weight not in QUADRATURE_WEIGHTS:
        raise ValueError(f"unknown quadrature weight {weight!r}; valid: {QUADRATURE_WEIGHTS}")
    if int(n) < 1:
        raise ValueError(f"gauss_wavelengths: n must be ≥ 1, got {n}")
    c = np.asarray(cmfs())
    w_dense = c[:, 1] if weight == "ybar" else c.sum(1)
    h = 0.05
    x = np.arange(380.0 + h / 2, 780.0, h)
    w = np.interp(x, WAVELENGTHS, w_dense) * h
    t = (x - 580.0) / 200.0  # [-1, 1] for conditioning
    alpha, beta = np.zeros(n), np.zeros(n)
    p_prev, p = np.zeros_like(t), np.ones_like(t)
    norm_prev = 1.0
    for k in range(n):
        norm = np.sum(w * p * p)
        alpha[k] = np.sum(w * t * p * p) / norm
        if k:
            beta[k] = norm / norm_prev
        p_prev, p = p, (t - alpha[k]) * p - (beta[k] if k else 0.0) * p_prev
        norm_prev = norm
        s = np.sqrt(np.sum(w * p * p))  # rescale to avoid overflow; ratios unchanged
        p, p_prev = p / s, p_prev / s
        norm_prev = norm_prev / s**2
    jac = np.diag(alpha) + np.diag(np.sqrt(beta[1:]), 1) + np.diag(np.sqrt(beta[1:]), -1)
    nodes = np.sort(np.linalg.eigvalsh(jac))
    return tuple(float(v) for v in 580.0 + 200.0 * nodes)

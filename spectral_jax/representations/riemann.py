"""RS-N Riemann summations (SPEC §3).

Encode: N equal bins on [380, 780]; each value is the mean of the spectrum over its bin, the
dense sample at λ standing for the cell [λ − 2.5, λ + 2.5] clipped to 380–780 and split
between bins by overlap. Multiply: elementwise. To XYZ: piecewise-constant reconstruction —
each dense node takes the value of the bin that holds it (a node on a bin edge belongs to
the bin above; 780 to the last) — then a plain sum.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .._grid import WAVELENGTH_MAX, WAVELENGTH_MIN, WAVELENGTH_STEP, WAVELENGTHS
from ..datasets import cmfs
from ._base import Representation
from ._options import RiemannSumOptions, check_riemann_bins


@functools.cache
def riemann_matrices(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(encode (N, 81), reconstruct (81, N)) matrices of RS-N."""
    check_riemann_bins(n)
    edges = np.linspace(WAVELENGTH_MIN, WAVELENGTH_MAX, n + 1)
    half = WAVELENGTH_STEP / 2
    lo = np.clip(WAVELENGTHS - half, WAVELENGTH_MIN, WAVELENGTH_MAX)
    hi = np.clip(WAVELENGTHS + half, WAVELENGTH_MIN, WAVELENGTH_MAX)
    overlap = np.clip(np.minimum(hi, edges[1:, None]) - np.maximum(lo, edges[:-1, None]), 0, None)
    enc = overlap / overlap.sum(axis=1, keepdims=True)
    idx = np.clip(np.searchsorted(edges, WAVELENGTHS, side="right") - 1, 0, n - 1)
    rec = np.eye(n)[idx]
    for m in (enc, rec):
        m.setflags(write=False)
    return enc, rec


@dataclasses.dataclass(frozen=True)
class RiemannSum(RiemannSumOptions, Representation):
    """RS-N: bin means, piecewise-constant reconstruction."""

    def encode(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> jax.Array:
        spectra = jnp.asarray(spectra)
        enc = jnp.asarray(riemann_matrices(self.samples)[0], jnp.result_type(spectra, jnp.float32))
        return spectra @ enc.T

    def decode(self, coeffs: jax.Array) -> jax.Array:
        """Piecewise-constant reconstruction on the dense grid (..., 81)."""
        return coeffs @ jnp.asarray(riemann_matrices(self.samples)[1], coeffs.dtype).T

    def reconstruct(self, coeffs: jax.Array, state: Any = None) -> jax.Array:
        return self.decode(coeffs)

    def to_xyz(self, coeffs: jax.Array, state: Any = None) -> jax.Array:
        w = riemann_matrices(self.samples)[1].T @ cmfs()
        return coeffs @ jnp.asarray(w, coeffs.dtype)

"""LIN-n: a linear basis fitted by SVD to the spectra a scene uses (Peercy 1993).

Prepare (data, not differentiated): the scene's spectra — reflectances and, with
``fit="scene"`` (default), the illuminants — each scaled to unit maximum, then the first n
right singular vectors V (81, n) of that stack (no mean removal, so sums of basis
functions represent the spectra themselves). Encode: orthogonal projection ``c = s V``.
Colour of a product: the bilinear form Σ a_i b_j T_ij with ``T_ij = Σ_λ v_i v_j x̄ȳz̄``
precomputed (exactly the dense product of the reconstructions). Multiply (to stay in the
basis): reconstruct, multiply on the dense grid, project back.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from ..colorimetry import bilinear_xyz
from ._base import Representation, cmfs_like
from ._options import FITS, LinearBasisOptions  # noqa: F401 - FITS re-exported


@dataclasses.dataclass(frozen=True)
class LinearBasis(LinearBasisOptions, Representation):
    """LIN-n: the scene's own SVD basis (see the module docstring).

    Parameters
    ----------
    samples : int
        n, the number of basis functions (1…81).
    fit : {"scene", "reflectances"}
        Fit to the illuminants and reflectances of the scene, or to the reflectances only.

    References
    ----------
    M. S. Peercy (1993), "Linear color representations for full spectral rendering",
    Proceedings of SIGGRAPH 93, 191–198.
    """

    def prepare(self, illuminants: ArrayLike, reflectances: ArrayLike) -> dict[str, jax.Array]:
        spectra = jnp.asarray(reflectances).reshape(-1, 81)
        if self.fit == "scene":
            spectra = jnp.concatenate([jnp.asarray(illuminants).reshape(-1, 81), spectra])
        spectra = jax.lax.stop_gradient(spectra)
        peak = jnp.max(jnp.abs(spectra), axis=-1, keepdims=True)
        spectra = spectra / jnp.where(peak > 0, peak, 1.0)
        if spectra.shape[0] < self.samples:
            raise ValueError(
                f"LIN{self.samples} needs at least {self.samples} spectra to fit, "
                f"got {spectra.shape[0]}"
            )
        _, _, vt = jnp.linalg.svd(spectra, full_matrices=False)
        v = vt[: self.samples].T  # (81, n)
        return {"basis": v, "tensor": jnp.einsum("li,lj,lk->ijk", v, v, cmfs_like(v))}

    def encode(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> jax.Array:
        return jnp.asarray(spectra) @ state["basis"]

    def decode(self, coeffs: jax.Array, state: Any) -> jax.Array:
        return coeffs @ state["basis"].T

    def reconstruct(self, coeffs: jax.Array, state: Any = None) -> jax.Array:
        return self.decode(coeffs, state)

    def multiply(self, a: jax.Array, b: jax.Array, state: Any = None) -> jax.Array:
        return (self.decode(a, state) * self.decode(b, state)) @ state["basis"]

    def to_xyz(self, coeffs: jax.Array, state: Any = None) -> jax.Array:
        return coeffs @ (state["basis"].T @ cmfs_like(coeffs))

    def product_xyz(self, a: jax.Array, b: jax.Array, state: Any = None) -> jax.Array:
        return bilinear_xyz(a, b, state["tensor"])

    @property
    def ops_multiply(self) -> int:
        return self.n**3  # Peercy's n×n×n product tensor

    @property
    def ops_to_xyz(self) -> int:
        return 3 * self.n

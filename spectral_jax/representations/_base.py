"""The interface every spectral representation implements (SPEC §3).

A representation is a frozen, hashable dataclass (its fields are static: sizes, modes,
filter kind), so it can be a static argument of ``jax.jit``. Continuous parameters (filter
radius and shape) arrive as a dict of arrays in ``params``; data-dependent preparation that
is not differentiated (a fitted basis) is returned by :meth:`prepare` as a pytree ``state``.

Colour of a product: ``product_xyz(a, b) = to_xyz(multiply(a, b))`` by default; the result
is the *un-normalised* Σ recon(λ)·[x̄ȳz̄](λ) — the evaluator multiplies by the reference k.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from ..datasets import cmfs

#: Stored coefficients of spectra: an array (..., n), or a pytree of arrays for a method that
#: keeps several parts (CS, RE: ``(smooth, spikes)``).
Coefficients = Any


@dataclasses.dataclass(frozen=True)
class Representation:
    """Base class. Subclasses set ``method`` and implement encode / multiply / to_xyz."""

    method: ClassVar[str] = ""
    #: Stored values linear in the spectrum: the colour is then a bilinear form of the
    #: light's and the reflectance's coefficients, and a scale passes through ``encode``
    #: (the evaluator's fast product and float32 scaling rely on both).
    linear: ClassVar[bool] = False

    @property
    def n(self) -> int:
        """Stored values per spectrum (the fixed part; spikes add 2 each, see stored_size):
        the ``samples`` option of every method."""
        return self.samples

    @property
    def label(self) -> str:
        return f"{self.method}{self.n}"

    # -- data preparation --------------------------------------------------------------
    def prepare(self, illuminants: ArrayLike, reflectances: ArrayLike) -> Any:
        """Data-dependent state (not differentiated); ``None`` for most methods."""
        return None

    # -- the three operations ----------------------------------------------------------
    def encode(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> Coefficients:
        raise NotImplementedError

    def encode_illuminants(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> Coefficients:
        """Encode lights (a representation may treat them differently; default: encode)."""
        return self.encode(spectra, params, state)

    def encode_reflectances(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> Coefficients:
        """Encode materials (default: encode)."""
        return self.encode(spectra, params, state)

    def bind(self, params: dict | None, state: Any = None) -> Any:
        """State for one parameter set (traced), computed once per evaluation before
        encoding: e.g. the to-XYZ matrix of learned PS wavelengths. Default: ``state``."""
        return state

    def multiply(self, a: Coefficients, b: Coefficients, state: Any = None) -> Coefficients:
        return jax.tree.map(jnp.multiply, a, b)

    def to_xyz(self, coeffs: Coefficients, state: Any = None) -> jax.Array:
        raise NotImplementedError

    def product_xyz(self, a: Coefficients, b: Coefficients, state: Any = None) -> jax.Array:
        return self.to_xyz(self.multiply(a, b, state), state)

    # -- lights dense (SPEC §3) ----------------------------------------------------------
    def reconstruct(self, coeffs: Coefficients, state: Any = None) -> jax.Array:
        """The dense reconstruction R̂ (..., 81) of stored spectra on the 5 nm grid."""
        raise NotImplementedError(f"{self.method} has no dense reconstruction")

    def dense_light_xyz(self, lights: ArrayLike, coeffs: Coefficients, state: Any = None):
        """Un-normalised Σ_λ S(λ)·R̂(λ)·[x̄ȳz̄](λ) for dense lights (I, 81) and stored
        reflectances (K, …) → (I, K, 3): the colour with lights kept dense (SPEC §3,
        ``lights: dense``). PS with ``product="interpolants"`` overrides it with the exact
        integral of lin₅(S)·lin(R̂)·lin₅(x̄ȳz̄)."""
        recon = self.reconstruct(coeffs, state)
        lights = jnp.asarray(lights, recon.dtype)
        weighted = lights[:, :, None] * cmfs_like(recon)[None]  # (I, 81, 3)
        return jnp.einsum("kl,ilc->ikc", recon, weighted)

    # -- cost ----------------------------------------------------------------------------
    @property
    def ops_multiply(self) -> int:
        """Multiplications per spectral product (stored domain)."""
        return self.n

    @property
    def ops_to_xyz(self) -> int:
        """Multiply-adds to turn one stored spectrum into XYZ."""
        return 3 * self.n

    def stored_size(self, spectra: ArrayLike) -> jax.Array:
        """Stored values for each spectrum (..., ) — ``n`` unless the method keeps spikes."""
        return jnp.full(jnp.shape(spectra)[:-1], self.n)


def cmfs_like(x: ArrayLike) -> jax.Array:
    """The CMFs (81, 3) in the dtype of ``x`` (at least float32)."""
    return jnp.asarray(cmfs(), dtype=jnp.result_type(x, jnp.float32))


def dense_to_xyz(dense: ArrayLike) -> jax.Array:
    """Σ over the dense grid of spectrum (..., 81) × CMFs → (..., 3)."""
    return dense @ cmfs_like(dense)

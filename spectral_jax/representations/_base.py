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

from ..datasets import cmfs


@dataclasses.dataclass(frozen=True)
class Representation:
    """Base class. Subclasses set ``method`` and implement encode / multiply / to_xyz."""

    method: ClassVar[str] = ""

    @property
    def n(self) -> int:
        """Stored values per spectrum (the fixed part; spikes add 2 each, see stored_size)."""
        raise NotImplementedError

    @property
    def label(self) -> str:
        return f"{self.method}{self.n}"

    # -- data preparation --------------------------------------------------------------
    def prepare(self, illuminants, reflectances) -> Any:
        """Data-dependent state (not differentiated); ``None`` for most methods."""
        return None

    # -- the three operations ----------------------------------------------------------
    def encode(self, spectra, params: dict | None = None, state: Any = None):
        raise NotImplementedError

    def encode_illuminants(self, spectra, params: dict | None = None, state: Any = None):
        """Encode lights (a representation may treat them differently; default: encode)."""
        return self.encode(spectra, params, state)

    def encode_reflectances(self, spectra, params: dict | None = None, state: Any = None):
        """Encode materials (default: encode)."""
        return self.encode(spectra, params, state)

    def bind(self, params: dict | None, state: Any = None) -> Any:
        """State for one parameter set (traced), computed once per evaluation before
        encoding: e.g. the to-XYZ matrix of learned PS wavelengths. Default: ``state``."""
        return state

    def multiply(self, a, b, state: Any = None):
        return jax.tree.map(jnp.multiply, a, b)

    def to_xyz(self, coeffs, state: Any = None):
        raise NotImplementedError

    def product_xyz(self, a, b, state: Any = None):
        return self.to_xyz(self.multiply(a, b, state), state)

    # -- cost ----------------------------------------------------------------------------
    @property
    def ops_multiply(self) -> int:
        """Multiplications per spectral product (stored domain)."""
        return self.n

    @property
    def ops_to_xyz(self) -> int:
        """Multiply-adds to turn one stored spectrum into XYZ."""
        return 3 * self.n

    def stored_size(self, spectra) -> Any:
        """Stored values for each spectrum (..., ) — ``n`` unless the method keeps spikes."""
        return jnp.full(jnp.shape(spectra)[:-1], self.n)


def cmfs_like(x):
    """The CMFs (81, 3) in the dtype of ``x`` (at least float32)."""
    return jnp.asarray(cmfs(), dtype=jnp.result_type(x, jnp.float32))


def dense_to_xyz(dense):
    """Σ over the dense grid of spectrum (..., 81) × CMFs → (..., 3)."""
    return dense @ cmfs_like(dense)

"""Shared machinery of the spike-keeping methods (CS, RE): smooth projection + exact spikes.

Coefficients are the pair (smooth part on the dense grid, spikes on the dense grid). The
smooth part is the method's own projection (``smooth_projector``), the spikes stay exact.
Products are formed in the sampled domain (SPEC §3): smooth×smooth on the dense grid,
spike×smooth by the smooth value at the spike wavelength, spike×spike where they coincide.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ._base import Representation, dense_to_xyz
from ._options import SpikeOptions
from ._segmentation import spike_mask, split_spikes


@dataclasses.dataclass(frozen=True)
class SpikedRepresentation(SpikeOptions, Representation):
    """Base of CS and RE: the segmentation options (:class:`~._options.SpikeOptions`)."""

    def smooth_projector(self) -> np.ndarray:
        """(81, 81) matrix: dense → smooth reconstruction on the dense grid."""
        raise NotImplementedError

    def mask(self, spectra: ArrayLike) -> jax.Array:
        s = jnp.asarray(spectra)
        if not self.spikes:
            return jnp.zeros(s.shape, dtype=bool)
        return spike_mask(
            s, self.threshold, self.max_width, self.min_height, self.min_energy, self.min_abs
        )

    def encode(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> tuple[jax.Array, jax.Array]:
        spectra = jnp.asarray(spectra)
        smooth, spk = split_spikes(spectra, self.mask(spectra))
        proj = jnp.asarray(self.smooth_projector(), jnp.result_type(spectra, jnp.float32))
        return smooth @ proj.T, spk

    def multiply(
        self,
        a: tuple[jax.Array, jax.Array],
        b: tuple[jax.Array, jax.Array],
        state: Any = None,
    ) -> tuple[jax.Array, jax.Array]:
        (sa, pa), (sb, pb) = a, b
        return sa * sb, pa * sb + sa * pb + pa * pb

    def to_xyz(self, coeffs: tuple[jax.Array, jax.Array], state: Any = None) -> jax.Array:
        smooth, spk = coeffs
        return dense_to_xyz(smooth + spk)

    def reconstruct(self, coeffs: tuple[jax.Array, jax.Array], state: Any = None) -> jax.Array:
        """Smooth part plus the exact spikes, on the dense grid."""
        smooth, spk = coeffs
        return smooth + spk

    def stored_size(self, spectra: ArrayLike) -> jax.Array:
        return self.n + 2 * jnp.sum(self.mask(spectra), axis=-1)

    @property
    def ops_multiply(self) -> int:
        # smooth×smooth evaluated on the dense grid (reconstruct both, then 81 products)
        return 2 * 81 * self.n + 81

    @property
    def ops_to_xyz(self) -> int:
        return 3 * self.n

"""A synthetic hyperspectral texture: millions of plausible reflectances made on demand.

:class:`MixtureTexture` is a ``height × width`` image whose pixel (y, x) is a convex mixture
of ``endmembers`` reflectances of a base set, with weights that vary smoothly over the image:
``w_e(y, x) = softmax_e(Σ_k a_ek sin(2π(f_ek · (y, x)/size) + φ_ek))`` over a few low
spatial frequencies. Every pixel is a function of its position and the seed alone, so any
slice ``texture[a:b]`` (pixels in row-major order) is made without the others: a million
spectra never have to be held at once, and chunks of any size give the same spectra.
"""

from __future__ import annotations

import numpy as np

from ._builtin import reflectances as _reflectances

#: Sinusoids per endmember weight field.
WAVES = 4


class MixtureTexture:
    """``height × width`` reflectances (row-major), each a smooth convex mixture of
    ``endmembers`` spectra drawn from ``base`` (a set name of
    :func:`~spectral_jax.datasets.reflectances`, or a (K, 81) array). ``len()`` is the pixel
    count; ``texture[a:b]`` is a (b − a, 81) float64 array in [min, max] of the base set."""

    def __init__(
        self,
        height: int,
        width: int,
        endmembers: int = 16,
        seed: int = 0,
        base: str | np.ndarray = "builtin",
        sharpness: float = 3.0,
    ):
        for name, v in (("height", height), ("width", width), ("endmembers", endmembers)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ValueError(f"{name}: expected a positive integer, got {v!r}")
        if not np.isfinite(sharpness) or sharpness <= 0:
            raise ValueError(f"sharpness: expected a positive finite number, got {sharpness!r}")
        spectra = _reflectances(base)[1] if isinstance(base, str) else np.asarray(base, float)
        if spectra.ndim != 2 or spectra.shape[1] != 81 or not np.all(np.isfinite(spectra)):
            raise ValueError("base: expected finite (K, 81) spectra on the 5 nm grid")
        rng = np.random.default_rng(seed)
        self.height, self.width = int(height), int(width)
        pick = rng.choice(spectra.shape[0], size=endmembers, replace=endmembers > spectra.shape[0])
        self.endmembers = spectra[pick]  # (E, 81)
        self.frequencies = rng.uniform(-3.0, 3.0, (endmembers, WAVES, 2))  # cycles per image
        self.amplitudes = rng.normal(0.0, sharpness / np.sqrt(WAVES), (endmembers, WAVES))
        self.phases = rng.uniform(0.0, 2 * np.pi, (endmembers, WAVES))

    def __len__(self) -> int:
        return self.height * self.width

    def weights(self, start: int, stop: int) -> np.ndarray:
        """The mixture weights (stop − start, E) of pixels ``start`` … ``stop − 1``."""
        i = np.arange(start, stop)
        yx = np.stack([i // self.width / self.height, i % self.width / self.width], -1)
        arg = 2 * np.pi * np.einsum("nd,ekd->nek", yx, self.frequencies) + self.phases
        z = np.einsum("nek,ek->ne", np.sin(arg), self.amplitudes)
        z -= z.max(axis=1, keepdims=True)
        w = np.exp(z)
        return w / w.sum(axis=1, keepdims=True)

    def __getitem__(self, index) -> np.ndarray:
        if not isinstance(index, slice):
            raise TypeError("MixtureTexture takes slices (texture[a:b])")
        start, stop, step = index.indices(len(self))
        if step != 1:
            raise ValueError("MixtureTexture takes contiguous slices (step 1)")
        return self.weights(start, max(start, stop)) @ self.endmembers

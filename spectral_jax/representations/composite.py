"""CS-m Sun's composite model (Sun 2000; Sun, Fracchia, Drew & Calvert 2001; SPEC §3).

Smooth part: m real coefficients of a series fitted by least squares on the dense grid.
``basis="cosine"`` (default) is the cosine series of the mirrored signal,
cos(πk(λ−380)/400), k = 0…m−1 — it does not ring at the ends of the non-periodic
380–780 nm interval. ``basis="fourier"`` is the periodic series a0, a1, b1, a2, b2, … of
period 400 nm as in Sun's paper (CS5 = a0, a1, b1, a2, b2); it rings at the ends (SPEC §3
pitfall b). Spikes: relative-gradient segmentation at 30 % (:mod:`._segmentation`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from .._grid import WAVELENGTH_MAX, WAVELENGTH_MIN, WAVELENGTHS
from ._options import BASES, CompositeOptions, check_series  # noqa: F401 - BASES re-exported
from ._spiked import SpikedRepresentation


@functools.cache
def series_basis(m: int, basis: str = "cosine") -> np.ndarray:
    """(81, m) basis functions on the dense grid."""
    check_series(m, basis)
    u = (WAVELENGTHS - WAVELENGTH_MIN) / (WAVELENGTH_MAX - WAVELENGTH_MIN)
    if basis == "cosine":
        b = np.cos(np.pi * np.arange(m)[None, :] * u[:, None])
    else:
        cols = [np.ones_like(u)]
        k = 1
        while len(cols) < m:
            cols.append(np.cos(2 * np.pi * k * u))
            if len(cols) < m:
                cols.append(np.sin(2 * np.pi * k * u))
            k += 1
        b = np.stack(cols, axis=1)
    b.setflags(write=False)
    return b


@functools.cache
def _projector(m: int, basis: str) -> np.ndarray:
    b = series_basis(m, basis)
    p = b @ np.linalg.pinv(b)
    p.setflags(write=False)
    return p


@dataclasses.dataclass(frozen=True)
class Composite(CompositeOptions, SpikedRepresentation):
    """CS-m, Sun's composite model: a series smooth part plus exact spikes.

    The smooth part is the least-squares fit of m series coefficients on the dense grid
    (:func:`series_basis`), the spikes are kept exactly (wavelength and height; two stored
    values each), found by relative-gradient segmentation (Deville et al. 1994;
    :func:`spectral_jax.representations.spike_mask`).

    Parameters
    ----------
    samples : int
        m, the number of series coefficients (1…81).
    basis : {"cosine", "fourier"}
        ``"cosine"`` (default): the cosine series of the mirrored signal, which does not
        ring at the ends of 380–780 nm; ``"fourier"``: Sun's periodic series (period 400 nm).
    threshold : float
        Relative-gradient threshold of the segmentation (Sun's 30 %).

    References
    ----------
    Y. Sun (2000), "A spectrally based framework for realistic image synthesis", PhD
    thesis, Simon Fraser University.

    Y. Sun, F. D. Fracchia, M. S. Drew and T. W. Calvert (2001), "A spectrally based
    framework for realistic image synthesis", The Visual Computer 17(7), 429–444.

    P. M. Deville, S. Merzouk, D. Cazier and J. C. Paul (1994), "Spectral data modeling for a
    lighting application", Computer Graphics Forum 13(3) (Proc. Eurographics '94).
    """

    def smooth_projector(self) -> np.ndarray:
        return _projector(self.samples, self.basis)

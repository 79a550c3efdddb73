"""RE-N enhanced Riemann summations (the thesis's own method; SPEC §3).

Smooth part: RS-N (bin means, piecewise-constant reconstruction); spikes kept exactly, found
by relative-gradient segmentation at 20 % (:mod:`._segmentation`). With no spike in either
factor a product is exactly RS-N's.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from ._options import EnhancedRiemannOptions
from ._spiked import SpikedRepresentation
from .riemann import riemann_matrices


@functools.cache
def _projector(n: int) -> np.ndarray:
    enc, rec = riemann_matrices(n)
    p = rec @ enc
    p.setflags(write=False)
    return p


@dataclasses.dataclass(frozen=True)
class EnhancedRiemann(EnhancedRiemannOptions, SpikedRepresentation):
    """RE-N, enhanced Riemann summations (the thesis's own method): RS-N + exact spikes.

    The smooth part is RS-N (bin means, piecewise-constant reconstruction); spikes are kept
    exactly, found by the relative-gradient segmentation of Deville et al. (1994) that Sun's
    composite model uses (:func:`spectral_jax.representations.spike_mask`), at 20 %. With
    no spike in either factor a product is exactly RS-N's.

    Parameters
    ----------
    samples : int
        N, the number of bins.
    threshold : float
        Relative-gradient threshold of the segmentation (the thesis's 20 %).

    References
    ----------
    P. M. Deville, S. Merzouk, D. Cazier and J. C. Paul (1994), "Spectral data modeling for a
    lighting application", Computer Graphics Forum 13(3) (Proc. Eurographics '94).
    """

    def smooth_projector(self) -> np.ndarray:
        return _projector(self.samples)

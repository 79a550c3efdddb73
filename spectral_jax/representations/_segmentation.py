"""Spike segmentation by relative gradient (Deville et al. 1994; Sun 2000) — data preparation.

Rule (exact): a *run* of 1…``max_width`` consecutive interior dense nodes i…j is a spike if
  1. it is entered by a relative rise  s_i − s_{i−1} > threshold · s_i   (s_i > 0),
  2. it is left by a relative fall     s_j − s_{j+1} > threshold · s_j   (s_j > 0),
  3. every node of the run lies above the straight baseline from s_{i−1} to s_{j+1},
  4. guards against dark, noisy spectra (SPEC §3 pitfall a): the largest excess over the
     baseline is at least ``min_height`` × max(s) and at least the absolute floor ``min_abs``
     (data units: reflectances in 0…1, illuminants ~100 at 560 nm), and the excess energy
     Σ(s − baseline) is at least ``min_energy`` × Σ s. The relative guards alone are
     scale-free, so they cannot tell a dark spectrum with ±50 % noise (values ~1e-3) from a
     line spectrum; the floor does (such noise has excess ≤ 1e-3 ≪ 1e-2).
A node is spiky if any run holds it. The smooth part is the spectrum with spiky nodes
replaced by linear interpolation between the nearest non-spiky neighbours; the spikes are
the remainder, so ``smooth + spikes == spectrum`` (exactly off the spikes, to one rounding,
≤ 1 ulp, on them). The mask is computed under
``stop_gradient`` (not differentiated); values stay differentiable in the spectrum.
Measured on ``builtin`` (342 reflectances) at thresholds 0.3 and 0.2: 0 spectra segmented
(a bare relative-slope rule without guards 3–4 flags 144). FL2 and FL7: 405, 435, 545 nm.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from ._options import MAX_SPIKE_WIDTH, MIN_ABS, MIN_ENERGY, MIN_HEIGHT  # noqa: F401


@functools.partial(jax.jit, static_argnames=("max_width",))
def spike_mask(
    spectra: ArrayLike,
    threshold: float,
    max_width: int = MAX_SPIKE_WIDTH,
    min_height: float = MIN_HEIGHT,
    min_energy: float = MIN_ENERGY,
    min_abs: float = MIN_ABS,
) -> jax.Array:
    """Boolean mask (..., 81) of the nodes that belong to a spike.

    Relative-gradient segmentation after Deville et al. (1994), with the guards of the
    module docstring (rules 3–4) against dark, noisy spectra. Jitted (``max_width``
    static): called eagerly, its ~40 small operations would each compile a program.

    Parameters
    ----------
    spectra : array_like
        (..., 81) spectra on the dense 380–780 nm / 5 nm grid.
    threshold : float
        Relative rise (entering) and fall (leaving) a spike needs (CS: 0.3, RE: 0.2).
    max_width : int
        Longest run of nodes that can be one spike.
    min_height, min_energy, min_abs : float
        The guards: largest excess over the baseline relative to the spectrum's peak, excess
        energy relative to its sum, and the absolute floor of the excess (data units).

    Returns
    -------
    jax.Array
        Boolean (..., 81); computed under ``stop_gradient``.

    References
    ----------
    P. M. Deville, S. Merzouk, D. Cazier and J. C. Paul (1994), "Spectral data modeling for a
    lighting application", Computer Graphics Forum 13(3) (Proc. Eurographics '94).
    Y. Sun (2000), "A spectrally based framework for realistic image synthesis", PhD
    thesis, Simon Fraser University.
    """
    s = jax.lax.stop_gradient(jnp.asarray(spectra))
    n = s.shape[-1]
    peak = jnp.max(s, axis=-1, keepdims=True)
    total = jnp.sum(s, axis=-1, keepdims=True)
    mask = jnp.zeros(s.shape, dtype=bool)
    for w in range(1, max_width + 1):
        starts = n - w - 1  # run i…i+w−1 with 1 ≤ i and i+w ≤ n−1
        if starts <= 0:
            break
        left, right = s[..., 0:starts], s[..., w + 1 : w + 1 + starts]
        first, last = s[..., 1 : 1 + starts], s[..., w : w + starts]
        ok = (first > 0) & (last > 0)
        ok &= (first - left > threshold * first) & (last - right > threshold * last)
        excess = []
        for j in range(w):
            base = left + (right - left) * (j + 1) / (w + 1)
            excess.append(s[..., 1 + j : 1 + j + starts] - base)
        excess = jnp.stack(excess, axis=-1)
        ok &= jnp.all(excess > 0, axis=-1)
        ok &= jnp.max(excess, axis=-1) >= jnp.maximum(min_height * peak, min_abs)
        ok &= jnp.sum(excess, axis=-1) >= min_energy * total
        for j in range(w):
            pad = [(0, 0)] * (s.ndim - 1) + [(1 + j, n - (1 + j) - starts)]
            mask |= jnp.pad(ok, pad)
    return mask


def split_spikes(spectra: ArrayLike, mask: ArrayLike) -> tuple[jax.Array, jax.Array]:
    """(smooth, spikes) with spiky nodes bridged linearly; ``smooth + spikes == spectra``
    (to one rounding on the spiky nodes)."""
    s = jnp.asarray(spectra)
    n = s.shape[-1]
    idx = jnp.broadcast_to(jnp.arange(n), s.shape)
    keep = ~mask
    prev = jax.lax.cummax(jnp.where(keep, idx, 0), axis=s.ndim - 1)
    nxt = jax.lax.cummin(jnp.where(keep, idx, n - 1), axis=s.ndim - 1, reverse=True)
    sp = jnp.take_along_axis(s, prev, axis=-1)
    sn = jnp.take_along_axis(s, nxt, axis=-1)
    span = nxt - prev
    ok = span > 0
    t = jnp.where(ok, (idx - prev) / jnp.where(ok, span, 1), 0.0)
    t = t.astype(jnp.result_type(s.dtype, jnp.float32))
    bridged = sp + (sn - sp) * t
    smooth = jnp.where(keep, s, bridged)
    return smooth, s - smooth


def segment_spikes(
    spectra: ArrayLike, threshold: float, **guards: float
) -> tuple[jax.Array, jax.Array]:
    """Convenience: ``split_spikes(spectra, spike_mask(spectra, threshold, **guards))``."""
    return split_spikes(spectra, spike_mask(spectra, threshold, **guards))

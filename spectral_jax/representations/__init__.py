"""Spectral representations (SPEC §3): one module each, a registry and a dispatcher.

A new representation is one module with a frozen ``Representation`` subclass that takes
its options from a dataclass in :mod:`._options` (the jax-free home of the method names and
their options), plus an entry in ``REPRESENTATION_METHODS`` (:mod:`._registry`). Names are
imported on first use (PEP 562), so reading the options does not import JAX.
"""

from __future__ import annotations

from .._lazy import lazy_exports

#: public name → the submodule that defines it
_NAMES = {
    "BASES": "_options",
    "FITS": "_options",
    "METHOD_OPTIONS": "_options",
    "PRODUCT_MODES": "_options",
    "check_options": "_options",
    "HELD_OUT_KNOBS": "_options",
    "KNOB_NEEDS": "_options",
    "check_knobs": "_options",
    "REPRESENTATION_METHODS": "_registry",
    "representation": "_registry",
    "Representation": "_base",
    "SpikedRepresentation": "_spiked",
    "segment_spikes": "_segmentation",
    "spike_mask": "_segmentation",
    "split_spikes": "_segmentation",
    "Composite": "composite",
    "series_basis": "composite",
    "EnhancedRiemann": "enhanced",
    "LinearBasis": "linear",
    "BoundedMese": "mese",
    "SigmoidQuadratic": "sigmoid",
    "fit_sigmoid": "sigmoid",
    "fit_sigmoid_lab": "sigmoid",
    "sigmoid_spectrum": "sigmoid",
    "PointSampling": "point",
    "RiemannSum": "riemann",
    "riemann_matrices": "riemann",
}

__all__ = sorted(_NAMES)


__getattr__, __dir__ = lazy_exports(__name__, _NAMES)

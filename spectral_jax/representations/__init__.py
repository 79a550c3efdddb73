"""Spectral representations (SPEC §3): one module each, a registry and a dispatcher.

A new representation is one module with a frozen ``Representation`` subclass that takes
its options from a dataclass in :mod:`._options` (the jax-free home of the method names and
their options), plus an entry in ``REPRESENTATION_METHODS`` (:mod:`._registry`). Names are
imported on first use (PEP 562), so reading the options does not import JAX.
"""

from __future__ import annotations

import importlib
from typing import Any

#: public name → the submodule that defines it
_NAMES = {
    "METHOD_OPTIONS": "_options",
    "check_options": "_options",
    "REPRESENTATION_METHODS": "_registry",
    "representation": "_registry",
    "Representation": "_base",
    "segment_spikes": "_segmentation",
    "spike_mask": "_segmentation",
    "split_spikes": "_segmentation",
    "Composite": "composite",
    "series_basis": "composite",
    "EnhancedRiemann": "enhanced",
    "LinearBasis": "linear",
    "PointSampling": "point",
    "RiemannSum": "riemann",
    "riemann_matrices": "riemann",
}

__all__ = sorted(_NAMES)


def __getattr__(name: str) -> Any:
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})

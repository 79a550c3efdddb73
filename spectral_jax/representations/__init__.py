"""Spectral representations (SPEC §3): one module each, a registry and a dispatcher.

A new representation is one module with a frozen ``Representation`` subclass plus an
entry in ``REPRESENTATION_METHODS``.
"""

from __future__ import annotations

import difflib
from typing import Any

from ._base import Representation
from ._segmentation import segment_spikes, spike_mask, split_spikes
from .composite import Composite, series_basis
from .enhanced import EnhancedRiemann
from .linear import LinearBasis
from .point import PointSampling
from .riemann import RiemannSum, riemann_matrices

REPRESENTATION_METHODS: dict[str, type[Representation]] = {
    "PS": PointSampling,
    "RS": RiemannSum,
    "CS": Composite,
    "RE": EnhancedRiemann,
    "LIN": LinearBasis,
}


def representation(method: str, samples: int, **options: Any) -> Representation:
    """Build a representation by method name: ``representation("PS", 16, filter="mitchell")``."""
    key = str(method).upper()
    if key not in REPRESENTATION_METHODS:
        close = difflib.get_close_matches(key, REPRESENTATION_METHODS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(
            f"unknown method {method!r}{hint}; valid: {', '.join(REPRESENTATION_METHODS)}"
        )
    cls = REPRESENTATION_METHODS[key]
    if isinstance(samples, bool) or int(samples) != samples:
        raise ValueError(f"method {key}: samples must be an integer, got {samples!r}")
    try:
        return cls(samples=int(samples), **options)
    except TypeError as e:
        raise ValueError(f"method {key}: {e}") from None


__all__ = [
    "REPRESENTATION_METHODS",
    "Composite",
    "EnhancedRiemann",
    "LinearBasis",
    "PointSampling",
    "Representation",
    "RiemannSum",
    "representation",
    "riemann_matrices",
    "segment_spikes",
    "series_basis",
    "spike_mask",
    "split_spikes",
]

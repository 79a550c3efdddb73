"""The representation of each method name, and the dispatcher :func:`representation`."""

from __future__ import annotations

from typing import Any

from ._base import Representation
from ._options import METHOD_OPTIONS, method_key
from .composite import Composite
from .enhanced import EnhancedRiemann
from .linear import LinearBasis
from .mese import BoundedMese
from .point import PointSampling
from .riemann import RiemannSum
from .sigmoid import SigmoidQuadratic

#: method name → representation class, in :data:`~._options.METHOD_OPTIONS` order (each
#: class takes its options from there: ``PointSampling.method == "PS"``).
REPRESENTATION_METHODS: dict[str, type[Representation]] = {
    cls.method: cls
    for cls in sorted(
        (
            PointSampling,
            RiemannSum,
            Composite,
            EnhancedRiemann,
            LinearBasis,
            BoundedMese,
            SigmoidQuadratic,
        ),
        key=lambda c: list(METHOD_OPTIONS).index(c.method),
    )
}


def representation(method: str, samples: int, **options: Any) -> Representation:
    """Build a representation by method name: ``representation("PS", 16, filter="mitchell")``."""
    key = method_key(method, samples)
    cls = REPRESENTATION_METHODS[key]
    try:
        return cls(samples=int(samples), **options)
    except TypeError as e:
        raise ValueError(f"method {key}: {e}") from None

"""The thesis side by side (issue 8): the extent mapping r = 2.5·e/Δ_N (SPEC §4), the
transcribed tables against ``shared/thesis_tables.md``, the report's thesis columns and the
checks of the thesis's conclusions."""

from __future__ import annotations

import math

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.filters import extent_to_radius, radius_to_extent


@pytest.mark.parametrize(
    ("n", "spacing"), [(4, 400 / 3), (8, 400 / 7), (16, 400 / 15), (32, 400 / 31)]
)
def test_extent_to_radius_closed_form(n, spacing):
    """e dense 5 nm samples = half-width 2.5·e nm = 2.5·e/Δ_N target spacings."""
    for e in range(3, 22, 2):
        assert extent_to_radius(e, n) == pytest.approx(2.5 * e / spacing, rel=1e-14)
        assert radius_to_extent(extent_to_radius(e, n), n) == pytest.approx(e, rel=1e-14)


def test_extent_to_radius_printed_values():
    """SPEC §4's figures: PS16 e = 3 → 0.28, e = 21 → 1.97; PS4 e = 21 → 0.39 (so the
    12-spacing cap MAX_RADIUS holds every thesis extent at every N of the study)."""
    assert round(extent_to_radius(3, 16), 2) == 0.28 and round(extent_to_radius(21, 16), 2) == 1.97
    assert round(extent_to_radius(21, 4), 2) == 0.39 and round(extent_to_radius(21, 8), 2) == 0.92
    assert all(extent_to_radius(21, n) < sj.filters.MAX_RADIUS for n in (4, 8, 16, 32, 64))
    with pytest.raises(ValueError, match="N ≥ 2"):
        extent_to_radius(3, 1)


def test_evaluate_accepts_extent():
    """filter={'extent': e} is the filter at radius 2.5·e/Δ_N; both or neither is an error."""
    kw = {"illuminants": ["FL2"], "reflectances": "ohta24"}
    by_extent = sj.evaluate("PS", 8, filter={"kind": "hann", "extent": 13}, **kw)
    by_radius = sj.evaluate("PS", 8, filter={"kind": "hann", "radius": 2.5 * 13 * 7 / 400}, **kw)
    np.testing.assert_allclose(by_extent, by_radius, rtol=0, atol=0)
    with pytest.raises(ValueError, match="exactly one of 'extent' and 'radius'"):
        sj.evaluate("PS", 8, filter={"kind": "hann", "extent": 13, "radius": 1.0}, **kw)
    with pytest.raises(ValueError, match="give 'radius'"):
        sj.evaluate("PS", 8, filter={"kind": "hann"}, **kw)
    with pytest.raises(ValueError, match="extent must be > 0"):
        sj.evaluate("PS", 8, filter={"kind": "hann", "extent": 0}, **kw)
    assert math.isfinite(float(by_extent.mean()))

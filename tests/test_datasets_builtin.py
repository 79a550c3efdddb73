"""The shipped colour-science snapshot (spectral_jax/datasets/builtin.npz) against
colour-science itself, and the loaders that read it."""

import numpy as np
import pytest

from spectral_jax.datasets import _builtin as B
from spectral_jax.datasets import cmfs, illuminant, illuminant_names, reflectances


@pytest.fixture(scope="module")
def fresh():
    return B.snapshot_from_colour()


def test_snapshot_equals_colour_science(fresh):
    """Every array recomputed now from the installed colour-science (SPEC §1 alignment)
    equals the shipped one: a colour-science update that changes its data fails here
    (then run ``make data-snapshot``)."""
    shipped = B._snapshot()
    assert sorted(shipped) == sorted(fresh)
    for key, value in fresh.items():
        if key == "colour_version":
            continue
        if value.dtype.kind in "US":
            assert shipped[key].tolist() == value.tolist(), key
        else:
            np.testing.assert_allclose(shipped[key], value, rtol=1e-13, atol=0, err_msg=key)


def test_loaders_read_the_snapshot_in_colour_sciences_terms(fresh):
    import colour

    labels, values = reflectances("builtin")
    assert values.shape == (342, 81) and len(labels) == 342
    assert labels[0] == "ohta24:dark skin" and labels[-1].startswith("aces190:")
    assert not values.flags.writeable
    ohta = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["dark skin"]
    np.testing.assert_allclose(values[0], B._align(ohta), rtol=1e-13)
    assert illuminant_names() == sorted(colour.SDS_ILLUMINANTS.keys())
    np.testing.assert_allclose(illuminant("FL11"), B._align(colour.SDS_ILLUMINANTS["FL11"]))
    np.testing.assert_array_equal(illuminant("fl11"), illuminant("FL11"))
    slug = "iso-7589-photographic-daylight"  # colour-science's slug form of the name
    np.testing.assert_array_equal(illuminant(slug), B._align(colour.SDS_ILLUMINANTS[slug]))
    assert cmfs().shape == (81, 3)
    assert cmfs()[35, 1] == pytest.approx(1.0, abs=1e-6)  # ȳ(555 nm) = 1 (CIE 1931 2°)


def test_unknown_illuminant_names_the_close_ones():
    with pytest.raises(ValueError, match=r"unknown illuminant 'FL99'.*did you mean"):
        illuminant("FL99")

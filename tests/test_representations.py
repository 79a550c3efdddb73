"""Spectral representations (SPEC §3): interpolant tensor, spikes, CS, RE, LIN, interface."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax._grid import WAVELENGTHS
from spectral_jax.colorimetry import interpolant_tensor
from spectral_jax.representations import (
    REPRESENTATION_METHODS,
    Composite,
    EnhancedRiemann,
    LinearBasis,
    PointSampling,
    RiemannSum,
    representation,
    series_basis,
    spike_mask,
    split_spikes,
)

U = (WAVELENGTHS - 380.0) / 400.0


@jax.jit
def _mask(spectra, threshold, min_abs=0.01):
    # jitted once per input shape (threshold and floor traced): cheaper than op-by-op dispatch
    return spike_mask(spectra, threshold, min_abs=min_abs)


@pytest.fixture(scope="module")
def builtin():
    return np.asarray(sj.datasets.reflectances("builtin")[1])


# -- the exact interpolant integral --------------------------------------------------------
@pytest.mark.parametrize("n", [8, 16, 32, 81])
def test_interpolant_tensor_matches_brute_force(n):
    rng = np.random.default_rng(n)
    s, r = rng.uniform(0.2, 1.5, n), rng.uniform(0.05, 1.0, n)
    nodes = np.linspace(380, 780, n)
    lam = np.linspace(380, 780, 40001)  # 0.01 nm
    cmf = sj.datasets.cmfs()
    lin_cmf = np.stack([np.interp(lam, WAVELENGTHS, cmf[:, k]) for k in range(3)], axis=1)
    f = (np.interp(lam, nodes, s) * np.interp(lam, nodes, r))[:, None] * lin_cmf
    brute = np.trapezoid(f, lam, axis=0)
    got = np.einsum("i,j,ijk->k", s, r, interpolant_tensor(n))
    # trapezoid error on a piecewise cubic at h = 0.01 nm is ~h²/12·∫|f''| ≈ 1e-8 relative
    np.testing.assert_allclose(got, brute, rtol=1e-6)


# -- spikes ----------------------------------------------------------------------------------
def test_builtin_has_no_spikes(builtin):
    for t in (0.2, 0.3):
        assert not np.asarray(_mask(builtin, t)).any()


@pytest.mark.parametrize("threshold", [0.2, 0.3])
def test_mercury_lines_of_fl2(threshold):
    fl2 = np.asarray(sj.datasets.illuminant("FL2"))
    found = set(WAVELENGTHS[np.asarray(_mask(fl2, threshold))].tolist())
    lines = {405.0, 435.0, 545.0}  # Hg 404.7, 435.8, 546.1 nm
    assert lines <= found
    assert all(min(abs(w - x) for x in lines) <= 5.0 for w in found), found
    smooth, spikes = split_spikes(fl2, _mask(fl2, threshold))
    np.testing.assert_array_equal(np.asarray(smooth + spikes), fl2)


def _synthetic():
    s = 0.5 + 0.2 * np.sin(2 * np.pi * U) + 0.1 * U
    s[20] += 0.5  # 1-node spike at 480 nm
    s[50:53] += [0.3, 0.6, 0.3]  # 3-node spike at 630–640 nm
    return s


@pytest.mark.parametrize("threshold", [0.2, 0.3])
def test_synthetic_spikes_found_exactly(threshold):
    s = _synthetic()
    mask = np.asarray(_mask(s, threshold))
    np.testing.assert_array_equal(np.flatnonzero(mask), [20, 50, 51, 52])
    smooth, spikes = (np.asarray(a) for a in split_spikes(s, mask))
    np.testing.assert_array_equal(smooth + spikes, s)
    assert np.all(spikes[~mask] == 0) and np.all(spikes[mask] > 0.25)
    # the smooth part bridges the spikes linearly
    np.testing.assert_allclose(smooth[20], (s[19] + s[21]) / 2, rtol=1e-15)
    np.testing.assert_allclose(smooth[51], (s[49] + s[53]) / 2, rtol=1e-15)


def test_split_spikes_adds_up():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 1, (200, 81))
    mask = rng.uniform(size=x.shape) < 0.2
    smooth, spikes = (np.asarray(a) for a in split_spikes(x, mask))
    np.testing.assert_array_equal(smooth[~mask], x[~mask])
    np.testing.assert_array_equal(spikes[~mask], 0.0)
    # on spiky nodes bridged + (s − bridged) is one rounding away from s (≤ 1 ulp)
    np.testing.assert_array_max_ulp(smooth + spikes, x, maxulp=1)


def test_dark_noisy_spectrum_not_flagged():
    rng = np.random.default_rng(1)
    dark = 1e-3 * (1 + 0.5 * rng.uniform(-1, 1, (50, 81)))
    for t in (0.2, 0.3):
        assert not np.asarray(_mask(dark, t)).any()
    # it is the absolute floor that guards: the relative guards alone are scale-free and flag
    # such noise as spikes (every one of these 50 rows)
    assert np.asarray(_mask(dark, 0.2, min_abs=0.0)).any(-1).all()


# -- RE / CS ---------------------------------------------------------------------------------
def test_re_equals_rs_without_spikes(builtin):
    a = np.asarray(sj.datasets.illuminant("A"))[None]
    assert not np.asarray(_mask(a, 0.2)).any()
    re = sj.Evaluator(EnhancedRiemann(16), a, builtin).delta_e()
    rs = sj.Evaluator(RiemannSum(16), a, builtin).delta_e()
    np.testing.assert_allclose(np.asarray(re), np.asarray(rs), rtol=0, atol=1e-12)
    assert EnhancedRiemann(16).label == "RE16"
    np.testing.assert_array_equal(np.asarray(EnhancedRiemann(16).stored_size(builtin)), 16)


def test_cs_all_cosine_coefficients_reconstruct(builtin):
    rep = Composite(samples=81, basis="cosine", spikes=False)
    rng = np.random.default_rng(2)
    x = np.concatenate([builtin[:20], rng.uniform(0, 2, (5, 81))])
    smooth, spikes = rep.encode(x)
    np.testing.assert_allclose(np.asarray(smooth), x, atol=1e-12)
    assert not np.asarray(spikes).any()
    xyz = np.asarray(rep.to_xyz((smooth, spikes)))
    np.testing.assert_allclose(xyz, x @ sj.datasets.cmfs(), rtol=1e-12)


@pytest.mark.parametrize("m", [21, 81])
def test_cs_fourier_reproduces_band_limited(m):
    s = (
        0.5
        + 0.2 * np.cos(2 * np.pi * U)
        - 0.1 * np.sin(2 * np.pi * 3 * U)
        + 0.05 * np.cos(2 * np.pi * 10 * U)
    )
    rep = Composite(samples=m, basis="fourier", spikes=False)
    smooth, _ = rep.encode(s)
    np.testing.assert_allclose(np.asarray(smooth), s, atol=1e-12)


def test_series_basis():
    for basis in ("cosine", "fourier"):
        for m in (1, 5, 15, 81):
            assert series_basis(m, basis).shape == (81, m)
    b = series_basis(5, "fourier")
    w = 2 * np.pi * U
    expected = np.stack([np.ones(81), np.cos(w), np.sin(w), np.cos(2 * w), np.sin(2 * w)], 1)
    np.testing.assert_allclose(b, expected, atol=1e-14)  # a0, a1, b1, a2, b2
    np.testing.assert_allclose(
        series_basis(3, "cosine"), np.cos(np.pi * np.arange(3)[None] * U[:, None]), atol=1e-14
    )
    with pytest.raises(ValueError, match="basis"):
        series_basis(5, "chebyshev")
    with pytest.raises(ValueError):
        Composite(samples=0)


# -- LIN -------------------------------------------------------------------------------------
def test_lin_full_rank_reproduces_fitted_spectra(builtin):
    refl = builtin[:10]
    illum = np.asarray(sj.datasets.illuminant("FL2"))[None]
    rep = LinearBasis(samples=11)
    state = rep.prepare(illum, refl)
    both = np.concatenate([illum, refl])
    back = np.asarray(rep.decode(rep.encode(both, state=state), state))
    rel = np.abs(back - both).max(1) / np.abs(both).max(1)
    assert rel.max() < 1e-10, rel
    de = np.asarray(sj.Evaluator(rep, illum, refl).delta_e())
    assert de.shape == (1, 10) and de.max() < 1e-6
    with pytest.raises(ValueError, match="at least 12 spectra"):
        LinearBasis(samples=12).prepare(illum, refl)


# -- interface ---------------------------------------------------------------------------------
@pytest.mark.parametrize("method", list(REPRESENTATION_METHODS))
def test_interface(method):
    n = 3 if method == "SIGMOID" else 8  # SIGMOID has exactly 3 coefficients
    rep = representation(method, n)
    assert isinstance(rep, REPRESENTATION_METHODS[method])
    for attr in ("encode", "multiply", "to_xyz", "product_xyz", "stored_size", "reconstruct"):
        assert callable(getattr(rep, attr))
    assert rep.n == n and rep.label == f"{method}{n}"
    assert isinstance(rep.ops_multiply, int) and rep.ops_multiply > 0
    assert isinstance(rep.ops_to_xyz, int) and rep.ops_to_xyz > 0
    # hashable, equal by value: a static jit argument
    assert hash(rep) == hash(representation(method, n)) and rep == representation(method, n)
    other = representation(method, 3, starts=5) if method == "SIGMOID" else None
    assert rep != (other or representation(method, 9))
    if method != "SIGMOID":  # its lights stay dense
        flipped = "sampled" if rep.lights == "dense" else "dense"
        assert rep != representation(method, n, lights=flipped)


def test_unknown_method_and_options():
    with pytest.raises(ValueError, match="valid: PS, RS, CS, RE, LIN"):
        representation("XX", 8)
    with pytest.raises(ValueError, match="valid kinds: box, tent"):
        representation("PS", 16, filter="cubic")
    with pytest.raises(ValueError, match="product"):
        representation("PS", 16, product="spectral")
    with pytest.raises(ValueError, match="method RS"):
        representation("RS", 16, filter="tent")


def test_representation_is_a_static_jit_argument():
    traces = []

    def encode(x, rep):
        traces.append(rep)
        return rep.encode(x)

    enc = jax.jit(encode, static_argnums=1)
    x = jnp.linspace(0.1, 0.9, 81)
    a = enc(x, PointSampling(16))
    b = enc(x, PointSampling(samples=16))  # equal value → cache hit
    assert len(traces) == 1
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    enc(x, PointSampling(8))
    assert len(traces) == 2


def test_options_are_the_representations_fields_and_checks():
    """Each representation takes its fields (names, defaults, order) from the jax-free
    options of its method, and the options check what the representation checks."""
    import dataclasses

    from spectral_jax.representations import METHOD_OPTIONS, REPRESENTATION_METHODS, check_options

    methods = ["PS", "RS", "CS", "RE", "LIN", "MESE", "SIGMOID"]
    assert list(METHOD_OPTIONS) == list(REPRESENTATION_METHODS) == methods
    for method, cls in REPRESENTATION_METHODS.items():
        opts = METHOD_OPTIONS[method]
        assert cls.method == opts.method == method and issubclass(cls, opts)
        assert [(f.name, f.default) for f in dataclasses.fields(cls)] == [
            (f.name, f.default) for f in dataclasses.fields(opts)
        ]
    assert (
        sj.representation("RE", 8).threshold == 0.2 and sj.representation("CS", 5).threshold == 0.3
    )
    for args, kwargs in [
        (("PS", 1), {}),
        (("CS", 5), {"basis": "sine"}),
        (("LIN", 90), {}),
        (("RS", 0), {}),
        (("PS", 8), {"filter": "mitchel"}),
        (("PS", 8), {"edge": "wrap"}),
        (("XX", 8), {}),
        (("MESE", 0), {}),
        (("MESE", 4), {"lights": "spectral"}),
        (("SIGMOID", 4), {}),
        (("SIGMOID", 3), {"lights": "sampled"}),
        (("PS", 8), {"lights": "Dense"}),
    ]:
        with pytest.raises(ValueError) as built:
            sj.representation(*args, **kwargs)
        with pytest.raises(ValueError) as checked:
            check_options(*args, **kwargs)
        assert str(checked.value) == str(built.value)


def test_linear_flag_means_a_bilinear_colour():
    """``Representation.linear`` (read by the evaluator's bilinear product and its float32
    scaling) is declared by each method; where it says linear, the colour is linear in the
    reflectance: xyz(a·x + b·y) = a·xyz(x) + b·xyz(y) on random spectra, through the
    method's own encode and product, with lights sampled and dense."""
    from spectral_jax.representations import REPRESENTATION_METHODS, representation

    rng = np.random.default_rng(7)
    x, y = rng.uniform(0.05, 0.95, (2, 6, 81))
    illum = jnp.asarray(rng.uniform(0.5, 1.5, (2, 81)))
    flagged = [m for m, cls in REPRESENTATION_METHODS.items() if cls.linear]
    assert sorted(flagged) == ["LIN", "PS", "RS"]
    for method in flagged:
        rep = representation(method, 9)
        state = rep.bind({}, rep.prepare(illum, np.concatenate([x, y])))
        lights = jax.tree.map(lambda a: a[:, None], rep.encode_illuminants(illum, {}, state))

        def xyz(r, rep=rep, state=state, lights=lights):
            coef = rep.encode_reflectances(jnp.asarray(r), {}, state)
            sampled = rep.product_xyz(lights, jax.tree.map(lambda a: a[None], coef), state)
            return np.asarray(sampled), np.asarray(rep.dense_light_xyz(illum, coef, state))

        mixed, first, second = xyz(0.3 * x + 0.6 * y), xyz(x), xyz(y)
        for whole, parts in zip(mixed, zip(first, second, strict=True), strict=True):
            np.testing.assert_allclose(whole, 0.3 * parts[0] + 0.6 * parts[1], rtol=0, atol=1e-10)

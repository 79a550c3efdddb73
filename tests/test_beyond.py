"""Issue 9 core numerics: integrated weights, non-uniform (learned) PS wavelengths, separate
filters for lights and materials — against brute force / independent references, gradients
against finite differences, and no retrace when their values change."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.colorimetry import (
    hat_functions,
    hat_matrix,
    interpolant_tensor,
    interpolant_tensor_at,
)
from spectral_jax.datasets import cmfs
from spectral_jax.evaluation import delta_e_traces
from spectral_jax.filters import FILTER_KERNELS, kernel, resampling_matrix, target_spacing
from spectral_jax.filters._resample import extended_grid
from spectral_jax.representations import PointSampling

F = ["FL2", "FL7", "FL11"]
F64 = jnp.float64
SHAPES = {"gaussian": {"alpha": 2.0}, "mitchell": {"b": -1.0, "c": 0.5}, "lanczos": {"tau": 3.0}}
K = 12


def brute_integrated(kind, n, radius, rows, lam=None, edge="zero", h=0.001, **params):
    """Rows of the integrated weight matrix by a 0.001 nm midpoint rule over the support
    [λ_i − rΔ, λ_i + rΔ] (NumPy; hats by their definition), normalised per SPEC §4."""
    d = target_spacing(n)
    ext, inside = extended_grid(n, 12.0)
    lam = np.linspace(380, 780, n) if lam is None else np.asarray(lam)
    out = []
    for i in rows:
        a, b = lam[i] - radius * d, lam[i] + radius * d
        m = int(np.ceil((b - a) / h))
        step = (b - a) / m
        x = a + step * (np.arange(m) + 0.5)
        k = np.asarray(kernel(kind, (x - lam[i]) / d, radius, **params)) * step
        pos = (x - ext[0]) / 5.0
        j = np.floor(pos).astype(int)
        t = pos - j
        w = np.bincount(j, k * (1 - t), ext.size) + np.bincount(j + 1, k * t, ext.size + 1)[:-1]
        out.append(w[inside] / (w.sum() if edge == "zero" else w[inside].sum()))
    return np.asarray(out)


@pytest.mark.parametrize("kind", list(FILTER_KERNELS))
def test_integrated_weights_match_brute_force(kind):
    rows = [0, 5, 15]
    p = SHAPES.get(kind, {})
    m = np.asarray(resampling_matrix(kind, 16, 2.3, dtype=F64, weights="integrated", **p))
    np.testing.assert_allclose(m[rows], brute_integrated(kind, 16, 2.3, rows, **p), atol=1e-8)
    # a radius whose ends fall between nodes, renormalised edges
    m = np.asarray(
        resampling_matrix(kind, 8, 0.61, "renormalize", dtype=F64, weights="integrated", **p)
    )
    ref = brute_integrated(kind, 8, 0.61, [0, 7], edge="renormalize", **p)
    np.testing.assert_allclose(m[[0, 7]], ref, atol=1e-8)


def test_integrated_weights_at_nonuniform_wavelengths_match_brute_force():
    lam = np.array([380.0, 397.3, 431.0, 470.2, 530.0, 611.7, 702.1, 780.0])
    m = resampling_matrix(
        "lanczos", 8, 1.1, dtype=F64, weights="integrated", wavelengths=lam, tau=2.5
    )
    ref = brute_integrated("lanczos", 8, 1.1, range(8), lam=lam, tau=2.5)
    np.testing.assert_allclose(np.asarray(m), ref, atol=1e-8)


@pytest.mark.parametrize("kind", list(FILTER_KERNELS))
def test_integrated_radius_gradient_matches_finite_differences(kind):
    """Also the kernels that jump at the cut-off (box, Lanczos, Hamming): the sampled
    weights are piecewise constant in r there, the integrated ones are not."""
    p = SHAPES.get(kind, {})
    v = jnp.asarray(np.asarray(sj.datasets.illuminant("FL11")))

    def f(r):
        return jnp.sum(resampling_matrix(kind, 16, r, dtype=F64, weights="integrated", **p) @ v)

    for r in (1.37, 2.3):
        g = float(jax.grad(f)(jnp.float64(r)))
        h = 1e-5
        fd = (float(f(r + h)) - float(f(r - h))) / (2 * h)
        assert g == pytest.approx(fd, rel=1e-5, abs=1e-7), (kind, r)
        assert abs(g) > 1e-6  # the radius moves the result for every kernel


def test_integrated_weights_sum_to_one_and_tend_to_sampled_for_wide_kernels():
    m = np.asarray(resampling_matrix("mitchell", 16, 2.5, dtype=F64, weights="integrated"))
    ext = np.asarray(
        resampling_matrix("mitchell", 16, 2.5, "renormalize", dtype=F64, weights="integrated")
    )
    np.testing.assert_allclose(ext.sum(1), 1.0, atol=1e-13)
    # rows whose support lies inside 380–780 nm: Σ hats = 1 there, so Σ weights = 1
    np.testing.assert_allclose(m[3:13].sum(1), 1.0, atol=1e-13)
    assert abs(m[0].sum() - 1) > 0.1  # zero edge: the first row loses the part beyond 380
    # PS4 with a wide smooth kernel: integrating over 5 nm cells barely differs from sampling
    s = np.asarray(resampling_matrix("gaussian", 4, 3.0, dtype=F64, alpha=0.5))
    i = np.asarray(
        resampling_matrix("gaussian", 4, 3.0, dtype=F64, weights="integrated", alpha=0.5)
    )
    np.testing.assert_allclose(i, s, atol=2e-5)


# -- non-uniform wavelengths ----------------------------------------------------------------


def test_hat_functions_and_interpolant_tensor_at_uniform_nodes_match_numpy():
    nodes = np.linspace(380, 780, 16)
    x = np.linspace(380, 780, 333)
    np.testing.assert_allclose(
        np.asarray(hat_functions(nodes, x)), hat_matrix(nodes, x), atol=1e-14
    )
    np.testing.assert_allclose(
        np.asarray(interpolant_tensor_at(jnp.asarray(nodes))), interpolant_tensor(16), atol=1e-9
    )


def test_interpolant_tensor_at_nonuniform_nodes_matches_fine_quadrature():
    nodes = np.array([380.0, 402.5, 437.0, 545.3, 611.0, 780.0])
    t = np.asarray(interpolant_tensor_at(jnp.asarray(nodes)))
    x = np.linspace(380, 780, 400001)
    w = np.full(x.size, x[1] - x[0])
    w[[0, -1]] /= 2  # trapezoid, O(h²) on kinks
    phi = hat_matrix(nodes, x)
    c = hat_matrix(np.linspace(380, 780, 81), x) @ cmfs()
    ref = np.einsum("q,qi,qj,qk->ijk", w, phi, phi, c)
    np.testing.assert_allclose(t, ref, rtol=1e-6, atol=1e-8)


@pytest.fixture(scope="module")
def scene():
    refl = np.asarray(sj.datasets.reflectances("builtin")[1])[:K]
    illum = np.stack([np.asarray(sj.datasets.illuminant(n)) for n in F])
    return illum, refl


# unfiltered with the interpolants product and Mitchell with samples run by default; the
# other two pairings (compile-heavy, the same code paths crossed) are slow
@pytest.mark.parametrize(
    ("product", "kind"),
    [
        ("samples", "mitchell"),
        ("interpolants", None),
        pytest.param("samples", None, marks=pytest.mark.slow),
        pytest.param("interpolants", "mitchell", marks=pytest.mark.slow),
    ],
)
def test_uniform_wavelengths_reproduce_uniform_ps(scene, product, kind):
    illum, refl = scene
    p = {} if kind is None else {"radius": 2.5, "b": -1.0, "c": 0.5}
    ev = sj.Evaluator(PointSampling(16, kind, product=product), illum, refl)
    w = np.linspace(380, 780, 16)
    np.testing.assert_allclose(
        np.asarray(ev.delta_e({**p, "wavelengths": w})), np.asarray(ev.delta_e(p)), atol=1e-10
    )


def test_nonuniform_sampling_matches_definition(scene):
    """Unfiltered: linear interpolation at λ_i; filtered: the kernel centred at λ_i on the
    zero-extended grid, argument scaled by the uniform Δ_N; samples product: reconstruction
    by linear interpolation between the λ_i on the 5 nm grid."""
    illum, refl = scene
    lam = np.array([380.0, 404.0, 436.0, 488.0, 546.0, 611.0, 700.0, 780.0])
    grid = np.linspace(380, 780, 81)
    rep = PointSampling(8)
    s = np.asarray(rep.encode(illum, {"wavelengths": lam}))
    np.testing.assert_allclose(s, np.stack([np.interp(lam, grid, x) for x in illum]), rtol=1e-13)
    m = np.asarray(resampling_matrix("tent", 8, 0.8, dtype=F64, wavelengths=jnp.asarray(lam)))
    ext, inside = extended_grid(8, 12.0)
    k = np.maximum(0, 1 - np.abs((ext[None] - lam[:, None]) / target_spacing(8)) / 0.8)
    np.testing.assert_allclose(m, k[:, inside] / k.sum(1, keepdims=True), atol=1e-14)
    # ΔE: the colour is k Σ_λ lin(S·R)(λ) cmf(λ), lin between the λ_i
    de = np.asarray(sj.evaluate("PS", 8, F, refl, wavelengths=lam))
    si = np.stack([np.interp(lam, grid, x) for x in illum])
    ri = np.stack([np.interp(lam, grid, x) for x in refl])
    prod = si[:, None, :] * ri[None, :, :]
    dense = np.stack([[np.interp(grid, lam, p) for p in row] for row in prod])
    kk = 100 / (illum @ cmfs()[:, 1])
    xyz = kk[:, None, None] * (dense @ cmfs())
    white = kk[:, None] * (illum @ cmfs())
    lab_t = sj.xyz_to_lab(jnp.asarray(xyz), jnp.asarray(white)[:, None])
    xyz_r = kk[:, None, None] * ((illum[:, None] * refl[None]) @ cmfs())
    lab_r = sj.xyz_to_lab(jnp.asarray(xyz_r), jnp.asarray(white)[:, None])
    np.testing.assert_allclose(de, np.asarray(sj.ciede2000(lab_r, lab_t)), atol=1e-9)


# the interpolants product's wavelength gradient (compile-heavy) is slow; samples runs
@pytest.mark.parametrize(
    "product", ["samples", pytest.param("interpolants", marks=pytest.mark.slow)]
)
def test_wavelength_gradient_matches_finite_differences(scene, product):
    illum, refl = scene
    ev = sj.Evaluator(PointSampling(8, "mitchell", product=product), illum[:1], refl)
    lam = jnp.asarray([380.0, 401.3, 437.9, 489.2, 547.7, 612.4, 700.6, 780.0])
    p = {"radius": 1.2, "b": 0.0, "c": 0.5}

    def f(w):
        return ev.mean({**p, "wavelengths": w})

    g = np.asarray(jax.grad(f)(lam))
    h = 1e-4
    for i in (1, 3, 5):
        e = np.zeros(8)
        e[i] = h
        fd = (float(f(lam + e)) - float(f(lam - e))) / (2 * h)
        assert g[i] == pytest.approx(fd, rel=1e-4, abs=1e-8)


def test_wavelengths_are_validated():
    with pytest.raises(ValueError, match="strictly increasing"):
        sj.evaluate("PS", 4, "FL2", "ohta24", wavelengths=[380, 500, 450, 780])
    with pytest.raises(ValueError, match=r"\[380, 780\]"):
        sj.evaluate("PS", 4, "FL2", "ohta24", wavelengths=[370, 500, 600, 780])
    with pytest.raises(ValueError, match="expected 4 positions"):
        sj.evaluate("PS", 4, "FL2", "ohta24", wavelengths=[380, 780])
    with pytest.raises(ValueError, match="PS"):
        sj.evaluate("RS", 4, "FL2", "ohta24", wavelengths=[380, 500, 600, 780])


# -- separate filters -----------------------------------------------------------------------


def test_separate_filters_apply_each_to_its_side(scene):
    illum, refl = scene
    m1 = {"kind": "mitchell", "radius": 2.5, "b": -1.0, "c": 0.5}
    m2 = {"kind": "gaussian", "radius": 1.5, "alpha": 0.7, "weights": "integrated"}
    shared = np.asarray(sj.evaluate("PS", 16, F, refl, filter=m1))
    same = np.asarray(
        sj.evaluate("PS", 16, F, refl, filter={"illuminants": m1, "reflectances": m1})
    )
    np.testing.assert_allclose(same, shared, atol=1e-12)
    de = np.asarray(sj.evaluate("PS", 16, F, refl, filter={"illuminants": m1, "reflectances": m2}))
    # by hand: samples of each side through its own matrix, product, reconstruction
    rep = PointSampling(16)
    ws = np.asarray(resampling_matrix("mitchell", 16, 2.5, dtype=F64, b=-1.0, c=0.5))
    wr = np.asarray(
        resampling_matrix("gaussian", 16, 1.5, dtype=F64, weights="integrated", alpha=0.7)
    )
    xyz_t = np.asarray(rep.to_xyz(jnp.asarray((illum @ ws.T)[:, None] * (refl @ wr.T)[None])))
    kk = 100 / (illum @ cmfs()[:, 1])
    white = kk[:, None] * (illum @ cmfs())
    xyz_r = kk[:, None, None] * ((illum[:, None] * refl[None]) @ cmfs())
    lab = lambda x: sj.xyz_to_lab(jnp.asarray(x), jnp.asarray(white)[:, None])  # noqa: E731
    ref = np.asarray(sj.ciede2000(lab(xyz_r), lab(kk[:, None, None] * xyz_t)))
    np.testing.assert_allclose(de, ref, atol=1e-9)
    lights_only = sj.evaluate("PS", 16, F, refl, filter={"illuminants": m1, "reflectances": None})
    assert np.all(np.isfinite(np.asarray(lights_only)))


def test_separate_filter_errors():
    with pytest.raises(ValueError, match="unknown key"):
        sj.evaluate("PS", 4, "FL2", "ohta24", filter={"illuminants": None, "materials": None})
    with pytest.raises(ValueError, match="weights"):
        sj.evaluate("PS", 4, "FL2", "ohta24", filter={"kind": "box", "radius": 1.0, "weights": "x"})


# -- no retrace -------------------------------------------------------------------------------


def test_no_knob_retraces_when_its_values_change(scene):
    illum, refl = scene
    reps = {
        "integrated": (
            PointSampling(8, "lanczos", weights="integrated"),
            {"radius": 1.0, "tau": 2.0},
        ),
        "separate": (
            PointSampling.with_filters(8, ("mitchell", "integrated"), "mitchell"),
            {
                "illuminants": {"radius": 1.0, "b": 0.0, "c": 0.5},
                "reflectances": {"radius": 2.0, "b": 0.3, "c": 0.3},
            },
        ),
        "wavelengths": (
            PointSampling(8, "mitchell", product="interpolants"),
            {"radius": 1.0, "b": 0.0, "c": 0.5, "wavelengths": np.linspace(380, 780, 8)},
        ),
    }
    for name, (rep, p) in reps.items():
        ev = sj.Evaluator(rep, illum, refl)
        ev.delta_e(p)
        before = delta_e_traces()
        for scale in (0.9, 1.1, 1.3):
            q = jax.tree.map(lambda v, a=scale: np.asarray(v) * a, p)
            if "wavelengths" in q:
                q["wavelengths"] = np.linspace(380, 780, 8) + np.r_[0, np.full(6, 3.0 * scale), 0]
            ev.delta_e(q)
        assert delta_e_traces() == before, name

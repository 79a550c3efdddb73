"""Numerics at the extremes, float32 and float64: 0 non-finite values or gradients.

The matrix: every kernel × radius {1e-6, 0.01, 0.5, 12, 64 = limits.max_radius} × shape
extremes (|b|, |c| up to 1e3; τ and α from 1e-6 to 1e3) × PS-N for N ∈ {2, 3, 8, 16, 81}
× special spectra (zeros, ones, a single-wavelength spike, 5.0, −0.5 and 1e30 reflectance)
under D65 and a laser line (one 5 nm node). A case outside a kernel's domain, or whose
support holds no dense node (radius 1e-6 at N = 16), must raise instead — and does.

Cheap by construction: the filter only changes the (N, 81) sampling matrix, so every valid
case's matrix (rows zero-padded to 81, with zero-padded reconstruction weights: the padding
adds exact zeros) goes through ONE vmapped ΔE pipeline (the library's reference XYZ,
scaled bilinear product, Lab and CIEDE2000), and gradients flow back through ``jax.vjp``
to each case's radius and shape parameters and to the reflectances. One compiled program
per dtype; a test checks the padded pipeline against :class:`spectral_jax.Evaluator`.
"""

from __future__ import annotations

import functools
import itertools

import hypothesis.extra.numpy as hnp
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import spectral_jax as sj
from spectral_jax._limits import DEFAULT_LIMITS
from spectral_jax.colorimetry import ciede2000, reference_xyz, xyz_to_lab
from spectral_jax.datasets import illuminant
from spectral_jax.evaluation import Prepared, delta_e_from
from spectral_jax.evaluation._evaluate import _scaled_product_xyz
from spectral_jax.filters import FILTER_KERNELS
from spectral_jax.representations import representation
from spectral_jax.representations.point import reconstruction_xyz

MAX_R = float(DEFAULT_LIMITS["max_radius"])
RADII = (1e-6, 0.01, 0.5, 12.0, MAX_R)
NS = (2, 3, 8, 16, 81)
SHAPES = {
    "gaussian": [{"alpha": a} for a in (1e-6, 1e-3, 1.0, 1e3)],
    "lanczos": [{"tau": t} for t in (1e-6, 1e-3, 1.0, 1e3)],
    "mitchell": [
        {"b": b, "c": c}
        for b, c in ((-1e3, -1e3), (1e3, 1e3), (1e3, -10.0), (-1e3, 1e3), (1e3, -1e3), (0.0, 0.5))
    ],
}
REFLECTANCE_NAMES = ("zeros", "ones", "spike", "5.0", "-0.5", "1e30")


def _spectra():
    refl = np.ones((6, 81))
    refl[0] = 0.0
    refl[2] = 0.0
    refl[2, 40] = 1.0  # 580 nm
    refl[3] = 5.0
    refl[4] = -0.5
    refl[5] = 1e30
    laser = np.zeros(81)
    laser[35] = 100.0  # 555 nm
    illum = np.stack([np.asarray(illuminant("D65")), laser])
    return illum, refl


class _Padded:
    """PS product on zero-padded (…, 81) samples: Σ_n a_n b_n W_n with W (81, 3)."""

    method = "PS"

    def product_xyz(self, a, b, w):
        return (a * b) @ w


def _delta_e_from_matrix(m, w, illum, refl):
    """ΔE00 (I, K) of PS through sampling matrix ``m`` (81, 81) — the library's steps."""
    xyz_ref, white, k = reference_xyz(refl[None], illum[:, None], "samples")
    white = white[:, 0]
    lab_ref = xyz_to_lab(xyz_ref, white[:, None])
    s, r = illum @ m.T, refl @ m.T
    xyz = _scaled_product_xyz(_Padded(), s, r, k[:, 0], w)
    return ciede2000(lab_ref, xyz_to_lab(xyz, white[:, None, :]))


def _support_ok(kind, n, col):
    """Mirror of the resampling matrix's support rule for many cases (traceable): every
    target sample's kernel reaches a dense node and does not cancel."""
    from spectral_jax.filters import kernel
    from spectral_jax.filters._resample import kernel_offsets, support_thresholds

    def one(c):
        x, _ = kernel_offsets(n, MAX_R)
        radius = c.pop("radius")
        k = kernel(kind, jnp.asarray(x, radius.dtype), radius, **c)
        probe = jnp.linspace(-1.0, 1.0, 65, dtype=radius.dtype) * radius
        peak = jnp.max(jnp.abs(kernel(kind, probe, radius, **c)))
        k = k / jnp.where(peak > 0, peak, 1.0)
        mass = jnp.abs(k).sum(-1)
        empty, tiny = support_thresholds(radius.dtype)
        return jnp.all((mass > empty) & (jnp.abs(k.sum(-1)) > tiny * mass))

    return jax.vmap(one)(dict(col))


def _cases(dtype, ns=NS):
    """(valid groups {(kind, N): [params…]}, invalid [(kind, N, params)]), the support rule
    evaluated for all cases in one compiled function."""
    every = {
        (kind, n): [
            {"radius": r, **shape} for r, shape in itertools.product(RADII, SHAPES.get(kind, [{}]))
        ]
        for kind, n in itertools.product(FILTER_KERNELS, ns)
    }
    cols = {
        g: {k: jnp.asarray([c[k] for c in cases], dtype) for k in cases[0]}
        for g, cases in every.items()
    }
    flags = jax.jit(lambda cols: {g: _support_ok(*g, c) for g, c in cols.items()})(cols)
    valid, invalid = {}, []
    for g, cases in every.items():
        for p, ok in zip(cases, np.asarray(flags[g]), strict=True):
            if ok:
                valid.setdefault(g, []).append(p)
            else:
                invalid.append((*g, p))
    return valid, invalid


@functools.cache
def _matrix_run(dtype_name: str, ns=NS):
    """Run the whole matrix in one compiled program: ΔE (P, I, K) per case, the gradient of
    Σ ΔE w.r.t. every case's parameters (separate per case) and w.r.t. the reflectances."""
    dtype = jnp.dtype(dtype_name).type
    valid, invalid = _cases(dtype, ns)
    groups = list(valid)
    illum_np, refl_np = _spectra()
    illum, refl = jnp.asarray(illum_np, dtype), jnp.asarray(refl_np, dtype)
    reps = {g: representation("PS", g[1], filter=g[0], max_radius=MAX_R) for g in groups}
    params = {
        g: {k: jnp.asarray([p[k] for p in valid[g]], dtype) for k in valid[g][0]} for g in groups
    }
    w_pad = {
        n: jnp.zeros((81, 3), dtype).at[:n].set(jnp.asarray(reconstruction_xyz(n), dtype))
        for n in ns
    }

    def per_case(params, refl):
        mats, ws = [], []
        for g in groups:
            m = jax.vmap(lambda q, g=g: reps[g].sampling_matrix(q, dtype))(params[g])
            mats.append(jnp.zeros((m.shape[0], 81, 81), dtype).at[:, : g[1]].set(m))
            ws.append(jnp.broadcast_to(w_pad[g[1]], (m.shape[0], 81, 3)))
        one = lambda m, w: _delta_e_from_matrix(m, w, illum, refl)  # noqa: E731
        return jax.vmap(one)(jnp.concatenate(mats), jnp.concatenate(ws))  # (P, I, K)

    run = jax.jit(
        jax.value_and_grad(lambda p, r: per_case(p, r).sum(), argnums=(0, 1), has_aux=False)
    )
    de = jax.jit(per_case)(params, refl)
    _, (dparams, drefl) = run(params, refl)
    return (
        groups,
        valid,
        invalid,
        np.asarray(de),
        np.asarray(drefl),
        jax.tree.map(np.asarray, dparams),
    )


def _nonfinite_report(dtype_name, ns=NS):
    groups, valid, _, de, drefl, dparams = _matrix_run(dtype_name, ns)
    bad, start = [], 0
    for g in groups:
        for i, p in enumerate(valid[g]):
            v_ok = np.isfinite(de[start + i]).all(axis=0)  # (K,)
            p_ok = all(np.isfinite(dparams[g][k][i]) for k in p)
            if not (v_ok.all() and p_ok):
                cols = [REFLECTANCE_NAMES[k] for k in np.flatnonzero(~v_ok)]
                bad.append(f"{g[0]} PS{g[1]} {p}: values non-finite for {cols}, grad ok={p_ok}")
        start += len(valid[g])
    bad += [
        f"gradient w.r.t. reflectance {REFLECTANCE_NAMES[k]} non-finite"
        for k in np.flatnonzero(~np.isfinite(drefl).all(axis=-1))
    ]
    return bad, de.shape[0]


#: N of the unit-suite matrix (one compile per dtype); the slow variant (``pytest -m slow``,
#: deselected by default) runs every N of the issue (2, 3, 8, 16, 81).
UNIT_NS = (16,)


def _check(bad, cases, dtype_name):
    assert not bad, f"{len(bad)} of {cases} cases non-finite in {dtype_name}:\n" + "\n".join(
        bad[:20]
    )


# float32 (the harder case) runs by default; float64, the same matrix, is slow
@pytest.mark.parametrize("dtype_name", [pytest.param("float64", marks=pytest.mark.slow), "float32"])
def test_matrix_values_and_gradients_finite(dtype_name):
    bad, cases = _nonfinite_report(dtype_name, UNIT_NS)
    assert cases >= 50  # 8 kernels × the 3 radii PS16 admits × shapes: the matrix really ran
    _check(bad, cases, dtype_name)


@pytest.mark.slow
@pytest.mark.parametrize("dtype_name", ["float64", "float32"])
def test_full_matrix_values_and_gradients_finite(dtype_name):
    bad, cases = _nonfinite_report(dtype_name, NS)
    assert cases > 300  # 8 kernels × 5 N × radii × shapes
    _check(bad, cases, dtype_name)


@pytest.mark.parametrize("dtype_name", ["float64", "float32"])
def test_matrix_invalid_cases_raise(dtype_name):
    dtype = jnp.dtype(dtype_name).type
    _, invalid = _cases(dtype, UNIT_NS)
    # radius 1e-6 / 0.01 leave PS8 and PS16 samples without a dense node: rejected, never
    # a silent unfiltered result
    kinds = {(k, n) for k, n, p in invalid if p["radius"] == 1e-6}
    assert {(k, 16) for k in FILTER_KERNELS} <= kinds
    # nodes lie on the samples at N = 3 (380, 580, 780 nm): radius 1e-6 is valid there
    valid3, _ = _cases(dtype, (3,))
    assert {"radius": 1e-6} in valid3[("box", 3)]
    # the library raises for each (first per kernel and N: eager calls are not free)
    seen = set()
    for kind, n, p in invalid:
        if (kind, n) in seen:
            continue
        seen.add((kind, n))
        rep = representation("PS", n, filter=kind, max_radius=MAX_R)
        with pytest.raises(ValueError, match="no dense 5 nm node|sum the kernel"):
            rep.sampling_matrix({k: dtype(v) for k, v in p.items()}, dtype)


def test_padded_pipeline_equals_evaluator():
    illum_np, refl_np = _spectra()
    illum, refl = jnp.asarray(illum_np[:1]), jnp.asarray(refl_np[1:5])
    for kind, n, p in (
        ("mitchell", 16, {"radius": 2.5, "b": -1.0, "c": 0.5}),
        ("tent", 8, {"radius": 0.5}),
    ):
        rep = representation("PS", n, filter=kind)
        m = jnp.zeros((81, 81)).at[:n].set(rep.sampling_matrix(p, jnp.float64))
        w = jnp.zeros((81, 3)).at[:n].set(jnp.asarray(reconstruction_xyz(n)))
        got = jax.jit(_delta_e_from_matrix)(m, w, illum, refl)
        want = sj.Evaluator(rep, illum, refl).delta_e(p)
        np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-10, atol=1e-12)


def test_domains_under_trace_and_at_evaluate():
    """Bad parameters raise in sj.evaluate and Evaluator (ValueError, on the host); a
    support the program finds empty is NaN with one FilterDomainWarning line."""
    with pytest.raises(ValueError, match="alpha=-1 is outside its domain"):
        sj.evaluate(
            "PS", 16, ["FL2"], "ohta24", filter={"kind": "gaussian", "radius": 2.0, "alpha": -1.0}
        )
    with pytest.raises(ValueError, match="tau=0 is outside its domain"):
        sj.evaluate(
            "PS", 16, ["FL2"], "ohta24", filter={"kind": "lanczos", "radius": 2.0, "tau": 0.0}
        )
    with pytest.raises(ValueError, match="PS16 needs radius > 0.0625"):
        sj.evaluate("PS", 16, ["FL2"], "ohta24", filter={"kind": "tent", "radius": 0.05})
    _, refl = sj.evaluation.resolve_reflectances("ohta24")
    ev = sj.Evaluator(
        representation("PS", 16, filter="mitchell"), jnp.asarray(illuminant("FL2"))[None], refl
    )
    g = jax.grad(lambda r: ev.delta_e({"radius": r, "b": 0.3, "c": 0.3}).mean())
    assert np.isfinite(g(2.0))
    for r in (40.0, -1.0):  # jax.grad's tracers hold their values: checked on the host
        with pytest.raises(ValueError, match=f"radius={r:g} is outside its domain"):
            g(r)
    # in its domain, but too small for PS16's support: met inside the program (NaN, a line)
    with pytest.warns(sj.filters.FilterDomainWarning, match="no dense node"):
        assert np.isnan(g(0.01))


def test_zero_luminance_illuminant_is_an_error():
    with pytest.raises(ValueError, match="zero .*luminance"):
        sj.evaluate("PS", 16, np.zeros((1, 81)), "ohta24")
    ill = np.stack([np.asarray(illuminant("D65")), np.zeros(81)])
    with pytest.raises(ValueError, match="row 1 has zero"):
        sj.Evaluator(representation("PS", 8), ill, np.ones((2, 81)))


# -- property tests (hypothesis) -------------------------------------------------------------

_de = jax.jit(ciede2000)
_de_grad = jax.jit(jax.grad(lambda a, b: ciede2000(a, b)))

_L = st.floats(-20.0, 150.0, allow_nan=False)
_ab = st.floats(-200.0, 200.0, allow_nan=False)
_lab = st.tuples(_L, _ab, _ab)


@settings(max_examples=150, deadline=None)
@given(_lab, _lab, st.sampled_from(["float64", "float32"]))
def test_ciede2000_properties(x, y, dtype_name):
    a, b = jnp.asarray(x, dtype_name), jnp.asarray(y, dtype_name)
    d_ab, d_ba, d_aa = float(_de(a, b)), float(_de(b, a)), float(_de(a, a))
    assert d_ab >= 0 and np.isfinite(d_ab)
    assert d_aa == 0.0
    tol = 1e-9 if dtype_name == "float64" else 2e-3
    assert abs(d_ab - d_ba) <= tol * max(1.0, d_ab)
    assert np.all(np.isfinite(np.asarray(_de_grad(a, b))))
    assert np.all(np.isfinite(np.asarray(_de_grad(a, a))))  # the singular point ΔE = 0


@functools.cache
def _spectra_fns():
    rep = representation("PS", 16, filter="mitchell")
    illum = jnp.asarray(illuminant("FL2"))[None]
    params = {"radius": 2.5, "b": -1.0, "c": 0.5}

    def de(refl):
        xyz, white, k = reference_xyz(refl[None], illum[:, None], "samples")
        w = white[:, 0]
        arrays = Prepared(
            illuminants=illum,
            reflectances=refl,
            lab_ref=xyz_to_lab(xyz, w[:, None]),
            white_ref=w,
            k=k[:, 0],
            state=rep.prepare(illum, refl),
        )
        return delta_e_from(rep, "reference", params, arrays)

    return jax.jit(de), jax.jit(jax.grad(lambda r: de(r).sum()))


@settings(max_examples=40, deadline=None)
@given(hnp.arrays(np.float64, (3, 81), elements=st.floats(-1.0, 10.0, allow_nan=False)))
def test_random_spectra_finite_nonnegative(refl):
    de, grad = _spectra_fns()
    d = np.asarray(de(jnp.asarray(refl)))
    assert np.all(np.isfinite(d)) and np.all(d >= 0)
    assert np.all(np.isfinite(np.asarray(grad(jnp.asarray(refl)))))


# -- the reflectance-only methods (issue 23): MESE and SIGMOID, lights dense ---------------
#: zeros, ones, constant ½, a 0→1 step at 580 nm, a narrow band (one node at 580 nm), and
#: values outside [0, 1] (MESE clips them; SIGMOID cannot reach them and keeps a residual)
NEW_SPECTRA = ("zeros", "ones", "0.5", "step", "band", "-0.5", "5.0")
NEW_METHODS = (("MESE", 1), ("MESE", 4), ("MESE", 16), ("SIGMOID", 3))


def _new_spectra():
    refl = np.zeros((len(NEW_SPECTRA), 81))
    refl[1] = 1.0
    refl[2] = 0.5
    refl[3, 40:] = 1.0
    refl[4, 40] = 1.0
    refl[5] = -0.5
    refl[6] = 5.0
    return refl


@functools.partial(jax.jit, static_argnames=("method", "n", "dtype"))
def _new_method_values_and_grads(illum, refl, warp, method, n, dtype):
    """ΔE (I, K) and the gradients of the mean ΔE w.r.t. the reflectances and the MESE
    warp, through ``sj.evaluate`` with lights dense."""

    def f(refl, warp):
        extra = {"warp": warp} if method == "MESE" else {}
        de = sj.evaluate(method, n, illum, refl, dtype=dtype, lights="dense", **extra)
        return jnp.mean(de), de

    (_, de), grads = jax.value_and_grad(f, argnums=(0, 1), has_aux=True)(refl, warp)
    return de, grads


#: float32 (the harder case) for the largest MESE and SIGMOID in the default run; the
#: rest of the matrix (float64, MESE-1 and MESE-4) is compile-heavy: slow
NEW_CASES = [
    pytest.param(dt, m, n, marks=() if (dt == "float32" and n in (3, 16)) else pytest.mark.slow)
    for dt in ("float32", "float64")
    for m, n in NEW_METHODS
]


@pytest.mark.parametrize(("dtype_name", "method", "n"), NEW_CASES)
def test_mese_sigmoid_values_and_gradients_finite(dtype_name, method, n):
    illum, _ = _spectra()
    refl = _new_spectra()
    warp = np.pi * (np.linspace(380, 780, 9) - 380) / 400 - np.pi
    dt = np.dtype(dtype_name)
    de, (g_refl, g_warp) = _new_method_values_and_grads(
        illum.astype(dt), refl.astype(dt), warp.astype(dt), method, n, dtype_name
    )
    for name, x in (("ΔE", de), ("dΔE/dR", g_refl), ("dΔE/dwarp", g_warp)):
        bad = ~np.isfinite(np.asarray(x))
        assert not bad.any(), f"{method}{n} {dtype_name}: non-finite {name} {np.argwhere(bad)}"
    if method == "MESE":
        # g ≡ 0 and g ≡ 1 are reproduced exactly (the degenerate moments' constant)
        np.testing.assert_allclose(np.asarray(de)[:, :2], 0.0, atol=1e-3)

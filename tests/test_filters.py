"""Resampling kernels and the dense → PS-N operator (SPEC §4)."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spectral_jax import filters as F
from spectral_jax._grid import WAVELENGTHS

KINDS = tuple(F.FILTER_KERNELS)
#: Kernels that are ≥ 0 everywhere with their default parameters (Mitchell with b = 1, c = 0).
POSITIVE = {
    "box": {},
    "tent": {},
    "welch": {},
    "gaussian": {},
    "hann": {},
    "hamming": {},
    "mitchell": {"b": 1.0, "c": 0.0},
}
F64 = jnp.float64


def _mat(kind, n, r, **kw):
    return np.asarray(F.resampling_matrix(kind, n, r, dtype=F64, **kw))


def test_registry_has_the_eight_kinds():
    assert KINDS == ("box", "tent", "welch", "gaussian", "mitchell", "lanczos", "hann", "hamming")


# -- kernels ------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_kernel_symmetric(kind):
    x = np.linspace(0.0, 3.5, 71)
    for r in (0.7, 2.5, 3.2):
        np.testing.assert_array_equal(
            np.asarray(F.kernel(kind, x, r)), np.asarray(F.kernel(kind, -x, r))
        )


def _bspline(t):
    t = np.abs(t)
    return np.where(t < 1, 4 - 6 * t**2 + 3 * t**3, np.where(t < 2, (2 - t) ** 3, 0.0)) / 6


def _catmull_rom(t):
    t = np.abs(t)
    near = 1.5 * t**3 - 2.5 * t**2 + 1
    far = -0.5 * t**3 + 2.5 * t**2 - 4 * t + 2
    return np.where(t < 1, near, np.where(t < 2, far, 0.0))


@pytest.mark.parametrize("r", [1.0, 2.5])
def test_mitchell_special_cases(r):
    x = np.linspace(-1.2 * r, 1.2 * r, 241)
    t = 2 * np.abs(x) / r
    got = np.asarray(F.kernel("mitchell", x, r, b=1.0, c=0.0))
    np.testing.assert_allclose(got, _bspline(t), atol=1e-14)
    got = np.asarray(F.kernel("mitchell", x, r, b=0.0, c=0.5))
    np.testing.assert_allclose(got, _catmull_rom(t), atol=1e-14)


def test_lanczos_tends_to_sinc():
    r = 3.0
    x = np.linspace(-r + 1e-9, r - 1e-9, 601)
    got = np.asarray(F.kernel("lanczos", x, r, tau=1e4))
    # sinc(x/τ) = 1 − (πx/τ)²/6 + …: at |x| < 3, τ = 1e4 the window deviates by ≤ 1.5e-7.
    np.testing.assert_allclose(got, np.sinc(x), atol=1e-6)
    assert np.all(np.asarray(F.kernel("lanczos", np.array([-3.5, 3.0, 4.0]), r, tau=1e4)) == 0)


def test_gaussian_small_alpha_tends_to_welch():
    r = 2.5
    x = np.linspace(-3.0, 3.0, 241)
    g = np.asarray(F.kernel("gaussian", x, r, alpha=1e-6))
    w = np.asarray(F.kernel("welch", x, r))
    # exp(−αx²) − exp(−αr²) = α(r² − x²)(1 + O(α r²)): relative deviation ≲ α r² ≈ 6e-6.
    np.testing.assert_allclose(g / g.max(), w / w.max(), atol=1e-5)
    # …and so do the normalised resampling weights.
    np.testing.assert_allclose(_mat("gaussian", 16, r, alpha=1e-6), _mat("welch", 16, r), atol=1e-5)


# -- the resampling operator --------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_rows_sum_to_one_renormalize(kind):
    for n, r in ((8, 1.3), (16, 2.5), (32, 4.0)):
        np.testing.assert_allclose(_mat(kind, n, r, edge="renormalize").sum(1), 1.0, atol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_rows_sum_edge_zero(kind):
    n, r = 16, 2.5
    m = _mat(kind, n, r, **POSITIVE.get(kind, {}))
    lam = np.linspace(380, 780, n)
    half = r * F.target_spacing(n)
    inside = (lam - half >= 380 - 2.5) & (lam + half <= 780 + 2.5)
    assert inside.sum() == n - 6  # three samples at each end reach past 380 / 780 nm
    np.testing.assert_allclose(m[inside].sum(1), 1.0, atol=1e-12)
    if kind in POSITIVE:
        ends = m[~inside].sum(1)
        assert np.all(ends < 1 - 1e-4) and np.all(ends > 0)  # 3rd row: tails only
        assert ends[0] < 0.7 and ends[-1] < 0.7  # half the kernel lies beyond the range


# Energy of a one-sample spike: Σ_i w_i(550 nm) · Δ_N / 5 nm. Its deviation from 1 has two parts:
# (1) the 5 nm quadrature of the kernel's integral (the normaliser), which shrinks as the
#     support r·Δ_N/5 nm holds more dense nodes (box r = 0.5: 4.8 % at N = 8, 6.7 % at 16, 29 %
#     at 32 where only 2–3 dense nodes fall inside), and
# (2) how far the kernel, sampled at unit target spacing, is from a partition of unity: exact
#     for Mitchell at r = 2 (the cubic's own knot spacing), near-exact for tent/Hann at
#     integer r, a few % for Welch and box whose support ends in a jump or a kink.
# Measured in float64 at 550 nm over N ∈ {8, 16, 32}, r ∈ {2, 3} (max |energy − 1|):
# box 1.9e-2, tent 3.8e-4, welch 5.3e-2, gaussian(α=1) 4.9e-3, mitchell(1/3, 1/3) 9.5e-3,
# lanczos(τ=2) 1.5e-2, hann 9.5e-6, hamming 2.5e-3. Tolerances ≈ 2–5× those.
ENERGY_TOL = {
    "box": 4e-2,
    "tent": 1e-3,
    "welch": 1e-1,
    "gaussian": 1e-2,
    "mitchell": 2e-2,
    "lanczos": 3e-2,
    "hann": 5e-5,
    "hamming": 6e-3,
}


def _spike_energy(kind, n, r, **kw):
    impulse = np.zeros(81)
    impulse[np.searchsorted(WAVELENGTHS, 550.0)] = 1.0
    return float((_mat(kind, n, r, **kw) @ impulse).sum() * F.target_spacing(n) / 5.0)


@pytest.mark.parametrize("kind", KINDS)
def test_spike_energy_conserved(kind):
    errs = [abs(_spike_energy(kind, n, r) - 1) for n in (8, 16, 32) for r in (2.0, 3.0)]
    assert max(errs) < ENERGY_TOL[kind], errs


def test_spike_energy_narrow_kernels_inexact():
    # The two figures quoted in the brief: box r = 0.5 at N = 32 is off by ~29 %, Mitchell
    # (default b, c) r = 2 at N = 32 by 0.15 % — the 5 nm grid under-resolves narrow kernels.
    assert 0.2 < _spike_energy("box", 32, 0.5) - 1 < 0.4
    assert 5e-4 < abs(_spike_energy("mitchell", 32, 2.0) - 1) < 3e-3


# -- ideal sampling-rate conversion -------------------------------------------------------
def test_src_factors():
    assert F.src_factors(16) == (3, 16)
    assert F.src_factors(8) == (7, 80)
    assert F.src_factors(32) == (31, 80)
    assert F.src_factors(81) == (1, 1)


@pytest.mark.parametrize("n", [8, 16, 32])
@pytest.mark.parametrize("r", [2.0, 3.0])
def test_ideal_src_is_the_continuous_lanczos_operator(n, r):
    l, m = F.src_factors(n)
    lam = np.linspace(380, 780, n)
    x = (WAVELENGTHS[None, :] - lam[:, None]) / F.target_spacing(n)
    cont = (l / m) * np.asarray(F.kernel_lanczos(jnp.asarray(x), r, tau=r))
    src = F.ideal_src_matrix(n, r)
    np.testing.assert_allclose(src, cont, rtol=0, atol=1e-12)
    # Rows normalised over the in-range nodes are exactly edge="renormalize" …
    norm = src / src.sum(1, keepdims=True)
    np.testing.assert_allclose(norm, _mat("lanczos", n, r, tau=r, edge="renormalize"), atol=1e-12)
    # … and edge="zero" (the default) on the rows whose support lies inside 380–780 nm; the end
    # rows differ (by up to 0.17 at N = 32, r = 3: the zero edge keeps the kernel's missing
    # mass in the normaliser).
    zero = _mat("lanczos", n, r, tau=r)
    half = r * F.target_spacing(n)
    inside = (lam - half >= 380 - 2.5) & (lam + half <= 780 + 2.5)
    np.testing.assert_allclose(norm[inside], zero[inside], atol=1e-12)
    assert np.abs(norm - zero).max() < 0.2
    # ideal_src applies the matrix
    s = np.linspace(0.2, 0.8, 81)
    np.testing.assert_allclose(np.asarray(F.ideal_src(s, n, r)), src @ s, atol=1e-12)


# -- edge values ----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_tiny_radius_is_an_error_not_linear(kind):
    # no dense node inside the support: never a silent unfiltered (linear) result under a
    # filter's label (SPEC §4: "no filter" is linear interpolation, not a small radius)
    with pytest.raises(ValueError, match="PS16 needs radius > 0.0625"):
        _mat(kind, 16, 1e-3)
    f = jax.jit(lambda r: F.resampling_matrix(kind, 16, r).sum())
    with pytest.warns(F.FilterDomainWarning, match="no dense node"):  # traced: NaN, one line
        assert np.isnan(f(1e-3))
    # just above the bound every sample reaches a node: weights rows sum to 1 in range
    ok = np.asarray(f(F._resample.min_radius(16) * 1.01))
    assert np.isfinite(ok)


@pytest.mark.parametrize(
    ("kind", "params", "bad"),
    [
        ("gaussian", {"alpha": -1.0}, "alpha"),
        ("lanczos", {"tau": 0.0}, "tau"),
        ("mitchell", {"b": 1e4, "c": 0.0}, "b"),
    ],
)
def test_shape_outside_domain(kind, params, bad):
    with pytest.raises(ValueError, match=f"{bad}=.* outside its domain"):
        _mat(kind, 16, 2.0, **params)
    f = jax.jit(lambda p: F.resampling_matrix(kind, 16, 2.0, **p).sum())
    with pytest.warns(F.FilterDomainWarning, match=f"{bad}=.* outside its domain"):
        assert np.isnan(f({k: jnp.asarray(v) for k, v in params.items()}))


def test_radius_domain_checked_under_grad():
    g = jax.grad(lambda r: F.resampling_matrix("tent", 16, r)[3, 20])
    assert np.isfinite(g(2.0))
    for r in (40.0, -1.0):  # traced: a NaN gradient (not a masked zero) and one line
        with pytest.warns(F.FilterDomainWarning, match=f"radius={r:g} is outside its domain"):
            assert np.isnan(g(r))


def test_nan_propagates():
    s = np.full(81, 0.5)
    s[34] = np.nan  # 550 nm
    m = _mat("mitchell", 16, 2.5)
    out = np.asarray(F.resample(s, 16, "mitchell", 2.5))
    touched = m[:, 34] != 0
    assert touched.any() and np.all(np.isnan(out[touched]))
    out_lin = np.asarray(F.resample(s, 16))
    assert np.isnan(out_lin).any()


def test_float32_preserved():
    s = np.linspace(0.1, 0.9, 81, dtype=np.float32)
    out = F.resample(s, 16, "mitchell", np.float32(2.5), b=np.float32(-1), c=np.float32(0.5))
    assert out.dtype == jnp.float32
    assert F.resampling_matrix("lanczos", 16, jnp.float32(2.0)).dtype == jnp.float32
    assert F.resample(s, 16).dtype == jnp.float32
    # Python-scalar parameters take the spectra's precision
    assert F.resample(s, 16, "tent", 2.0).dtype == jnp.float32
    ref = F.resample(s.astype(np.float64), 16, "mitchell", 2.5, b=-1.0, c=0.5)
    assert ref.dtype == jnp.float64
    np.testing.assert_allclose(np.asarray(out), np.asarray(ref), rtol=1e-6)


def test_traced_parameters_never_retrace():
    traces = []

    @jax.jit
    def f(radius, b, c):
        traces.append(1)
        return F.resampling_matrix("mitchell", 16, radius, b=b, c=c)

    for r, b, c in ((2.5, -1.0, 0.5), (1.7, 0.3, 0.3), (4.2, 1.0, 0.0)):
        m = f(jnp.float64(r), jnp.float64(b), jnp.float64(c))
        np.testing.assert_allclose(np.asarray(m), _mat("mitchell", 16, r, b=b, c=c), atol=1e-12)
    assert len(traces) == 1


def test_unknown_kind_and_params():
    with pytest.raises(ValueError, match="valid kinds"):
        F.kernel("cubic", 0.0, 1.0)
    with pytest.raises(ValueError, match="unknown"):
        F.kernel("tent", 0.0, 1.0, tau=2.0)
    with pytest.raises(ValueError, match="edge"):
        F.resampling_matrix("tent", 16, 1.0, edge="wrap")


# -- the registry and the kind as data ---------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_registry_continuity_matches_the_kernel(kind):
    """``KernelSpec.continuous`` (what the radius screening relies on) is what the kernel
    does just inside its cut-off, at its default shape parameters."""
    spec = F.filter_spec(kind)
    r = 1.37
    inside = float(F.kernel(kind, r * (1 - 1e-9), r, **F.filter_defaults(kind)))
    assert spec.continuous == (abs(inside) < 1e-6)
    # every shape parameter has a domain, default bounds inside it and a thesis grid
    for name, default in spec.defaults.items():
        lo, hi = spec.domain[name]
        assert lo <= default <= hi
        assert lo <= spec.bounds[name][0] < spec.bounds[name][1] <= hi
        start, stop, step = spec.thesis_grid[name]
        assert lo <= start < stop <= hi and step > 0


@pytest.mark.parametrize("kind", KINDS)
def test_kind_as_data_equals_the_named_kernel(kind):
    rng = np.random.default_rng(kind_seed := F.kind_index(kind))
    x = jnp.asarray(rng.uniform(-3, 3, 101))
    shape = {n: d * (1 + 0.3 * kind_seed / 8) for n, d in F.filter_defaults(kind).items()}
    p = F.indexed_params(kind, {"radius": 2.3, **shape})
    assert F.named_params(p["kind_index"], p["shape"]) == (kind, pytest.approx(shape))
    named = F.kernel(kind, x, 2.3, **shape)
    indexed = F.kernel_indexed(p["kind_index"], x, 2.3, p["shape"])
    np.testing.assert_allclose(np.asarray(indexed), np.asarray(named), rtol=1e-14, atol=1e-15)
    m_named = F.resampling_matrix(kind, 16, 2.3, **shape)
    m_indexed = F.resampling_matrix(F.INDEXED, 16, **p)
    np.testing.assert_allclose(np.asarray(m_indexed), np.asarray(m_named), rtol=0, atol=1e-15)


def test_kind_as_data_domain_and_batches():
    """The kind-as-data form checks each kind's own domain, concrete and traced, and batches
    a mixed-kind (P,) set under vmap."""
    with pytest.raises(ValueError, match="lanczos tau=-1 is outside its domain"):
        F.resampling_matrix(
            F.INDEXED, 16, **F.indexed_params("lanczos", {"radius": 2.0, "tau": -1.0})
        )
    p = F.indexed_params("mitchell", {"radius": 2.0, "b": 5e3, "c": 0.0})
    assert bool(
        F._kernels.domain_violation_indexed(p["kind_index"], 2.0, jnp.asarray(p["shape"]), 12.0)
    )
    ok = F.indexed_params("mitchell", {"radius": 2.0, "b": 5.0, "c": 0.0})
    assert not bool(
        F._kernels.domain_violation_indexed(ok["kind_index"], 2.0, jnp.asarray(ok["shape"]), 12.0)
    )
    kinds = ["box", "gaussian", "mitchell", "lanczos"]
    parts = [F.indexed_params(k, {"radius": np.array([1.5])}) for k in kinds]
    batch = {k: np.concatenate([q[k] for q in parts]) for k in parts[0]}
    mats = jax.vmap(
        lambda q: F.resampling_matrix(
            F.INDEXED, 16, q["radius"], **{k: v for k, v in q.items() if k != "radius"}
        )
    )(batch)
    for i, k in enumerate(kinds):
        expect = F.resampling_matrix(k, 16, 1.5, **F.filter_defaults(k))
        np.testing.assert_allclose(np.asarray(mats[i]), np.asarray(expect), atol=1e-15)


def test_float32_flags_the_kernel_that_is_zero_at_every_node_as_float64_does():
    """Mitchell b = 3, c = 1 at the thesis's extent 3 is zero at every dense node of some
    target sample: float64 leaves ~3e-15 of rounding noise there, float32 ~1.6e-6 (14 ulps),
    which normalised would be plausible weights (PS16: mean ΔE 0.87). Both dtypes flag it
    in the batched, kind-as-data program; a neighbouring setting is not flagged."""
    from spectral_jax.evaluation import Evaluator, resolve_illuminants, resolve_reflectances
    from spectral_jax.representations import representation

    _, ill = resolve_illuminants(["FL2"])
    _, refl = resolve_reflectances("ohta24")
    for n in (16,):  # one N in both dtypes (test_padded flags the same setting at PS4)
        rep = representation("PS", n, filter="mitchell", product="samples", edge="zero")
        r = F.extent_to_radius(3, n)
        params = {"radius": np.full(2, r), "b": np.array([3.0, 2.8]), "c": np.array([1.0, 1.0])}
        for dtype in (np.float32, np.float64):
            ev = Evaluator(rep, np.asarray(ill, dtype), np.asarray(refl, dtype))
            out, flags = ev.batch_flagged(params, reduce="mean")
            assert flags.tolist() == [True, False], (n, dtype)
            assert np.isnan(np.asarray(out)[0]) and np.isfinite(np.asarray(out)[1])


# -- one parameter form per kind ------------------------------------------------------------
def test_parameter_classes_are_the_registry():
    """One class per registry kind, its fields radius then the shape parameters in slot
    order with the registry's defaults; a JAX pytree whose leaves are those fields."""
    assert tuple(F.FILTER_PARAMS) == KINDS
    for kind, cls in F.FILTER_PARAMS.items():
        assert cls is getattr(F, kind.capitalize()) and cls.kind == kind
        assert cls.names == F.filter_parameter_names(kind)
        p = cls(0.75)
        assert p.shape_params() == F.filter_defaults(kind)
        assert jax.tree.leaves(p) == [0.75, *F.filter_defaults(kind).values()]
        with pytest.raises(dataclasses.FrozenInstanceError):
            p.radius = 1.0  # immutable
    m = F.Mitchell(2.5, b=-1.0, c=0.5)
    assert m == F.Mitchell(radius=2.5, b=-1.0, c=0.5) and hash(m) == hash(m.replace())
    assert F.make_filter("mitchell", {"radius": 2.5, "b": -1.0, "c": 0.5}) == m
    with pytest.raises(ValueError, match=r"^filter 'mitchell': unknown parameter\(s\) \['tau'\]"):
        F.make_filter("mitchell", {"radius": 2.5, "tau": 1.0})


def test_parameter_object_vmaps_and_matches_the_kernel_keywords():
    """A stacked batch is the same class with (P,) fields: vmapping the kernel over it gives
    the keyword path's values set by set (b ≠ c, so swapped fields would show)."""
    sets = [F.Mitchell(r, b=b, c=c) for r, b, c in [(1.5, -1.0, 0.5), (2.5, 0.25, -0.75)]]
    batch = F.stack_filters(sets)
    assert type(batch) is F.Mitchell and batch.b.shape == (2,)
    x = jnp.linspace(-3.0, 3.0, 13)
    got = jax.vmap(lambda p: F.kernel(p.kind, x, p.radius, **p.shape_params()))(batch)
    for row, s in zip(got, sets, strict=True):
        ref = F.kernel_mitchell(x, s.radius, b=s.b, c=s.c)
        np.testing.assert_array_equal(np.asarray(row), np.asarray(ref))
    # a gradient with respect to the object is the same class, field by field the keywords'
    g = jax.grad(lambda p: F.kernel(p.kind, 0.3, p.radius, **p.shape_params()))(sets[0])
    ref = jax.grad(lambda r, b, c: F.kernel_mitchell(0.3, r, b=b, c=c), (0, 1, 2))(1.5, -1.0, 0.5)
    assert type(g) is F.Mitchell
    np.testing.assert_allclose(jax.tree.leaves(g), ref, rtol=1e-15)
    with pytest.raises(ValueError, match="one kind per batch"):
        F.stack_filters([F.Mitchell(1.0), F.Tent(1.0)])


@pytest.mark.parametrize(
    ("obj", "text"),
    [
        (F.Mitchell(2.5, b=2000.0), "mitchell b=2000 is outside its domain [-1000, 1000]"),
        (F.Lanczos(2.5, tau=0.0), "lanczos tau=0 is outside its domain [1e-06, 1000]"),
        (F.Tent(0.0), "tent radius=0 is outside its domain (0, 12]"),
        (F.Gaussian(np.array([1.0, 13.0])), "gaussian radius=13 is outside its domain (0, 12]"),
    ],
)
def test_parameter_domain_is_checked_in_one_place(obj, text):
    """The class's check is the one domain check: one line naming the field, the same words
    from the Python API's mapping and from a study config's model."""
    with pytest.raises(ValueError) as e:
        obj.check()
    assert str(e.value).startswith(f"filter: {text}") and "\n" not in str(e.value)
    if np.ndim(obj.radius) == 0:
        from spectral_jax.evaluation import split_filter

        with pytest.raises(ValueError) as api:
            split_filter({"kind": obj.kind, **obj.named()})
        assert str(api.value) == str(e.value)
        with pytest.raises(ValueError) as api:
            split_filter(obj)
        assert str(api.value) == str(e.value)
    from spectral_jax.study import ConfigError, validate_config

    bad = next(k for k in obj.names if text.split()[1].startswith(f"{k}="))
    if bad != "radius":
        cfg = {
            "name": "t",
            "illuminants": {"F": ["FL2"]},
            "scenarios": [
                {"name": "s", "method": "PS", "samples": 16,
                 "filter": {"kind": obj.kind, "radius": 2.5, bad: float(getattr(obj, bad))}}
            ],
        }  # fmt: skip
        with pytest.raises(ConfigError) as c:
            validate_config(cfg)
        assert str(c.value).endswith(text + f" (filters.FILTER_DOMAINS[{obj.kind!r}])")

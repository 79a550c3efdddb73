"""MESE-n (bounded MESE, Peters et al. 2019; SPEC §3) against an independent NumPy
reference written here: plain loops, NumPy complex, the moments from the complex
antiderivative of (α + βφ)·e^{ijφ}, and the Toeplitz system solved densely (no Levinson)."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.datasets import reflectances
from spectral_jax.representations import representation
from spectral_jax.representations.mese import evaluate_mese, lagrange_multipliers

GRID = np.arange(380.0, 781.0, 5.0)
KNOTS = np.linspace(380.0, 780.0, 9)
LINEAR = np.pi * (KNOTS - 380.0) / 400.0 - np.pi
#: a non-linear warp (more phase in the middle of the spectrum)
BENT = np.array([-np.pi, -2.9, -2.5, -1.9, -1.3, -0.8, -0.45, -0.2, 0.0])


def ref_moments(g, phases, n):
    c = np.zeros(n)
    for p in range(len(g) - 1):
        a, b = phases[p], phases[p + 1]
        beta = (g[p + 1] - g[p]) / (b - a)
        alpha = g[p] - beta * a
        for j in range(n):
            if j == 0:
                val = alpha * (b - a) + beta * (b * b - a * a) / 2
            else:
                ea, eb = np.exp(1j * j * a), np.exp(1j * j * b)
                ij = 1j * j
                val = alpha * (eb - ea) / ij + beta * (
                    eb * (b / ij + 1 / j**2) - ea * (a / ij + 1 / j**2)
                )
            c[j] += np.real(val) / np.pi
    return c


def ref_multipliers(c):
    n = len(c)
    gamma = np.zeros(n, complex)
    gamma[0] = np.exp(1j * np.pi * (c[0] - 0.5)) / (4 * np.pi)
    for l in range(1, n):
        s = 0j
        for j in range(l):
            s += (l - j) * gamma[j] * c[l - j]
        gamma[l] = 2j * np.pi / l * s
    tau = gamma / (2 * np.pi)
    tau[0] = 2 * np.real(tau[0])
    t = np.zeros((n, n), complex)
    for r in range(n):
        for k in range(n):
            t[r, k] = tau[r - k] if r >= k else np.conj(tau[k - r])
    e0 = np.zeros(n, complex)
    e0[0] = 1.0
    q = np.linalg.solve(t, e0)
    a = np.zeros(n, complex)
    for k in range(n):
        for j in range(n - k):
            a[k] += np.conj(q[j + k]) * q[j]
    lam = np.zeros(n, complex)
    for l in range(n):
        for k in range(n - l):
            lam[l] += gamma[k] * a[k + l]
        lam[l] /= np.pi * 1j * q[0]
    return lam


def ref_evaluate(lam, phi):
    s = np.real(lam[0]) + sum(
        2 * np.real(lam[l] * np.exp(-1j * l * phi)) for l in range(1, len(lam))
    )
    return np.arctan(s) / np.pi + 0.5


def _sample():
    _, refl = reflectances("builtin")
    refl = np.clip(np.asarray(refl), 0.0, 1.0)
    return refl[::23]  # 15 spectra across the five sets


@functools.partial(jax.jit, static_argnums=0)
def _mese(rep, refl, warp):
    """(moments, dense reconstruction) of ``refl`` through the library (one program)."""
    state = rep.bind({"warp": warp})
    c = rep.encode(refl, {"warp": warp}, state)
    return c, rep.reconstruct(c, state)


@pytest.mark.parametrize("warp", [LINEAR, BENT], ids=["linear", "bent"])
def test_reconstruction_matches_numpy_reference(warp):
    refl = _sample()
    phases = np.interp(GRID, KNOTS, warp)
    for n in (4, 8, 16):
        c, recon = (np.asarray(x) for x in _mese(representation("MESE", n), refl, warp))
        for r, cr, rr in zip(refl, c, recon, strict=True):
            c_ref = ref_moments(r, phases, n)
            np.testing.assert_allclose(cr, c_ref, rtol=0, atol=1e-12)
            want = ref_evaluate(ref_multipliers(c_ref), phases)
            np.testing.assert_allclose(rr, want, rtol=0, atol=1e-10)
        assert np.all((recon >= 0) & (recon <= 1))


@functools.partial(jax.jit, static_argnums=0)
def _moments_and_fine(rep, refl, phi):
    c = rep.encode(refl)
    lam, ok = lagrange_multipliers(c)
    return c, jnp.where(jnp.all(ok), evaluate_mese(lam, ok, c[:, 0], phi), jnp.nan)


def test_reconstruction_reproduces_its_moments():
    """(1/π)∫₋π⁰ ĝ cos(jφ) dφ = c_j to 1e-10: ĝ is smooth, even and 2π-periodic in φ, so
    the uniform rule over a full period converges exponentially."""
    refl = _sample()
    phi = np.linspace(-np.pi, np.pi, 1 << 14, endpoint=False)
    for n in (4, 8, 16):
        c, g = _moments_and_fine(representation("MESE", n), refl, phi)
        g = np.asarray(g)
        j = np.arange(n)
        moments = g @ np.cos(j[None, :] * phi[:, None]) / phi.size  # (1/2π)∫₋π^π
        np.testing.assert_allclose(moments, np.asarray(c), rtol=0, atol=1e-10)


def test_builtin_table_lights_dense():
    """Issue 23's table (independent NumPy reference), NF / F, one program per n."""
    table = {4: (5.013, 5.492), 6: (1.102, 1.563), 8: (0.312, 0.693), 16: (0.026, 0.178)}
    for n, want in table.items():
        de = np.asarray(sj.evaluate("MESE", n, ["A", "B", "C", "FL2", "FL7", "FL11"]))
        got = de[:3].mean(), de[3:].mean()
        np.testing.assert_allclose(got, want, rtol=0, atol=2e-3, err_msg=f"MESE-{n}")


def test_warp_is_traced():
    """A new warp reuses the compiled program; the linear default equals the explicit
    linear warp; evaluate(warp=...) equals the Evaluator's."""
    ev = sj.Evaluator(representation("MESE", 4), ["FL2"], "ohta24")
    base = ev.delta_e({"warp": LINEAR})
    before = sj.evaluation.delta_e_traces()
    bent = ev.delta_e({"warp": BENT})
    assert sj.evaluation.delta_e_traces() == before
    assert float(jnp.abs(bent - base).max()) > 1e-3
    np.testing.assert_allclose(ev.delta_e({}), base, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        sj.evaluate("MESE", 4, ["FL2"], "ohta24", warp=BENT), bent, rtol=0, atol=1e-12
    )


@pytest.mark.slow
def test_warp_gradient_matches_finite_differences():
    """d mean ΔE / d knot phase against central differences (float64)."""
    ev = sj.Evaluator(representation("MESE", 4), ["FL2"], "ohta24")
    g = np.asarray(jax.jit(jax.grad(lambda w: ev.mean({"warp": w})))(jnp.asarray(BENT)))
    h = 1e-6
    for i in (2, 5):
        up, down = BENT.copy(), BENT.copy()
        up[i] += h
        down[i] -= h
        fd = (float(ev.mean({"warp": up})) - float(ev.mean({"warp": down}))) / (2 * h)
        np.testing.assert_allclose(g[i], fd, rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"warp": LINEAR[::-1]}, "warp"),
        ({"warp": LINEAR[:5]}, "warp"),
        ({"lights": "spectral"}, "lights"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        sj.evaluate("MESE", 4, ["FL2"], "ohta24", **kwargs)


def test_warp_logits_round_trip_and_order():
    from spectral_jax.solvers import logits_from_warp, warp_from_logits

    np.testing.assert_allclose(warp_from_logits(np.zeros(7)), LINEAR, rtol=0, atol=1e-15)
    np.testing.assert_allclose(warp_from_logits(logits_from_warp(BENT)), BENT, atol=1e-13)
    w = np.asarray(warp_from_logits(np.array([8.0, -8, 3, 0, -3, 5, -5])))
    assert w[0] == -np.pi and w[-1] == 0.0 and np.all(np.diff(w) > 0)


def test_objective_takes_only_the_warp_for_mese():
    from spectral_jax.solvers import Objective

    ev = sj.Evaluator(representation("MESE", 4), ["FL2"], "ohta24")
    with pytest.raises(ValueError, match="warp"):
        Objective(ev, ["radius"], {"radius": (0.5, 2.0)})
    obj = Objective(ev, ["warp"], {"warp": (-4.0, 4.0)})
    assert obj.dim == 7
    assert obj.spec_params(np.zeros(7)) == {"warp": pytest.approx(list(LINEAR), abs=1e-15)}


@pytest.mark.slow
def test_learned_warp_generalises():
    """Issue 23: trained on aces190 under F by gradient, scored on held-out cie2017, the
    learned warp is ≥ 3× better than the linear one at 4 stored values."""
    from spectral_jax.solvers import Objective, tune

    rep = representation("MESE", 4)
    obj = Objective(
        sj.Evaluator(rep, ["FL2", "FL7", "FL11"], "aces190"), ["warp"], {"warp": (-4.0, 4.0)}
    )
    res = tune(obj, "optimistix-bfgs", starts=2, max_steps=100)
    test = sj.Evaluator(rep, ["FL2", "FL7", "FL11"], "cie2017")
    linear, learned = float(test.mean({})), float(test.mean({"warp": res.params["warp"]}))
    assert linear / learned >= 3.0, (linear, learned)


def ref_unbounded(c, phi):
    """Burg's MESE q₀/|Σ q_k e^{ikφ}|², T q = e₀ solved densely (T_jk = c_{|j−k|}, real)."""
    n = len(c)
    t = np.array([[c[abs(r - k)] for k in range(n)] for r in range(n)])
    e0 = np.zeros(n)
    e0[0] = 1.0
    q = np.linalg.solve(t, e0)
    a = sum(q[k] * np.exp(1j * k * phi) for k in range(n))
    return q[0] / np.abs(a) ** 2


@functools.partial(jax.jit, static_argnums=0)
def _lights(rep, lights, phi):
    (c,) = rep.encode_illuminants(lights)
    from spectral_jax.representations.mese import unbounded_mese

    return c, rep.reconstruct_light((c,), rep.bind({})), unbounded_mese(c, phi)


def test_unbounded_mese_for_lights():
    """Lights sampled: the unbounded MESE matches a dense-solve NumPy reference at the
    dense phases, is positive, and reproduces the lights' moments (periodic rule)."""
    from spectral_jax.datasets import illuminant

    lights = np.stack([np.asarray(illuminant(n)) for n in ("A", "D65", "FL2", "FL11")])
    phases = np.interp(GRID, KNOTS, LINEAR)
    phi = np.linspace(-np.pi, np.pi, 1 << 14, endpoint=False)
    c, recon, fine = (np.asarray(x) for x in _lights(representation("MESE", 8), lights, phi))
    for s, cs, rs in zip(lights, c, recon, strict=True):
        np.testing.assert_allclose(cs, ref_moments(s, phases, 8), rtol=1e-12, atol=1e-10)
        want = ref_unbounded(cs, phases)
        np.testing.assert_allclose(rs, want, rtol=1e-9, atol=1e-9 * np.max(want))
    assert np.all(recon > 0)
    moments = fine @ np.cos(np.arange(8)[None, :] * phi[:, None]) / phi.size
    np.testing.assert_allclose(moments, c, rtol=0, atol=1e-9 * np.abs(c).max())

"""SIGMOID-3 (Jakob & Hanika 2019; SPEC §3) against an independent fit: SciPy's
Levenberg–Marquardt (``scipy.optimize.least_squares``) on colour-science CIELAB, in NumPy."""

from __future__ import annotations

import colour
import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import least_squares

import spectral_jax as sj
from spectral_jax.datasets import cmfs, illuminant, reflectances
from spectral_jax.representations import fit_sigmoid
from spectral_jax.representations.sigmoid import sigmoid

GRID = np.arange(380.0, 781.0, 5.0)


def _lab_d65(spectra):
    s, c = np.asarray(illuminant("D65")), np.asarray(cmfs())
    k = 100.0 / (s @ c[:, 1])
    white = k * (s @ c)
    return colour.XYZ_to_Lab(k * (spectra * s) @ c / 100, colour.XYZ_to_xy(white / 100))


def _reference_fit(r):
    x = (GRID - 380.0) / 400.0
    target = _lab_d65(r)

    def spectrum(c):
        z = c[0] * x**2 + c[1] * x + c[2]
        return 0.5 + z / (2 * np.sqrt(1 + z**2))

    def residual(c):
        return _lab_d65(spectrum(c)) - target

    best = None
    for start in ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [10.0, -10.0, 0.0]):
        sol = least_squares(residual, start, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if best is None or sol.cost < best.cost:
            best = sol
    return spectrum(best.x), float(np.sqrt(2 * best.cost))


def test_fit_matches_scipy_reference():
    """And the residual is reported: a reflectance of 1.3 (brighter than white) is outside
    the sigmoid's range, so its fit keeps a positive residual instead of pretending."""
    _, refl = reflectances("ohta24")
    refl = np.asarray(refl)
    coeffs, residual = jax.jit(fit_sigmoid)(np.concatenate([refl, np.full((1, 81), 1.3)]))
    assert float(residual[-1]) > 1.0
    coeffs, residual = coeffs[:-1], residual[:-1]
    assert float(jnp.max(residual)) < 1e-8
    x = (GRID - 380.0) / 400.0
    c = np.asarray(coeffs)
    mine = 0.5 + (z := c[:, :1] * x**2 + c[:, 1:2] * x + c[:, 2:]) / (2 * np.sqrt(1 + z**2))
    for r, m in zip(refl, mine, strict=True):
        want, res = _reference_fit(r)
        assert res < 1e-8
        np.testing.assert_allclose(m, want, rtol=0, atol=1e-7)


def test_builtin_table_lights_dense():
    """Issue 23's table (independent NumPy reference): 0.807 / 1.246 (NF / F)."""
    de = np.asarray(sj.evaluate("SIGMOID", 3, ["A", "B", "C", "FL2", "FL7", "FL11"]))
    np.testing.assert_allclose((de[:3].mean(), de[3:].mean()), (0.807, 1.246), atol=2e-3)


def test_sigmoid_has_no_overflow():
    z = jnp.asarray([-1e30, -1.0, 0.0, 1.0, 1e30], jnp.float32)
    np.testing.assert_allclose(
        sigmoid(z), 0.5 + z / (2 * np.sqrt(1 + np.float64(z) ** 2)), atol=1e-7
    )

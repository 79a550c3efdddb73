"""Lights dense (SPEC §3, ``lights: dense``): the illuminant stays on the 5 nm grid and only
the reflectance goes through the method. Checked against independent NumPy /
colour-science computations of the same definition (no library code in the reference)."""

from __future__ import annotations

import colour
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.datasets import cmfs, illuminant, reflectances

GRID = np.arange(380.0, 781.0, 5.0)
NF = ["A", "B", "C"]
F = ["FL2", "FL7", "FL11"]


def _reference_de(lights, recon, refl):
    """ΔE00 (I, K) of dense sums Σ S·R̂·cmf vs Σ S·R·cmf, colour-science Lab/CIEDE2000."""
    c = np.asarray(cmfs())
    out = []
    for s in lights:
        k = 100.0 / np.sum(s * c[:, 1])
        white = k * (s @ c)
        lab_ref = colour.XYZ_to_Lab(k * (refl * s) @ c / 100, colour.XYZ_to_xy(white / 100))
        lab = colour.XYZ_to_Lab(k * (recon * s) @ c / 100, colour.XYZ_to_xy(white / 100))
        out.append(colour.delta_E(lab_ref, lab, method="CIE 2000"))
    return np.asarray(out)


def test_ps_rs_dense_match_numpy():
    _, refl = reflectances("ohta24")
    refl = np.asarray(refl)
    lights = np.stack([np.asarray(illuminant(n)) for n in F])
    nodes = np.linspace(380, 780, 16)
    recon = np.stack([np.interp(GRID, nodes, np.interp(nodes, GRID, r)) for r in refl])
    got = sj.evaluate("PS", 16, F, "ohta24", lights="dense")
    np.testing.assert_allclose(got, _reference_de(lights, recon, refl), atol=1e-8)
    # RS-8: bin means over 50 nm bins (each end node's 5 nm cell is half inside)
    edges = np.linspace(380, 780, 9)
    recon = np.zeros_like(refl)
    for b in range(8):
        lo, hi = edges[b], edges[b + 1]
        cell_lo, cell_hi = np.maximum(GRID - 2.5, 380), np.minimum(GRID + 2.5, 780)
        ov = np.clip(np.minimum(cell_hi, hi) - np.maximum(cell_lo, lo), 0, None)
        mean = refl @ ov / ov.sum()
        inside = (GRID >= lo) & ((GRID < hi) | (b == 7))
        recon[:, inside] = mean[:, None]
    got = sj.evaluate("RS", 8, F, "ohta24", lights="dense")
    np.testing.assert_allclose(got, _reference_de(lights, recon, refl), atol=1e-8)


def test_ps_interpolants_dense_is_the_exact_integral():
    """lin₅(S)·lin₁₆(R̂)·lin₅(cmf) integrated on a fine grid (trapezoid, 0.01 nm: error
    far below the tolerance) against the library's exact tensor."""
    _, refl = reflectances("tcs1995")
    refl = np.asarray(refl)[:6]
    s = np.asarray(illuminant("FL11"))
    nodes = np.linspace(380, 780, 16)
    x = np.linspace(380, 780, 40001)
    c = np.asarray(cmfs())
    cx = np.stack([np.interp(x, GRID, c[:, j]) for j in range(3)], 1)
    sx = np.interp(x, GRID, s)
    refx = np.stack([np.interp(x, GRID, r) for r in refl])
    recx = np.stack([np.interp(x, nodes, np.interp(nodes, GRID, r)) for r in refl])
    raw_w = np.trapezoid(sx[:, None] * cx, x, axis=0)
    k = 100.0 / raw_w[1]
    xyz_ref = k * np.trapezoid((refx * sx)[:, :, None] * cx, x, axis=1)
    xyz = k * np.trapezoid((recx * sx)[:, :, None] * cx, x, axis=1)
    wxy = colour.XYZ_to_xy(k * raw_w / 100)
    want = colour.delta_E(
        colour.XYZ_to_Lab(xyz_ref / 100, wxy), colour.XYZ_to_Lab(xyz / 100, wxy), "CIE 2000"
    )
    got = sj.evaluate("PS", 16, ["FL11"], refl, product="interpolants", lights="dense")
    np.testing.assert_allclose(got[0], want, atol=1e-5)


def test_dense_builtin_numbers_and_default_untouched():
    """Issue 23's PS16 lights-dense row (0.627 / 0.634) and the SPEC §5 defaults."""
    dense_nf = float(sj.evaluate("PS", 16, NF, lights="dense").mean())
    dense_f = float(sj.evaluate("PS", 16, F, lights="dense").mean())
    assert abs(dense_nf - 0.627) < 2e-3 and abs(dense_f - 0.634) < 2e-3
    assert round(float(sj.evaluate("PS", 16, F).mean()), 3) == 11.896
    explicit = sj.evaluate("PS", 16, F, lights="sampled")
    np.testing.assert_array_equal(explicit, sj.evaluate("PS", 16, F))


@pytest.mark.slow
def test_dense_learned_wavelengths_and_gradients():
    """Non-uniform PS positions with lights dense match NumPy; gradients of a filter radius
    and of the positions are finite; Evaluator(lights=...) equals evaluate(lights=...)."""
    _, refl = reflectances("ohta24")
    refl = np.asarray(refl)
    w = np.array([380.0, 400, 450, 470, 520, 560, 600, 650, 700, 780])
    recon = np.stack([np.interp(GRID, w, np.interp(w, GRID, r)) for r in refl])
    lights = np.stack([np.asarray(illuminant(n)) for n in NF])
    got = sj.evaluate("PS", 10, NF, "ohta24", lights="dense", wavelengths=w)
    np.testing.assert_allclose(got, _reference_de(lights, recon, refl), atol=1e-8)
    ev = sj.Evaluator(
        sj.representations.representation("PS", 10, filter="tent"), F, "ohta24", lights="dense"
    )
    assert ev.rep.lights == "dense"
    g = jax.grad(lambda r, w: ev.mean({"radius": r, "wavelengths": w}), argnums=(0, 1))(
        jnp.asarray(1.2), jnp.asarray(w)
    )
    assert all(bool(jnp.all(jnp.isfinite(x))) for x in g)
    direct = sj.evaluate(
        "PS", 10, F, "ohta24", filter={"kind": "tent", "radius": 1.2}, lights="dense"
    )
    np.testing.assert_allclose(ev.delta_e({"radius": 1.2}), direct, rtol=0, atol=1e-12)


@pytest.mark.parametrize("bad", ["Dense", "spectral"])
def test_bad_lights_is_value_error(bad):
    with pytest.raises(ValueError, match="lights"):
        sj.evaluate("PS", 16, F, lights=bad)


def test_represented_white_with_dense_lights():
    """White through the method: for unfiltered PS the reconstruction of 1 is 1, so the
    represented white equals the reference white."""
    ref = sj.evaluate("PS", 8, F, "ohta24", lights="dense")
    rep = sj.evaluate("PS", 8, F, "ohta24", lights="dense", white="represented")
    np.testing.assert_allclose(rep, ref, rtol=0, atol=1e-10)

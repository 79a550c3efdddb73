"""xyz_to_lab: colour-science reference, broadcasting, finite gradients, NaN propagation."""

import colour
import jax
import jax.numpy as jnp
import numpy as np
from jax.test_util import check_grads

from spectral_jax.colorimetry import xyz_to_lab

lab_jit = jax.jit(xyz_to_lab)
jac_jit = jax.jit(jax.vmap(jax.jacrev(xyz_to_lab, argnums=(0, 1))))

D65 = np.array([95.04559271, 100.0, 108.90577508])  # Y_white = 100
WHITES = np.array([D65, [109.85, 100.0, 35.58], [96.42, 100.0, 82.51]])  # D65, A, D50
EPS = (6.0 / 29.0) ** 3


def colour_lab(xyz, white):
    """colour-science reference: only xyz / white matters, so pass Y_white = 1."""
    white = np.asarray(white, float)
    return colour.XYZ_to_Lab(np.asarray(xyz) / white[..., 1:2], colour.XYZ_to_xy(white))


def test_matches_colour_science_random_positive():
    rng = np.random.default_rng(0)
    for white in WHITES:
        xyz = rng.uniform(0.0, 1.2, (2000, 3)) * white
        out = np.asarray(lab_jit(xyz, white))
        np.testing.assert_allclose(out, colour_lab(xyz, white), rtol=0, atol=1e-10)
        # The equivalent "xyz / 100" call (valid because Y_white = 100 here).
        ref = colour.XYZ_to_Lab(xyz / 100.0, colour.XYZ_to_xy(white / 100.0))
        np.testing.assert_allclose(out, ref, rtol=0, atol=1e-10)


def test_white_scale_does_not_matter():
    rng = np.random.default_rng(1)
    xyz = rng.uniform(0.0, 100.0, (100, 3))
    out = np.asarray(lab_jit(xyz * 0.37, D65 * 0.37))
    np.testing.assert_allclose(out, colour_lab(xyz, D65), rtol=0, atol=1e-10)
    np.testing.assert_allclose(lab_jit(D65, D65), [100.0, 0.0, 0.0], atol=1e-12)


def test_matches_colour_science_below_threshold():
    """Dark colours: every ratio (or some) below (6/29)^3, on the linear branch of f."""
    rng = np.random.default_rng(2)
    t = rng.uniform(0.0, EPS, (1000, 3))
    t[:300, 0] = rng.uniform(EPS, 1.0, 300)  # mixed branches within one colour
    t[300:400] = EPS  # exactly at the threshold (both branches agree there)
    t[400:410] = 0.0  # black
    xyz = t * D65
    out = np.asarray(lab_jit(xyz, D65))
    np.testing.assert_allclose(out, colour_lab(xyz, D65), rtol=0, atol=1e-10)
    np.testing.assert_allclose(out[400:410], 0.0, atol=1e-12)


def test_negative_xyz_linear_branch():
    xyz = np.array([[-1.0, -2.0, -0.5], [-5.0, 3.0, 10.0]])
    out = np.asarray(lab_jit(xyz, D65))
    np.testing.assert_allclose(out, colour_lab(xyz, D65), rtol=0, atol=1e-10)
    assert np.isfinite(out).all()
    assert out[0, 0] < 0.0  # L* < 0 for Y < 0


def test_broadcasting():
    rng = np.random.default_rng(3)
    xyz = rng.uniform(0.0, 100.0, (4, 3, 3))
    assert lab_jit(xyz[0, 0], D65).shape == (3,)
    out = np.asarray(lab_jit(xyz, D65))
    assert out.shape == (4, 3, 3)
    np.testing.assert_allclose(out, colour_lab(xyz, D65), atol=1e-10)
    out = np.asarray(lab_jit(xyz, WHITES))  # (4, 3, 3) vs (3, 3): one white per column
    assert out.shape == (4, 3, 3)
    for k in range(3):
        np.testing.assert_allclose(out[:, k], colour_lab(xyz[:, k], WHITES[k]), atol=1e-10)
    out = np.asarray(lab_jit(xyz[0, 0], WHITES))  # (3,) vs (3, 3) → (3, 3)
    assert out.shape == (3, 3)
    np.testing.assert_allclose(out[1], colour_lab(xyz[0, 0], WHITES[1]), atol=1e-10)
    np.testing.assert_allclose(
        jax.jit(jax.vmap(xyz_to_lab, (0, None)))(xyz[:, 0], D65), lab_jit(xyz[:, 0], D65)
    )


def test_dtype():
    out = lab_jit(jnp.asarray([[20.0, 30.0, 40.0]], jnp.float32), jnp.asarray(D65, jnp.float32))
    assert out.dtype == jnp.float32
    np.testing.assert_allclose(out, colour_lab([[20.0, 30.0, 40.0]], D65), atol=1e-4)
    assert lab_jit(np.array([20, 30, 40]), np.array([95, 100, 109])).dtype == jnp.float64


def test_gradients_finite_at_black_negative_and_threshold():
    xyz = np.array(
        [
            [0.0, 0.0, 0.0],  # black: cbrt'(0) = inf must not leak
            [-1.0, -2.0, -3.0],  # negative (resampling-filter lobes)
            [-1e-3, 0.0, 5.0],
            EPS * D65,  # exactly at the threshold
            [1e-300, 1e-300, 1e-300],
            [20.0, 30.0, 40.0],
        ]
    )
    white = np.broadcast_to(D65, xyz.shape)
    j_xyz, j_white = jac_jit(xyz, white)
    assert np.isfinite(np.asarray(j_xyz)).all()
    assert np.isfinite(np.asarray(j_white)).all()
    # Zero white component: invalid, but values and gradients stay finite.
    j_xyz, j_white = jac_jit(xyz[:1] + 1.0, np.array([[0.0, 100.0, 100.0]]))
    assert np.isfinite(np.asarray(j_xyz)).all() and np.isfinite(np.asarray(j_white)).all()
    assert np.isfinite(np.asarray(lab_jit(xyz[:1] + 1.0, np.array([0.0, 100.0, 100.0])))).all()


def test_check_grads_smooth():
    xyz = jnp.asarray([[20.0, 30.0, 40.0], [0.1, 0.2, 0.3], [90.0, 100.0, 5.0]])
    check_grads(lab_jit, (xyz, jnp.asarray(D65)), order=1, modes=["rev", "fwd"])


def test_nan_propagates():
    xyz = np.array([[np.nan, 50.0, 50.0], [50.0, np.nan, 50.0], [50.0, 50.0, np.nan]])
    out = np.asarray(lab_jit(xyz, D65))
    # X feeds a*; Y feeds L*, a*, b*; Z feeds b*.
    assert np.isnan(out[0, 1]) and np.isfinite(out[0, [0, 2]]).all()
    assert np.isnan(out[1]).all()
    assert np.isnan(out[2, 2]) and np.isfinite(out[2, :2]).all()
    assert np.isnan(np.asarray(lab_jit(np.full(3, 50.0), [np.nan, 100.0, 100.0])))[1]


def test_cube_root_equals_cbrt():
    """exp(log t / 3) + one Newton step equals cbrt to 1e-12 (relative ~4e-16) in float64."""
    from spectral_jax.colorimetry._lab import _cbrt_positive

    t = np.concatenate([np.geomspace(EPS, 1e30, 5000), np.linspace(EPS, 2.0, 5000)])
    out = np.asarray(jax.jit(_cbrt_positive)(t))
    np.testing.assert_allclose(out, np.cbrt(t), rtol=1e-15, atol=0)
    rng = np.random.default_rng(7)
    xyz = rng.uniform(0.0, 1.2, (3000, 3)) * D65
    ref = np.stack(
        [
            116 * np.cbrt(xyz[:, 1] / D65[1]) - 16,
            500 * (np.cbrt(xyz[:, 0] / D65[0]) - np.cbrt(xyz[:, 1] / D65[1])),
            200 * (np.cbrt(xyz[:, 1] / D65[1]) - np.cbrt(xyz[:, 2] / D65[2])),
        ],
        -1,
    )
    above = (xyz / D65 > EPS).all(axis=1)
    np.testing.assert_allclose(np.asarray(lab_jit(xyz, D65))[above], ref[above], atol=1e-12)

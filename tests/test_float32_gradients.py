"""float32 parameter gradients against float64 where normalising the kernel cancels.

The Gaussian's kernel is ≈ α·(r² − x²) at small α, so d/dα of its normalised weights
divides two numbers ~1/α apart: float32 gave +1.40 for −1.83 at α = 1e-6 (r = 2, PS16,
FL2, ohta24) before the weights normalised the α-free form (filters.kernel_gaussian_weights).
Mitchell near a vanishing weight sum (extent 3, c = 1, b → 3) keeps float32 gradients within
1e-2 up to b = 2.97, the documented edge (docs/config.md); nearer, compute in float64.
The float64 gradient is checked against a central finite difference first (independent).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.evaluation import resolve_illuminants, resolve_reflectances
from spectral_jax.filters import extent_to_radius


@pytest.fixture(scope="module")
def data():
    _, ill = resolve_illuminants(["FL2"])
    _, refl = resolve_reflectances("ohta24")
    return np.asarray(ill, np.float64), np.asarray(refl, np.float64)


def _mean(data, dtype, kind, radius, name, fixed):
    ill, refl = (a.astype(dtype) for a in data)

    def f(v):
        filt = {"kind": kind, "radius": radius, **fixed, name: v}
        return jnp.mean(sj.evaluate("PS", 16, ill, refl, filter=filt))

    return f


def _grad(data, dtype, kind, radius, name, value, fixed):
    f = _mean(data, dtype, kind, radius, name, fixed)
    return float(jax.grad(f)(jnp.asarray(value, dtype)))


def _check(data, kind, radius, name, value, fixed, rel, fd_step):
    g64 = _grad(data, np.float64, kind, radius, name, value, fixed)
    f64 = _mean(data, np.float64, kind, radius, name, fixed)
    # second-order one-sided difference: α = 1e-6 is the domain's lower end
    f0, f1, f2 = (float(f64(value + k * fd_step)) for k in range(3))
    fd = (-3 * f0 + 4 * f1 - f2) / (2 * fd_step)
    np.testing.assert_allclose(g64, fd, rtol=1e-5)  # float64 is the reference
    g32 = _grad(data, np.float32, kind, radius, name, value, fixed)
    assert abs(g32 - g64) <= rel * abs(g64), (kind, name, value, g32, g64)


@pytest.mark.parametrize(
    "alpha",
    [1e-6, pytest.param(1e-5, marks=pytest.mark.slow), pytest.param(1e-3, marks=pytest.mark.slow)],
)
def test_gaussian_small_alpha_float32_gradient(data, alpha):
    _check(data, "gaussian", 2.0, "alpha", alpha, {}, 1e-3, alpha * 1e-2)


@pytest.mark.slow
@pytest.mark.parametrize("b", [2.5, 2.9, 2.97])
def test_mitchell_near_a_vanishing_weight_sum_float32_gradient(data, b):
    radius = float(extent_to_radius(3, 16))
    _check(data, "mitchell", radius, "b", b, {"c": 1.0}, 1e-2, 1e-5)

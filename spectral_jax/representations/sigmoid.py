"""SIGMOID-3: the sigmoid of a quadratic (Jakob & Hanika 2019; SPEC §3).

R̂(λ) = ½ + z/(2√(1 + z²)), z = c₀x² + c₁x + c₂, x = (λ − 380)/400: the RGB-asset spectrum
of Mitsuba 3 and pbrt-v4. Encode: per reflectance, (c₀, c₁, c₂) fitted so that the CIELAB
of R̂ under the fit's illuminant (D65, white D65, SPEC §1 sums) equals the reflectance's —
a damped Gauss–Newton (Levenberg–Marquardt) in ``lax.fori_loop``, vmapped over spectra and
over several starts (the inverse sigmoid's least-squares quadratic, its half and double,
and the mean's constant), the start with the smallest residual kept. The fit residual (ΔE00
under the fit's illuminant) is :meth:`SigmoidQuadratic.fit`'s second result.

Gradients with respect to the reflectance flow through one Newton step at the fitted
coefficients (the implicit-function gradient −J⁻¹ ∂r/∂R at a zero residual), not through
the iterations, whose value is kept.

References
----------
W. Jakob, J. Hanika (2019), "A low-dimensional function space for efficient spectral
upsampling", Computer Graphics Forum 38(2), 147–155.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .._grid import WAVELENGTHS
from ..colorimetry import ciede2000, xyz_to_lab
from ..datasets import cmfs, illuminant
from ._base import Representation
from ._options import SigmoidOptions

#: x = (λ − 380)/400 on the dense grid.
_X = (WAVELENGTHS - 380.0) / 400.0
#: Levenberg–Marquardt damping: start, floor, ceiling.
_MU0, _MU_MIN, _MU_MAX = 1e-3, 1e-12, 1e12


def sigmoid_spectrum(coeffs: ArrayLike) -> jax.Array:
    """R̂ (..., 81) of coefficients (..., 3) on the dense grid."""
    c = jnp.asarray(coeffs)
    x = jnp.asarray(_X, c.dtype).reshape((1,) * (c.ndim - 1) + (-1,))
    z = c[..., :1] * x * x + c[..., 1:2] * x + c[..., 2:3]
    return sigmoid(z)


def sigmoid(z: ArrayLike) -> jax.Array:
    """½ + z/(2√(1 + z²)) without overflow: for |z| > 1 as ½ + sign(z)/(2√(1 + 1/z²))."""
    z = jnp.asarray(z)
    big = jnp.abs(z) > 1
    zb = jnp.where(big, z, 1.0)
    zs = jnp.where(big, 0.0, z)
    far = jnp.sign(zb) / jnp.sqrt(1.0 + 1.0 / (zb * zb))
    near = zs / jnp.sqrt(1.0 + zs * zs)
    return 0.5 + 0.5 * jnp.where(big, far, near)


def _inverse_sigmoid(r):
    """z with sigmoid(z) = r for r in (0, 1): (2r − 1)/√(1 − (2r − 1)²)."""
    u = 2.0 * r - 1.0
    return u / jnp.sqrt(1.0 - u * u)


class _Fit:
    """CIELAB under one illuminant as the fit's target (constants in a dtype)."""

    def __init__(self, name: str, dtype):
        s = np.asarray(illuminant(name), dtype=np.float64)
        c = np.asarray(cmfs(), dtype=np.float64)
        k = 100.0 / (s @ c[:, 1])
        self.weights = jnp.asarray(k * s[:, None] * c, dtype)  # (81, 3)
        self.white = jnp.asarray(k * (s @ c), dtype)

    def lab(self, spectra):
        return xyz_to_lab(spectra @ self.weights, self.white)

    def residual(self, coeffs, target):
        return self.lab(sigmoid_spectrum(coeffs)) - target


def _lm(fit: _Fit, start, target, iterations: int):
    """Levenberg–Marquardt from ``start`` (3,) towards Lab ``target`` (3,) → (c, cost)."""
    dtype = start.dtype
    eye = jnp.eye(3, dtype=dtype)

    def cost_of(c):
        r = fit.residual(c, target)
        v = jnp.sum(r * r)
        return jnp.where(jnp.isfinite(v), v, jnp.inf)

    def body(_, carry):
        c, mu, cost = carry
        r = fit.residual(c, target)
        jac = jax.jacfwd(fit.residual)(c, target)
        a = jac.T @ jac
        g = jac.T @ r
        scale = jnp.diag(jnp.diag(a)) + jnp.trace(a) * 1e-9 * eye + 1e-30 * eye
        delta = jnp.linalg.solve(a + mu * scale, -g)
        delta = jnp.where(jnp.all(jnp.isfinite(delta)), delta, 0.0)
        trial = c + delta
        new = cost_of(trial)
        better = new < cost
        c = jnp.where(better, trial, c)
        mu = jnp.clip(jnp.where(better, mu / 3.0, mu * 4.0), _MU_MIN, _MU_MAX)
        return c, mu, jnp.where(better, new, cost)

    init = (start, jnp.asarray(_MU0, dtype), cost_of(start))
    c, _, cost = jax.lax.fori_loop(0, iterations, body, init)
    return c, cost


def _starts(spectra, count: int):
    """(…, count, 3) starting coefficients: the least-squares quadratic through the inverse
    sigmoid of the (clipped) reflectance, its half and double, and the mean's constant."""
    dtype = spectra.dtype
    r = jnp.clip(spectra, 0.02, 0.98)
    z = _inverse_sigmoid(r)
    x = np.asarray(_X)
    design = np.stack([x * x, x, np.ones_like(x)], axis=1)
    pinv = jnp.asarray(np.linalg.pinv(design), dtype)  # (3, 81)
    lsq = z @ pinv.T
    mean = jnp.zeros_like(lsq).at[..., 2].set(_inverse_sigmoid(jnp.mean(r, axis=-1)))
    zero = jnp.zeros_like(lsq)
    pool = [lsq, mean, 0.5 * lsq, 2.0 * lsq, zero]
    pool += [s * lsq for s in (0.25, 1.5, 3.0, 4.0)]
    while len(pool) < count:
        pool.append(pool[len(pool) % 9] * (1.0 + 0.1 * len(pool)))
    return jnp.stack(pool[:count], axis=-2)


def fit_sigmoid(
    spectra: ArrayLike, fit: str = "D65", starts: int = 4, iterations: int = 60
) -> tuple[jax.Array, jax.Array]:
    """(coefficients (..., 3), residual ΔE00 (...)) of the sigmoid fitted to ``spectra``
    (..., 81) so that its CIELAB under ``fit`` matches theirs (see the module docstring)."""
    spectra = jnp.asarray(spectra)
    spectra = spectra.astype(jnp.result_type(spectra, jnp.float32))
    batch = spectra.shape[:-1]
    flat = spectra.reshape(-1, 81)
    f = _Fit(fit, flat.dtype)
    target = f.lab(flat)  # (K, 3), differentiable in the spectra
    fixed = jax.lax.stop_gradient(target)
    begin = jax.lax.stop_gradient(_starts(flat, starts))

    def one(starts_k, target_k):
        cs, costs = jax.vmap(lambda s: _lm(f, s, target_k, iterations))(starts_k)
        best = jnp.argmin(costs)
        return cs[best]

    c = jax.lax.stop_gradient(jax.vmap(one)(begin, fixed))

    # one Newton step at the fit: value unchanged, gradient −J⁻¹ ∂r/∂R (implicit function)
    def newton(ck, tk):
        r = f.residual(ck, tk)
        jac = jax.lax.stop_gradient(jax.jacfwd(f.residual)(ck, jax.lax.stop_gradient(tk)))
        a = jac.T @ jac
        eye = jnp.eye(3, dtype=ck.dtype)
        delta = jnp.linalg.solve(a + (jnp.trace(a) * 1e-9 + 1e-30) * eye, -(jac.T @ r))
        delta = jnp.where(jnp.all(jnp.isfinite(delta)), delta, 0.0)
        return delta - jax.lax.stop_gradient(delta)

    c = c + jax.vmap(newton)(c, target)
    residual = ciede2000(fixed, f.lab(sigmoid_spectrum(jax.lax.stop_gradient(c))))
    return c.reshape(*batch, 3), residual.reshape(batch)


def _lab_starts(lab, dtype):
    """(…, 9, 3) starts for a CIELAB target without a spectrum: the constant of its
    lightness, and bumps (peaked at the blue, green and red ends, two widths) and slopes
    (rising, falling) around it — the shapes an in-gamut colour's sigmoid takes."""
    y = jnp.clip(
        jnp.where(lab[..., 0] > 8.0, ((lab[..., 0] + 16.0) / 116.0) ** 3, 0.05), 0.02, 0.98
    )
    c = _inverse_sigmoid(y)
    zero = jnp.zeros_like(c)
    pool = [jnp.stack([zero, zero, c], axis=-1)]
    for k in (12.0, 40.0):
        for x0 in (0.1, 0.45, 0.8):
            pool.append(jnp.stack([zero - k, zero + 2 * k * x0, c - k * x0 * x0 + k / 8], -1))
    for slope in (8.0, -8.0):
        pool.append(jnp.stack([zero, zero + slope, c - slope / 2], axis=-1))
    return jnp.stack(pool, axis=-2).astype(dtype)


def fit_sigmoid_lab(
    lab: ArrayLike, fit: str = "D65", iterations: int = 100
) -> tuple[jax.Array, jax.Array]:
    """(coefficients (..., 3), residual ΔE00 (...)) of the sigmoid whose CIELAB under
    ``fit`` (white ``fit``, SPEC §1 sums) matches the target ``lab`` (..., 3) — e.g. an RGB
    asset's colour, as Mitsuba 3 and pbrt-v4 tabulate it (Jakob & Hanika 2019). The same
    Levenberg–Marquardt as :func:`fit_sigmoid`, from the starts of a colour without a
    spectrum (the lightness's constant, bumps and slopes); no gradient flows."""
    lab = jnp.asarray(lab)
    lab = jax.lax.stop_gradient(lab.astype(jnp.result_type(lab, jnp.float32)))
    batch = lab.shape[:-1]
    flat = lab.reshape(-1, 3)
    f = _Fit(fit, flat.dtype)
    begin = _lab_starts(flat, flat.dtype)

    def one(starts_k, target_k):
        cs, costs = jax.vmap(lambda s: _lm(f, s, target_k, iterations))(starts_k)
        return cs[jnp.argmin(costs)]

    c = jax.vmap(one)(begin, flat)
    residual = ciede2000(flat, f.lab(sigmoid_spectrum(c)))
    return c.reshape(*batch, 3), residual.reshape(batch)


@dataclasses.dataclass(frozen=True)
class SigmoidQuadratic(SigmoidOptions, Representation):
    """SIGMOID-3 (see the module docstring): lights stay dense (``lights="dense"``)."""

    def fit_spectra(self, spectra: ArrayLike) -> tuple[jax.Array, jax.Array]:
        """(coefficients (..., 3), fit residual ΔE00 under :attr:`fit_illuminant` (...))."""
        return fit_sigmoid(spectra, self.fit_illuminant, int(self.starts), int(self.iterations))

    def encode(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> jax.Array:
        return self.fit_spectra(spectra)[0]

    def reconstruct(self, coeffs: jax.Array, state: Any = None) -> jax.Array:
        return sigmoid_spectrum(coeffs)

    def to_xyz(self, coeffs: jax.Array, state: Any = None) -> jax.Array:
        from ._base import dense_to_xyz

        return dense_to_xyz(self.reconstruct(coeffs, state))

    def multiply(self, a, b, state=None):
        raise NotImplementedError("SIGMOID keeps the lights dense: products are formed densely")

    @property
    def ops_to_xyz(self) -> int:
        # the quadratic and the sigmoid at 81 nodes, then the dense sum
        return 81 * 6 + 3 * 81

"""MESE-n: the bounded maximum-entropy spectral estimate (Peters et al. 2019; SPEC §3).

Encode: the reflectance, clipped to [0, 1], as a function g of the phase φ(λ) — a warp
piecewise linear through 9 knots at 380, 430, …, 780 nm from φ(380) = −π to φ(780) = 0
(default linear) — with g linear in φ between the dense nodes; stored are the n real
trigonometric moments ``c_j = (1/π) ∫₋π⁰ g(φ) cos(jφ) dφ``, j = 0…n−1, integrated exactly
over each linear piece.

Reconstruct (m = n − 1): exponential moments γ, the Toeplitz system T q = e₀ solved by the
Levinson recursion, the autocorrelation of q and the Lagrange multipliers λ in closed form;
``ĝ(φ) = arctan(Re λ₀ + 2 Σ_l Re(λ_l e^{−ilφ}))/π + ½`` at the dense nodes' phases. ĝ
reproduces the moments exactly and stays in [0, 1]. Every loop is a ``lax.fori_loop`` over
complex arrays, so values and gradients are traced (the warp is a parameter: a learned warp
never recompiles).

Degenerate moments: g ≡ 0 or g ≡ 1 lies on the boundary of the moment space (T₀₀ = 0, the
estimate is the constant itself; within √eps of it the higher moments are rounding noise);
a numerically singular recursion order (prediction error Π(1 − |ε|²) ≤ √eps/10: a narrow
band, a sharp 0/1 step; below it the solution keeps less than half the working digits) ends
the recursion at the last sound order. Both are guarded with the double-``where`` pattern,
so values and gradients stay finite. The built-in sets meet neither, so the guards leave
their figures untouched.

References
----------
C. Peters, S. Merzbach, J. Hanika, C. Dachsbacher (2019), "Using moments to represent
bounded signals for spectral rendering", ACM Transactions on Graphics 38(4), 136.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .._grid import WAVELENGTHS
from ._base import Representation
from ._options import MeseOptions

#: The warp's knots (nm): 380, 430, …, 780.
WARP_KNOTS = np.linspace(380.0, 780.0, 9)
WARP_KNOTS.setflags(write=False)


def linear_warp() -> np.ndarray:
    """The default warp's 9 knot phases: φ = π(λ − 380)/400 − π."""
    w = np.pi * (WARP_KNOTS - 380.0) / 400.0 - np.pi
    w.setflags(write=False)
    return w


def _complex_dtype(dtype):
    return jnp.complex128 if jnp.dtype(dtype) == jnp.float64 else jnp.complex64


def _guard(x, floor):
    """``x`` where ``x > floor``, else 1 (the double-where's safe operand) and the mask."""
    ok = x > floor
    return jnp.where(ok, x, 1.0), ok


def node_phases(warp: ArrayLike, dtype=None) -> jax.Array:
    """φ at the 81 dense nodes (81,) from the 9 knot phases (piecewise linear in λ)."""
    warp = jnp.asarray(warp, dtype)
    return jnp.interp(
        jnp.asarray(WAVELENGTHS, warp.dtype), jnp.asarray(WARP_KNOTS, warp.dtype), warp
    )


def trigonometric_moments(g: ArrayLike, phases: ArrayLike, n: int) -> jax.Array:
    """``c_j = (1/π) ∫ g cos(jφ) dφ`` (..., n) of g (..., 81) linear in φ between ``phases``
    (81,), exact per piece: ∫ₐᵇ g cos(jφ) = [g sin(jφ)/j]ₐᵇ + s [cos(jφ)/j²]ₐᵇ (s the slope)."""
    g = jnp.asarray(g)
    phases = jnp.asarray(phases, g.dtype)
    a, b = phases[None, :-1], phases[None, 1:]
    ga, gb = g[..., :-1], g[..., 1:]
    width = phases[1:] - phases[:-1]
    safe_w, ok = _guard(width, 0.0)
    shape = (1,) * (g.ndim - 1) + (-1,)
    slope = jnp.where(ok.reshape(shape), (gb - ga) / safe_w.reshape(shape), 0.0)
    j = jnp.arange(1, n, dtype=g.dtype)[:, None]  # (n-1, 1)
    sin_b, sin_a = jnp.sin(j * b), jnp.sin(j * a)
    cos_b, cos_a = jnp.cos(j * b), jnp.cos(j * a)
    # (..., n-1): Σ over pieces
    first = jnp.einsum("...p,jp->...j", gb, sin_b / j) - jnp.einsum("...p,jp->...j", ga, sin_a / j)
    second = jnp.einsum("...p,jp->...j", slope, (cos_b - cos_a) / j**2)
    c0 = jnp.sum(width.reshape(shape) * (ga + gb) / 2, axis=-1, keepdims=True)
    return jnp.concatenate([c0, first + second], axis=-1) / jnp.pi


def _exponential_moments(c: jax.Array) -> jax.Array:
    """γ (n,) complex of one moment vector c (n,): γ₀ = e^{iπ(c₀−½)}/(4π),
    γ_l = (2πi/l) Σ_{j<l} (l − j) γ_j c_{l−j}."""
    n = c.shape[0]
    cdt = _complex_dtype(c.dtype)
    idx = jnp.arange(n)
    gamma0 = jnp.exp(1j * jnp.pi * (c[0] - 0.5)).astype(cdt) / (4 * jnp.pi)
    gamma = jnp.zeros(n, cdt).at[0].set(gamma0)

    def step(l, gamma):
        lag = jnp.clip(l - idx, 0, n - 1)
        terms = jnp.where(idx < l, (l - idx) * gamma * c[lag], 0.0)
        return gamma.at[l].set(2j * jnp.pi / l * jnp.sum(terms))

    return jax.lax.fori_loop(1, n, step, gamma)


def _levinson(t: jax.Array, floor, bound) -> jax.Array:
    """q (n,) with T q = e₀ for the Hermitian Toeplitz T of first column ``t`` (t₀ real > 0,
    guarded by the caller): q ← (q̃ − ε·J q̃*)/(1 − |ε|²) per order, ε = Σ_c t_{j−c} q_c.

    P_j = Π (1 − |ε_i|²) is the order-j prediction error relative to t₀ (1/P bounds T's
    condition from below). An order with P_j ≤ ``floor`` — T numerically singular: the
    moments of a narrow band or a sharp 0/1 step lie on the boundary of the moment space to
    working precision, and the solution's rounding error grows as eps/P — or whose solution
    would exceed ``bound`` (its autocorrelation would overflow) ends the recursion: q stays
    the solution of the last sound order, and the estimate is that order's MESE (it matches
    the moments up to that order)."""
    n = t.shape[0]
    idx = jnp.arange(n)
    real = jnp.real(t).dtype
    q = jnp.zeros(n, t.dtype).at[0].set(1.0 / t[0])

    def step(j, carry):
        q, error, alive = carry
        lag = jnp.clip(j - idx, 0, n - 1)
        eps = jnp.sum(jnp.where(idx < j, t[lag] * q, 0.0))
        flipped = jnp.where((idx >= 1) & (idx <= j), jnp.conj(q[lag]), 0.0)
        denom = 1.0 - jnp.real(eps * jnp.conj(eps))
        new_error = error * denom
        sound = new_error > floor  # P ≤ 1, so denom > floor too
        new = (q - eps * flipped) / jnp.where(sound, denom, 1.0)
        sound = alive & sound & (jnp.max(jnp.abs(new)) < bound)
        return jnp.where(sound, new, q), jnp.where(sound, new_error, error), sound

    init = (q, jnp.ones((), real), jnp.asarray(True))
    q, _, _ = jax.lax.fori_loop(1, n, step, init)
    return q


def lagrange_multipliers(c: ArrayLike) -> tuple[jax.Array, jax.Array]:
    """(λ (..., n) complex, ok (...) bool) of moments c (..., n): λ_l = Σ_k γ_k a_{k+l}/(πi q₀)
    with a the autocorrelation of the Levinson solution q. ``ok`` is False where the moments
    are degenerate (g ≡ 0 or ≡ 1: T₀₀ = 2 Re γ₀/(2π) ≈ 0); λ is finite there (a safe
    substitute) and :func:`evaluate_mese` returns the constant c₀ instead."""
    c = jnp.asarray(c)
    c = c.astype(jnp.result_type(c, jnp.float32))
    batch = c.shape[:-1]
    flat = c.reshape(-1, c.shape[-1])
    eps = jnp.finfo(c.dtype).eps
    # T₀₀ = sin(π c₀)/(4π²): within √eps of c₀ = 0 or 1 the higher moments are rounding
    # noise of the same order as T₀₀, and the estimate is the constant c₀
    tol = float(np.sqrt(eps))
    tau_floor = np.sin(np.pi * tol) / (4 * np.pi**2)
    # |q|² enters the autocorrelation: keep it well inside the dtype's range
    bound = float(jnp.finfo(c.dtype).max) ** 0.25

    def one(cv):
        n = cv.shape[0]
        gamma = _exponential_moments(cv)
        tau = gamma / (2 * jnp.pi)
        t0, ok = _guard(2 * jnp.real(tau[0]), tau_floor)
        ok = ok & (cv[0] > tol) & (cv[0] < 1.0 - tol)
        # a degenerate spectrum runs on the moments of g ≡ ½ (finite, discarded)
        tau = jnp.where(ok, tau.at[0].set(t0.astype(tau.dtype)), jnp.zeros_like(tau).at[0].set(0.5))
        gamma = jnp.where(ok, gamma, jnp.zeros_like(gamma).at[0].set(1 / (4 * jnp.pi)))
        q = _levinson(tau, tol / 10, bound)
        idx = jnp.arange(n)
        # a_k = Σ_j conj(q_{j+k}) q_j
        shift = idx[None, :] + idx[:, None]  # [k, j] → j + k
        qs = jnp.where(shift < n, q[jnp.clip(shift, 0, n - 1)], 0.0)
        a = jnp.sum(jnp.conj(qs) * q[None, :], axis=1)
        ga = jnp.where(shift < n, a[jnp.clip(shift, 0, n - 1)], 0.0)  # [l, k] → a_{k+l}
        lam = jnp.sum(gamma[None, :] * ga, axis=1) / (jnp.pi * 1j * q[0])
        return lam, ok

    lam, ok = jax.vmap(one)(flat)
    return lam.reshape(*batch, -1), ok.reshape(batch)


def evaluate_mese(lam: ArrayLike, ok: ArrayLike, c0: ArrayLike, phases: ArrayLike) -> jax.Array:
    """ĝ (..., P) at phases (P,): arctan(Re λ₀ + 2 Σ_{l≥1} Re(λ_l e^{−ilφ}))/π + ½ (where
    ``ok``), else the clipped constant c₀."""
    lam = jnp.asarray(lam)
    real = jnp.real(lam).dtype
    phases = jnp.asarray(phases, real)
    l_idx = jnp.arange(1, lam.shape[-1], dtype=real)
    arg = -l_idx[:, None] * phases[None, :]  # (m, P)
    series = jnp.einsum("...l,lp->...p", jnp.real(lam[..., 1:]), jnp.cos(arg)) - jnp.einsum(
        "...l,lp->...p", jnp.imag(lam[..., 1:]), jnp.sin(arg)
    )
    g = jnp.arctan(jnp.real(lam[..., :1]) + 2 * series) / jnp.pi + 0.5
    constant = jnp.clip(jnp.asarray(c0, real), 0.0, 1.0)[..., None]
    return jnp.where(jnp.asarray(ok)[..., None], g, constant)


def unbounded_mese(c: ArrayLike, phases: ArrayLike) -> jax.Array:
    """The unbounded MESE (Burg's maximum-entropy density; Peters et al. 2019 §3) of
    non-negative signals from their moments c (..., n) — the same ``c_j = (1/π)∫₋π⁰ g
    cos(jφ) dφ`` of :func:`trigonometric_moments` — at ``phases`` (P,) → (..., P):
    ``ĝ(φ) = q₀ / |Σ_k q_k e^{ikφ}|²`` with T q = e₀ for the Toeplitz matrix of c (Levinson,
    ended at the last sound order as for the bounded estimate). ĝ > 0 and reproduces c.
    A zero signal (c₀ ≈ 0) reconstructs as 0."""
    c = jnp.asarray(c)
    c = c.astype(jnp.result_type(c, jnp.float32))
    real = c.dtype
    batch = c.shape[:-1]
    flat = c.reshape(-1, c.shape[-1])
    eps = jnp.finfo(real).eps
    bound = float(jnp.finfo(real).max) ** 0.25
    cdt = _complex_dtype(real)
    phases = jnp.asarray(phases, real)

    def one(cv):
        scale = jnp.abs(cv[0])
        safe, ok = _guard(scale, jnp.finfo(real).tiny / eps)
        # normalised to c₀ = 1 (the estimate is homogeneous of degree 1 in c)
        t = jnp.where(ok, cv / safe, jnp.zeros_like(cv).at[0].set(1.0)).astype(cdt)
        q = _levinson(t, float(np.sqrt(eps)) / 10, bound)
        k = jnp.arange(cv.shape[0], dtype=real)
        poly = jnp.exp(1j * k[:, None] * phases[None, :]).astype(cdt)  # (n, P)
        a = q @ poly
        mag = jnp.real(a * jnp.conj(a))
        safe_mag, pos = _guard(mag, jnp.finfo(real).tiny)
        g = jnp.where(pos, jnp.real(q[0]) / safe_mag, 0.0)
        return jnp.where(ok, g * safe, 0.0)

    return jax.vmap(one)(flat).reshape(*batch, phases.shape[0])


@dataclasses.dataclass(frozen=True)
class BoundedMese(MeseOptions, Representation):
    """MESE-n (see the module docstring). ``params["warp"]``: the 9 knot phases (traced;
    default :func:`linear_warp`). Lights dense (default) or, with ``lights="sampled"``,
    stored as n moments of their own and reconstructed by the unbounded MESE
    (:func:`unbounded_mese`); the product is formed on the dense grid."""

    def warp(self, params: dict | None, dtype) -> jax.Array:
        w = (params or {}).get("warp")
        return jnp.asarray(linear_warp() if w is None else w, dtype)

    def bind(self, params: dict | None, state: Any = None) -> dict:
        leaves = jax.tree.leaves(params or {})
        dtype = jnp.result_type(*leaves, jnp.float32) if leaves else jnp.result_type(float)
        return {"phases": node_phases(self.warp(params, dtype))}

    def _phases(self, params, state, dtype):
        if state:
            return state["phases"].astype(dtype)
        return node_phases(self.warp(params, dtype))

    def encode(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> jax.Array:
        """Moments of the reflectances clipped to [0, 1]."""
        spectra = jnp.asarray(spectra)
        dtype = jnp.result_type(spectra, jnp.float32)
        g = jnp.clip(spectra.astype(dtype), 0.0, 1.0)
        return trigonometric_moments(g, self._phases(params, state, dtype), self.samples)

    def encode_illuminants(
        self, spectra: ArrayLike, params: dict | None = None, state: Any = None
    ) -> tuple[jax.Array]:
        """Lights sampled: the moments of the (non-negative part of the) lights, tagged as
        a 1-tuple so products know which estimate each side takes."""
        spectra = jnp.asarray(spectra)
        dtype = jnp.result_type(spectra, jnp.float32)
        g = jnp.maximum(spectra.astype(dtype), 0.0)
        return (trigonometric_moments(g, self._phases(params, state, dtype), self.samples),)

    def reconstruct(self, coeffs: jax.Array, state: Any = None) -> jax.Array:
        """Bounded MESE of reflectance moments at the dense nodes' phases."""
        phases = self._phases(None, state, coeffs.dtype)
        lam, ok = lagrange_multipliers(coeffs)
        return evaluate_mese(lam, ok, coeffs[..., 0], phases).astype(coeffs.dtype)

    def reconstruct_light(self, coeffs: tuple[jax.Array], state: Any = None) -> jax.Array:
        """Unbounded MESE of light moments at the dense nodes' phases."""
        (c,) = coeffs
        return unbounded_mese(c, self._phases(None, state, c.dtype)).astype(c.dtype)

    def _dense(self, coeffs, state):
        if isinstance(coeffs, tuple):
            return self.reconstruct_light(coeffs, state)
        return self.reconstruct(coeffs, state)

    def to_xyz(self, coeffs, state: Any = None) -> jax.Array:
        from ._base import dense_to_xyz

        return dense_to_xyz(self._dense(coeffs, state))

    def product_xyz(self, a, b, state: Any = None) -> jax.Array:
        """Σ Ŝ·R̂·x̄ȳz̄ on the dense grid of the two reconstructions (broadcasting)."""
        from ._base import dense_to_xyz

        return dense_to_xyz(self._dense(a, state) * self._dense(b, state))

    def multiply(self, a, b, state=None):
        raise NotImplementedError("MESE forms products on the dense grid (product_xyz)")

    @property
    def ops_to_xyz(self) -> int:
        # reconstruction (Levinson m², autocorrelation, multipliers) + 81 evaluations
        return 3 * self.n**2 + 81 * (2 * self.n + 1) + 3 * 81

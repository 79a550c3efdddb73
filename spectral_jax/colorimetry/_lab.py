"""CIE 1976 L*a*b* from CIE XYZ, in pure JAX (jit / vmap / grad safe)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

# CIE 1976 constants: δ = 6/29; f(t) = cbrt(t) for t > δ³, else t / (3 δ²) + 4/29.
_DELTA = 6.0 / 29.0
_T_THRESHOLD = _DELTA**3  # (24/116)^3 = 216/24389
_LINEAR_SLOPE = 1.0 / (3.0 * _DELTA**2)  # 841/108
_LINEAR_OFFSET = 4.0 / 29.0  # 16/116
#: |XYZ / white| is clamped at this fraction of the dtype's largest value (float32: 3.4e25,
#: float64: 1.8e295), so L*a*b* (≤ ~4e3 times it) and CIEDE2000 of it stay finite.
_T_MAX_FRACTION = 1e-13


@jax.custom_jvp
def _cbrt_positive(t):
    """Cube root of t > 0 as exp(log(t) / 3) refined by one Newton step.

    XLA's ``cbrt`` costs about as much as an atan2 on CPU; exp + log + one Newton step
    y ← (2 y + t / y²) / 3 cost less and give the cube root to rounding (the step squares
    the ~1e-16 relative error of the exp-log estimate). Autodiff through it gives
    d/dt = 1 / (3 y²) at y³ = t.
    """
    y = jnp.exp(jnp.log(t) * (1.0 / 3.0))
    return (2.0 * y + t / (y * y)) * (1.0 / 3.0)


@_cbrt_positive.defjvp
def _cbrt_positive_jvp(primals, tangents):
    """d t^(1/3) = dt / (3 y²), y = t^(1/3) (t > 0 here): written out, not differentiated
    through the exp-log estimate and the Newton step (a smaller program to compile)."""
    (t,), (dt,) = primals, tangents
    y = _cbrt_positive(t)
    return y, dt / (3.0 * y * y)


def _f(t):
    """CIE piecewise f(t), with values and gradients finite for every real t.

    Double-``where``: the cube root only ever sees arguments above the threshold (others are
    replaced by 1.0), so neither its value nor its gradient (infinite at 0) leaks into the
    linear branch used for t <= δ³ (black, negatives). NaN takes the linear branch and
    propagates.
    """
    above = t > _T_THRESHOLD
    t_safe = jnp.where(above, t, 1.0)
    return jnp.where(above, _cbrt_positive(t_safe), t * _LINEAR_SLOPE + _LINEAR_OFFSET)


def xyz_to_lab(xyz: ArrayLike, white: ArrayLike) -> jax.Array:
    """CIE 1976 L*a*b* of XYZ (..., 3) relative to a reference white (..., 3).

    ``xyz`` and ``white`` are on the same scale (conventionally Y_white = 100) and broadcast
    against each other over the leading axes; the result is (..., 3) = (L*, a*, b*) with
    L* in [0, 100] for 0 <= Y <= Y_white. Only the ratios ``xyz / white`` matter, so this
    equals ``colour.XYZ_to_Lab(xyz / white[..., 1:2], colour.XYZ_to_xy(white))``.

    Values and gradients are finite for every finite input, including black (XYZ = 0) and
    negative XYZ (which resampling filters with negative lobes can produce): those fall on
    the linear branch of f. Ratios |XYZ / white| beyond 1e-13 of the dtype's largest value
    (3.4e25 in float32) are clamped there, where no Lab value would be representable. A
    zero white component is invalid; there the ratio is taken as 0 (rather than inf / NaN)
    so gradients stay finite. NaN in ``xyz`` (or ``white``)
    propagates to the affected outputs. The dtype follows the inputs (float32 stays
    float32).
    """
    xyz = jnp.asarray(xyz)
    white = jnp.asarray(white)
    dtype = jnp.result_type(xyz, white, 1.0)
    # leading axes broadcast explicitly (rank promotion is an error in the tests)
    xyz, white = jnp.broadcast_arrays(xyz.astype(dtype), white.astype(dtype))

    white_ok = white != 0
    t = jnp.where(white_ok, xyz / jnp.where(white_ok, white, 1.0), 0.0)
    # beyond ±t_max the Lab values (up to ~4e3·|t| on the linear branch) would leave the
    # float range, or CIEDE2000's; such colours are clamped there (zero gradient beyond)
    t_max = float(jnp.finfo(dtype).max) * _T_MAX_FRACTION
    t = jnp.clip(t, -t_max, t_max)

    fx = _f(t[..., 0])
    fy = _f(t[..., 1])
    fz = _f(t[..., 2])

    L = 116.0 * fy - 16.0
    a = 500.0 * (fx - fy)
    b = 200.0 * (fy - fz)
    return jnp.stack([L, a, b], axis=-1)

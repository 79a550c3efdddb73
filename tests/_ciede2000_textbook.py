"""The textbook (step-by-step) CIEDE2000 form, kept as an independent reference for tests.

This is the implementation spectral_jax shipped before the vector form of
``spectral_jax.colorimetry.ciede2000`` (2 atan2, 2 sin, 4 cos per pair); the tests require
the two to agree to 1e-12 in float64. Original docstring follows.

CIEDE2000 colour difference in pure JAX (jit / vmap / grad safe).

Reference: G. Sharma, W. Wu and E. N. Dalal (2005), "The CIEDE2000 color-difference formula:
Implementation notes, supplementary test data, and mathematical observations", Color Research
and Application 30(1):21–30. The result equals colour-science's
``colour.delta_E(lab1, lab2, method="CIE 2000")`` except exactly at |h1' − h2'| = 180°, see
:func:`ciede2000`.
"""

from __future__ import annotations

import jax.numpy as jnp

_25_POW_7 = 25.0**7


def _safe_sqrt(x):
    """sqrt with a finite (zero) gradient at x == 0; NaN propagates.

    Double-``where``: the sqrt only sees the safe argument 1.0 where x == 0, so its infinite
    derivative there never multiplies a zero cotangent into NaN.
    """
    zero = x == 0
    return jnp.where(zero, 0.0, jnp.sqrt(jnp.where(zero, 1.0, x)))


def _safe_hypot(x, y):
    return _safe_sqrt(x * x + y * y)


def _c7_ratio_sqrt(c):
    """sqrt(C^7 / (C^7 + 25^7)) for C >= 0, written as u^7 / (u^7 + 1) with u = C / 25.

    The scaling keeps u^7 in range for float32; the sqrt is safe at C = 0 (value 0, finite
    gradient).
    """
    u7 = (c / 25.0) ** 7
    return _safe_sqrt(u7 / (u7 + 1.0))


def _hue_degrees(b, a_p, neutral):
    """h' = atan2(b, a') in degrees, in [0, 360); 0 where a' = b = 0 (Sharma's convention).

    atan2 is evaluated at the safe point (b, a') = (0, 1) where the hue is undefined, since
    its gradient there is 0/0.
    """
    h = jnp.degrees(jnp.arctan2(jnp.where(neutral, 0.0, b), jnp.where(neutral, 1.0, a_p)))
    return jnp.where(neutral, 0.0, jnp.mod(h, 360.0))


def ciede2000(lab1, lab2, k_L=1.0, k_C=1.0, k_H=1.0):
    """CIEDE2000 colour difference ΔE00 between CIE L*a*b* colours.

    Implements Sharma, Wu & Dalal (2005), "The CIEDE2000 color-difference formula:
    Implementation notes, supplementary test data, and mathematical observations", Color Res.
    Appl. 30(1):21–30, including their conventions: h' = 0 where a' = b = 0;
    Δh' = 0 and h̄' = h1' + h2' where C1' C2' = 0; Δh' and h̄' wrap by 360° only when
    |h1' − h2'| > 180° (strictly), and h̄' subtracts 360° when h1' + h2' >= 360°.

    Args:
        lab1, lab2: (..., 3) L*a*b* arrays (L* in [0, 100]), broadcast against each other.
        k_L, k_C, k_H: parametric weighting factors (1 under reference conditions; textiles
            use k_L = 2).

    Returns:
        ΔE00 with the broadcast leading shape (...). The dtype follows the inputs (float32
        stays float32; integer input gives the default float dtype).

    Numerics: jit / vmap / grad compatible. Every sqrt, atan2 and branch that meets a
    singular point uses the double-``where`` pattern, so values and gradients (forward and
    reverse) are finite at zero chroma in one or both colours, identical colours (ΔE = 0,
    where the returned gradient is the zero subgradient), black (L* = 0), exactly on the
    |Δh'| = 180° branch and across the hue-mean wrap. NaN input gives NaN output (no
    exception); infinite input gives inf or NaN.

    Exactly antipodal hues (|h1' − h2'| = 180° in exact arithmetic, e.g. Sharma's Table 1
    pairs 10 and 14) are detected exactly, from a1 b2 == b1 a2 (zero cross product; a' =
    (1 + G) a with one G per pair) and a negative dot product, and take Sharma's no-wrap
    branch (|Δh'| <= 180°). Plain floating-point h2' − h1' can land an ulp above 180° there
    and wrongly wrap (as colour-science does for pair 14 on some platforms: 4.7461 instead
    of 4.8045), which changes ΔE by O(1).
    """
    lab1 = jnp.asarray(lab1)
    lab2 = jnp.asarray(lab2)
    dtype = jnp.result_type(lab1, lab2, 1.0)
    lab1 = lab1.astype(dtype)
    lab2 = lab2.astype(dtype)
    L1, a1, b1 = lab1[..., 0], lab1[..., 1], lab1[..., 2]
    L2, a2, b2 = lab2[..., 0], lab2[..., 1], lab2[..., 2]

    # Step 1: C*, G, a', C', h'.
    C1_ab = _safe_hypot(a1, b1)
    C2_ab = _safe_hypot(a2, b2)
    C_bar_ab = 0.5 * (C1_ab + C2_ab)
    G = 0.5 * (1.0 - _c7_ratio_sqrt(C_bar_ab))
    a1_p = (1.0 + G) * a1
    a2_p = (1.0 + G) * a2
    C1_p = _safe_hypot(a1_p, b1)
    C2_p = _safe_hypot(a2_p, b2)
    neutral1 = (a1_p == 0) & (b1 == 0)
    neutral2 = (a2_p == 0) & (b2 == 0)
    h1_p = _hue_degrees(b1, a1_p, neutral1)
    h2_p = _hue_degrees(b2, a2_p, neutral2)

    # Step 2: ΔL', ΔC', Δh', ΔH'.
    dL_p = L2 - L1
    dC_p = C2_p - C1_p
    C_prod = C1_p * C2_p
    any_neutral = C_prod == 0
    dh_raw = h2_p - h1_p
    # Exact antipode test (see docstring): |h1' − h2'| is exactly 180°, not an ulp off.
    # (a1', b1) ∥ (a2', b2) ⟺ a1 b2 = b1 a2, since a' = (1 + G) a with one G per pair. The
    # two products are compared rather than their difference taken, which XLA may contract
    # into an FMA and so turn the exact 0 of an exactly negated / power-of-2-scaled pair
    # into a rounding residual.
    parallel = (a1 * b2) == (b1 * a2)
    opposite = (a1_p * a2_p + b1 * b2) < 0
    antipodal = parallel & opposite & ~any_neutral
    wrap = (jnp.abs(dh_raw) > 180.0) & ~antipodal
    dh_p = jnp.where(
        any_neutral,
        0.0,
        jnp.where(
            antipodal,
            jnp.where(dh_raw >= 0, 180.0, -180.0),
            jnp.where(wrap, jnp.where(dh_raw > 0, dh_raw - 360.0, dh_raw + 360.0), dh_raw),
        ),
    )
    dH_p = 2.0 * _safe_sqrt(C_prod) * jnp.sin(jnp.radians(0.5 * dh_p))

    # Step 3: means L̄', C̄', h̄'.
    L_bar_p = 0.5 * (L1 + L2)
    C_bar_p = 0.5 * (C1_p + C2_p)
    h_sum = h1_p + h2_p
    h_bar_p = jnp.where(
        any_neutral,
        h_sum,
        jnp.where(
            wrap,
            jnp.where(h_sum < 360.0, 0.5 * (h_sum + 360.0), 0.5 * (h_sum - 360.0)),
            0.5 * h_sum,
        ),
    )

    # Step 4: T, Δθ, R_C, S_L, S_C, S_H, R_T and ΔE00.
    T = (
        1.0
        - 0.17 * jnp.cos(jnp.radians(h_bar_p - 30.0))
        + 0.24 * jnp.cos(jnp.radians(2.0 * h_bar_p))
        + 0.32 * jnp.cos(jnp.radians(3.0 * h_bar_p + 6.0))
        - 0.20 * jnp.cos(jnp.radians(4.0 * h_bar_p - 63.0))
    )
    d_theta = 30.0 * jnp.exp(-(((h_bar_p - 275.0) / 25.0) ** 2))
    R_C = 2.0 * _c7_ratio_sqrt(C_bar_p)
    L50_sq = (L_bar_p - 50.0) ** 2
    S_L = 1.0 + 0.015 * L50_sq / jnp.sqrt(20.0 + L50_sq)
    S_C = 1.0 + 0.045 * C_bar_p
    S_H = 1.0 + 0.015 * C_bar_p * T
    R_T = -jnp.sin(jnp.radians(2.0 * d_theta)) * R_C

    tL = dL_p / (k_L * S_L)
    tC = dC_p / (k_C * S_C)
    tH = dH_p / (k_H * S_H)
    s = tL * tL + tC * tC + tH * tH + R_T * tC * tH
    # The quadratic form is positive semi-definite (|R_T| < 2), so s < 0 only by rounding:
    # clamp to 0. s == 0 (identical colours) takes the safe sqrt; NaN propagates.
    pos = s > 0
    return jnp.where(
        pos, jnp.sqrt(jnp.where(pos, s, 1.0)), jnp.where(jnp.isnan(s), s, jnp.zeros_like(s))
    )

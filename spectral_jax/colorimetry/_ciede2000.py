"""CIEDE2000 colour difference in pure JAX (jit / vmap / grad safe), in a vector form.

Reference: G. Sharma, W. Wu and E. N. Dalal (2005), "The CIEDE2000 color-difference formula:
Implementation notes, supplementary test data, and mathematical observations", Color Research
& Application 30(1), 21–30, doi:10.1002/col.20070. The result equals colour-science's
``colour.delta_E(lab1, lab2, method="CIE 2000")`` except exactly at |h1' − h2'| = 180°, see
:func:`ciede2000`.

The textbook form evaluates 2 atan2 (the hues h1', h2'), 2 sin, 4 cos (T) and 1 exp per pair.
Here the hue terms come from the chroma vectors z = (a', b) instead: ΔH' from the chord of
the unit vectors, the mean hue h̄' as the direction of their bisector, and T by angle
addition from (cos h̄', sin h̄'), leaving 1 atan2 (h̄' itself, for Δθ), 1 sin (R_T) and 1 exp
(Δθ) per pair. It equals the textbook form to rounding (≤ 1e-12 in float64 over the test
sets, tests/test_ciede2000.py) and is written so that no intermediate overflows in float32
for chroma up to ~1e30.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

# cos/sin of the phase constants of T (degrees): T = 1 − 0.17 cos(h − 30) + 0.24 cos 2h
# + 0.32 cos(3h + 6) − 0.20 cos(4h − 63).
# (Python floats, so they stay weakly typed and float32 input stays float32.)
_C30, _S30 = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
_C6, _S6 = math.cos(math.radians(6.0)), math.sin(math.radians(6.0))
_C63, _S63 = math.cos(math.radians(63.0)), math.sin(math.radians(63.0))
# Unit vector of 275° (the centre of Δθ's Gaussian).
_C275, _S275 = math.cos(math.radians(275.0)), math.sin(math.radians(275.0))
_C95 = math.cos(math.radians(95.0))
# Components above this are scaled by 2^-64 before squaring in the hypot (float32 safe).
_HYPOT_BIG = 2.0**60
_HYPOT_SCALE = 2.0**-64


# Cephes atan (S. L. Moshier): atan(z) = z + z³ P(z²) / Q(z²) for |z| <= 0.66, accurate to
# ~1 ulp in float64 (and so in float32).
_ATAN_P = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_ATAN_Q = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)
# Taylor coefficients (−1)^k / (2k + 1)! of sin x, k = 1..8: the truncation error on
# |x| <= π/3 is below 3e-17.
_SIN_TAYLOR = tuple((-1.0) ** k / math.factorial(2 * k + 1) for k in range(1, 9))


def _const(value: float, like) -> jax.Array:
    """``value`` in ``like``'s dtype: a ``where`` between two Python floats would be a
    float64 select (under x64) converted per element, in float32 programs too."""
    return jnp.asarray(value, jnp.result_type(like))


@jax.custom_jvp
def _atan2(y, x):
    """atan2(y, x) in radians, (−π, π], for (x, y) != (0, 0), from the Cephes rational atan.

    XLA's CPU atan2 is a slow elementwise operation; this is two divisions and a few FMAs
    and agrees with it to ~4e-16 rad in float64.
    Reduction: t = min/max ∈ [0, 1] (t > 0.66 → (t − 1) / (t + 1), offset π/4), then the
    octant and quadrant by symmetry. The sign follows y (copysign, so −0 → −π like atan2).
    """
    ax, ay = jnp.abs(x), jnp.abs(y)
    mx, mn = jnp.maximum(ax, ay), jnp.minimum(ax, ay)
    big = mn > 0.66 * mx
    z = jnp.where(big, mn - mx, mn) / jnp.where(big, mn + mx, jnp.where(mx == 0, 1.0, mx))
    z2 = z * z
    p, q = _ATAN_P[0], z2 + _ATAN_Q[0]
    for c in _ATAN_P[1:]:
        p = p * z2 + c
    for c in _ATAN_Q[1:]:
        q = q * z2 + c
    a = jnp.where(big, _const(math.pi / 4, z), _const(0.0, z)) + (z + z * z2 * p / q)
    a = jnp.where(ay > ax, math.pi / 2 - a, a)
    a = jnp.where(x < 0, math.pi - a, a)
    return jnp.copysign(a, y)


@_atan2.defjvp
def _atan2_jvp(primals, tangents):
    """d atan2 = (x dy − y dx) / (x² + y²) (0 at the origin): a few operations instead of
    differentiating the rational approximation (a smaller program to compile)."""
    y, x = primals
    dy, dx = tangents
    return _atan2(y, x), (x * dy - y * dx) * _safe_recip(x * x + y * y)


@jax.custom_jvp
def _sin_small(x):
    """sin x for |x| <= π/3 by its Taylor polynomial (Horner in x²; error < 3e-17)."""
    x2 = x * x
    acc = _SIN_TAYLOR[-1]
    for c in reversed(_SIN_TAYLOR[:-1]):
        acc = acc * x2 + c
    return x + x * x2 * acc


@_sin_small.defjvp
def _sin_small_jvp(primals, tangents):
    """d sin x = cos x dx, cos x = sqrt(1 − sin² x) on |x| <= π/3 (where cos x >= 1/2)."""
    (x,), (dx,) = primals, tangents
    s = _sin_small(x)
    return s, jnp.sqrt(1.0 - s * s) * dx


def _safe_sqrt(x):
    """sqrt with a finite (zero) gradient at x == 0; NaN propagates.

    Double-``where``: the sqrt only sees the safe argument 1.0 where x == 0, so its infinite
    derivative there never multiplies a zero cotangent into NaN.
    """
    zero = x == 0
    return jnp.where(zero, 0.0, jnp.sqrt(jnp.where(zero, 1.0, x)))


@jax.custom_jvp
def _safe_hypot(x, y):
    """sqrt(x² + y²) without overflow (components above 2^60 are scaled by the exact power
    of two 2^-64 first) and with a zero gradient at x = y = 0."""
    big = jnp.maximum(jnp.abs(x), jnp.abs(y)) > _HYPOT_BIG
    s = jnp.where(big, _const(_HYPOT_SCALE, x), _const(1.0, x))
    xs, ys = x * s, y * s
    back = jnp.where(big, _const(1.0 / _HYPOT_SCALE, x), _const(1.0, x))  # exact
    return _safe_sqrt(xs * xs + ys * ys) * back


@_safe_hypot.defjvp
def _safe_hypot_jvp(primals, tangents):
    """d|z| = (x dx + y dy) / |z|, and 0 at z = 0 (the zero subgradient): written out, the
    six hypots of a pair differentiate in a few operations each."""
    x, y = primals
    dx, dy = tangents
    h = _safe_hypot(x, y)
    r = _safe_recip(h)
    return h, (x * r) * dx + (y * r) * dy


def _safe_recip(x):
    """1 / x, and 0 (with zero gradient) where x == 0."""
    zero = x == 0
    return jnp.where(zero, 0.0, 1.0 / jnp.where(zero, 1.0, x))


@jax.custom_jvp
def _c7_ratio_sqrt(c):
    """sqrt(C^7 / (C^7 + 25^7)) for C >= 0, overflow-free in float32 up to C ~ 3e38.

    With u = C / 25 the ratio is u^7 / (u^7 + 1) for u <= 1 and 1 / (1 + u^-7) for u > 1, so
    the power never exceeds 1 (double-``where``: each branch only sees its own safe range, so
    neither an overflow nor its NaN gradient leaks in). The sqrt is safe at C = 0 (value 0,
    finite gradient).
    """
    u = c / 25.0
    low = u <= 1.0
    u_lo = jnp.where(low, u, 1.0)
    u_hi = jnp.where(low, 2.0, u)  # 2.0: any safe value > 1
    lo7 = u_lo**7
    hi7 = (1.0 / u_hi) ** 7
    # one division for both branches: u^7 / (u^7 + 1) or 1 / (1 + u^-7)
    return _safe_sqrt(jnp.where(low, lo7, 1.0) / (1.0 + jnp.where(low, lo7, hi7)))


@_c7_ratio_sqrt.defjvp
def _c7_ratio_sqrt_jvp(primals, tangents):
    """d f / dc = 3.5 f / (u (1 + u^7)) / 25 with u = C / 25 (0 at C = 0, where f ~ u^3.5),
    as u^-8 / (1 + u^-7) above u = 1 so that nothing overflows (double-``where``)."""
    (c,), (dc,) = primals, tangents
    f = _c7_ratio_sqrt(c)
    u = c / 25.0
    low = u <= 1.0
    pos = u > 0.0
    u_lo = jnp.where(low & pos, u, 1.0)
    v = 1.0 / jnp.where(low, 2.0, u)
    lo = jnp.where(pos, f / (u_lo * (1.0 + u_lo**7)), 0.0)
    hi = f * v**8 / (1.0 + v**7)
    return f, (3.5 / 25.0) * jnp.where(low, lo, hi) * dc


@jax.custom_jvp
def _sl_term(d):
    """d² / sqrt(20 + d²) for d = |L̄' − 50| >= 0, without overflow of d² (float32 |L̄'| up
    to ~3e38): d / sqrt(1 + 20 / d²) for d > 1 (double-``where``: each branch sees only its
    own range)."""
    big = d > 1.0
    d_hi = jnp.where(big, d, 2.0)
    d_lo = jnp.where(big, 1.0, d)
    lo = d_lo * d_lo
    return jnp.where(big, d_hi / jnp.sqrt(1.0 + 20.0 / (d_hi * d_hi)), lo / jnp.sqrt(20.0 + lo))


@_sl_term.defjvp
def _sl_term_jvp(primals, tangents):
    """d/dd [d² / sqrt(20 + d²)] = d (40 + d²) / (20 + d²)^1.5, written as
    (1 + 40 w) / (1 + 20 w)^1.5 with w = 1/d² for d > 1 (no overflow of d²)."""
    (d,), (dd,) = primals, tangents
    big = d > 1.0
    d_lo = jnp.where(big, 1.0, d)
    w = 1.0 / jnp.where(big, d, 2.0) ** 2
    q_lo = 20.0 + d_lo * d_lo
    q_hi = 1.0 + 20.0 * w
    lo = d_lo * (40.0 + d_lo * d_lo) / (q_lo * jnp.sqrt(q_lo))
    hi = (1.0 + 40.0 * w) / (q_hi * jnp.sqrt(q_hi))
    return _sl_term(d), jnp.where(big, hi, lo) * dd


def _angle_addition_T(c1, s1):
    """T(h̄') from c1 = cos h̄', s1 = sin h̄' by angle addition (no trigonometric calls)."""
    c2 = c1 * c1 - s1 * s1
    s2 = 2.0 * s1 * c1
    c3 = c1 * c2 - s1 * s2
    s3 = s1 * c2 + c1 * s2
    c4 = c2 * c2 - s2 * s2
    s4 = 2.0 * s2 * c2
    return (
        1.0
        - 0.17 * (c1 * _C30 + s1 * _S30)  # cos(h − 30)
        + 0.24 * c2
        + 0.32 * (c3 * _C6 - s3 * _S6)  # cos(3h + 6)
        - 0.20 * (c4 * _C63 + s4 * _S63)  # cos(4h − 63)
    )


def ciede2000(
    lab1: ArrayLike,
    lab2: ArrayLike,
    k_L: ArrayLike = 1.0,
    k_C: ArrayLike = 1.0,
    k_H: ArrayLike = 1.0,
) -> jax.Array:
    """CIEDE2000 colour difference ΔE00 between CIE L*a*b* colours.

    Implements the formula as Sharma, Wu & Dalal (2005) state it, including their
    conventions: h' = 0 where a' = b = 0; Δh' = 0 and h̄' = h1' + h2' where C1' C2' = 0;
    Δh' and h̄' wrap by 360° only when |h1' − h2'| > 180° (strictly), and h̄' subtracts 360°
    when h1' + h2' >= 360°.

    Parameters
    ----------
    lab1, lab2 : array_like
        (..., 3) L*a*b* arrays (L* in [0, 100]), broadcast against each other over the
        leading axes.
    k_L, k_C, k_H : array_like
        Parametric weighting factors (1 under reference conditions; textiles use k_L = 2).

    Returns
    -------
    jax.Array
        ΔE00 with the broadcast leading shape (...). The dtype follows the inputs (float32
        stays float32; integer input gives the default float dtype).

    Notes
    -----
    Vector form (same values as the textbook steps, to rounding): with z_i = (a_i', b_i),
    C_i' = |z_i| and unit vectors u_i = z_i / C_i' (0 for a neutral colour),

    - Sharma's wrapped Δh' always lies in [−180°, 180°], the angle from u1 to u2 along the
      shorter arc, so ΔH' = 2 sqrt(C1' C2') sin(Δh'/2) = sign · sqrt(C1' C2') |u2 − u1|,
      with sign = sign(u1 × u2) (no cancellation: the chord is computed, not 1 − cos);
    - h̄' ≡ h1' + Δh'/2 (mod 360°) in both of Sharma's branches, i.e. the direction of the
      bisector u1 + u2 (taken as sign · rot₋₉₀(u2 − u1) when u1 · u2 < 0, where the sum
      cancels but the chord does not); with one neutral colour the sum is the other's
      direction (Sharma's h̄' = h1' + h2' with h' = 0), with both neutral it is 0;
    - T from cos h̄', sin h̄' by angle addition; Δθ needs h̄' in degrees in [0°, 360°):
      the one atan2.

    Numerics: jit / vmap / grad compatible. Every sqrt, division, atan2 and branch that meets
    a singular point uses the double-``where`` pattern, so values and gradients (forward and
    reverse) are finite at zero chroma in one or both colours, identical colours (ΔE = 0,
    where the returned gradient is the zero subgradient), black (L* = 0), exactly on the
    |Δh'| = 180° branch and across the hue-mean wrap. No intermediate overflows for chroma
    up to ~1e30 in float32 (C^7 is never formed; hypot scales large components). NaN input
    gives NaN output (no exception); infinite input gives inf or NaN.

    Exactly antipodal hues (|h1' − h2'| = 180° in exact arithmetic, e.g. Sharma's Table 1
    pairs 10 and 14) are detected exactly, from a1 b2 == b1 a2 (zero cross product; a' =
    (1 + G) a with one G per pair) and a negative dot product, and take Sharma's no-wrap
    branch (|Δh'| <= 180°): Δh' = +180° when h1' < 180° (b1 > 0, or b1 = 0 and a1 > 0),
    else −180°. Plain floating-point h2' − h1' can land an ulp above 180° there and wrongly
    wrap (as colour-science does for pair 14 on some platforms: 4.7461 instead of 4.8045),
    which changes ΔE by O(1).

    References
    ----------
    G. Sharma, W. Wu and E. N. Dalal (2005), "The CIEDE2000 color-difference formula:
    Implementation notes, supplementary test data, and mathematical observations", Color
    Research & Application 30(1), 21–30. doi:10.1002/col.20070

    Examples
    --------
    Pair 1 of Sharma et al.'s Table 1 (ΔE00 = 2.0425); jit it once and reuse it (an eager
    call dispatches operation by operation):

    >>> delta_e = jax.jit(ciede2000)
    >>> round(float(delta_e([50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485])), 4)
    2.0425
    """
    lab1 = jnp.asarray(lab1)
    lab2 = jnp.asarray(lab2)
    dtype = jnp.result_type(lab1, lab2, 1.0)
    # leading axes broadcast explicitly (rank promotion is an error in the tests)
    lab1, lab2 = jnp.broadcast_arrays(lab1.astype(dtype), lab2.astype(dtype))
    L1, a1, b1 = lab1[..., 0], lab1[..., 1], lab1[..., 2]
    L2, a2, b2 = lab2[..., 0], lab2[..., 1], lab2[..., 2]

    # Step 1: C*, G, a', C'; unit chroma vectors u = (a', b) / C'.
    C1_ab = _safe_hypot(a1, b1)
    C2_ab = _safe_hypot(a2, b2)
    C_bar_ab = 0.5 * (C1_ab + C2_ab)
    G = 0.5 * (1.0 - _c7_ratio_sqrt(C_bar_ab))
    a1_p = (1.0 + G) * a1
    a2_p = (1.0 + G) * a2
    C1_p = _safe_hypot(a1_p, b1)
    C2_p = _safe_hypot(a2_p, b2)
    r1 = _safe_recip(C1_p)
    r2 = _safe_recip(C2_p)
    x1, y1 = a1_p * r1, b1 * r1
    x2, y2 = a2_p * r2, b2 * r2

    # Step 2: ΔL', ΔC', ΔH' (signed chord).
    dL_p = L2 - L1
    dC_p = C2_p - C1_p
    sqrt_C_prod = _safe_sqrt(C1_p) * _safe_sqrt(C2_p)  # C' >= 0; C1' C2' may overflow
    any_neutral = sqrt_C_prod == 0
    # Exact antipode test (see docstring). (a1', b1) ∥ (a2', b2) ⟺ a1 b2 = b1 a2, since
    # a' = (1 + G) a with one G per pair. The two products are compared rather than their
    # difference taken, which XLA may contract into an FMA and so turn the exact 0 of an
    # exactly negated / power-of-2-scaled pair into a rounding residual.
    p1, p2 = a1 * b2, b1 * a2
    opposite = (x1 * x2 + y1 * y2) < 0
    antipodal = (p1 == p2) & opposite & ~any_neutral
    h1_low = (b1 > 0) | ((b1 == 0) & (a1 > 0))  # h1' < 180°
    one = _const(1.0, a1)
    sign = jnp.where(antipodal, jnp.where(h1_low, one, -one), jnp.where(p1 > p2, one, -one))
    # Equal chroma vectors give u1 = u2 exactly; say so explicitly, since XLA may contract
    # a2' r2 − a1' r1 into an FMA and leave a rounding residual (a spurious O(1) gradient of
    # |ΔH'| at identical colours, where the zero subgradient is wanted).
    same = (a1 == a2) & (b1 == b2)
    dx = jnp.where(same, 0.0, x2 - x1)
    dy = jnp.where(same, 0.0, y2 - y1)
    chord = _safe_hypot(dx, dy)  # |u2 − u1| = 2 |sin(Δh'/2)|
    dH_p = jnp.where(any_neutral, 0.0, sign * sqrt_C_prod * chord)

    # Step 3: means L̄', C̄', and h̄' as the bisector direction.
    L_bar_p = 0.5 * (L1 + L2)
    C_bar_p = 0.5 * (C1_p + C2_p)
    mx = jnp.where(opposite, sign * dy, x1 + x2)
    my = jnp.where(opposite, -sign * dx, y1 + y2)
    m_norm = _safe_hypot(mx, my)
    both_neutral = m_norm == 0
    r_m = _safe_recip(m_norm)
    cos_h = jnp.where(both_neutral, 1.0, mx * r_m)
    sin_h = jnp.where(both_neutral, 0.0, my * r_m)

    # Step 4: T, Δθ, R_C, S_L, S_C, S_H, R_T and ΔE00.
    T = _angle_addition_T(cos_h, sin_h)
    # h̄' − 275° from the bisector rotated by −275°: an angle in (−180°, 180°]. Sharma's
    # h̄' is in [0°, 360°), so h̄' − 275° is in [−275°, 85°): for h̄' in [0°, 95°] (decided
    # on the vector, so h̄' = +0 and 360° − ε fall on their own sides) subtract 360°.
    qx = cos_h * _C275 + sin_h * _S275
    qy = sin_h * _C275 - cos_h * _S275
    d275 = jnp.degrees(_atan2(qy, qx))  # qx, qy never both 0 (unit vector)
    first = (sin_h >= 0) & (cos_h >= _C95)
    d275 = jnp.where(first, d275 - 360.0, d275)
    d_theta = 30.0 * jnp.exp(-((d275 / 25.0) ** 2))
    R_C = 2.0 * _c7_ratio_sqrt(C_bar_p)
    S_L = 1.0 + 0.015 * _sl_term(jnp.abs(L_bar_p - 50.0))
    S_C = 1.0 + 0.045 * C_bar_p
    S_H = 1.0 + 0.015 * C_bar_p * T
    R_T = -_sin_small(jnp.radians(2.0 * d_theta)) * R_C  # 2Δθ ∈ [0°, 60°]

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

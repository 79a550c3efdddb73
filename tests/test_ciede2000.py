"""ciede2000: colour-science reference, Sharma et al. (2005) Table 1, float32, NaN, grads."""

import functools

import colour
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _ciede2000_textbook import ciede2000 as _textbook_ciede2000
from jax.test_util import check_grads

from spectral_jax.colorimetry import _ciede2000 as _cd
from spectral_jax.colorimetry import ciede2000

# Compile once, reuse everywhere (keeps the file fast).
de_jit = jax.jit(ciede2000)
de_vmap_jit = jax.jit(jax.vmap(ciede2000))
grad_mean_jit = jax.jit(jax.grad(lambda l1, l2: jnp.mean(ciede2000(l1, l2)), argnums=(0, 1)))


def _jvp_tangent_sum(l1, l2, t1, t2):
    return jax.jvp(lambda x, y: jnp.sum(ciede2000(x, y)), (l1, l2), (t1, t2))[1]


jvp_jit = jax.jit(_jvp_tangent_sum)


def colour_de(lab1, lab2, textiles=False):
    return colour.delta_E(np.asarray(lab1), np.asarray(lab2), method="CIE 2000", textiles=textiles)


# --------------------------------------------------------------------------------------
# Random reference set
# --------------------------------------------------------------------------------------


def _G(c_bar):
    c7 = c_bar**7
    return 0.5 * (1.0 - np.sqrt(c7 / (c7 + 25.0**7)))


def _hue_p(a, b, G):
    """Sharma's h' (degrees, [0, 360)) computed like colour-science."""
    return np.degrees(np.arctan2(b, (1.0 + G) * a)) % 360.0


def _partner_at_hue_offset(lab1, L2, C2_ab, offset_deg):
    """Colour 2 with chroma C2_ab (in a*b*) and h2' = h1' + 180° + offset (in a'b space).

    G depends only on the two a*b* chromas, so fixing C2_ab fixes G; the direction of
    (a2', b2) is then set exactly, and its length chosen so that hypot(a2, b2) = C2_ab.
    """
    C1_ab = np.hypot(lab1[:, 1], lab1[:, 2])
    G = _G(0.5 * (C1_ab + C2_ab))
    h2 = np.radians(_hue_p(lab1[:, 1], lab1[:, 2], G) + 180.0 + offset_deg)
    ca, sb = np.cos(h2) / (1.0 + G), np.sin(h2)
    s = C2_ab / np.hypot(ca, sb)
    return np.stack([L2, s * ca, s * sb], axis=-1)


def _polar(rng, n, c_lo=0.0, c_hi=130.0):
    L = rng.uniform(0.0, 100.0, n)
    C = rng.uniform(c_lo, c_hi, n)
    h = rng.uniform(0.0, 2 * np.pi, n)
    return np.stack([L, C * np.cos(h), C * np.sin(h)], axis=-1)


@functools.cache
def random_set():
    """≥ 10,000 pairs (fixed seed) with the singular / branch cases mixed in.

    Returns (lab1, lab2, ref, groups) where ref is colour-science's ΔE00, except for the
    exactly antipodal group (see below), and groups maps a name to an index slice.
    """
    rng = np.random.default_rng(20050101)
    parts = {}

    # Generic pairs, in polar and in Cartesian sampling.
    parts["generic_polar"] = (_polar(rng, 3000), _polar(rng, 3000))
    lo, hi = [0.0, -128.0, -128.0], [100.0, 128.0, 128.0]
    parts["generic_box"] = (rng.uniform(lo, hi, (2000, 3)), rng.uniform(lo, hi, (2000, 3)))

    # Small, realistic differences (ΔE ~ 0.1-5).
    base = _polar(rng, 1000)
    parts["small_diff"] = (base, base + rng.normal(0.0, 1.0, (1000, 3)))

    # Near-neutral: chroma exactly 0, or log-uniform in [1e-12, 1e-3], in one or both.
    def near_neutral(n):
        lab = _polar(rng, n, 0.0, 1.0)
        c = 10.0 ** rng.uniform(-12.0, -3.0, n)
        c[: n // 4] = 0.0
        h = rng.uniform(0.0, 2 * np.pi, n)
        lab[:, 1], lab[:, 2] = c * np.cos(h), c * np.sin(h)
        # exact zeros of a alone / b alone
        lab[n // 4 : n // 4 + n // 8, 1] = 0.0
        lab[n // 4 + n // 8 : n // 2, 2] = 0.0
        return lab

    parts["neutral_one"] = (near_neutral(800), _polar(rng, 800))
    parts["neutral_two"] = (near_neutral(400), near_neutral(400))
    parts["neutral_other"] = (_polar(rng, 400), near_neutral(400))

    # Exactly equal colours (including neutral ones and black).
    eq = np.concatenate([_polar(rng, 300), near_neutral(100), [[0.0, 0.0, 0.0]]])
    parts["equal"] = (eq, eq.copy())

    # Hue differences 180° ± 1e-6° (and ± 1e-4°), constructed exactly in h' (see helper).
    lab1 = _polar(rng, 1200, 0.5, 130.0)
    offsets = rng.choice([-1e-6, 1e-6, -1e-4, 1e-4], 1200)
    C2 = rng.uniform(0.5, 130.0, 1200)
    parts["near_180"] = (lab1, _partner_at_hue_offset(lab1, rng.uniform(0, 100, 1200), C2, offsets))

    # Exactly antipodal in floating point: lab2 = (L2, -k a1, -k b1) with k a power of 2, so
    # a2' = -k a1' and b2 = -k b1 exactly and the cross product a1' b2 - b1 a2' is exactly 0.
    lab1 = _polar(rng, 600, 0.5, 100.0)
    k = rng.choice([1.0, 2.0, 0.5], 600)
    lab2 = np.stack([rng.uniform(0, 100, 600), -k * lab1[:, 1], -k * lab1[:, 2]], axis=-1)
    lab2[:150, 0] = lab1[:150, 0]  # also with equal L (like Sharma pairs 10 and 14)
    parts["exact_180"] = (lab1, lab2)

    # Axis-aligned antipodes: h' in {0, 90, 180, 270} exactly, so colour-science also sees
    # |h1' - h2'| = 180 exactly and needs no special reference.
    n = 100
    v = rng.uniform(0.5, 100.0, n)
    L1, L2 = rng.uniform(0, 100, n), rng.uniform(0, 100, n)
    z = np.zeros(n)
    ax1 = np.concatenate([np.stack([L1, v, z], -1), np.stack([L1, z, v], -1)])
    ax2 = np.concatenate([np.stack([L2, -v, z], -1), np.stack([L2, z, -2 * v], -1)])
    parts["axis_180"] = (ax1, ax2)

    # Hue-mean wrap: h1 in (340°, 360°), h2 in (0°, 20°) and the reverse.
    n = 400
    h1 = np.radians(rng.uniform(340.0, 360.0, n))
    h2 = np.radians(rng.uniform(0.0, 20.0, n))
    C1, C2 = rng.uniform(1.0, 100.0, n), rng.uniform(1.0, 100.0, n)
    w1 = np.stack([rng.uniform(0, 100, n), C1 * np.cos(h1), C1 * np.sin(h1)], -1)
    w2 = np.stack([rng.uniform(0, 100, n), C2 * np.cos(h2), C2 * np.sin(h2)], -1)
    parts["hue_wrap"] = (np.concatenate([w1, w2]), np.concatenate([w2, w1]))

    groups, l1s, l2s, start = {}, [], [], 0
    for name, (a, b) in parts.items():
        groups[name] = slice(start, start + len(a))
        start += len(a)
        l1s.append(a)
        l2s.append(b)
    lab1, lab2 = np.concatenate(l1s), np.concatenate(l2s)

    ref = colour_de(lab1, lab2)
    # Exactly antipodal pairs: the exact answer follows Sharma's rule (|Δh'| = 180 is not
    # > 180, so no wrap), but colour-science's float h2' - h1' can land an ulp either side
    # of 180 and then takes either branch (ΔE jumps by O(1) across it). The reference is
    # colour-science at the same pair with h2' moved 1e-9° to the no-wrap side (ΔE is
    # continuous up to the branch from that side; the shift changes ΔE by ~1e-9). With this
    # seed colour-science's direct value takes the wrapped branch for 54 of the 600.
    sl = groups["exact_180"]
    a1, b2 = lab1[sl], lab2[sl]
    C1_ab, C2_ab = np.hypot(a1[:, 1], a1[:, 2]), np.hypot(b2[:, 1], b2[:, 2])
    h1p = _hue_p(a1[:, 1], a1[:, 2], _G(0.5 * (C1_ab + C2_ab)))
    nudge = np.where(h1p < 180.0, -1e-9, 1e-9)  # toward |h2' - h1'| < 180
    ref[sl] = colour_de(a1, _partner_at_hue_offset(a1, b2[:, 0], C2_ab, nudge))
    return lab1, lab2, ref, groups


def test_random_set_matches_colour_science():
    lab1, lab2, ref, groups = random_set()
    assert len(lab1) >= 10_000
    out = np.asarray(de_jit(lab1, lab2))
    assert out.dtype == np.float64
    err = np.abs(out - ref)
    for name, sl in groups.items():
        assert err[sl].max() <= 1e-6, (name, err[sl].max())
    assert np.all(out[groups["equal"]] == 0.0)


def test_exact_antipodes_follow_sharma_not_wrap():
    """At |h1' - h2'| = 180 exactly we take the no-wrap branch, like h2' - 1e-9°."""
    lab1, lab2, ref, groups = random_set()
    sl = groups["exact_180"]
    out = np.asarray(de_jit(lab1[sl], lab2[sl]))
    np.testing.assert_allclose(out, ref[sl], rtol=0, atol=1e-6)
    # ... and *not* like the wrapped side (h2' + 1e-9°): that differs clearly somewhere.
    a1, b2 = lab1[sl], lab2[sl]
    C1_ab, C2_ab = np.hypot(a1[:, 1], a1[:, 2]), np.hypot(b2[:, 1], b2[:, 2])
    h1p = _hue_p(a1[:, 1], a1[:, 2], _G(0.5 * (C1_ab + C2_ab)))
    wrapped = colour_de(
        a1, _partner_at_hue_offset(a1, b2[:, 0], C2_ab, np.where(h1p < 180, 1e-9, -1e-9))
    )
    assert np.abs(out - wrapped).max() > 0.1


# --------------------------------------------------------------------------------------
# Sharma, Wu & Dalal (2005), Table 1: L1, a1, b1, L2, a2, b2, ΔE00
# --------------------------------------------------------------------------------------
# Pairs 10 and 14 are exactly antipodal in h' (a2 = -a1, b2 = -b1), so |h1' - h2'| = 180°
# exactly and the mean hue is ambiguous; their neighbours 9/11 and 13/15 sit just inside /
# just outside 180°. Sharma's rule wraps only for |h1' - h2'| > 180° (strictly), so at
# exactly 180° there is no wrap: h̄' = (h1' + h2') / 2, and pair 10 equals pair 9 (7.1792),
# pair 14 equals pair 13 (4.8045), not pair 15 (4.7461). ciede2000 detects the exact
# antipode from a1' b2 - b1 a2' == 0 rather than from the rounded h2' - h1' (which can be
# 180 + 1 ulp: colour-science's own test suite skips pair 14 because of this), so the
# expected values match. Cross-checked against colour-science below (1e-4).
SHARMA_2005_TABLE_1 = np.array(
    [
        # fmt: off
        [50.0000, 2.6772, -79.7751, 50.0000, 0.0000, -82.7485, 2.0425],  # 1
        [50.0000, 3.1571, -77.2803, 50.0000, 0.0000, -82.7485, 2.8615],  # 2
        [50.0000, 2.8361, -74.0200, 50.0000, 0.0000, -82.7485, 3.4412],  # 3
        [50.0000, -1.3802, -84.2814, 50.0000, 0.0000, -82.7485, 1.0000],  # 4
        [50.0000, -1.1848, -84.8006, 50.0000, 0.0000, -82.7485, 1.0000],  # 5
        [50.0000, -0.9009, -85.5211, 50.0000, 0.0000, -82.7485, 1.0000],  # 6
        [50.0000, 0.0000, 0.0000, 50.0000, -1.0000, 2.0000, 2.3669],  # 7
        [50.0000, -1.0000, 2.0000, 50.0000, 0.0000, 0.0000, 2.3669],  # 8
        [50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0009, 7.1792],  # 9
        [50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0010, 7.1792],  # 10
        [50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0011, 7.2195],  # 11
        [50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0012, 7.2195],  # 12
        [50.0000, -0.0010, 2.4900, 50.0000, 0.0009, -2.4900, 4.8045],  # 13
        [50.0000, -0.0010, 2.4900, 50.0000, 0.0010, -2.4900, 4.8045],  # 14
        [50.0000, -0.0010, 2.4900, 50.0000, 0.0011, -2.4900, 4.7461],  # 15
        [50.0000, 2.5000, 0.0000, 50.0000, 0.0000, -2.5000, 4.3065],  # 16
        [50.0000, 2.5000, 0.0000, 73.0000, 25.0000, -18.0000, 27.1492],  # 17
        [50.0000, 2.5000, 0.0000, 61.0000, -5.0000, 29.0000, 22.8977],  # 18
        [50.0000, 2.5000, 0.0000, 56.0000, -27.0000, -3.0000, 31.9030],  # 19
        [50.0000, 2.5000, 0.0000, 58.0000, 24.0000, 15.0000, 19.4535],  # 20
        [50.0000, 2.5000, 0.0000, 50.0000, 3.1736, 0.5854, 1.0000],  # 21
        [50.0000, 2.5000, 0.0000, 50.0000, 3.2972, 0.0000, 1.0000],  # 22
        [50.0000, 2.5000, 0.0000, 50.0000, 1.8634, 0.5757, 1.0000],  # 23
        [50.0000, 2.5000, 0.0000, 50.0000, 3.2592, 0.3350, 1.0000],  # 24
        [60.2574, -34.0099, 36.2677, 60.4626, -34.1751, 39.4387, 1.2644],  # 25
        [63.0109, -31.0961, -5.8663, 62.8187, -29.7946, -4.0864, 1.2630],  # 26
        [61.2901, 3.7196, -5.3901, 61.4292, 2.2480, -4.9620, 1.8731],  # 27
        [35.0831, -44.1164, 3.7933, 35.0232, -40.0716, 1.5901, 1.8645],  # 28
        [22.7233, 20.0904, -46.6940, 23.0331, 14.9730, -42.5619, 2.0373],  # 29
        [36.4612, 47.8580, 18.3852, 36.2715, 50.5065, 21.2231, 1.4146],  # 30
        [90.8027, -2.0831, 1.4410, 91.1528, -1.6435, 0.0447, 1.4441],  # 31
        [90.9257, -0.5406, -0.9208, 88.6381, -0.8985, -0.7239, 1.5381],  # 32
        [6.7747, -0.2908, -2.4247, 5.8714, -0.0985, -2.2286, 0.6377],  # 33
        [2.0776, 0.0795, -1.1350, 0.9033, -0.0636, -0.5514, 0.9082],  # 34
        # fmt: on
    ]
)


def test_sharma_2005_table_1():
    lab1, lab2, expected = (
        SHARMA_2005_TABLE_1[:, :3],
        SHARMA_2005_TABLE_1[:, 3:6],
        SHARMA_2005_TABLE_1[:, 6],
    )
    assert len(expected) == 34
    out = np.asarray(de_jit(lab1, lab2))
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-4)
    # Table typed correctly: colour-science agrees everywhere except possibly pair 14,
    # where its float h2' - h1' may exceed 180 by an ulp (platform dependent).
    ref = colour_de(lab1, lab2)
    keep = np.arange(34) != 13
    np.testing.assert_allclose(ref[keep], expected[keep], rtol=0, atol=1e-4)
    np.testing.assert_allclose(out[keep], ref[keep], rtol=0, atol=1e-10)


def test_parametric_factors_textiles():
    lab1, lab2, _, _ = random_set()
    sl = slice(0, 2000)
    out = np.asarray(jax.jit(functools.partial(ciede2000, k_L=2.0))(lab1[sl], lab2[sl]))
    np.testing.assert_allclose(out, colour_de(lab1[sl], lab2[sl], textiles=True), atol=1e-6)


# --------------------------------------------------------------------------------------
# float32
# --------------------------------------------------------------------------------------

# Measured max |ΔE_f32 - ΔE_f64| on this set (10,201 pairs, ΔE up to 157): 7.3e-5, at a
# pair with ΔE = 116 (relative error <= 4e-5 everywhere; jax 0.10, CPU). Tolerance ~3x that.
FLOAT32_ATOL = 2e-4


def test_float32_matches_float64():
    lab1, lab2, _, groups = random_set()
    # Drop the 180° ± 1e-6° / ± 1e-4° pairs: float32 cannot resolve hue to better than
    # ~3e-5° near 360, so it may take the other branch there (an O(1) jump in ΔE), which
    # is conditioning, not error. The exact antipodes stay (detected exactly in float32 too).
    keep = np.ones(len(lab1), bool)
    keep[groups["near_180"]] = False
    l1, l2 = lab1[keep], lab2[keep]
    ref = np.asarray(de_jit(l1, l2))
    out = de_jit(jnp.asarray(l1, jnp.float32), jnp.asarray(l2, jnp.float32))
    assert out.dtype == jnp.float32
    err = np.abs(np.asarray(out, np.float64) - ref)
    assert err.max() <= FLOAT32_ATOL, err.max()
    assert np.isfinite(np.asarray(out)).all()


def test_dtypes():
    lab = jnp.asarray([[50.0, 10.0, -3.0]], jnp.float32)
    assert de_jit(lab, lab).dtype == jnp.float32
    out = de_jit(np.array([50, 10, 0]), np.array([40, 0, 10]))  # integers → default float
    assert out.dtype == jnp.float64
    np.testing.assert_allclose(out, colour_de([50.0, 10, 0], [40.0, 0, 10]), atol=1e-10)


# --------------------------------------------------------------------------------------
# Shapes, broadcasting, jit, vmap
# --------------------------------------------------------------------------------------


def test_shapes_broadcasting_jit_vmap():
    rng = np.random.default_rng(1)
    a = _polar(rng, 10).reshape(2, 5, 3)
    b = _polar(rng, 5)
    c = _polar(rng, 1)[0]

    out0 = de_jit(a[0, 0], c)
    assert out0.shape == ()
    np.testing.assert_allclose(out0, colour_de(a[0, 0], c), atol=1e-10)

    out1 = de_jit(b, c)
    assert out1.shape == (5,)
    np.testing.assert_allclose(out1, colour_de(b, np.broadcast_to(c, b.shape)), atol=1e-10)
    np.testing.assert_allclose(de_jit(c, b), colour_de(np.broadcast_to(c, b.shape), b), atol=1e-10)

    out2 = de_jit(a, b)
    assert out2.shape == (2, 5)
    np.testing.assert_allclose(out2, colour_de(a, np.broadcast_to(b, a.shape)), atol=1e-10)

    # Direct (eager) call, jit and vmap agree. (One eager shape only: eager dispatch
    # compiles every primitive per shape, ~1 s each.)
    direct = ciede2000(a, b)
    np.testing.assert_allclose(out2, direct, rtol=0, atol=1e-12)
    np.testing.assert_allclose(de_vmap_jit(a, np.broadcast_to(b, a.shape)), direct, atol=1e-12)
    np.testing.assert_allclose(de_vmap_jit(b, np.broadcast_to(c, b.shape)), out1, atol=1e-12)
    nested = jax.jit(jax.vmap(jax.vmap(ciede2000), (0, None)))(a, b)
    np.testing.assert_allclose(nested, direct, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------------------
# NaN / inf
# --------------------------------------------------------------------------------------


def test_nan_in_nan_out():
    """NaN in any channel of either colour gives NaN for that pair only, no exception."""
    good = np.array([50.0, 10.0, -5.0])
    lab1 = np.tile(good, (7, 1))
    lab2 = np.tile([55.0, 0.0, 0.0], (7, 1))
    for i in range(3):
        lab1[i, i] = np.nan
        lab2[3 + i, i] = np.nan
    out = np.asarray(de_jit(lab1, lab2))
    assert np.isnan(out[:6]).all()
    assert np.isfinite(out[6])
    # Neutral / identical partners do not mask the NaN.
    nan_lab = np.array([np.nan, 0.0, 0.0])
    assert np.isnan(de_jit(nan_lab, np.zeros(3)))
    assert np.isnan(de_jit(np.array([50.0, np.nan, 0.0]), np.array([50.0, np.nan, 0.0])))


def test_inf_does_not_raise():
    lab1 = np.array([[np.inf, 0, 0], [50, np.inf, 0], [50, 0, -np.inf], [50, 10, 10]])
    out = np.asarray(de_jit(lab1, np.full((4, 3), 20.0)))
    assert out.shape == (4,)
    assert np.isfinite(out[3])


# --------------------------------------------------------------------------------------
# Gradients
# --------------------------------------------------------------------------------------


def _on_circle(L, C, h_deg):
    h = np.radians(h_deg)
    return [L, C * np.cos(h), C * np.sin(h)]


SINGULAR_PAIRS = {
    "a=b=0 in lab1": ([50.0, 0.0, 0.0], [60.0, 10.0, -20.0]),
    "a=b=0 in lab2": ([60.0, 10.0, -20.0], [50.0, 0.0, 0.0]),
    "a=b=0 in both": ([40.0, 0.0, 0.0], [60.0, 0.0, 0.0]),
    "a=0 only": ([50.0, 0.0, 7.0], [50.0, 3.0, 3.0]),
    "b=0 only": ([50.0, -7.0, 0.0], [50.0, 3.0, 3.0]),
    "identical": ([50.0, 10.0, -20.0], [50.0, 10.0, -20.0]),
    "identical neutral": ([50.0, 0.0, 0.0], [50.0, 0.0, 0.0]),
    "identical black": ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
    "black vs colour": ([0.0, 0.0, 0.0], [30.0, 20.0, 5.0]),
    "black L=0 chromatic": ([0.0, 5.0, -5.0], [0.0, 4.0, -6.0]),
    "180 on a axis": ([50.0, 10.0, 0.0], [50.0, -10.0, 0.0]),
    "180 on b axis": ([50.0, 0.0, 10.0], [50.0, 0.0, -10.0]),
    "180 Sharma pair 14": ([50.0, -0.001, 2.49], [50.0, 0.001, -2.49]),
    "180 Sharma pair 10": ([50.0, 2.49, -0.001], [50.0, -2.49, 0.001]),
    "180 general": ([50.0, 3.0, 4.0], [70.0, -6.0, -8.0]),
    "hue wrap 350/10": (_on_circle(50.0, 20.0, 350.0), _on_circle(50.0, 20.0, 10.0)),
    "hue wrap 10/350": (_on_circle(40.0, 20.0, 10.0), _on_circle(60.0, 30.0, 350.0)),
    "hue wrap 359/1": (_on_circle(50.0, 20.0, 359.0), _on_circle(50.0, 20.0, 1.0)),
    "tiny chroma": ([50.0, 1e-9, -1e-9], [50.0, 2e-9, 1e-9]),
    "tiny vs zero": ([50.0, 1e-6, 0.0], [50.0, 0.0, 0.0]),
}


@pytest.mark.parametrize("dtype", [jnp.float64, jnp.float32])
def test_gradients_finite_at_singular_points(dtype):
    names = list(SINGULAR_PAIRS)
    lab1 = jnp.asarray([SINGULAR_PAIRS[n][0] for n in names], dtype)
    lab2 = jnp.asarray([SINGULAR_PAIRS[n][1] for n in names], dtype)
    assert np.isfinite(np.asarray(de_jit(lab1, lab2))).all()
    g1, g2 = grad_mean_jit(lab1, lab2)
    for k, n in enumerate(names):
        assert np.isfinite(np.asarray(g1[k])).all(), (n, g1[k])
        assert np.isfinite(np.asarray(g2[k])).all(), (n, g2[k])
    # Forward mode too, along each coordinate direction.
    for j in range(3):
        t = jnp.zeros_like(lab1).at[:, j].set(1.0)
        for t1, t2 in ((t, jnp.zeros_like(t)), (jnp.zeros_like(t), t)):
            assert np.isfinite(np.asarray(jvp_jit(lab1, lab2, t1, t2))).all()
    # Identical colours: ΔE = 0 is a minimum; the returned (sub)gradient is 0.
    for n in ("identical", "identical neutral", "identical black"):
        k = names.index(n)
        assert np.all(np.asarray(g1[k]) == 0) and np.all(np.asarray(g2[k]) == 0)


SMOOTH_POINTS = [
    ([50.0, 10.0, -20.0], [55.0, 12.0, -15.0]),
    ([30.0, -40.0, 20.0], [35.0, -20.0, 40.0]),
    ([70.0, 5.0, 60.0], [65.0, -30.0, 50.0]),
    ([20.0, 60.0, 10.0], [25.0, 40.0, -30.0]),
    ([85.0, -3.0, -4.0], [80.0, 2.0, -6.0]),
]


def test_check_grads_smooth_points():
    """check_grads (rev and fwd) at interior points, batched so jit compiles once per mode."""
    lab1 = jnp.asarray([p[0] for p in SMOOTH_POINTS])
    lab2 = jnp.asarray([p[1] for p in SMOOTH_POINTS])
    check_grads(de_jit, (lab1, lab2), order=1, modes=["rev", "fwd"])


# --------------------------------------------------------------------------------------
# Vector form against the textbook form; float32 at extreme chroma; the cheap helpers
# --------------------------------------------------------------------------------------

textbook_jit = jax.jit(_textbook_ciede2000)


def test_vector_form_equals_textbook_form():
    """The vector form (1 atan2, 1 sin, 1 exp) equals the step-by-step form to 1e-12."""
    lab1, lab2, _, groups = random_set()
    err = np.abs(np.asarray(de_jit(lab1, lab2)) - np.asarray(textbook_jit(lab1, lab2)))
    for name, sl in groups.items():
        assert err[sl].max() <= 1e-12, (name, err[sl].max())
    t = SHARMA_2005_TABLE_1
    sharma = np.asarray(de_jit(t[:, :3], t[:, 3:6])) - np.asarray(textbook_jit(t[:, :3], t[:, 3:6]))
    assert np.abs(sharma).max() <= 1e-12


def test_vector_form_gradients_equal_textbook_form():
    """Away from Sharma's h̄' = 0/360 discontinuity of Δθ, gradients agree too."""
    lab1, lab2, _, _ = random_set()
    sl = slice(0, 3000)
    g_new = grad_mean_jit(lab1[sl], lab2[sl])
    g_old = jax.jit(jax.grad(lambda a, b: jnp.mean(_textbook_ciede2000(a, b)), argnums=(0, 1)))(
        lab1[sl], lab2[sl]
    )
    for gn, go in zip(g_new, g_old, strict=True):
        np.testing.assert_allclose(np.asarray(gn), np.asarray(go), rtol=0, atol=1e-12)


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_extreme_chroma_finite_values_and_gradients(dtype):
    """C̄ up to 1e30 and |L*| up to 3e33: no intermediate overflows in float32."""
    lab1 = jnp.asarray(
        [
            [50.0, 1e30, -3e29],
            [50.0, 8e6, 1.0],
            [1e12, 1e12, -1e12],
            [50.0, 1e20, 0.0],
            [50.0, 0.0, 0.0],
            [60.0, -1e25, 1e25],
            [1e12, 0.0, 2e5],
            [3e33, 1e33, -1e33],
        ],
        dtype,
    )
    lab2 = jnp.asarray(
        [
            [40.0, 3e29, 1e30],
            [55.0, 9e6, -2.0],
            [1e11, -1e12, 1e10],
            [50.0, -1e20, 0.0],
            [50.0, 1e28, 1e28],
            [60.0, -1e25, 1e25],
            [-6e19, -7e19, -1e20],
            [-2e33, 5e32, 1e30],
        ],
        dtype,
    )
    out = np.asarray(de_jit(lab1, lab2))
    assert np.isfinite(out).all(), out
    assert out[5] == 0.0 and np.delete(out, 5).min() > 0
    g1, g2 = grad_mean_jit(lab1, lab2)
    assert np.isfinite(np.asarray(g1)).all() and np.isfinite(np.asarray(g2)).all()
    # At 8e6 (where (C/25)^7 overflowed float32 before) float32 agrees with float64.
    if dtype == jnp.float32:
        ref = np.asarray(de_jit(np.asarray(lab1, np.float64), np.asarray(lab2, np.float64)))
        np.testing.assert_allclose(out[:4], ref[:4], rtol=1e-5)


def test_atan2_and_sin_helpers():
    rng = np.random.default_rng(3)
    h = rng.uniform(-np.pi, np.pi, 20000)
    r = 10.0 ** rng.uniform(-3, 3, h.size)
    x = np.concatenate([r * np.cos(h), [1.0, -1.0, 0.0, 0.0, 1.0, -1.0, 2.0, -2.0]])
    y = np.concatenate([r * np.sin(h), [0.0, 0.0, 1.0, -1.0, 1.0, -1.0, -2.0, 2.0]])
    out = np.asarray(jax.jit(_cd._atan2)(y, x))
    np.testing.assert_allclose(out, np.arctan2(y, x), rtol=0, atol=1e-15)
    s = np.linspace(0.0, np.pi / 3, 1001)
    np.testing.assert_allclose(np.asarray(jax.jit(_cd._sin_small)(s)), np.sin(s), atol=1e-16)


def test_float32_program_holds_no_float64_operation():
    """float32 in, float32 throughout the compiled program: a ``where`` between two Python
    floats is a float64 select under x64, converted per element (slow where float64 is,
    e.g. on many GPUs). (Weak float64 scalars in the lowered text fold into float32.)"""
    lab = jnp.zeros((4, 3), jnp.float32)
    text = jax.jit(ciede2000).lower(lab, lab).compile().as_text()
    assert "f64" not in text and "f32" in text

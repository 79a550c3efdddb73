"""Batched summary statistics equal the per-row ones exactly (and numpy's definitions)."""

import numpy as np

from spectral_jax.evaluation import STAT_NAMES, summary_statistics
from spectral_jax.evaluation._stats import summary_statistics_batch


def test_batch_equals_per_row_exactly():
    rng = np.random.default_rng(5)
    de = rng.gamma(2.0, 1.0, (37, 3, 50))
    de[3] = 0.0
    de[4, 0, 0] = 1e3
    cols = summary_statistics_batch(de)
    assert set(cols) == set(STAT_NAMES)
    for i in range(de.shape[0]):
        row = summary_statistics(de[i])
        assert row == {k: cols[k][i] for k in STAT_NAMES}
        d = de[i].ravel()
        assert row["n"] == 150 and row["max"] == d.max() and row["median"] == np.median(d)
        assert row["q97_5"] == np.quantile(d, 0.975) and row["std"] == d.std()


def test_quantiles_equal_numpys_for_every_size_and_nan():
    """Sizes 1…40 (every floor/ceil case of the five quantiles), ties, and a NaN row."""
    rng = np.random.default_rng(11)
    for n in range(1, 41):
        de = rng.gamma(2.0, 1.0, (6, n))
        de[1] = 1.0
        de[2, : n // 2] = 0.0
        if n > 1:
            de[5, n // 3] = np.nan
        cols = summary_statistics_batch(de)
        ref = np.quantile(de, (0.025, 0.25, 0.5, 0.75, 0.975), axis=1)
        for name, r in zip(("q2_5", "q25", "median", "q75", "q97_5"), ref, strict=True):
            np.testing.assert_array_equal(np.asarray(cols[name]), r, err_msg=f"{name} n={n}")


def test_float32_input_equals_its_float64_copy():
    """A float32 sweep's ΔE is sorted as float32: every statistic equals the float64 copy's."""
    rng = np.random.default_rng(7)
    de = rng.gamma(2.0, 1.0, (9, 3, 41)).astype(np.float32)
    de[2, 1, 5] = np.nan
    de[4] = 3.0
    got = summary_statistics_batch(de)
    want = summary_statistics_batch(de.astype(np.float64))
    for name in STAT_NAMES:
        np.testing.assert_array_equal(np.asarray(got[name]), np.asarray(want[name]), name)
        assert all(type(v) in (float, int) for v in got[name]), name

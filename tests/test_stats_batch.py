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

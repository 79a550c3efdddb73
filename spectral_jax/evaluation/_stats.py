"""Summary statistics over all (illuminant, reflectance) pairs of a scenario (SPEC §1)."""

from __future__ import annotations

import numpy as np

STAT_NAMES = ("n", "mean", "std", "median", "q2_5", "q25", "q75", "q97_5", "max")
_QUANTILES = (0.025, 0.25, 0.5, 0.75, 0.975)


def summary_statistics(delta_e) -> dict[str, float]:
    """n, mean, std (population), median, q2.5, q25, q75, q97.5, max of ΔE values."""
    d = np.asarray(delta_e, dtype=np.float64).ravel()
    return {k: v[0] for k, v in summary_statistics_batch(d[None]).items()}


def summary_statistics_batch(delta_e) -> dict[str, list]:
    """The statistics of :func:`summary_statistics` for each of P scenarios at once.

    ``delta_e`` is (P, ...) — e.g. a batch's (P, I, K) ΔE — and each row is pooled over its
    trailing axes. Returns ``{name: list of P Python numbers}`` (column form, ready for
    records and CSV rows): one vectorised numpy pass per statistic instead of a Python loop
    over rows (the quantiles sort each row once). Equal to the per-row function (the
    reductions run along the last, contiguous axis either way).
    """
    d = np.asarray(delta_e, dtype=np.float64)
    d = np.ascontiguousarray(d.reshape(d.shape[0], -1))
    q = np.quantile(d, _QUANTILES, axis=1)
    return {
        "n": [int(d.shape[1])] * d.shape[0],
        "mean": d.mean(axis=1).tolist(),
        "std": d.std(axis=1).tolist(),
        "median": q[2].tolist(),
        "q2_5": q[0].tolist(),
        "q25": q[1].tolist(),
        "q75": q[3].tolist(),
        "q97_5": q[4].tolist(),
        "max": d.max(axis=1).tolist(),
    }

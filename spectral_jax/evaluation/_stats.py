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
    over rows (the quantiles from one sort of each row, cheaper than ``np.quantile``'s
    partitions). Equal to the per-row function, and to ``np.quantile``'s default (linear)
    method bit for bit.
    """
    raw = np.asarray(delta_e)
    raw = raw.reshape(raw.shape[0], -1)
    d = np.ascontiguousarray(raw, dtype=np.float64)
    # a float32 sweep's values sort as themselves (half the bytes of their float64 copies,
    # the same order and so the same order statistics, taken to float64 before use)
    q = _quantiles_linear(np.sort(raw if raw.dtype == np.float32 else d, axis=1))
    return {
        "n": [int(d.shape[1])] * d.shape[0],
        "mean": d.mean(axis=1).tolist(),
        "std": d.std(axis=1).tolist(),
        "median": q[2].tolist(),
        "q2_5": q[0].tolist(),
        "q25": q[1].tolist(),
        "q75": q[3].tolist(),
        "q97_5": q[4].tolist(),
        "max": d.max(axis=1).tolist(),  # NaN-propagating, like np.quantile
    }


def _quantiles_linear(sorted_rows: np.ndarray) -> np.ndarray:
    """``np.quantile(x, _QUANTILES, axis=1)`` of rows already sorted (numpy's ``linear``
    method and its two-sided interpolation formula, so the values are identical); a row
    holding NaN gives NaN, as ``np.quantile`` does."""
    n = sorted_rows.shape[1]
    out = np.empty((len(_QUANTILES), sorted_rows.shape[0]))
    for j, q in enumerate(_QUANTILES):
        v = q * (n - 1)
        lo = int(np.floor(v))
        hi = min(lo + 1, n - 1)
        t = v - lo
        a = sorted_rows[:, lo].astype(np.float64)
        b = sorted_rows[:, hi].astype(np.float64)
        diff = b - a
        out[j] = b - diff * (1.0 - t) if t >= 0.5 else a + diff * t
    bad = np.isnan(sorted_rows[:, -1])  # np.sort puts NaN last
    out[:, bad] = np.nan
    return out

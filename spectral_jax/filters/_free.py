"""The free-form prefilter (SPEC §4, ``kind: free``): the (N, 81) weight matrix W is itself
the parameter, sample i = Σ_j W[i, j] · dense value j.

W is a traced array (its shape is static), so every value of it runs one compiled program
and ``jax.grad`` reaches each entry. It is not normalised: rows summing to 1 is a choice of
whoever sets or tunes W (:func:`spectral_jax.solvers.tune_free`). A kernel's weights are a
natural start: :func:`free_weights_from` gives the matrix of any kind at any parameters
(sampled or integrated weights, either edge), and with it the free filter evaluates exactly
as that kernel. This module imports NumPy only (a config can be checked without JAX);
:func:`free_weights_from` and :func:`free_matrix` import JAX on use.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._grid import N_DENSE
from ._spec import FREE, MAX_RADIUS, extent_to_radius, filter_defaults


def _is_tracer(x) -> bool:
    jax = sys.modules.get("jax")
    return jax is not None and isinstance(x, jax.core.Tracer)


def check_free_weights(weights: Any, samples: int | None, where: str = "filter") -> Any:
    """``weights`` of a free filter for PS-``samples``: N rows of 81 numbers (an array whose
    last two axes are (N, 81); leading axes are parameter sets of a batch). Concrete values
    must be finite. Returns a float64 NumPy array for concrete input (nested lists, e.g.
    from JSON, included), the input itself when traced; else a one-line ValueError naming
    ``<where>.weights`` and the bad row or entry."""
    name = f"{where}.weights"
    if _is_tracer(weights) or hasattr(weights, "aval"):
        shape = tuple(weights.shape)
        arr = weights
    else:
        if isinstance(weights, list | tuple):
            for i, row in enumerate(weights):
                if not isinstance(row, list | tuple | np.ndarray) or len(row) != N_DENSE:
                    got = len(row) if isinstance(row, list | tuple | np.ndarray) else type(row)
                    raise ValueError(
                        f"{name}: row {i} must be {N_DENSE} numbers (the 380–780/5 nm "
                        f"grid), got {got!r}"
                    )
        try:
            arr = np.asarray(weights, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: must be N rows of {N_DENSE} numbers") from None
        shape = arr.shape
    want = (N_DENSE,) if samples is None else (int(samples), N_DENSE)
    if len(shape) < 2 or tuple(shape[-len(want) :]) != want:
        rows = "N" if samples is None else str(int(samples))
        raise ValueError(
            f"{name}: expected shape ({rows}, {N_DENSE}) (one row of 81 dense weights per "
            f"PS sample), got {tuple(shape)}"
        )
    if isinstance(arr, np.ndarray):
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            idx = "".join(f"[{int(i)}]" for i in bad[0])
            raise ValueError(f"{name}{idx} is not finite ({arr[tuple(bad[0])]!r})")
    elif not _is_tracer(arr):  # a concrete JAX array
        host = np.asarray(arr)
        if not np.all(np.isfinite(host)):
            idx = "".join(f"[{int(i)}]" for i in np.argwhere(~np.isfinite(host))[0])
            raise ValueError(f"{name}{idx} is not finite")
    return arr


def free_params(filter: Mapping, samples: int | None = None, where: str = "filter") -> dict:
    """``{"kind": "free", "weights": W}`` → ``{"weights": W}`` (checked; see
    :func:`check_free_weights`), ValueError for any other key or a missing ``weights``."""
    unknown = set(filter) - {"kind", "weights"}
    if unknown:
        raise ValueError(
            f"{where}: filter 'free' takes only 'weights' (N rows of {N_DENSE} numbers); "
            f"unknown key(s) {sorted(unknown)}"
        )
    if "weights" not in filter:
        raise ValueError(f"{where}: filter 'free' needs 'weights' (N rows of {N_DENSE} numbers)")
    return {"weights": check_free_weights(filter["weights"], samples, where)}


def free_matrix(weights: Any, samples: int, dtype=None):
    """The (N, 81) JAX array of a free filter's ``weights`` (traced or not) in ``dtype``."""
    import jax.numpy as jnp

    w = jnp.asarray(weights, dtype)
    if w.shape != (int(samples), N_DENSE):
        raise ValueError(
            f"filter 'free': weights must have shape ({int(samples)}, {N_DENSE}), got {w.shape}"
        )
    return w


def free_weights_from(
    kind: str | None,
    samples: int,
    params: Mapping[str, Any] | None = None,
    edge: str = "zero",
    weights: str = "sampled",
    max_radius: float = MAX_RADIUS,
    wavelengths=None,
) -> np.ndarray:
    """The (N, 81) weights of filter ``kind`` on PS-``samples`` as a NumPy array (float64
    when JAX runs with x64): the start of a free filter that evaluates exactly as the
    kernel. ``params``: ``radius`` (target spacings) or ``extent`` (the thesis's e) and any
    shape parameters (missing ones take the kind's defaults); ``edge``, ``weights``,
    ``max_radius`` and ``wavelengths`` as for :func:`~spectral_jax.filters.resampling_matrix`.
    ``kind=None`` is linear interpolation (PS-N without a filter)."""
    import jax.numpy as jnp

    from ._resample import linear_sampling_at, linear_sampling_matrix, resampling_matrix

    n = int(samples)
    if n < 2:
        raise ValueError(f"free_weights_from: PS-N needs N ≥ 2, got {samples}")
    dtype = jnp.float64 if jnp.zeros(()).dtype == jnp.float64 else jnp.float32
    if kind == FREE:
        raise ValueError("free_weights_from: give a kernel kind (or None), not 'free'")
    if kind is None:
        if params:
            raise ValueError("free_weights_from: no filter (kind None) takes no parameters")
        if wavelengths is None:
            return np.array(linear_sampling_matrix(n), dtype=float)
        return np.asarray(linear_sampling_at(wavelengths, dtype), dtype=float)
    p = {**filter_defaults(kind), **dict(params or {})}
    if "extent" in p:
        if "radius" in p:
            raise ValueError(f"filter {kind!r}: give exactly one of 'extent' and 'radius'")
        p["radius"] = extent_to_radius(float(p.pop("extent")), n)
    if "radius" not in p:
        raise ValueError(f"filter {kind!r}: give 'radius' (target spacings) or 'extent'")
    radius = p.pop("radius")
    m = resampling_matrix(
        kind,
        n,
        float(radius),
        edge=edge,
        max_radius=max_radius,
        dtype=dtype,
        weights=weights,
        wavelengths=wavelengths,
        **{k: float(v) for k, v in p.items()},
    )
    return np.asarray(m, dtype=float)


def free_filter(
    kind: str | None, samples: int, params: Mapping[str, Any] | None = None, **options: Any
) -> dict[str, Any]:
    """``{"kind": "free", "weights": W}`` with W = :func:`free_weights_from` (same
    arguments): a filter mapping for :func:`~spectral_jax.evaluation.evaluate`."""
    return {"kind": FREE, "weights": free_weights_from(kind, samples, params, **options)}

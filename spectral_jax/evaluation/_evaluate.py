"""ΔE00 of a representation against the dense reference: the engine every study uses.

The parameter-free part (reference Lab, white, k, a fitted basis) is prepared once by
:class:`Evaluator`; :meth:`Evaluator.delta_e` then maps filter parameters to ΔE (I, K)
through one jitted function whose static arguments are the representation and the white
convention only, so new parameter values never retrace. :meth:`Evaluator.batch` maps over
many parameter sets with ``vmap`` inside ``lax.map`` over fixed-size chunks (bounded memory).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._limits import MAX_ABS_VALUE, check_limit
from ..colorimetry import ciede2000, reference_xyz, xyz_to_lab
from ..datasets import illuminant as _illuminant
from ..datasets import reflectances as _reflectances
from ..datasets import spectra_from_colour
from ..filters import (
    FREE,
    INDEXED,
    MAX_RADIUS,
    FilterParams,
    check_filter_params,
    collect_filter_violations,
    extent_to_radius,
    filter_defaults,
    free_params,
    indexed_params,
    make_filter,
    named_params,
    undefined_factor,
)
from ..representations import Representation, representation
from ._modes import WHITE_MODES

_INT = jnp.int32


def _row_scale(r):
    """σ = max|r| over the last axis (…, 1), gradient-free; 1 where that is 0 or not finite."""
    mag = jax.lax.stop_gradient(jnp.max(jnp.abs(r), axis=-1, keepdims=True))
    ok = (mag > 0) & jnp.isfinite(mag)
    return jnp.where(ok, mag, 1.0)


def _scaled_product_xyz(rep: Representation, s, r, k, state):
    """k · product(s, r) for a bilinear product, evaluated without intermediate overflow:
    ``σ_r · product(k·s, r/σ_r)`` with σ_r = max|r| per reflectance (gradient-free; exact by
    bilinearity). float32 otherwise overflows at S·R·weights ≳ 3e38 (a reflectance of 1e30
    through an amplifying filter) long before the colour itself does."""
    sigma = _row_scale(r)
    out = rep.product_xyz((k[:, None] * s)[:, None], (r / sigma)[None, :], state)
    return sigma[None, :, :] * out


def _folded_product_xyz(rep: Representation, ks, refl, params, state):
    """k · product(s, encode(R)) (I, K, 3) through :meth:`PointSampling.folded_xyz`, or None
    where the representation has no folded form. Scaled like :func:`_scaled_product_xyz`:
    ``σ · folded(R / σ)`` with σ = max|R| per (dense) reflectance, gradient-free and
    parameter-free (computed once per call, not per set)."""
    folded = getattr(rep, "folded_xyz", None)
    if folded is None:
        return None
    sigma = _row_scale(refl)
    xyz = folded(ks, refl / sigma, params, state)
    if xyz is None:
        return None
    # components first: each of X, Y, Z is contiguous for XYZ → Lab and CIEDE2000
    return jnp.moveaxis(sigma[None, None, :, 0] * xyz, 0, -1)


def _dense_lights_lab(rep: Representation, white: str, params, illum, refl, white_ref, k, state):
    """Test Lab (I, K, 3) with the lights kept dense (SPEC §3, ``lights: dense``): only the
    reflectances go through ``rep``; the colour is k·Σ S·R̂·x̄ȳz̄ (PS ``interpolants``: the
    exact integral). A linear method runs on R/σ (σ = max|R| per reflectance, gradient-free)
    and scales back, as the sampled path does, so float32 does not overflow early."""
    state = rep.bind(params, state)
    ks = k[:, None] * illum
    if rep.linear:
        sigma = _row_scale(refl)
        r = rep.encode_reflectances(refl / sigma, params, state)
        xyz = sigma[None, :, :] * rep.dense_light_xyz(ks, r, state)
    else:
        xyz = rep.dense_light_xyz(ks, rep.encode_reflectances(refl, params, state), state)
    if white == "represented":
        ones = rep.encode_reflectances(jnp.ones_like(illum[:1]), params, state)
        w = rep.dense_light_xyz(ks, ones, state)[:, 0]
    else:
        w = white_ref
    return xyz_to_lab(xyz, w[:, None, :])


def _test_lab(rep: Representation, white: str, params, illum, refl, white_ref, k, state):
    if getattr(rep, "lights", "sampled") == "dense":
        return _dense_lights_lab(rep, white, params, illum, refl, white_ref, k, state)
    state = rep.bind(params, state)
    s = rep.encode_illuminants(illum, params, state)
    xyz = None
    if isinstance(s, jax.Array):
        xyz = _folded_product_xyz(rep, k[:, None] * s, refl, params, state)
    if xyz is None:
        xyz = _product_xyz(rep, s, rep.encode_reflectances(refl, params, state), k, state)
    if white == "represented":
        ones = rep.encode_reflectances(jnp.ones_like(illum[:1]), params, state)
        w = k[:, None] * rep.product_xyz(s, jax.tree.map(lambda x: x[:1], ones), state)
    else:
        w = white_ref
    return xyz_to_lab(xyz, w[:, None, :])


def _product_xyz(rep: Representation, s, r, k, state):
    """k · product(s, r) (I, K, 3) of encoded lights s and reflectances r (the general path)."""
    if rep.linear and isinstance(s, jax.Array) and isinstance(r, jax.Array):
        return _scaled_product_xyz(rep, s, r, k, state)
    s_b = jax.tree.map(lambda x: x[:, None], s)
    r_b = jax.tree.map(lambda x: x[None, :], r)
    return k[:, None, None] * rep.product_xyz(s_b, r_b, state)


class Prepared(NamedTuple):
    """The parameter-free arrays of a scenario (a pytree: may be traced or device-put)."""

    illuminants: Any  # (I, 81)
    reflectances: Any  # (K, 81)
    lab_ref: Any  # (I, K, 3) reference Lab
    white_ref: Any  # (I, 3) reference white XYZ
    k: Any  # (I,) normalising factors
    state: Any  # the representation's prepared state (e.g. a fitted basis), or None


def delta_e_from(rep: Representation, white: str, params, arrays: Prepared):
    """ΔE00 (I, K) of ``rep`` at ``params`` from :class:`Prepared` ``arrays`` (may be
    traced). Pure: the one body behind every compiled evaluation."""
    illum, refl, lab_ref, white_ref, k, state = arrays
    return ciede2000(lab_ref, _test_lab(rep, white, params, illum, refl, white_ref, k, state))


#: :func:`delta_e_from` as the compiled evaluations trace it (single set and batched):
#: ``equinox.debug.get_num_traces(delta_e_program)`` counts the traces (tests check that
#: new parameter values never retrace).
delta_e_program = eqx.debug.assert_max_traces(delta_e_from, max_traces=None)
_delta_e = jax.jit(delta_e_program, static_argnums=(0, 1))


#: XLA options of :meth:`Evaluator.delta_e_once` (CPU): LLVM optimisation level 0 compiles
#: the single-set program faster and runs it slower: the better trade for a program asked a
#: handful of times (a float32 sweep's float64 re-evaluations, a group of one set).
ONCE_COMPILER_OPTIONS: dict[str, object] = {"xla_backend_optimization_level": 0}


@functools.cache
def _single_program(rep: Representation, white: str):
    """:func:`delta_e_program` with its static arguments bound, for ahead-of-time compiling."""
    return jax.jit(functools.partial(delta_e_program, rep, white))


def delta_e_traces() -> int:
    """How often the evaluations (single and batched) have been traced (``equinox.debug``)."""
    return eqx.debug.get_num_traces(delta_e_program)


@functools.partial(jax.jit, static_argnames=("rep", "white", "chunk"))
def _delta_e_batch(rep, white, params, shared, arrays: Prepared, chunk: int):
    """ΔE of P parameter sets, P a multiple of ``chunk``: ``lax.map`` over chunks of
    ``chunk`` sets, ``vmap`` within a chunk (bounded memory). ``shared`` holds parameters
    common to every set (the kind index: unbatched, ``lax.switch`` stays a branch instead of
    computing every kernel and selecting).

    Returns (ΔE (P, I, K), mean ΔE (P,), flags (P,)) — both forms from one program, so a
    sweep that keeps pairs and a grid that keeps means share its compilation (the caller
    reads back only the one it needs). A flagged set's filter weights are undefined (a
    parameter outside its kernel's domain, or a target sample whose support is empty or
    cancels: the checks of :func:`~spectral_jax.filters.resampling_matrix` collected as
    flags); its ΔE is NaN, never a fallback's plausible number."""

    def f(p):
        with collect_filter_violations() as flags:
            d = delta_e_program(rep, white, {**p, **shared}, arrays)
        bad = jnp.any(jnp.stack(flags)) if flags else jnp.zeros((), bool)
        d = jnp.where(bad, jnp.nan, d)
        return d, jnp.mean(d), bad

    size = jax.tree.leaves(params)[0].shape[0]
    n_chunks = size // chunk
    chunks = jax.tree.map(lambda x: x.reshape(n_chunks, chunk, *x.shape[1:]), params)
    d, mean, bad = jax.lax.map(jax.vmap(f), chunks)
    p = n_chunks * chunk
    return d.reshape(p, *d.shape[2:]), mean.reshape(p), bad.reshape(p)


@functools.partial(jax.jit, static_argnames=("product",))
def _reference(illuminants, reflectances, product):
    """Reference Lab (I, K, 3), white (I, 3) and k (I,): one compiled program per shape
    (run eagerly, these ~40 small operations would each compile a program)."""
    xyz, w, k = reference_xyz(reflectances[None], illuminants[:, None], product)
    white = w[:, 0]
    return xyz_to_lab(xyz, white[:, None]), white, k[:, 0]


@functools.cache
def parameter_mesh(devices: int):
    """A 1-D ``jax.sharding.Mesh`` (axis ``"p"``) over the first ``devices`` local devices."""
    from jax.sharding import Mesh

    local = jax.local_devices()
    if not 1 <= devices <= len(local):
        raise ValueError(f"devices must be in 1..{len(local)} (local devices), got {devices}")
    return Mesh(np.asarray(local[:devices]), ("p",))


def bucket_size(size: int) -> int:
    """The padded batch size for ``size`` parameter sets: the next power of two (so ragged
    groups of 3, 5, 7 … sets reuse one compiled program per bucket)."""
    return 1 << max(0, int(size) - 1).bit_length()


def _is_concrete(x) -> bool:
    return not isinstance(x, jax.core.Tracer)


def _is_colour_object(x) -> bool:
    """A colour-science SpectralDistribution / MultiSpectralDistributions (or a dict of them)."""
    if isinstance(x, Mapping):
        return bool(x) and all(hasattr(v, "align") for v in x.values())
    if isinstance(x, list | tuple):
        return bool(x) and all(hasattr(v, "align") and hasattr(v, "wavelengths") for v in x)
    return hasattr(x, "align") and hasattr(x, "wavelengths")


def resolve_reflectances(reflectances) -> tuple[list[str], Any]:
    """A dataset name, a CSV path, colour-science spectra, or an array (K, 81) → (labels, array).

    colour-science objects are aligned to 380–780 nm / 5 nm with its ``align`` defaults."""
    if isinstance(reflectances, str) or hasattr(reflectances, "__fspath__"):
        return _reflectances(str(reflectances))
    if _is_colour_object(reflectances):
        return spectra_from_colour(reflectances)
    arr = _real_array(reflectances, "reflectances")
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[-1] != 81 or arr.shape[0] == 0:
        raise ValueError(
            f"reflectances must be a dataset name, a CSV path or an array (K, 81) on the "
            f"380–780/5 nm grid; got shape {tuple(arr.shape)}"
        )
    _check_values(arr, "reflectances")
    arr = jnp.asarray(arr)
    return [f"#{i}" for i in range(arr.shape[0])], arr


def _real_array(x, what: str):
    """``x`` as an array of real numbers (numpy, or the JAX array given); ValueError (not
    TypeError) for object, string, complex or ragged input."""
    if isinstance(x, jax.Array) or hasattr(x, "aval"):  # traced or on device: as given
        arr = x
    else:
        try:
            host = np.asarray(x)
        except (TypeError, ValueError):  # ragged nesting, names mixed with arrays
            raise ValueError(
                f"{what}: not an array of numbers (ragged, or names mixed with arrays)"
            ) from None
        if host.dtype.kind not in "biuf":
            raise ValueError(f"{what}: expected real numbers, got an array of dtype {host.dtype}")
        arr = host
    if getattr(arr, "dtype", None) is not None and np.dtype(arr.dtype).kind == "c":
        raise ValueError(f"{what}: expected real numbers, got complex values")
    return arr  # host arrays stay numpy until checked: 1e300 must not become inf first


def _check_values(arr, what: str) -> None:
    """Concrete spectra: finite and within ±:data:`~spectral_jax._limits.MAX_ABS_VALUE`
    (beyond it XYZ overflows: NaN in float32 at 1e38, a wrong 0 in float64 at 1e300)."""
    if not _is_concrete(arr):
        return
    host = np.asarray(arr)
    if not np.all(np.isfinite(host)):
        bad = int(np.argwhere(~np.isfinite(host))[0][0])
        raise ValueError(f"{what}: row {bad} contains NaN or inf")
    big = np.abs(host) > MAX_ABS_VALUE
    if big.any():
        row, col = (int(i) for i in np.argwhere(big)[0])
        raise ValueError(
            f"{what}: row {row} holds {float(host[row, col]):.3g} (wavelength {380 + 5 * col} "
            f"nm), beyond ±{MAX_ABS_VALUE:g}, the range the computation keeps finite"
        )


#: Batched parameters with trailing axes of their own: (P, N) wavelengths, (P, slots) shape,
#: (P, 9) warp knots, (P, N, 81) free-filter weights; their dimensions in a batch.
_MATRIX_PARAMS = {"wavelengths": 2, "shape": 2, "warp": 2, "weights": 3}


def check_real(value, where: str, ndim: int | None = 0) -> None:
    """A concrete filter parameter is a real number (int or float, NumPy or JAX; never a
    string, bool, complex or object) with ``ndim`` dimensions (None: any), else a one-line
    ValueError naming ``where``. Tracers pass (their dtype is JAX's, their shape the
    caller's). Numeric strings are refused too: YAML and JSON give numbers already, and
    accepting ``"0.3"`` for one parameter but not another was the inconsistency."""
    if not _is_concrete(value):
        return
    if isinstance(value, (str, bytes, bool, np.bool_)) or value is None:
        raise ValueError(f"{where}: expected a real number, got {value!r}")
    if isinstance(value, (int, float, np.integer, np.floating)):
        if ndim not in (None, 0):
            raise ValueError(f"{where}: expected {ndim} dimension(s), got a scalar {value!r}")
        return
    try:
        kind = np.asarray(value).dtype.kind
    except (TypeError, ValueError):  # ragged lists and the like
        kind = "O"
    if kind not in "iuf":
        what = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes"}
        got = what.get(kind, f"{type(value).__name__} of dtype {'object' if kind == 'O' else kind}")
        raise ValueError(f"{where}: expected real numbers, got {got}")
    shape = np.shape(value)
    if ndim is not None and len(shape) != ndim:
        raise ValueError(
            f"{where}: expected {'a scalar' if ndim == 0 else f'{ndim} dimension(s)'}, "
            f"got shape {tuple(shape)}"
        )


def _check_batch_shapes(params: Mapping) -> None:
    """A batch is P ≥ 1 parameter sets: every parameter (P,) — (P, …) for the matrix ones —
    with one P; else a ValueError naming it (not an IndexError or TypeError later)."""
    if not params:
        raise ValueError("batch: no parameters given (use delta_e({}) for none)")
    sizes = {}
    leaves = [  # in the caller's order: the first bad one is the one the caller gave
        ((key, *path), leaf)
        for key, value in params.items()
        for path, leaf in jax.tree_util.tree_leaves_with_path(value)
    ]
    for path, leaf in leaves:
        k = ".".join(str(getattr(p, "key", p)) for p in path)
        name = str(getattr(path[-1], "key", path[-1]))  # a separate filter's role.name
        want = _MATRIX_PARAMS.get(name, 1)
        if jnp.ndim(leaf) != want:
            each = {2: ", each a row", 3: ", each a matrix"}.get(want, "")
            raise ValueError(
                f"batch: parameter {k!r} must have {want} dimension(s) (one value per "
                f"set{each}), got shape {tuple(jnp.shape(leaf))}"
            )
        sizes[k] = int(jnp.shape(leaf)[0])
    if len(set(sizes.values())) > 1:
        raise ValueError(f"batch: parameters of different lengths {sizes}")
    if not min(sizes.values(), default=0):
        raise ValueError("batch: empty parameter arrays (need at least one parameter set)")


def resolve_illuminants(illuminants) -> tuple[list[str], Any]:
    """Names (``"FL2"``), a list of names, colour-science spectra, or an array (I, 81)."""
    if isinstance(illuminants, str):
        illuminants = [illuminants]
    if _is_colour_object(illuminants):
        names, arr = spectra_from_colour(illuminants)
        return names, jnp.asarray(arr)
    if isinstance(illuminants, Sequence) and all(isinstance(x, str) for x in illuminants):
        if not illuminants:
            raise ValueError("illuminants: empty list")
        return list(illuminants), jnp.stack([jnp.asarray(_illuminant(n)) for n in illuminants])
    arr = _real_array(illuminants, "illuminants")
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[-1] != 81 or arr.shape[0] == 0:
        raise ValueError(f"illuminants: expected names or an array (I, 81), got {arr.shape}")
    _check_values(arr, "illuminants")
    arr = jnp.asarray(arr)
    return [f"S{i}" for i in range(arr.shape[0])], arr


def split_filter(
    filter: Mapping | FilterParams | None, samples: int | None = None
) -> tuple[str | None, dict]:
    """``{"kind": "mitchell", "radius": 2.5, "b": -1, "c": .5}`` or
    ``filters.Mitchell(2.5, b=-1, c=.5)`` → ("mitchell", params).

    Give exactly one of ``radius`` (target sample spacings) and ``extent`` (the thesis's e,
    dense 5 nm samples; mapped to ``radius = 2.5 · e / Δ_N`` of PS-``samples``, SPEC §4)."""
    if filter is None:
        return None, {}
    if isinstance(filter, FilterParams):
        return filter.kind, _checked_filter(filter).named()
    if not isinstance(filter, Mapping) or "kind" not in filter:
        raise ValueError(f"filter must be None or a mapping with a 'kind' key, got {filter!r}")
    kind = filter["kind"]
    if kind == FREE:  # the (N, 81) matrix itself (SPEC §4)
        return FREE, free_params(filter, samples)
    params = {k: v for k, v in filter.items() if k != "kind"}
    if "extent" in params:
        params["radius"] = _extent_radius(kind, params, samples)
    if "radius" not in params and not set(params) - {"radius", *filter_defaults(kind)}:
        raise ValueError(
            f"filter {kind!r}: give 'radius' (in target sample spacings) or 'extent' (the "
            "thesis's extent e in dense 5 nm samples)"
        )
    return kind, _checked_filter(make_filter(kind, params)).named()


def _checked_filter(p: FilterParams) -> FilterParams:
    """A filter's parameter object with real, finite values inside its domains (the
    kind's :meth:`~spectral_jax.filters.FilterParams.check`; traced values are checked
    inside the resampling matrix: ``filters.undefined_factor``)."""
    for name, v in p.named().items():
        check_real(v, f"filter {p.kind!r}: parameter {name}")
        if _is_concrete(v) and not np.all(np.isfinite(np.asarray(v, dtype=float))):
            raise ValueError(f"filter {p.kind!r}: parameter {name}={v!r} is not finite")
    return p.check("filter", MAX_RADIUS)


def _host_values(params: Mapping) -> dict | None:
    """``params`` with every leaf as its concrete value: a tracer of ``jax.grad`` outside
    ``jit`` holds one (``Tracer.to_concrete_value``); None when any leaf is abstract (under
    ``jit`` or ``vmap``)."""
    leaves, tree = jax.tree.flatten(params)
    values = []
    for leaf in leaves:
        if isinstance(leaf, jax.core.Tracer):
            to_value = getattr(leaf, "to_concrete_value", None)
            leaf = to_value() if to_value is not None else None
            if leaf is None:
                return None
        values.append(leaf)
    return jax.tree.unflatten(tree, values)


def _extent_radius(kind: str, params: dict, samples: int | None):
    """Pop ``extent`` from ``params`` and return its radius at PS-``samples`` (traceable)."""
    if "radius" in params:
        raise ValueError(f"filter {kind!r}: give exactly one of 'extent' and 'radius', not both")
    if samples is None:
        raise ValueError(
            f"filter {kind!r}: 'extent' needs the number of PS samples N (r = 2.5·e/Δ_N)"
        )
    e = params.pop("extent")
    check_real(e, f"filter {kind!r}: parameter extent")
    if _is_concrete(e) and not np.all(np.asarray(e, dtype=float) > 0):
        raise ValueError(f"filter {kind!r}: extent must be > 0 (dense 5 nm samples), got {e!r}")
    return extent_to_radius(e, int(samples))


def check_luminance(illuminants) -> None:
    """An illuminant with Σ S ȳ ≤ 0 (all zero, or negative) has no white (k = 100 / Σ S ȳ is
    undefined) and would score ΔE ≡ 0: a ValueError naming its row (concrete arrays only)."""
    if not _is_concrete(illuminants):
        return
    from ..datasets import cmfs

    lum = np.asarray(illuminants, dtype=float) @ np.asarray(cmfs())[:, 1]
    bad = np.flatnonzero(~(lum > 0))
    if bad.size:
        raise ValueError(
            f"illuminants: row {int(bad[0])} has zero (or negative) luminance Σ S·ȳ = "
            f"{lum[bad[0]]:g}; an illuminant must emit light"
        )


FILTER_ROLES = ("illuminants", "reflectances")


def resolve_filter(filter: Mapping | None, *args) -> tuple[dict, dict]:
    """A filter argument → (PS options, params); the filter-shaped parts go through
    :func:`split_filter` (``args`` are passed on to it).

    - ``None`` → ``{"filter": None}``;
    - ``{"kind": ..., "weights": "integrated", ...}`` → ``{"filter": kind, "weights": w}``
      (``weights`` defaults to ``"sampled"``);
    - ``{"illuminants": F1, "reflectances": F2}`` (each None or a filter mapping; a missing
      side is None) → ``{"separate": ((kind1, w1), (kind2, w2))}`` and params
      ``{"illuminants": p1, "reflectances": p2}``.
    """
    from ..filters import WEIGHT_MODES

    def one(f, where):
        if f is None:
            return (None, "sampled"), {}
        if isinstance(f, FilterParams):  # sampled weights (a mapping chooses others)
            kind, params = split_filter(f)
            return (kind, "sampled"), params
        if not isinstance(f, Mapping):
            raise ValueError(f"{where} must be None or a filter mapping, got {f!r}")
        if f.get("kind") == FREE:  # its "weights" is the matrix, not a weight mode
            return (FREE, "sampled"), free_params(f, *args[:1], where=where)
        weights = f.get("weights", "sampled")
        if weights not in WEIGHT_MODES:
            raise ValueError(
                f"{where}: unknown weights {weights!r}; valid: {', '.join(WEIGHT_MODES)}"
            )
        kind, params = split_filter({k: v for k, v in f.items() if k != "weights"}, *args)
        return (kind, weights), params

    if isinstance(filter, Mapping) and "kind" not in filter and set(filter) & set(FILTER_ROLES):
        unknown = set(filter) - set(FILTER_ROLES)
        if unknown:
            raise ValueError(
                f"separate filters: unknown key(s) {sorted(unknown)}; valid: {list(FILTER_ROLES)}"
            )
        parts = [one(filter.get(role), f"filter.{role}") for role in FILTER_ROLES]
        return {"separate": tuple(p[0] for p in parts)}, {
            role: p[1] for role, p in zip(FILTER_ROLES, parts, strict=True)
        }
    (kind, weights), params = one(filter, "filter")
    return {"filter": kind, "weights": weights}, params


def check_wavelengths(wavelengths, samples: int):
    """Non-uniform PS positions: (N,) strictly increasing inside [380, 780] nm (concrete
    values are checked; traced ones pass). Returns the array."""
    w = jnp.asarray(wavelengths)
    if w.ndim != 1 or w.shape[0] != int(samples):
        raise ValueError(
            f"wavelengths: expected {int(samples)} positions (one per PS sample), got shape "
            f"{tuple(w.shape)}"
        )
    if _is_concrete(w):
        a = np.asarray(w, dtype=float)
        if not np.all(np.isfinite(a)):
            raise ValueError("wavelengths: contains NaN or inf")
        if a[0] < 380.0 or a[-1] > 780.0:
            raise ValueError(f"wavelengths: must lie in [380, 780] nm, got {a[0]:g}…{a[-1]:g}")
        bad = np.flatnonzero(np.diff(a) <= 0)
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"wavelengths: must be strictly increasing; position {i + 1} ({a[i + 1]:g}) "
                f"follows {a[i]:g}"
            )
    return w


def check_warp(warp):
    """MESE's warp: 9 knot phases, φ(380) = −π, φ(780) = 0, strictly increasing (concrete
    values are checked; traced ones pass). Returns the array."""
    w = jnp.asarray(warp)
    if w.ndim != 1 or w.shape[0] != 9:
        raise ValueError(
            f"warp: expected 9 knot phases (380, 430, …, 780 nm), got shape {tuple(w.shape)}"
        )
    if _is_concrete(w):
        a = np.asarray(w, dtype=float)
        if not np.all(np.isfinite(a)):
            raise ValueError("warp: contains NaN or inf")
        if abs(a[0] + np.pi) > 1e-6 or abs(a[-1]) > 1e-6:
            raise ValueError(
                f"warp: must run from -pi at 380 nm to 0 at 780 nm, got {a[0]:g}…{a[-1]:g}"
            )
        bad = np.flatnonzero(np.diff(a) <= 0)
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"warp: must be strictly increasing; knot {i + 1} ({a[i + 1]:g}) follows {a[i]:g}"
            )
    return w


def core_representation(rep: Representation, pad_samples: bool = False) -> Representation:
    """What an Evaluator of ``rep`` compiles: ``rep`` with a shared, sampled filter's kind
    made data (``with_kind_as_data``), and with ``pad_samples`` PS-N as its sample bucket's
    (``with_samples_as_data``) where it can be; else ``rep`` itself."""
    if pad_samples and hasattr(rep, "with_samples_as_data"):
        padded = rep.with_samples_as_data()
        if padded is not rep:
            return padded
    to_data = getattr(rep, "with_kind_as_data", None)
    return to_data() if to_data is not None else rep


class Evaluator(eqx.Module):
    """Prepared scenario: ``Evaluator(rep, illuminants, reflectances).delta_e(params)``.

    ``illuminants`` and ``reflectances`` take what :func:`evaluate` takes (resolved by
    :func:`resolve_illuminants` / :func:`resolve_reflectances`): names (``["FL2", "FL7"]``,
    ``"builtin"``), a CSV path, colour-science spectra (one, a list, a dict) or arrays
    (I, 81) / (K, 81) on the 380–780/5 nm grid. ``product`` follows the representation
    (``interpolants`` for PS changes the reference integral too). ``dtype``
    (``"float32"``/``"float64"``, :func:`compute_dtype`) casts the spectra; ``None`` keeps
    the arrays' own dtype (JAX's default float for names and lists). ``devices``: see
    :attr:`devices`. ``pad_samples``: a PS-N whose filter kind can be data runs as its
    sample bucket's program (``PointSampling.with_samples_as_data``: PS4…PS16 share one),
    its ΔE equal to its own to rounding (≤ ~1e-12 in float64: the kernel sums run in another
    order); it takes no ``wavelengths``.
    ``lights``: None keeps ``rep``'s own; ``"sampled"``/``"dense"`` replaces it (SPEC §3).

    An ``equinox.Module``: a frozen pytree whose leaves are the prepared arrays
    (:attr:`arrays`) and whose static part is the representation, the white convention, the
    labels and the device count — exactly what the compiled evaluations take, so an
    Evaluator can itself be passed through ``jax.jit``.
    """

    rep: Representation = eqx.field(static=True)
    white: str = eqx.field(static=True)
    #: What the compiled programs run: ``rep`` with a shared, sampled filter's kind made
    #: data (``filters.INDEXED``), so every kind runs one program; else ``rep`` itself.
    core_rep: Representation = eqx.field(static=True)
    illuminant_labels: tuple[str, ...] = eqx.field(static=True)
    reflectance_labels: tuple[str, ...] = eqx.field(static=True)
    #: The prepared arrays (:class:`Prepared`), what every compiled evaluation takes.
    arrays: Prepared
    #: Local devices :meth:`batch` splits the parameter axis over (None: all of them).
    devices: int | None = eqx.field(static=True)

    def __init__(
        self,
        rep: Representation,
        illuminants,
        reflectances,
        white: str = "reference",
        dtype: str | None = None,
        devices: int | None = None,
        pad_samples: bool = False,
        lights: str | None = None,
    ):
        if lights is not None and lights != getattr(rep, "lights", None):
            try:
                rep = dataclasses.replace(rep, lights=lights)
            except TypeError:
                raise ValueError(f"{rep.method}: takes no lights option") from None
        if white not in WHITE_MODES:
            raise ValueError(f"unknown white {white!r}; valid: {', '.join(WHITE_MODES)}")
        dtype = None if dtype is None else compute_dtype(dtype)  # None: keep the inputs'
        self.rep, self.white = rep, white
        ill_labels, illuminants = resolve_illuminants(illuminants)
        refl_labels, reflectances = resolve_reflectances(reflectances)
        self.illuminant_labels = tuple(ill_labels)
        self.reflectance_labels = tuple(refl_labels)
        illuminants = jnp.asarray(illuminants, dtype)
        reflectances = jnp.asarray(reflectances, dtype)
        check_luminance(illuminants)
        product = getattr(rep, "product", "samples")
        lab_ref, white_ref, k = _reference(illuminants, reflectances, product)
        state = rep.prepare(illuminants, reflectances)
        self.core_rep = core_representation(rep, pad_samples)
        if self.padded:
            float_dtype = np.dtype(jnp.result_type(reflectances.dtype, jnp.float32))
            state = jax.tree.map(jnp.asarray, rep.padded_state(float_dtype))
        self.arrays = Prepared(illuminants, reflectances, lab_ref, white_ref, k, state)
        self.devices = None if devices is None else int(devices)

    @property
    def padded(self) -> bool:
        """True when PS-N runs as its sample bucket's program (``pad_samples``)."""
        from ..representations.point import PaddedPointSampling

        return isinstance(self.core_rep, PaddedPointSampling)

    @property
    def illuminants(self):
        return self.arrays.illuminants

    @property
    def reflectances(self):
        return self.arrays.reflectances

    @property
    def lab_ref(self):
        return self.arrays.lab_ref

    @property
    def white_ref(self):
        return self.arrays.white_ref

    @property
    def k(self):
        return self.arrays.k

    @property
    def state(self):
        return self.arrays.state

    def _named(self, params: Mapping | FilterParams) -> dict:
        """The parameters as the representation's dict: a filter's parameter object
        (``filters.Mitchell(radius, b, c)``, one set or a batch; for separate filters the
        value of a role) becomes its named fields once its kind is the representation's."""
        if isinstance(params, FilterParams):
            return self._filter_kind_checked(params, None).named()
        return {
            k: self._filter_kind_checked(v, k).named() if isinstance(v, FilterParams) else v
            for k, v in params.items()
        }

    def _filter_kind_checked(self, p: FilterParams, role: str | None) -> FilterParams:
        filter_of = getattr(self.rep, "filter_of", None)
        shared = getattr(self.rep, "separate", None) is None
        want = None
        if filter_of is not None and (role is None) == shared and role in (None, *FILTER_ROLES):
            want = filter_of(role or "reflectances")[0]
        if want != p.kind:
            where = "filter" if role is None else f"filter.{role}"
            raise ValueError(
                f"{where}: parameters of a {p.kind!r} filter given to "
                f"{self.rep.method}{self.rep.samples} whose filter there is {want!r}"
            )
        return p

    def _canonical(self, params: Mapping | FilterParams) -> dict:
        """Parameters as arrays of the evaluator's float dtype (not weakly typed), so a
        Python float, an int, np.float64 or a float32 array of the same value all hit one
        compiled program. A filter's parameter object becomes the representation's dict
        here (:meth:`_named`), and, where the kind is data, its private layout
        (``kind_index`` and ``shape`` slots: one program for every kind)."""
        dtype = jnp.result_type(self.reflectances.dtype, jnp.float32)
        params = self._named(params)
        checked = getattr(self.rep, "checked_params", None)
        if checked is not None:  # e.g. a free filter's (N, 81) weights
            params = checked(params)
        if self.padded and "wavelengths" in params:
            raise ValueError("an Evaluator with pad_samples=True takes no 'wavelengths'")
        indexed = getattr(self.core_rep, "filter", None) == INDEXED
        if indexed and self.core_rep is not self.rep and "kind_index" not in params:
            wavelengths = params.pop("wavelengths", None)
            if "radius" not in params:
                raise ValueError(f"filter {self.rep.filter!r}: parameters need a 'radius'")
            params = indexed_params(self.rep.filter, params)
            if wavelengths is not None:
                params["wavelengths"] = wavelengths

        def cast(v, k):
            want = _INT if k == "kind_index" else dtype
            if isinstance(v, jax.core.Tracer):
                return jnp.asarray(v, want)
            check_real(v, f"parameter {k!r}", ndim=None)  # "0.3" would cast silently
            return jnp.asarray(np.asarray(v, want))  # cast on the host: no eager program

        return {k: jax.tree.map(lambda v, k=k: cast(v, k), v) for k, v in params.items()}

    def delta_e(self, params: Mapping | FilterParams | None = None):
        """ΔE00 (I, K) for one parameter set (dict of scalars; ``{}`` for none).

        Concrete filter values outside their domains are a ValueError naming the parameter
        (checked on the host first); a violation the program meets (traced values under
        ``jit``/``vmap``, or a support that holds no dense node or cancels) gives NaN ΔE and
        gradients and one ``filters.FilterDomainWarning`` line."""
        params = self._canonical(params or {})
        self._check_domains(params)
        return _delta_e(self.core_rep, self.white, params, self.arrays)

    def _check_domains(self, params: dict) -> None:
        """The NumPy domain check of concrete filter values (no program runs for it)."""
        rep = self.core_rep
        if not hasattr(rep, "filter_of"):
            return
        params = _host_values(params)  # jax.grad's tracers outside jit hold their values
        if params is None:
            return
        for role in ("illuminants", "reflectances"):
            kind = rep.filter_of(role)[0]
            if kind is None or kind == FREE:
                continue
            p = rep.filter_params(params, role)
            if kind == INDEXED:
                if np.ndim(p.get("kind_index", 0)) != 0:
                    continue  # a batch's arrays: the batched program flags them
                kind, named = named_params(int(p.pop("kind_index")), p.pop("shape"))
                p = {**p, **named}
            if any(np.ndim(v) for v in p.values()):
                continue
            check_filter_params(kind, p, "filter", getattr(rep, "max_radius", None))

    def delta_e_once(self, params: Mapping | FilterParams | None = None):
        """:meth:`delta_e` from a program compiled for a few calls (:data:`ONCE_COMPILER_OPTIONS`
        on CPU: less compile time, more run time), shared across threads; equal
        to :meth:`delta_e` to ~1e-15 relative in float64 (another compilation of the same
        arithmetic). Traced parameters go to :meth:`delta_e`."""
        from .._compiled import compiled

        params = self._canonical(params or {})
        if any(isinstance(x, jax.core.Tracer) for x in jax.tree.leaves(params)):
            return _delta_e(self.core_rep, self.white, params, self.arrays)
        self._check_domains(params)
        options = ONCE_COMPILER_OPTIONS if jax.default_backend() == "cpu" else {}
        program = _single_program(self.core_rep, self.white)
        key = ("delta_e_once", self.core_rep, self.white)
        exe, _ = compiled(key, program, params, self.arrays, options=options)
        return exe(params, self.arrays)

    def mean(self, params: Mapping | FilterParams | None = None):
        return jnp.mean(self.delta_e(params))

    def batch(
        self,
        params: Mapping | FilterParams,
        chunk: int = 64,
        reduce: str | None = "mean",
        devices: int | None = None,
    ):
        """ΔE for P parameter sets (dict of (P,) arrays): (P,) means or (P, I, K).

        Concrete parameters are evaluated in blocks of :data:`BLOCK` sets, one call of one
        compiled program per block (the last block padded by repeating its last set): a
        batch of any size — a sweep group, a grid, a heat map — reuses the one program of
        this representation and these data shapes, and a set's ΔE does not depend on the
        batch it came in. Within a block, ``lax.map`` runs over chunks of ``chunk`` sets,
        ``vmap`` within a chunk (bounded memory). A set whose filter weights are undefined
        (see :meth:`batch_flagged`) is a ValueError naming it.

        The parameter axis is split over ``devices`` local devices (default
        :attr:`devices`, else ``jax.local_device_count()``): P is padded to a multiple of
        ``devices × chunk``, each device runs the same single-device program on its shard
        (dispatched asynchronously, so the devices work concurrently), and the shards are
        assembled into one global array with a ``NamedSharding`` over a 1-D ``Mesh`` (axis
        ``"p"``). Running the identical program makes the values equal a one-device run bit
        for bit. For several hosts call ``jax.distributed.initialize()`` first and give each
        process its share of the sets (:func:`spectral_jax.solvers.grid_search` does).
        Traced parameters (under ``jit``/``grad``) run as one traced program instead (an
        undefined set is then NaN in value and gradient, with one
        ``filters.FilterDomainWarning`` line).
        """
        out, flags = self._batch(params, chunk, reduce, devices)
        if flags is not None and flags.any():
            params = self._named(params)
            i = int(np.flatnonzero(flags)[0])
            shown = ", ".join(
                f"{k}={float(np.asarray(v)[i]):g}" for k, v in params.items() if np.ndim(v) == 1
            )
            kind = getattr(self.rep, "filter", None) or getattr(self.rep, "separate", None)
            raise ValueError(
                f"filter {kind!r} on {self.rep.method}{self.rep.samples}: parameter set {i} "
                f"({shown}; {int(flags.sum())} set(s) in all) has a parameter outside its "
                "domain or a target sample whose support holds no dense node or cancels; "
                "no unfiltered fallback"
            )
        return out

    def batch_flagged(
        self,
        params: Mapping | FilterParams,
        chunk: int = 64,
        reduce: str | None = "mean",
        devices: int | None = None,
    ) -> tuple[Any, np.ndarray]:
        """(:meth:`batch`'s ΔE, flags (P,) bool) for concrete parameters, without raising: a
        flagged set's filter weights are undefined (a parameter outside its kernel's domain,
        or a kernel that is zero or cancels over some target sample's support, e.g. Mitchell
        b = 3, c = 1 at the thesis's extent 3) and its ΔE is NaN. The same program as
        :meth:`batch`: a sweep finds its few degenerate sets in the run itself."""
        out, flags = self._batch(params, chunk, reduce, devices)
        if flags is None:
            raise ValueError("batch_flagged takes concrete parameters (not traced)")
        return out, flags

    def _batch(self, params: Mapping | FilterParams, chunk: int, reduce, devices):
        params = self._canonical(params)
        _check_batch_shapes(params)
        size = int(jax.tree.leaves(params)[0].shape[0])
        check_limit("chunk", chunk, "chunk")  # before anything is sized by it
        chunk = int(max(1, chunk))
        shared = {}
        traced = any(isinstance(x, jax.core.Tracer) for x in jax.tree.leaves(params))
        if "kind_index" in params:  # one kind per batch (an Evaluator has one kind)
            index = params.pop("kind_index")
            shared["kind_index"] = index[0] if traced else np.asarray(index)[0]
        if traced:
            return self._traced_batch(params, shared, size, chunk, reduce), None
        n_dev = int(devices or self.devices or jax.local_device_count())
        step = n_dev * chunk
        padded = -(-size // step) * step
        host = jax.tree.map(lambda x: _pad_rows(np.asarray(x), padded), params)
        block = max(chunk, BLOCK - BLOCK % chunk)
        share = padded // n_dev
        outs, flags = [], []
        for i, device in enumerate(self._devices(n_dev)):
            shard = jax.tree.map(lambda x, i=i: x[i * share : (i + 1) * share], host)
            args = self.arrays if n_dev == 1 else jax.device_put(self.arrays, device)
            parts = []
            for start in range(0, share, block):
                part = jax.tree.map(lambda x, s=start: _pad_rows(x[s : s + block], block), shard)
                part = jax.device_put(part, device)
                # one program whatever ``reduce`` (it returns pairs and means)
                d, mean, bad = _delta_e_batch(self.core_rep, self.white, part, shared, args, chunk)
                parts.append((mean if reduce == "mean" else d, bad, min(block, share - start)))
            # read back only once every block is dispatched (the devices work meanwhile)
            flags += [np.asarray(b)[:m] for _, b, m in parts]
            if n_dev == 1:  # on the host: eager slices and concatenations compile programs
                outs.append(np.concatenate([np.asarray(o)[:m] for o, _, m in parts]))
            else:
                outs.append(jnp.concatenate([o[:m] for o, _, m in parts]))
        flags = np.concatenate(flags)[:size]
        if n_dev == 1:
            out = outs[0]
            return jnp.asarray(out if padded == size else out[:size]), flags
        from jax.sharding import NamedSharding, PartitionSpec

        sharding = NamedSharding(parameter_mesh(n_dev), PartitionSpec("p"))
        shape = (padded, *outs[0].shape[1:])
        out = jax.make_array_from_single_device_arrays(shape, sharding, outs)
        return (out if padded == size else jnp.asarray(np.asarray(out)[:size])), flags

    @staticmethod
    def _devices(n_dev: int):
        return [None] if n_dev == 1 else list(parameter_mesh(n_dev).devices.flat)

    def _traced_batch(self, params: dict, shared: dict, size: int, chunk: int, reduce):
        """:meth:`batch` of traced parameters: one program, P padded to a power of two."""
        padded = -(-bucket_size(size) // chunk) * chunk
        if padded != size:
            params = jax.tree.map(
                lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], padded - size, 0)]), params
            )
        d, mean, bad = _delta_e_batch(self.core_rep, self.white, params, shared, self.arrays, chunk)
        out = mean if reduce == "mean" else d
        # NaN already where a set is flagged; the factor warns once and makes the gradients
        # NaN too (filters.undefined_factor: a traced batch has no host to raise on)
        factor = undefined_factor(bad, f"{self.rep.method}{self.rep.samples}")
        floats = [v for v in jax.tree.leaves(params) if jnp.issubdtype(v.dtype, jnp.floating)]
        probe = sum(jnp.sum((v - jax.lax.stop_gradient(v)).reshape(padded, -1), 1) for v in floats)
        per_set = (padded,) + (1,) * (out.ndim - 1)
        out = out * factor.reshape(per_set) + (probe * (factor - 1)).reshape(per_set)
        return out[:size]


#: Parameter sets per call of the batched program (:meth:`Evaluator.batch`).
BLOCK = 256


def _pad_rows(x: np.ndarray, rows: int) -> np.ndarray:
    """``x`` padded to ``rows`` rows by repeating its last row (NumPy, host side)."""
    if x.shape[0] == rows:
        return x
    return np.concatenate([x, np.repeat(x[-1:], rows - x.shape[0], 0)])


def compute_dtype(dtype: str | None):
    """The float dtype an evaluation computes in: ``None`` → JAX's default float (float32,
    or float64 after ``jax.config.update("jax_enable_x64", True)``; the CLI enables it
    unless ``--no-x64``), ``"float32"`` or ``"float64"`` (which needs x64 enabled: JAX
    would silently compute in float32 otherwise, so that is a ValueError)."""
    if dtype is None:
        return jnp.float64 if jax.config.jax_enable_x64 else jnp.float32
    if str(dtype) not in ("float32", "float64"):
        raise ValueError(f"dtype must be None, 'float32' or 'float64', got {dtype!r}")
    if str(dtype) == "float64" and not jax.config.jax_enable_x64:
        raise ValueError(
            "dtype='float64' needs 64-bit JAX: call jax.config.update('jax_enable_x64', "
            "True) at start-up (float32 is JAX's default; accuracy in float32: README)"
        )
    return jnp.dtype(str(dtype))


def evaluate(
    method: str,
    samples: int,
    illuminants,
    reflectances="builtin",
    filter: Mapping | FilterParams | None = None,
    white: str = "reference",
    product: str = "samples",
    wavelengths=None,
    dtype: str | None = None,
    lights: str | None = None,
    warp=None,
    **options,
):
    """ΔE00 (len(illuminants), K) of ``method``-``samples`` against the dense reference.

    >>> de = evaluate("PS", 16, ["FL2", "FL7", "FL11"], filter={"kind": "mitchell",
    ...               "radius": 2.5, "b": -1.0, "c": 0.5})
    >>> de.shape, round(float(de.mean()), 3)  # SPEC §5: 0.809
    ((3, 342), 0.809)

    ``jax.grad`` works with respect to the numbers in ``filter`` and an array of
    reflectances. ``options`` go to the representation (``edge``, ``basis``, ``threshold``…).
    ``filter`` may carry ``"weights": "integrated"`` or be ``{"illuminants": F1,
    "reflectances": F2}`` (separate filters, SPEC §4); ``wavelengths`` (N,) places the PS
    samples (strictly increasing in [380, 780] nm; traced values allowed).

    ``lights``: ``"sampled"`` (the thesis: lights go through the method too) or
    ``"dense"`` (lights stay on the 5 nm grid, only the reflectances are represented; SPEC
    §3); ``None`` is the method's default (``"sampled"``; MESE and SIGMOID: ``"dense"``).
    ``warp`` (9,): MESE's phases at the knots 380, 430, …, 780 nm (traced; default linear).

    Bad input is a one-line ValueError: names, shapes, kinds (real numbers only, no
    strings), filter domains and supports — also under ``jax.grad``, whose tracers carry
    their values. Under ``jax.jit``/``jax.vmap`` the values are abstract: a filter value
    outside its domain makes that result and its gradients NaN, with one
    ``filters.FilterDomainWarning`` line naming the parameter (docs/config.md).

    Precision: the Python API computes in JAX's default float — float32 unless the program
    enabled x64 (``jax.config.update("jax_enable_x64", True)``), while the CLI runs in
    float64 (``--no-x64`` for float32). ``dtype="float32"``/``"float64"`` chooses per call
    (:func:`compute_dtype`). How far float32 lands from float64 is measured by ``make bench``
    (README 'float32 accuracy').
    """
    filter_options, params = resolve_filter(filter, samples)
    kind = filter_options.get("filter") or filter_options.get("separate")
    if str(method).upper() == "PS":
        options = {**filter_options, "product": product, **options}
        if wavelengths is not None:
            params = {**params, "wavelengths": check_wavelengths(wavelengths, samples)}
    else:
        if wavelengths is not None:
            raise ValueError(f"wavelengths apply to point sampling (PS) only, not {method!r}")
        if kind is not None:
            raise ValueError(f"a filter applies to point sampling (PS) only, not {method!r}")
        if product != "samples":
            raise ValueError(f"product {product!r} applies to point sampling (PS) only")
    if lights is not None:
        options = {**options, "lights": lights}
    if warp is not None:
        if str(method).upper() != "MESE":
            raise ValueError(f"warp applies to MESE only, not {method!r}")
        params = {**params, "warp": check_warp(warp)}
    rep = representation(method, samples, **options)
    _, illum = resolve_illuminants(illuminants)
    _, refl = resolve_reflectances(reflectances)
    dt = compute_dtype(dtype)
    host = _host_values(params)
    if kind is not None and host is not None:
        # on the host, before any program runs: a domain or support violation is then one
        # ValueError line, also under jax.grad (its tracers carry their values); under jit
        # or vmap the values are abstract: NaN and a FilterDomainWarning (undefined_factor)
        rep.sampling_matrix(host, dt)
    return Evaluator(rep, illum, refl, white, dtype=dtype).delta_e(params)

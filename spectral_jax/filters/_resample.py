"""Sample-rate conversion of dense spectra to PS-N through a filter (SPEC §4).

Weights of target sample i are the kernel at ``x = (λ − λ_i) / Δ_N`` on the 5 nm grid
extended with zeros beyond 380–780 nm, divided by the kernel's sum over that extended grid
(``edge="zero"``) or over the in-range nodes only (``edge="renormalize"``). The extended grid
has a static size (``max_radius`` target spacings either side), so radius and shape
parameters are traced values: changing them never recompiles.

``weights="integrated"`` replaces the kernel samples by the kernel integrated against each
node's linear hat (:mod:`._integrated`); ``wavelengths`` (N,) places the targets anywhere
in 380–780 nm (traced; the kernel argument keeps the uniform spacing Δ_N, SPEC §4).
"""

from __future__ import annotations

import contextlib
import functools
import math
import threading
from collections.abc import Iterator

import jax
import jax.numpy as jnp
import numpy as np

from .._grid import N_DENSE, WAVELENGTH_MAX, WAVELENGTH_MIN, WAVELENGTH_STEP, WAVELENGTHS
from ..colorimetry import hat_matrix
from ._integrated import WEIGHT_MODES, integrated_weights
from ._kernels import (
    INDEXED,
    check_filter_params,
    domain_violation,
    domain_violation_indexed,
    named_params,
    weight_kernel,
    weight_kernel_indexed,
)
from ._spec import (  # noqa: F401 - the grid facts' home, re-exported here
    EDGE_MODES,
    MAX_RADIUS,
    extent_to_radius,
    min_radius,
    radius_to_extent,
    target_spacing,
)

#: A kernel sum at most this fraction of Σ|kernel| counts as empty (no dense node in the
#: support, or weights cancelling to rounding noise): an error, never a silent fallback.
_TINY = 1e-6
#: Σ|k| over a support at most this fraction of the kernel's peak: no node inside it.
_EMPTY = 1e-9
#: ... and in any dtype at least this many ulps of it: where a kernel is exactly zero at
#: every node of a support (Mitchell b = 3, c = 1 at the thesis's extent 3), float32 leaves
#: ~14 ulps of rounding noise, which normalised would be plausible-looking weights.
_NOISE_ULPS = 1000


def support_thresholds(dtype) -> tuple[float, float]:
    """(empty, tiny) of the support rule in ``dtype``: a target sample's Σ|k| (relative to
    the kernel's peak) must exceed ``empty`` and its |Σk| must exceed ``tiny``·Σ|k| —
    :data:`_EMPTY` and :data:`_TINY`, raised to :data:`_NOISE_ULPS` and 64 ulps of the
    dtype (float32: 1.2e-4 and 7.6e-6; float64 keeps 1e-9 and 1e-6)."""
    eps = float(jnp.finfo(dtype).eps)
    return max(_EMPTY, _NOISE_ULPS * eps), max(_TINY, 64 * eps)


@functools.cache
def extended_grid(n: int, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The zero-extended 5 nm grid (E,) covering ``max_radius`` target spacings beyond
    380–780 nm (plus one node, so the hats cover the support), and its in-range mask (E,)."""
    pad = math.ceil(max_radius * target_spacing(n) / WAVELENGTH_STEP) + 1
    ext = WAVELENGTH_MIN + WAVELENGTH_STEP * np.arange(-pad, N_DENSE + pad)
    inside = np.zeros(ext.size, dtype=bool)
    inside[pad : pad + N_DENSE] = True
    ext.setflags(write=False)
    inside.setflags(write=False)
    return ext, inside


@functools.cache
def kernel_offsets(n: int, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Kernel arguments on the extended grid (n, E) and the in-range mask (E,)."""
    ext, inside = extended_grid(n, max_radius)
    lam = np.linspace(WAVELENGTH_MIN, WAVELENGTH_MAX, n)
    x = (ext[None, :] - lam[:, None]) / target_spacing(n)
    return x, inside


#: PS-N sizes that share one kind-as-data program: N in [lo, hi] runs as PS-hi whose rows
#: beyond N are zero (:func:`padded_geometry`: as many kernel pairs as the N of the bucket
#: that reaches most). A sweep over PS4, PS8 and PS16 then compiles one program, not three.
SAMPLE_BUCKETS: tuple[tuple[int, int], ...] = ((4, 16), (17, 64))


def sample_bucket(n: int) -> tuple[int, int] | None:
    """The (lo, hi) of :data:`SAMPLE_BUCKETS` holding PS-``n``, or None."""
    return next(((lo, hi) for lo, hi in SAMPLE_BUCKETS if lo <= n <= hi), None)


def _reach(n: int, max_radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """PS-``n``'s (row, extended-grid column) pairs a kernel of radius <= ``max_radius`` can
    reach (|x| <= max_radius plus half a node: every kernel is 0 beyond its radius), row by
    row, with their kernel arguments x: (rows, columns, x)."""
    x, _ = kernel_offsets(n, max_radius)
    half = 0.5 * WAVELENGTH_STEP / target_spacing(n)
    rows, cols = np.nonzero(np.abs(x) <= max_radius + half)
    return rows, cols, x[rows, cols]


@functools.cache
def _bucket_pairs(lo: int, hi: int, max_radius: float) -> int:
    """The most reachable pairs of any PS-N in [lo, hi]: the flat length of the bucket."""
    return max(_reach(m, max_radius)[0].size for m in range(lo, hi + 1))


@functools.cache
def padded_geometry(n: int, max_radius: float) -> dict[str, np.ndarray]:
    """PS-``n``'s filter geometry as data for :func:`resampling_matrix` (``geometry=``),
    padded to its bucket (:func:`sample_bucket`; ``hi`` target rows, M pairs): the kernel
    arguments ``x`` (M,) of the (row, node) pairs a kernel can reach (0 beyond PS-n's own),
    ``node`` (M,) marking the real ones, ``rows`` (hi, M) each row's pairs (a 0/1 matrix:
    the kernel sums as one product), ``gather`` (hi, 81) the pair of each (row, dense node),
    M (a zero) where there is none, ``row`` (hi,) the real target samples and ``fallback``
    (hi, 81) their linear interpolation. Every N of a bucket evaluates ~M kernel values, about
    what PS-hi's own (N, E) grid takes; padding adds exact zeros: PS-n's weights are its own
    to rounding (the sums' order), its rows beyond n zero."""
    bucket = sample_bucket(n)
    if bucket is None:
        raise ValueError(f"PS{n} is in no sample bucket {SAMPLE_BUCKETS}")
    lo, hi = bucket
    size = _bucket_pairs(lo, hi, float(max_radius))
    rows, cols, x_n = _reach(n, float(max_radius))
    m = rows.size
    x = np.zeros(size)
    x[:m] = x_n
    node = np.arange(size) < m
    members = np.zeros((hi, size))
    members[rows, np.arange(m)] = 1.0
    _, inside = extended_grid(n, float(max_radius))
    dense = np.cumsum(inside) - 1  # extended column → dense node (where inside)
    gather = np.full((hi, N_DENSE), size, dtype=np.int32)
    on = inside[cols]
    gather[rows[on], dense[cols[on]]] = np.flatnonzero(on)
    fallback = np.zeros((hi, N_DENSE))
    fallback[:n] = linear_sampling_matrix(n)
    out = {
        "x": x,
        "node": node,
        "rows": members,
        "gather": gather,
        "row": np.arange(hi) < n,
        "fallback": fallback,
    }
    for v in out.values():
        v.setflags(write=False)
    return out


def linear_sampling_at(wavelengths, dtype=None):
    """Linear interpolation of dense spectra at ``wavelengths`` (N,) in 380–780 nm: the
    (N, 81) hat weights ``max(0, 1 − |λ_i − λ_j| / 5 nm)`` (traceable, differentiable)."""
    lam = jnp.asarray(wavelengths, dtype)
    nodes = jnp.asarray(WAVELENGTHS, lam.dtype)
    return jnp.maximum(0.0, 1.0 - jnp.abs(lam[:, None] - nodes[None, :]) / WAVELENGTH_STEP)


@functools.cache
def linear_sampling_matrix(n: int) -> np.ndarray:
    """PS-N without a filter: linear interpolation of the dense spectrum, (n, 81)."""
    return hat_matrix(WAVELENGTHS, np.linspace(WAVELENGTH_MIN, WAVELENGTH_MAX, n))


def resampling_matrix(
    kind: str,
    n: int,
    radius,
    edge: str = "zero",
    max_radius: float = MAX_RADIUS,
    dtype=None,
    weights: str = "sampled",
    wavelengths=None,
    geometry=None,
    **params,
):
    """The (n, 81) weight matrix converting dense spectra to PS-n through filter ``kind``.

    ``radius`` and ``params`` may be traced. Their domains (``filters.FILTER_DOMAINS``,
    ``0 < radius ≤ max_radius``) are enforced, and so is a usable support: every target
    sample's kernel must reach a dense node and its sum must not cancel to rounding noise
    (|Σk| > 1e-6·Σ|k| and Σ|k| > 1e-9 of the peak, at least 64 and 1000 ulps of the dtype:
    :func:`support_thresholds`). With concrete values a violation is a ValueError naming the
    parameter; traced (under ``jit``/``grad``/``vmap``) NaN weights, so NaN ΔE and
    gradients, and one :class:`FilterDomainWarning` line (:func:`undefined_factor`; a
    solver's objective collects a flag instead: :func:`collect_filter_violations`). Never an
    unfiltered result: "no filter" is ``kind=None`` (linear interpolation).
    ``weights``: ``"sampled"`` (the kernel at the 5 nm nodes, the thesis's) or
    ``"integrated"`` (the kernel integrated against each node's hat; SPEC §4).
    ``wavelengths``: None for ``linspace(380, 780, n)``, else the (n,) target positions
    (may be traced), the kernel still scaled by the uniform spacing Δ_n.
    ``geometry``: :func:`padded_geometry` of some PS-m as data (may be traced; sampled
    weights, no ``wavelengths``): the (n, 81) weights of PS-m, its rows beyond m zero, with
    ``n`` the bucket's size — one compiled program for every m of a bucket.
    """
    if edge not in EDGE_MODES:
        raise ValueError(f"unknown edge mode {edge!r}; valid: {', '.join(EDGE_MODES)}")
    if weights not in WEIGHT_MODES:
        raise ValueError(f"unknown weights {weights!r}; valid: {', '.join(WEIGHT_MODES)}")
    n = int(n)
    if dtype is None:
        # Python scalars are weak: they take the default float (float64 under x64), arrays
        # keep their dtype; at least float32.
        dtype = jnp.promote_types(jnp.result_type(radius, *params.values(), 1.0), jnp.float32)
    node = row = None
    if geometry is not None:
        if weights != "sampled" or wavelengths is not None:
            raise ValueError("a padded geometry takes sampled weights and no wavelengths")
        x = jnp.asarray(geometry["x"], dtype)
        node, row = geometry["node"], geometry["row"]
        fallback = jnp.asarray(geometry["fallback"], dtype)
    elif wavelengths is None:
        x, inside = kernel_offsets(n, float(max_radius))
        x = jnp.asarray(x, dtype)
        fallback = jnp.asarray(linear_sampling_matrix(n), dtype)
    else:
        ext, inside = extended_grid(n, float(max_radius))
        lam = jnp.asarray(wavelengths, dtype)
        x = (jnp.asarray(ext, dtype)[None, :] - lam[:, None]) / target_spacing(n)
        fallback = linear_sampling_at(lam, dtype)
    concrete = not any(isinstance(v, jax.core.Tracer) for v in (radius, *params.values()))
    radius = jnp.asarray(radius, dtype)
    if kind == INDEXED:  # the kind is data (filters.indexed_params): one program for all
        if weights != "sampled":
            raise ValueError("the kind as data (filters.INDEXED) has sampled weights only")
        index, shape = params["kind_index"], jnp.asarray(params["shape"], dtype)
        if concrete:
            named_kind, named = named_params(index, shape)
            check_filter_params(named_kind, {"radius": radius, **named}, "filter", max_radius)

        def kfun(u, r):
            return weight_kernel_indexed(index, u, r, shape)

        def violation():
            return domain_violation_indexed(index, radius, shape, float(max_radius))
    else:
        if concrete:
            check_filter_params(kind, {"radius": radius, **params}, "filter", max_radius)

        def kfun(u, r):
            return weight_kernel(kind, u, r, **params)

        def violation():
            return domain_violation(kind, radius, params, float(max_radius))

    if weights == "integrated":
        k = integrated_weights(kind, x, WAVELENGTH_STEP / target_spacing(n), radius, **params)
    else:
        k = kfun(x, radius)
    if node is not None:  # padding: exact zeros (the kernel saw the safe argument 0 there)
        k = jnp.where(node, k, 0.0)
    # scaled by the kernel's peak |k| over its support first (exact: the weights are a
    # ratio; gradient-free scale): a tiny radius or α gives kernel sums ~1e-12, whose
    # 1/total² in the quotient rule overflows float32 gradients (inf − inf) although the
    # weights are O(1). Relative to that peak, nodes whose |k| sum to ≤ _EMPTY are an empty
    # support (rounding noise of a kernel that is zero there, e.g. Mitchell b = 3, c = 1;
    # at least _NOISE_ULPS ulps of the dtype).
    probe = jnp.linspace(-1.0, 1.0, 65, dtype=dtype) * radius
    peak = jax.lax.stop_gradient(jnp.max(jnp.abs(kfun(probe, radius))))
    k = k / jnp.where(peak > 0, peak, 1.0)
    if node is None:
        k_in = k[:, inside]
        summed = k_in if edge == "renormalize" else k
        total = jnp.sum(summed, axis=1, keepdims=True)
        mass = jnp.sum(jnp.abs(summed), axis=1, keepdims=True)
    else:  # flat pairs: gather the dense nodes' weights, sum each row's pairs as a product
        k_in = jnp.take(jnp.append(k, jnp.zeros(1, k.dtype)), geometry["gather"], axis=0)
        if edge == "renormalize":
            total = jnp.sum(k_in, axis=1, keepdims=True)
            mass = jnp.sum(jnp.abs(k_in), axis=1, keepdims=True)
        else:
            members = jnp.asarray(geometry["rows"], dtype)
            total, mass = (members @ k)[:, None], (members @ jnp.abs(k))[:, None]
    empty, tiny = support_thresholds(dtype)
    ok = (mass > empty) & (jnp.abs(total) > tiny * mass)
    out = jnp.where(ok, k_in / jnp.where(ok, total, 1.0), 0.0)
    # a padded row is no target sample: zero weights (and a zero fallback), never a flag
    fine = ok if row is None else ok | ~jnp.asarray(row)[:, None]
    if concrete and not isinstance(ok, jax.core.Tracer):
        if not bool(jnp.all(fine)):
            if kind == INDEXED:
                kind, params = named_params(params["kind_index"], params["shape"])
            if row is not None:
                n = int(np.asarray(row).sum())
            raise ValueError(empty_support_message(kind, n, float(radius), params, fine))
        return out
    bad = violation() | ~jnp.all(fine)
    collectors = _collectors()
    if collectors:  # a solver's objective: flag it, keep every value and gradient finite
        collectors[-1].append(bad)
        return jnp.where(ok, out, fallback)
    where = f"PS{n if row is None else f'-N (N <= {n})'}"
    factor = undefined_factor(bad, where, kind, float(max_radius), radius, params)
    return out * factor + nan_gradient(factor, radius, params)


class FilterDomainWarning(RuntimeWarning):
    """A filter parameter outside its domain, or a target sample's support with no dense
    node, met inside a compiled program (``jax.jit``, ``jax.vmap``, an ``Evaluator`` call)
    where the value is not known on the host: that result and its gradients are NaN."""


#: The end of the warning: what the NaN means.
_NAN_NOTE = "its weights, ΔE and gradients are NaN (no unfiltered fallback)"

#: Warnings registry of :func:`undefined_factor`: a message is shown once per process (as
#: Python shows a warning once per location), not once per program that meets it.
_WARNED: dict = {}


def nan_gradient(factor, *values):
    """Zero where ``factor`` (:func:`undefined_factor`) is 1, NaN where it is NaN, with a
    NaN gradient there with respect to every float leaf of ``values``: added to a result it
    makes an undefined set's gradient NaN even where the result's own gradient is masked to
    zero (a ``where`` that selected the safe branch)."""
    leaves = [
        v for v in jax.tree.leaves(values) if jnp.issubdtype(jnp.result_type(v), jnp.floating)
    ]
    if not leaves:
        return jnp.zeros_like(factor)
    probe = sum(jnp.sum(v - jax.lax.stop_gradient(v)) for v in leaves)
    return probe * (factor - 1)


def undefined_factor(bad, where: str, kind=None, max_radius=None, radius=None, params=None):
    """NaN where the traced flag ``bad`` is set, else 1 (same shape as ``bad``): a result
    multiplied by it is NaN in value *and* gradient (``0·NaN`` too) for an undefined set.

    A host callback (run only when some set is flagged) computes it and issues one
    :class:`FilterDomainWarning` line naming the parameter and value where it can (the
    domain check of ``kind`` on the values, also under ``vmap``: one call for the whole
    batch). Was ``equinox.error_if``, whose runtime error under ``jax.jit`` reaches the user
    as a logged traceback and "INTERNAL: CpuCallback error". The callback's inputs carry no
    gradient; the factor is a constant of differentiation."""
    import warnings

    dtype = jnp.result_type(radius if radius is not None else jnp.float32, jnp.float32)
    values = jax.lax.stop_gradient({"radius": radius, **dict(params or {})})

    def host(flag, values):
        flag = np.asarray(flag, bool)
        if flag.any():
            warnings.warn_explicit(
                f"filter on {where}: {_reason(flag, kind, max_radius, values)}; {_NAN_NOTE}",
                FilterDomainWarning,
                "spectral_jax",  # no source line to print: the warning is one line
                0,
                module="spectral_jax.filters",
                registry=_WARNED,
            )
        return np.where(flag, np.nan, 1.0).astype(dtype)

    def call():
        return jax.pure_callback(
            host,
            jax.ShapeDtypeStruct(jnp.shape(bad), dtype),
            bad,
            values if radius is not None else {},
            vmap_method="broadcast_all",
        )

    # the host is called only when some set is flagged (under vmap the branches become a
    # select: one call for the whole batch)
    return jax.lax.cond(jnp.any(bad), call, lambda: jnp.ones(jnp.shape(bad), dtype))


def _reason(flag: np.ndarray, kind, max_radius, values: dict) -> str:
    """Why the first flagged set is undefined: the domain check's words where it fails."""
    generic = (
        f"{'' if kind in (None, INDEXED) else f'{kind}: '}a parameter is outside its domain "
        "(filters.FILTER_DOMAINS, 0 < radius <= "
        f"max_radius{'' if max_radius is None else f' {max_radius:g}'}) or a target sample's "
        "support holds no dense node or cancels"
    )
    if kind is None or not values:
        return generic
    try:
        i = int(np.argmax(flag.reshape(-1)))
        one = {k: np.asarray(v).reshape(flag.size, -1)[i] for k, v in values.items()}
        one = {k: (v[0] if v.size == 1 else v) for k, v in one.items()}
        if kind == INDEXED:
            kind, named = named_params(int(one.pop("kind_index")), one.pop("shape"))
            one = {**one, **named}
        check_filter_params(kind, one, "filter", max_radius)
    except ValueError as e:
        return str(e).removeprefix("filter: ")
    except Exception:  # naming is a courtesy: never fail the callback over it
        return generic
    shown = ", ".join(f"{k}={float(np.asarray(v)):g}" for k, v in one.items() if np.size(v) == 1)
    return f"{kind} ({shown}): a target sample's support holds no dense node or cancels"


#: Active collectors of :func:`collect_filter_violations` (innermost last; trace time only).
_LOCAL = threading.local()


def _collectors() -> list[list]:
    """This thread's active collectors (programs may be traced in several threads at once,
    e.g. compiled ahead by a study runner)."""
    if not hasattr(_LOCAL, "stack"):
        _LOCAL.stack = []
    return _LOCAL.stack


@contextlib.contextmanager
def collect_filter_violations() -> Iterator[list]:
    """Trace filter domain checks into flags instead of runtime errors.

    Inside the block, a traced :func:`resampling_matrix` whose parameters leave the kernel's
    domain or whose support holds no dense node does not raise: such rows get finite
    linear-interpolation weights (so values *and* gradients stay finite) and the traced
    violation flag is appended to the yielded list. The caller must turn a raised flag into
    something that is never mistaken for a result (a solver's objective: a penalty value;
    a reported mean: NaN). Used by :mod:`spectral_jax.solvers`, whose line searches may
    probe such points inside the bounds (e.g. Mitchell b = 3 at the narrowest radius).
    """
    flags: list = []
    _collectors().append(flags)
    try:
        yield flags
    finally:
        _collectors().pop()


def empty_support_message(kind: str, n: int, radius: float, params, ok=None) -> str:
    """Why PS-``n`` weights of ``kind`` at these parameters are undefined (``ok``: the rows
    that are fine, when known), for a flagged set (``Evaluator.batch_flagged``) whose
    parameters lie inside their domains."""
    if ok is None:
        which = "some target sample's weights"
    else:
        rows = np.flatnonzero(~np.asarray(ok).ravel())
        which = f"the weights of {rows.size} target sample(s) (first: sample {rows[0]})"
    shape = ", ".join(f"{k}={float(v):g}" for k, v in params.items())
    return (
        f"filter {kind!r} (radius={radius:g}{', ' + shape if shape else ''}) on PS{n}: "
        f"{which} are empty or "
        f"cancel: no dense 5 nm node inside a support of ±{radius * target_spacing(n):.3g} nm,"
        f" or shape parameters that sum the kernel to zero; PS{n} needs radius > "
        f"{min_radius(n):.4g} (or use no filter: linear interpolation)"
    )


def resample(
    spectra,
    n: int,
    kind: str | None = None,
    radius=None,
    edge: str = "zero",
    weights: str = "sampled",
    wavelengths=None,
    **params,
):
    """Dense spectra (..., 81) → PS-n samples (..., n); ``kind=None`` is linear interpolation
    (at ``wavelengths`` when given, else at ``linspace(380, 780, n)``)."""
    spectra = jnp.asarray(spectra)
    if kind is None:
        dtype = jnp.result_type(spectra, jnp.float32)
        if wavelengths is None:
            m = jnp.asarray(linear_sampling_matrix(int(n)), dtype)
        else:
            m = linear_sampling_at(wavelengths, dtype)
    else:
        dtype = jnp.promote_types(
            jnp.result_type(spectra, radius, *params.values(), 1.0), jnp.float32
        )
        m = resampling_matrix(
            kind,
            n,
            radius,
            edge=edge,
            dtype=dtype,
            weights=weights,
            wavelengths=wavelengths,
            **params,
        )
    return spectra @ m.T

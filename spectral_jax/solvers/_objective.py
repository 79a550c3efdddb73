"""The tuning objective: ΔE00 statistics of a filtered PS-N representation as a function of
a vector ``theta`` of free filter parameters.

An :class:`Objective` wraps one :class:`~spectral_jax.evaluation.Evaluator` (one illuminant,
or a group scored jointly: the statistics run over all (illuminant, reflectance) pairs).
``theta`` holds the free parameters in the order of ``free``; the other parameters of the
kind are fixed (given, or the kind's defaults). The value is

- ``tail=None``: mean ΔE00;
- ``{"kind": "lse", "weight": w, "temperature": t}``: mean + w · t · log Σᵢ exp(ΔEᵢ / t),
  a soft maximum (max ≤ lse ≤ max + t·log n; n equal values v give v + t·log n);
- ``{"kind": "q97.5", "weight": w, "bandwidth": h}``: mean + w · q̃, where q̃ is a
  kernel-smoothed 97.5 % quantile: the sorted values weighted by a Gaussian in rank
  centred on rank p·(n − 1) (p = 0.975) with standard deviation max(1, h·n) ranks
  (default h = 0.01), weights normalised to sum 1. Sorting is differentiable almost
  everywhere; the smoothing spreads the gradient over ~h·n order statistics instead of
  the two a linear-interpolation quantile uses. n equal values v give exactly v.

Everything traced is a pure function ``objective_value(static, theta, data)``: ``static``
(hashable: representation, white, free names, fixed names, tail) selects the compiled
program, ``data`` (the evaluator's arrays, the fixed values and the bounds) is a traced
argument. So new ``theta`` values never recompile, and objectives that differ only in data
of the same shapes (e.g. each single illuminant of a study, other fixed values or bounds)
share one compiled program — the solvers cache theirs on the same key.

Counting (host side, exact): :meth:`Objective.value` adds 1 to ``counts["value"]``;
:meth:`Objective.value_and_grad` adds 1 to ``counts["value"]`` and ``counts["gradient"]``;
:meth:`Objective.value_batch` adds the number of points to ``counts["value"]``. Solvers
that evaluate inside one compiled loop report their own counts (see each solver).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._compiled import compiled
from ..evaluation import Evaluator, check_wavelengths, delta_e_from
from ..filters import (
    FILTER_SPECS,
    FREE,
    collect_filter_violations,
    default_radius_bounds,
    filter_defaults,
)

TAIL_KINDS = ("lse", "q97.5")
#: Parameters whose domain lies above 0 (registry domains): bounds must stay above 0.
POSITIVE_PARAMETERS = (
    "radius",
    *(n for s in FILTER_SPECS.values() for n, (lo, _) in s.domain.items() if lo > 0),
)


def default_bounds(rep, name: str) -> tuple[float, float] | None:
    """The registry's tuning box of parameter ``name`` of PS representation ``rep``: a
    radius's :func:`~spectral_jax.filters.default_radius_bounds` at its N, a shape
    parameter's ``FILTER_SPECS[kind].bounds`` (``illuminants.b`` is the illuminant filter's
    ``b``); None where the registry has none (learned wavelengths)."""
    role, _, param = name.rpartition(".")
    if param == "radius":
        return default_radius_bounds(rep.samples)
    kind = rep.filter_of(role)[0] if role else getattr(rep, "filter", None)
    box = FILTER_SPECS[kind].bounds.get(param) if kind in FILTER_SPECS else None
    return None if box is None else (float(box[0]), float(box[1]))


def objective_traces() -> int:
    """How often the objective functions have been traced (``equinox.debug`` counters)."""
    return sum(eqx.debug.get_num_traces(f) for f in (objective_value, objective_value_and_mean))


def lse_tail(d, temperature: float):
    """Soft maximum t · log Σ exp(d / t) over all elements of ``d``."""
    d = jnp.ravel(d)
    return temperature * jax.nn.logsumexp(d / temperature)


def smooth_quantile(d, p: float = 0.975, bandwidth: float = 0.01):
    """Kernel-smoothed ``p`` quantile of all elements of ``d`` (see the module docstring)."""
    d = jnp.sort(jnp.ravel(d))
    n = d.shape[0]
    h = max(1.0, bandwidth * n)
    ranks = jnp.arange(n, dtype=d.dtype)
    w = jnp.exp(-0.5 * ((ranks - p * (n - 1)) / h) ** 2)
    return jnp.sum(w * d) / jnp.sum(w)


def validate_tail(tail: Mapping | None) -> dict | None:
    """Check a tail option; return it with defaults filled in (ValueError if bad)."""
    if tail is None:
        return None
    if not isinstance(tail, Mapping) or tail.get("kind") not in TAIL_KINDS:
        raise ValueError(f"tail must be None or a mapping with kind in {TAIL_KINDS}, got {tail!r}")
    allowed = (
        {"kind", "weight", "temperature"}
        if tail["kind"] == "lse"
        else {"kind", "weight", "bandwidth"}
    )
    unknown = set(tail) - allowed
    if unknown:
        raise ValueError(f"tail {tail['kind']!r}: unknown key(s) {sorted(unknown)}")
    out = {
        "weight": 1.0,
        **({"temperature": 0.1} if tail["kind"] == "lse" else {"bandwidth": 0.01}),
        **tail,
    }
    for key in allowed - {"kind"}:
        v = out[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
            raise ValueError(f"tail.{key} must be a finite number, got {v!r}")
    if out["weight"] < 0:
        raise ValueError(f"tail.weight must be ≥ 0, got {out['weight']}")
    if out.get("temperature", 1.0) <= 0 or out.get("bandwidth", 1.0) <= 0:
        raise ValueError("tail.temperature / tail.bandwidth must be > 0")
    return out


def reduce_delta_e(d, tail: Mapping | None):
    """The objective from ΔE values ``d`` (any shape): mean, plus the weighted tail."""
    mean = jnp.mean(d)
    if tail is None:
        return mean
    if tail["kind"] == "lse":
        return mean + tail["weight"] * lse_tail(d, tail["temperature"])
    return mean + tail["weight"] * smooth_quantile(d, 0.975, tail["bandwidth"])


def _tail_key(tail: Mapping | None):
    return None if tail is None else tuple(sorted(tail.items()))


#: Free-parameter names of learned PS wavelengths: ends fixed at 380/780 nm (N − 2 logits)
#: or free (N logits).
WAVELENGTH_NAMES = ("wavelengths", "wavelengths+ends")
WAVELENGTH_MIN, WAVELENGTH_MAX = 380.0, 780.0


def wavelength_logits(samples: int, name: str) -> int:
    """Number of free logits of learned wavelengths ``name`` at PS-``samples``."""
    return int(samples) if name == "wavelengths+ends" else int(samples) - 2


def wavelengths_from_logits(z, samples: int, free_ends: bool = False):
    """Logits (m,) → N strictly increasing positions in [380, 780] nm (traceable).

    The gaps between consecutive positions (and the two end gaps when ``free_ends``) are
    400 nm · softmax([z, 0]): positive for every finite z, so every iterate is ordered; z = 0
    is the uniform grid. Fixed ends: N − 1 gaps, m = N − 2; free ends: N + 1 gaps, m = N.
    """
    z = jnp.asarray(z)
    gaps = jax.nn.softmax(jnp.concatenate([z, jnp.zeros((1,), z.dtype)]))
    c = WAVELENGTH_MIN + (WAVELENGTH_MAX - WAVELENGTH_MIN) * jnp.cumsum(gaps)
    n = int(samples)
    if free_ends:
        return c[:n]
    ends = jnp.asarray([WAVELENGTH_MIN, WAVELENGTH_MAX], z.dtype)
    return jnp.concatenate([ends[:1], c[: n - 2], ends[1:]])


def logits_from_wavelengths(wavelengths, free_ends: bool = False) -> np.ndarray:
    """Inverse of :func:`wavelengths_from_logits` (NumPy)."""
    w = np.asarray(wavelengths, float)
    pts = np.concatenate([[WAVELENGTH_MIN], w, [WAVELENGTH_MAX]]) if free_ends else w
    g = np.diff(pts)
    if np.any(g <= 0):
        raise ValueError("wavelengths must be strictly increasing inside [380, 780] nm")
    return np.log(g[:-1]) - np.log(g[-1])


#: Free-parameter name of a learned MESE warp: the 9 knot phases from −π to 0 (ends fixed),
#: their 8 gaps π · softmax([z, 0]) (7 logits): ordered for every finite z, z = 0 linear.
WARP_NAMES = ("warp",)
WARP_LOGITS = 7


def warp_from_logits(z):
    """Logits (7,) → the 9 knot phases of a MESE warp, −π … 0 strictly increasing
    (traceable); z = 0 is the linear warp."""
    z = jnp.asarray(z)
    gaps = jax.nn.softmax(jnp.concatenate([z, jnp.zeros((1,), z.dtype)]))
    inner = -jnp.pi + jnp.pi * jnp.cumsum(gaps)[:-1]
    ends = jnp.asarray([-jnp.pi, 0.0], z.dtype)
    return jnp.concatenate([ends[:1], inner, ends[1:]])


def logits_from_warp(warp) -> np.ndarray:
    """Inverse of :func:`warp_from_logits` (NumPy)."""
    g = np.diff(np.asarray(warp, float))
    if g.size != WARP_LOGITS + 1 or np.any(g <= 0):
        raise ValueError("warp: 9 strictly increasing knot phases from -pi to 0")
    return np.log(g[:-1]) - np.log(g[-1])


def nest_params(flat: Mapping[str, Any]) -> dict[str, Any]:
    """``{"illuminants.radius": r, ...}`` → ``{"illuminants": {"radius": r}, ...}``."""
    out: dict[str, Any] = {}
    for key, v in flat.items():
        if "." in key:
            role, name = key.split(".", 1)
            out.setdefault(role, {})[name] = v
        else:
            out[key] = v
    return out


def rep_parameters(rep) -> dict[str, float]:
    """Scalar filter parameters of a PS representation and their defaults: the shared
    filter's (``radius``, shape) or, for separate filters, ``illuminants.<name>`` and
    ``reflectances.<name>``. Radius has no default (NaN). A free filter (``kind: free``)
    has no scalar parameters: its matrix is tuned by :func:`~._free.tune_free`."""
    kinds = [getattr(rep, "filter", None), *(k for k, _ in getattr(rep, "separate", None) or ())]
    if FREE in kinds:
        raise ValueError(
            "a free filter's (N, 81) matrix is tuned with spectral_jax.solvers.tune_free, "
            "not an Objective over scalar parameters"
        )
    if getattr(rep, "separate", None) is None:
        kind = getattr(rep, "filter", None)
        if kind is None:
            return {}
        return {"radius": np.nan, **filter_defaults(kind)}
    out = {}
    for role, (kind, _) in zip(("illuminants", "reflectances"), rep.separate, strict=True):
        if kind is not None:
            out[f"{role}.radius"] = np.nan
            out.update({f"{role}.{k}": v for k, v in filter_defaults(kind).items()})
    return out


def objective_params(static, theta, data) -> dict[str, Any]:
    """theta (d,) and the fixed values in ``data`` → the full (nested) parameter dict
    (traceable): learned wavelength logits become ``"wavelengths"`` positions."""
    rep, _, free, fixed_names, _ = static
    out = {k: data["fixed"][i] for i, k in enumerate(fixed_names)}
    i = 0
    for name in free:
        if name in WARP_NAMES:
            out["warp"] = warp_from_logits(theta[i : i + WARP_LOGITS])
            i += WARP_LOGITS
        elif name in WAVELENGTH_NAMES:
            m = wavelength_logits(rep.samples, name)
            out["wavelengths"] = wavelengths_from_logits(
                theta[i : i + m], rep.samples, name == "wavelengths+ends"
            )
            i += m
        else:
            out[name] = theta[i]
            i += 1
    if "wavelengths" in data:
        out["wavelengths"] = data["wavelengths"]
    return nest_params(out)


def objective_delta_e(static, theta, data):
    """ΔE00 (I, K) at theta (pure, traceable)."""
    rep, white, *_ = static
    return delta_e_from(
        rep, white, objective_params(static, jnp.asarray(theta), data), data["arrays"]
    )


#: XLA:CPU options of the shared value-and-gradient program (:meth:`Objective._vg_executable`;
#: other backends compile it with their defaults).
VG_OPTIONS: dict[str, object] = {"xla_cpu_use_fusion_emitters": False}

#: Objective value where the filter is undefined (parameters outside the kernel's domain,
#: or a support with no dense node): far above any mean ΔE00, with zero gradient, so a line
#: search backs off; never reported as a mean (:func:`objective_value_and_mean`: NaN there).
DEGENERATE_PENALTY = 1.0e4


def _flagged(flags):
    return jnp.any(jnp.stack([jnp.asarray(f) for f in flags])) if flags else False


@eqx.debug.assert_max_traces(max_traces=None)  # tests count traces (get_num_traces)
def objective_value(static, theta, data):
    """The objective at theta (pure, traceable; what every solver compiles)."""
    tail = static[4]
    with collect_filter_violations() as flags:
        v = reduce_delta_e(objective_delta_e(static, theta, data), tail and dict(tail))
    return jnp.where(_flagged(flags), jnp.asarray(DEGENERATE_PENALTY, v.dtype), v)


@eqx.debug.assert_max_traces(max_traces=None)
def objective_value_and_mean(static, theta, data):
    """(objective, plain mean ΔE00) at theta: the mean is NaN where the filter is undefined
    (see above). One program gives both (and, differentiated, the gradient)."""
    tail = static[4]
    with collect_filter_violations() as flags:
        d = objective_delta_e(static, theta, data)
        v = reduce_delta_e(d, tail and dict(tail))
    bad = _flagged(flags)
    return jnp.where(bad, jnp.asarray(DEGENERATE_PENALTY, v.dtype), v), jnp.where(
        bad, jnp.nan, jnp.mean(d)
    )


@functools.cache
def _programs(static):
    """Compiled value and value-and-gradient (with the plain mean as auxiliary output) for
    one static key, shared by every solver, the final re-evaluation and the reports."""
    value = functools.partial(objective_value, static)
    both = functools.partial(objective_value_and_mean, static)
    return jax.jit(value), jax.jit(jax.value_and_grad(both, has_aux=True))


def value_and_grad_executable(static, theta, data):
    """The shared value-and-gradient executable of static key ``static`` for the shapes of
    ``theta`` and ``data`` (compiled on first use, with :data:`VG_OPTIONS` on CPU).

    Full LLVM optimisation: solvers call it hundreds of times, so its run time is what
    counts; XLA:CPU's older loop emitters instead of its fusion emitters: quicker to compile
    at the same cost a call (the batched sweep programs keep the fusion emitters, they run
    faster with them)."""
    return _vg_executable(static, theta, data)[0]


def _vg_executable(static, theta, data):
    """(executable, seconds spent compiling it now: 0.0 when it already existed)."""
    options = VG_OPTIONS if jax.default_backend() == "cpu" else {}
    return compiled(("value_and_grad", static), _programs(static)[1], theta, data, options=options)


def _parameter_names(rep, free: tuple[str, ...], fixed: Mapping, placed: bool) -> dict:
    """Check ``free`` and ``fixed`` (and fixed wavelengths, ``placed``) against ``rep``;
    return the kind's defaults (:func:`rep_parameters`)."""
    if rep.method == "MESE":
        if free != WARP_NAMES or fixed or placed:
            raise ValueError(
                f"MESE{rep.samples}: the free parameter is the warp (free: ['warp']), "
                f"got {list(free)}"
            )
        return {}
    if not hasattr(rep, "filter_of"):
        raise ValueError(
            "Objective needs an evaluator of a PS-N representation (or MESE-n for a warp)"
        )
    defaults = rep_parameters(rep)
    names = (*defaults, *WAVELENGTH_NAMES)
    for name in (*free, *fixed):
        if name not in names:
            raise ValueError(
                f"PS{rep.samples} ({rep.filter or rep.separate}): unknown parameter "
                f"{name!r}; valid: {', '.join(names)}"
            )
    return defaults


def _resolved_fixed(defaults: Mapping, free: tuple[str, ...], fixed: Mapping) -> dict:
    """The fixed values: the given ones over the kind's defaults, less the free names."""
    if len(set(free)) != len(free) or set(free) & set(fixed):
        raise ValueError("Objective: a parameter is listed twice (free and/or fixed)")
    if len(set(free) & set(WAVELENGTH_NAMES)) > 1 or set(fixed) & set(WAVELENGTH_NAMES):
        raise ValueError("Objective: learned wavelengths are one free entry, never fixed")
    out = {
        **{k: v for k, v in defaults.items() if not np.isnan(v)},
        **{k: float(v) for k, v in fixed.items()},
    }
    out = {k: v for k, v in out.items() if k not in free}
    for key in (k for k in defaults if k.endswith("radius")):
        if key not in free and key not in out:
            raise ValueError(f"Objective: {key!r} must be free or fixed")
    return out


def _resolved_bounds(rep, free: tuple[str, ...], bounds: Mapping | None) -> dict:
    """(lo, hi) of every free parameter: the given ones, else the registry's box."""
    given = dict(bounds or {})
    out = {}
    for name in free:
        box = given[name] if name in given else default_bounds(rep, name)
        if box is None:
            raise ValueError(
                f"Objective: no bounds for free parameter {name!r} (the registry has no "
                f"default for it: pass bounds={{{name!r}: (lo, hi)}})"
            )
        a, b = (float(x) for x in box)
        if not (np.isfinite(a) and np.isfinite(b) and a < b):
            raise ValueError(f"Objective: bounds of {name!r} must be finite with lo < hi")
        if name.rsplit(".", 1)[-1] in POSITIVE_PARAMETERS and a <= 0:
            raise ValueError(
                f"Objective: bounds of {name!r} must be > 0 (the kernel's domain), got "
                f"[{a:g}, {b:g}]"
            )
        out[name] = (a, b)
    return out


def _coordinates(rep, bounds: Mapping) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """The objective's coordinates (a learned vector's entries one by one) and their box."""
    coords, lo, hi = [], [], []
    for name, (a, b) in bounds.items():
        if name in WAVELENGTH_NAMES:
            m = wavelength_logits(rep.samples, name)
            if m < 1:
                raise ValueError(f"Objective: PS{rep.samples} has no inner wavelengths to learn")
        else:
            m = WARP_LOGITS if name in WARP_NAMES else 1
        scalar = m == 1 and name not in (*WAVELENGTH_NAMES, *WARP_NAMES)
        coords += [name] if scalar else [f"{name}[{j}]" for j in range(m)]
        lo += [a] * m
        hi += [b] * m
    return tuple(coords), np.asarray(lo), np.asarray(hi)


def _resolve(evaluator, free, bounds, fixed, tail, wavelengths) -> dict[str, Any]:
    """Every field of an :class:`Objective` from its arguments (ValueError if bad)."""
    rep, free = evaluator.rep, tuple(free)
    if not free:
        raise ValueError("Objective: no free parameters")
    defaults = _parameter_names(rep, free, dict(fixed or {}), wavelengths is not None)
    fixed = _resolved_fixed(defaults, free, dict(fixed or {}))
    bounds = _resolved_bounds(rep, free, bounds)
    coords, lower, upper = _coordinates(rep, bounds)
    tail = validate_tail(tail)
    # The value and value-and-gradient programs specialise on the kind (ev.rep, not the
    # kind-as-data ev.core_rep): with every kernel as a lax.switch branch, forward and
    # backward, the value-and-gradient program would compile markedly longer — what a
    # first tune waits for. Objectives of one kind and shapes share them; batches (grid,
    # screening) still run through the evaluator's kind-as-data program (value_batch).
    static = (rep, evaluator.white, free, tuple(fixed), _tail_key(tail))
    data = {
        "arrays": evaluator.arrays,
        "fixed": jnp.asarray([fixed[k] for k in fixed], float),
        "lower": jnp.asarray(lower),
        "upper": jnp.asarray(upper),
    }
    if wavelengths is not None:
        if set(free) & set(WAVELENGTH_NAMES):
            raise ValueError("Objective: wavelengths are either learned or fixed, not both")
        w = np.asarray(check_wavelengths(wavelengths, rep.samples), float)
        wavelengths = tuple(float(x) for x in w)
        data["wavelengths"] = jnp.asarray(w)
    shared = getattr(rep, "filter", None) if getattr(rep, "separate", None) is None else None
    return {
        "evaluator": evaluator,
        "free": free,
        "bounds": bounds,
        "fixed": fixed,
        "tail": tail,
        "wavelengths": wavelengths,
        "kind": shared,
        "coords": coords,
        "lower": lower,
        "upper": upper,
        "static": static,
        "data": data,
        "counts": {"value": 0, "gradient": 0},
        "memo": {},
    }


@dataclasses.dataclass(frozen=True, eq=False, init=False)
class Objective:
    """ΔE00 objective of a filtered PS-N evaluator over the free parameters ``free``.

    ``Objective(evaluator, free, bounds=None, fixed=None, tail=None, wavelengths=None)``:
    ``bounds[name] = (lo, hi)`` for the free parameters (lo < hi, finite); a free parameter
    without bounds takes the registry's tuning box (:func:`default_bounds`: the radius's
    per-N default, a shape parameter's ``FILTER_SPECS`` bounds); ``fixed`` gives
    values for the other parameters of the kind (missing shape parameters take the kind's
    defaults; ``radius`` must be free or fixed). ``tail``: see the module docstring.
    ``wavelengths``: fixed non-uniform PS positions (N,) (e.g. Meyer's quadrature nodes);
    None: uniform unless learned (a ``"wavelengths"`` entry in ``free``).

    Frozen: every field is resolved once, at construction (bounds and fixed values filled
    in from the registry, the tail's defaults). The one mutable part is ``counts``, the
    tally of evaluations (module docstring), and ``memo``, derived results computed on first
    use (screened starts, a float32 copy for sweeps): neither changes what the objective is.
    """

    evaluator: Evaluator
    free: tuple[str, ...]
    bounds: dict[str, tuple[float, float]]
    fixed: dict[str, float]
    tail: dict | None
    wavelengths: tuple[float, ...] | None
    #: The shared filter's kind (None: separate filters, or a MESE warp).
    kind: str | None
    #: One name per coordinate of theta (``wavelengths[0]``, … for a learned vector).
    coords: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    #: The hashable key of the compiled programs, and their traced arguments.
    static: tuple
    data: dict[str, Any]
    counts: dict[str, int]
    memo: dict = dataclasses.field(repr=False)

    def __init__(
        self,
        evaluator: Evaluator,
        free: Sequence[str],
        bounds: Mapping[str, Sequence[float]] | None = None,
        fixed: Mapping[str, float] | None = None,
        tail: Mapping | None = None,
        wavelengths: Sequence[float] | None = None,
    ):
        for name, value in _resolve(evaluator, free, bounds, fixed, tail, wavelengths).items():
            object.__setattr__(self, name, value)

    @property
    def dim(self) -> int:
        return len(self.coords)

    @property
    def legacy(self) -> bool:
        """True for a shared filter with scalar free parameters only (the grid's case)."""
        return self.kind is not None and self.coords == self.free

    def value_fn(self, theta):
        """The objective at theta with this objective's data (pure, traceable)."""
        return objective_value(self.static, theta, self.data)

    def delta_e(self, theta):
        """ΔE00 (I, K) at theta."""
        return objective_delta_e(self.static, jnp.asarray(theta, float), self.data)

    def value(self, theta) -> float:
        """The objective at theta (compiled once per static key; counted)."""
        self.counts["value"] += 1
        return float(_programs(self.static)[0](jnp.asarray(theta, float), self.data))

    def value_and_grad(self, theta) -> tuple[float, np.ndarray]:
        """Objective and its gradient at theta (counted as one of each)."""
        self.counts["value"] += 1
        self.counts["gradient"] += 1
        (v, _), g = self._vg(theta)
        return float(v), np.asarray(g)

    def _vg(self, theta):
        """The shared value-and-gradient executable (:func:`value_and_grad_executable`)
        at theta."""
        theta = jnp.asarray(theta, float)
        return value_and_grad_executable(self.static, theta, self.data)(theta, self.data)

    def compile_value_and_grad(self) -> float:
        """Compile the shared value-and-gradient program now; the seconds it took (0.0 when
        it was compiled already). Nothing is evaluated or counted."""
        return _vg_executable(self.static, jnp.asarray(self.lower, float), self.data)[1]

    def mean(self, theta) -> float:
        """The plain mean ΔE00 at theta, whatever the tail (not counted: a report value;
        computed by the shared value-and-gradient program)."""
        (_, m), _ = self._vg(theta)
        return float(m)

    def params(self, theta) -> dict[str, Any]:
        """theta → all parameters as plain floats (free and fixed; dotted names for separate
        filters) and, when learned, ``"wavelengths"``: the N positions (nm) as a list."""
        theta = np.asarray(theta, float)
        out = dict(self.fixed)
        flat = objective_params(self.static, jnp.asarray(theta), self.data)
        if self.wavelengths is not None:
            out["wavelengths"] = list(self.wavelengths)
        for name in self.free:
            if name in WARP_NAMES:
                out["warp"] = [float(x) for x in np.asarray(flat["warp"])]
            elif name in WAVELENGTH_NAMES:
                out["wavelengths"] = [float(x) for x in np.asarray(flat["wavelengths"])]
            elif "." in name:
                role, key = name.split(".", 1)
                out[name] = float(flat[role][key])
            else:
                out[name] = float(flat[name])
        return out

    def evaluator_params(self, theta) -> dict[str, Any]:
        """theta → the nested parameter dict an :class:`Evaluator` takes."""
        flat = objective_params(self.static, jnp.asarray(theta, float), self.data)
        return jax.tree.map(np.asarray, flat)

    def spec_params(self, theta) -> dict[str, Any]:
        """What was evaluated, in SPEC §6 form (optimise.csv ``params``): the filter's
        numbers with ``radius`` (and ``weights`` when not sampled), or
        ``{"illuminants": {"kind": ..., ...}, "reflectances": {...}}`` for separate filters
        (an unfiltered side is null), plus ``"wavelengths": [...]`` when learned."""
        rep = self.evaluator.rep
        p = jax.tree.map(lambda v: np.asarray(v).tolist(), self.evaluator_params(theta))
        if rep.method == "MESE":
            return {"warp": p["warp"]}
        wavelengths = p.pop("wavelengths", None)
        if rep.separate is None:
            out = dict(p)
            if rep.filter is not None and rep.weights != "sampled":
                out["weights"] = rep.weights
        else:
            out = {}
            for role, (kind, weights) in zip(
                ("illuminants", "reflectances"), rep.separate, strict=True
            ):
                if kind is None:
                    out[role] = None
                    continue
                side = {"kind": kind, **p.get(role, {})}
                if weights != "sampled":
                    side["weights"] = weights
                out[role] = side
        if wavelengths is not None:
            out["wavelengths"] = wavelengths
        return out

    def with_evaluator(self, evaluator: Evaluator) -> Objective:
        """The same objective on another evaluator (e.g. a test reflectance set)."""
        return Objective(
            evaluator, self.free, self.bounds, self.fixed, self.tail, wavelengths=self.wavelengths
        )

    def value_batch(self, thetas, chunk: int = 64, block: int = 2048) -> np.ndarray:
        """Objective at P points (P, d) via ``Evaluator.batch``, in blocks of ``block``
        points (the last padded, so one compiled shape); counts P evaluations."""
        thetas = np.atleast_2d(np.asarray(thetas, float))
        size = thetas.shape[0]
        block = int(min(block, 1 << max(0, size - 1).bit_length()))  # power of two: few shapes
        out = []
        for start in range(0, size, block):
            part = thetas[start : start + block]
            pad = block - part.shape[0]
            if pad:
                part = np.concatenate([part, np.repeat(part[-1:], pad, 0)])
            out.append(np.asarray(self._batch_block(part, chunk))[: block - pad])
        self.counts["value"] += size
        return np.concatenate(out)

    def mean_batch(self, thetas, chunk: int = 64) -> np.ndarray:
        """The plain mean ΔE00 at P points (P, d) through the evaluator's batched program
        (NaN where the filter is undefined); not counted (a report value, like :meth:`mean`)."""
        thetas = np.atleast_2d(np.asarray(thetas, float))
        params = _params_batch(self.static)(jnp.asarray(thetas), self.data)
        out, flags = self.evaluator.batch_flagged(params, chunk=chunk, reduce="mean")
        return np.where(flags, np.nan, np.asarray(out))

    def _batch_block(self, thetas: np.ndarray, chunk: int):
        # a point whose filter is undefined takes the penalty, as in value() (a grid over
        # the thesis's b, c may hold one, e.g. Mitchell b = 3, c = 1 at extent 3)
        params = _params_batch(self.static)(jnp.asarray(thetas), self.data)
        if self.tail is None:
            out, flags = self.evaluator.batch_flagged(params, chunk=chunk, reduce="mean")
        else:
            d, flags = self.evaluator.batch_flagged(params, chunk=chunk, reduce=None)
            out = _tail_batch(_tail_key(self.tail))(d)
        return np.where(flags, DEGENERATE_PENALTY, np.asarray(out))


@functools.cache
def _params_batch(static):
    return jax.jit(jax.vmap(functools.partial(objective_params, static), in_axes=(0, None)))


@functools.cache
def _tail_batch(tail_key):
    return jax.jit(jax.vmap(lambda x: reduce_delta_e(x, dict(tail_key))))

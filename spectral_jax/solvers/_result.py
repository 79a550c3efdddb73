"""What every solver is (:class:`Solver`) and returns (:class:`TuneResult`), and the pieces
they share: deterministic start points, the on-bound test and the final re-evaluation."""

from __future__ import annotations

import abc
import contextlib
import dataclasses
import math
import threading
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import equinox as eqx
import jax
import numpy as np

from .._compiled import compiled as _compiled
from .._limits import check_count, check_seed
from ._objective import Objective

#: A free parameter within this fraction of its box range of a bound counts as on the bound.
ON_BOUND_FRACTION = 1e-3
NEAR_BOUND_FRACTION = 2e-2


@dataclasses.dataclass(frozen=True)
class TuneResult:
    """The outcome of tuning one objective with one solver (frozen: a caller that adds to
    it builds a new one, ``dataclasses.replace(result, baseline=...)``).

    ``mean`` is always the plain mean ΔE00 at the best point, re-evaluated (also when a
    tail objective was optimised, whose value is ``objective``). ``evaluations`` counts
    objective evaluations over all starts, ``gradient_evaluations`` gradient evaluations
    (each solver documents what it counts). ``wall_s`` excludes compilation, which is
    ``compile_s``. ``path`` lists the theta iterates (free parameters, in ``free`` order) of
    the best start; ``starts`` the start points; ``per_start`` one dict per start.
    """

    solver: str
    free: tuple[str, ...]
    params: dict[str, Any]
    mean: float
    objective: float
    evaluations: int
    gradient_evaluations: int
    wall_s: float
    compile_s: float
    on_bound: bool
    path: tuple[tuple[float, ...], ...] = ()
    starts: tuple[tuple[float, ...], ...] = ()
    per_start: tuple[dict[str, Any], ...] = ()
    #: Evaluations spent screening radius levels before the gradient runs (in evaluations).
    screened: int = 0
    #: The solver's point (one value per objective coordinate, e.g. wavelength logits).
    x: tuple[float, ...] = ()
    #: What was evaluated at the best point, in SPEC §6 form (optimise.csv ``params``).
    evaluated: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: Grid search with a float32 sweep: the largest |float32 − float64| objective
    #: difference at the re-evaluated best points (None: no float32 sweep, or not a grid).
    sweep_gap: float | None = None
    #: Honest baselines added by the study (unfiltered, start means, the flag).
    baseline: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        # sequences as tuples of floats: the iterates cannot be edited through a shared
        # list, and two results compare by value
        for name in ("path", "starts"):
            rows = tuple(tuple(float(v) for v in row) for row in getattr(self, name))
            object.__setattr__(self, name, rows)
        object.__setattr__(self, "x", tuple(float(v) for v in self.x))
        object.__setattr__(self, "free", tuple(self.free))
        object.__setattr__(self, "per_start", tuple(self.per_start))

    @property
    def theta(self) -> np.ndarray:
        if self.x:
            return np.asarray(self.x)
        return np.asarray([self.params[n] for n in self.free])


class Solver(eqx.Module):
    """A multi-start solver: an immutable object whose fields are its options (as
    ``optimistix.BFGS(rtol, atol)`` is), run on an objective from start points (S, d).

    Each subclass declares its options with their defaults, so a misspelt option is a
    TypeError and :func:`~._tune.solver_options` reads them from the class; ``name`` is the
    registry key the result reports.
    """

    name: ClassVar[str]

    def __check_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name == "max_steps" and (
                isinstance(value, bool) or not isinstance(value, int) or value < 1
            ):
                raise ValueError(f"{self.name}: max_steps must be an integer ≥ 1, got {value!r}")
            if field.name in ("rtol", "atol", "gtol", "ftol") and not (
                isinstance(value, int | float)
                and not isinstance(value, bool)
                and math.isfinite(value)
                and value >= 0
            ):
                raise ValueError(
                    f"{self.name}: {field.name} must be a finite number ≥ 0, got {value!r}"
                )

    @abc.abstractmethod
    def run(self, objective: Objective, starts: np.ndarray) -> TuneResult:
        """Minimise ``objective`` from each row of ``starts`` (S, d); the best start wins."""

    def compile(self, objective: Objective) -> float:
        """Compile what :meth:`run` on ``objective`` will need, ahead (e.g. in a worker
        thread); the seconds it took. This default has nothing to compile ahead."""
        return 0.0


def _primes(count: int) -> list[int]:
    """The first ``count`` primes (2, 3, 5, …)."""
    primes: list[int] = []
    k = 2
    while len(primes) < count:
        if all(k % p for p in primes if p * p <= k):
            primes.append(k)
        k += 1
    return primes


def halton(n: int, dim: int, skip: int = 0) -> np.ndarray:
    """Halton points ``skip + 2 … skip + n + 1`` in [0, 1)^dim, unscrambled: coordinate j of
    point i is the radical inverse of i in the j-th prime base (the digits of i mirrored
    about the radix point; :class:`scipy.stats.qmc.Halton` with ``scramble=False`` gives the
    same points). Index 1, the point 0.5 in the first dimension, is skipped: it repeats the
    box centre that starts use first. Written here because importing ``scipy.stats`` would be
    a noticeable part of every run's start."""
    if n < 1:
        return np.empty((0, dim))
    index = np.arange(skip + 2, skip + n + 2, dtype=np.int64)
    out = np.zeros((n, dim))
    for j, base in enumerate(_primes(dim)):
        rest, scale = index.copy(), 1.0
        while rest.any():
            scale /= base
            rest, digit = np.divmod(rest, base)
            out[:, j] += digit * scale
    return out


def make_starts(
    objective: Objective,
    starts: int | Sequence[Sequence[float]] | np.ndarray = 8,
    seed: int = 0,
    start: Mapping[str, float] | None = None,
) -> np.ndarray:
    """Deterministic start points (S, d) inside the box.

    An integer S gives: the given ``start`` (missing entries: the box centre), else the box
    centre, followed by S − 1 Halton points skipping the first ``seed · 1000`` (so the same
    seed always gives the same points). An array is used as given (clipped into the box).
    """
    lo, hi = objective.lower, objective.upper
    seed = check_seed(seed, "seed")
    if isinstance(starts, int | np.integer) and not isinstance(starts, bool):
        starts = check_count("starts", starts, "starts")
        first = (lo + hi) / 2
        if start:
            first = np.asarray(
                [float(start.get(n, c)) for n, c in zip(objective.coords, first, strict=True)]
            )
        rest = lo + (hi - lo) * halton(int(starts) - 1, objective.dim, skip=1000 * int(seed))
        points = np.concatenate([first[None], rest])
    else:
        points = np.atleast_2d(np.asarray(starts, float))
        if points.shape[1] != objective.dim:
            raise ValueError(f"starts: expected shape (S, {objective.dim}), got {points.shape}")
    return np.clip(points, lo, hi)


def on_bound(objective: Objective, theta, lower=None, upper=None, gradient=None) -> bool:
    """True if a free parameter ends on a bound.

    On a bound means within ``ON_BOUND_FRACTION`` of its range of the bound, or — since a
    smooth reparameterisation only approaches a bound — within ``NEAR_BOUND_FRACTION`` of it
    with the objective's ``gradient`` pointing out of the box (the minimum lies beyond it).
    """
    lo = objective.lower if lower is None else np.asarray(lower)
    hi = objective.upper if upper is None else np.asarray(upper)
    theta = np.asarray(theta, float)
    at_lo, at_hi = theta - lo, hi - theta
    if np.any((at_lo <= ON_BOUND_FRACTION * (hi - lo)) | (at_hi <= ON_BOUND_FRACTION * (hi - lo))):
        return True
    if gradient is None:
        return False
    g = np.asarray(gradient, float)
    near = NEAR_BOUND_FRACTION * (hi - lo)
    return bool(np.any(((at_lo <= near) & (g > 0)) | ((at_hi <= near) & (g < 0))))


def finish(
    objective: Objective,
    solver: str,
    thetas: np.ndarray,
    values: np.ndarray,
    starts: np.ndarray,
    per_start: list[dict[str, Any]],
    evaluations: int,
    gradient_evaluations: int,
    wall_s: float,
    compile_s: float,
    gradient: bool = True,
    paths: Sequence | None = None,
) -> tuple[TuneResult, int]:
    """Pick the best start by the solver's reported objective, re-evaluate it on the host
    (objective and plain mean; not added to the counts) and build the TuneResult.
    Returns it and the index of the best start. ``gradient=False`` (the grid) re-evaluates
    through the evaluator's batched program, which the sweep compiled, instead of the
    value-and-gradient program (no gradient: ``on_bound`` from the position only).
    ``paths`` (one per start, optional): the result's ``path`` is the best start's."""
    values = np.where(np.isfinite(values), values, np.inf)
    best = int(np.argmin(values))
    theta = np.clip(thetas[best], objective.lower, objective.upper)
    saved = dict(objective.counts)
    if gradient:
        obj, grad = objective.value_and_grad(theta)
        mean = objective.mean(theta)
    else:
        obj, grad = float(objective.value_batch(theta[None])[0]), None
        mean = float(objective.mean_batch(theta[None])[0])
    objective.counts.update(saved)
    result = TuneResult(
        solver=solver,
        free=tuple(objective.free),
        params=objective.params(theta),
        mean=mean,
        objective=obj,
        evaluations=int(evaluations),
        gradient_evaluations=int(gradient_evaluations),
        wall_s=float(wall_s),
        compile_s=float(compile_s),
        on_bound=on_bound(objective, theta, gradient=grad),
        path=() if paths is None else paths[best],
        starts=starts,
        per_start=per_start,
        x=theta,
        evaluated=objective.spec_params(theta),
    )
    return result, best


def finish_starts(
    objective: Objective,
    solver: str,
    starts: np.ndarray,
    thetas: np.ndarray,
    values: np.ndarray,
    evaluations: np.ndarray,
    gradient_evaluations: np.ndarray,
    converged: np.ndarray,
    wall_s: float,
    compile_s: float,
    paths: Sequence | None = None,
) -> tuple[TuneResult, int]:
    """:func:`finish` from per-start arrays (one entry per start) of a batched solver run
    (``paths``: each start's iterates, or None)."""
    per_start = [
        {
            "start": list(map(float, s)),
            "theta": list(map(float, t)),
            "objective": float(v),
            "evaluations": int(a),
            "gradient_evaluations": int(b),
            "converged": bool(c),
        }
        for s, t, v, a, b, c in zip(
            starts, thetas, values, evaluations, gradient_evaluations, converged, strict=True
        )
    ]
    return finish(
        objective,
        solver,
        thetas,
        values,
        starts,
        per_start,
        int(np.sum(evaluations)),
        int(np.sum(gradient_evaluations)),
        wall_s,
        compile_s,
        paths=paths,
    )


#: XLA options of the programs that compile far longer than they run — a compiled-in solver loop
#: (``inline=True``, jaxopt): LLVM optimisation level 0 cuts their compile time on CPU by more than
#: it adds to their (short) run time. The objective's value-and-gradient, which the host-driven
#: solvers call hundreds of times, and the batched evaluator keep XLA's default level.
SOLVER_COMPILER_OPTIONS: dict[str, object] = {"xla_backend_optimization_level": 0}


#: JAX's monitoring events of a compilation (trace, lowering, XLA compile; jax._src.dispatch).
_COMPILE_EVENTS = frozenset(
    {
        "/jax/core/compile/jaxpr_trace_duration",
        "/jax/core/compile/jaxpr_to_mlir_module_duration",
        "/jax/core/compile/backend_compile_duration",
    }
)
_CLOCK = threading.local()


def _on_event(event: str, duration: float, **_) -> None:
    clock = getattr(_CLOCK, "seconds", None)
    if clock is not None and event in _COMPILE_EVENTS:
        clock[0] += duration


jax.monitoring.register_event_duration_secs_listener(_on_event)


@contextlib.contextmanager
def compile_clock():
    """Seconds this thread spends tracing, lowering and compiling programs inside the block,
    from JAX's monitoring events: ``with compile_clock() as c: …; c[0]``. Compilations in
    other threads (a study's compile-ahead pool) are not counted; nested clocks add theirs
    to the enclosing one."""
    outer, seconds = getattr(_CLOCK, "seconds", None), [0.0]
    _CLOCK.seconds = seconds
    try:
        yield seconds
    finally:
        _CLOCK.seconds = outer
        if outer is not None:
            outer[0] += seconds[0]


def compiled(key, jitted, *args, options: Mapping | None = None):
    """:func:`spectral_jax._compiled.compiled` with XLA ``options`` defaulting to
    :data:`SOLVER_COMPILER_OPTIONS`: (executable, seconds spent compiling or waiting)."""
    opts = SOLVER_COMPILER_OPTIONS if options is None else options
    return _compiled(key, jitted, *args, options=opts)

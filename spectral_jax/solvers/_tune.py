"""One entry point for every solver: :func:`tune` and the :data:`SOLVERS` registry.

Radius levels. For kernels that do not vanish at their cutoff (box, Lanczos, Hamming) the
weights change only when a node of the (extended) 5 nm grid enters or leaves the support,
so the objective is piecewise constant in the radius: its derivative is 0 and a gradient
solver never moves the radius. With ``radius_levels="auto"`` (default) such kernels get a
screened radius search: the radius intervals between consecutive breakpoints
|λ_node − λ_i| / Δ_N inside the bounds are enumerated (their midpoints, the "levels"), each
level is evaluated at ``screen`` shape-parameter points (the start/box centre, then Halton),
and the gradient solver starts from the best (level, shape) pair of the ``starts`` best
distinct levels; the radius stays on its level while the shape parameters are tuned. The
screening evaluations are counted in ``evaluations`` (and in ``TuneResult.screened``) and
their time in ``wall_s``. With ``weights: integrated`` (SPEC §4) every kernel is continuous
in the radius, so there is no screening: the gradient solver moves the radius directly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from .._limits import check_count, check_limit
from ..filters import filter_spec, target_spacing
from ._grid import GridSearch, timed_batch
from ._jaxopt import JaxoptLBFGSB
from ._objective import Objective
from ._optimistix import MultiStartBFGS, MultiStartLBFGS
from ._result import Solver, TuneResult, halton, make_starts
from ._scipy import ScipyLBFGSB


@dataclasses.dataclass(frozen=True)
class SolverEntry:
    """A solver of the registry: its class (whose fields are its options, with their
    defaults) and the label reports show."""

    solver: type[Solver]
    label: str

    @property
    def name(self) -> str:
        return self.solver.name

    @property
    def options(self) -> dict[str, Any]:
        """Option name → default."""
        return {f.name: f.default for f in dataclasses.fields(self.solver)}


#: solver name (what configs and the CLI say) → :class:`SolverEntry`. ``optimistix-bfgs``/
#: ``-lbfgs`` compile a small loop around the objective's shared value-and-gradient program
#: (``inline``: the objective compiled in); ``jaxopt-lbfgsb`` compiles its whole loop (slow
#: to compile on CPU); ``scipy-lbfgsb`` runs on the host on the shared program (no
#: compilation of its own); ``grid`` sweeps the evaluator's batched program.
SOLVERS: Mapping[str, SolverEntry] = MappingProxyType(
    {
        e.name: e
        for e in (
            SolverEntry(MultiStartBFGS, "BFGS (optimistix)"),
            SolverEntry(MultiStartLBFGS, "L-BFGS (optimistix)"),
            SolverEntry(ScipyLBFGSB, "L-BFGS-B (scipy)"),
            SolverEntry(JaxoptLBFGSB, "L-BFGS-B (jaxopt)"),
            SolverEntry(GridSearch, "grid search"),
        )
    }
)


def solver_options(solver: str) -> tuple[str, ...]:
    """The options ``solver`` takes (its class's fields)."""
    return tuple(SOLVERS[solver].options)


def make_solver(solver: str, **options: Any) -> Solver:
    """The solver ``solver`` (a :data:`SOLVERS` key) with ``options`` (those it takes; the
    rest of its options keep their defaults). Options it does not take are ignored, so one
    set of options can be given to every solver of a study."""
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; valid: {', '.join(SOLVERS)}")
    takes = SOLVERS[solver].options
    return SOLVERS[solver].solver(**{k: v for k, v in options.items() if k in takes})


def edge_discontinuous(kind: str) -> bool:
    """True if the kernel does not tend to 0 at its cut-off (``KernelSpec.continuous``)."""
    return not filter_spec(kind).continuous


def radius_levels(objective: Objective) -> np.ndarray:
    """Midpoints of the radius intervals (inside the bounds) on which the weights are
    constant for an edge-discontinuous kernel."""
    rep = objective.evaluator.rep
    n = int(rep.samples)
    lo, hi = objective.bounds["radius"]
    spacing = target_spacing(n)
    pad = int(np.ceil(hi * spacing / 5.0)) + 2
    nodes = 380.0 + 5.0 * np.arange(-pad, 81 + pad)
    x = np.abs(nodes[None, :] - np.linspace(380, 780, n)[:, None]).ravel() / spacing
    breaks = np.unique(np.round(x, 9))
    breaks = breaks[(breaks > lo) & (breaks < hi)]
    edges = np.concatenate([[lo], breaks, [hi]])
    return (edges[1:] + edges[:-1]) / 2


def level_starts(
    objective: Objective,
    keep: int,
    screen: int = 4,
    seed: int = 0,
    start: Mapping[str, float] | None = None,
    chunk: int = 64,
) -> tuple[np.ndarray, int, float, float]:
    """Screened starts (see the module docstring): (starts, evaluations, wall_s, compile_s).

    Deterministic in its arguments, so it is computed once per objective and arguments (a
    study tunes one objective with several solvers); a repeat returns the first call's
    starts with its evaluations and times (each solver's cost includes its screening)."""
    # keyed by the first start itself (what ``start`` means for the screening): a start
    # given as arrays is not hashable, and {"tau": 2} and {"tau": 2.0} are one key
    screen = check_count("screen", screen, "screen")
    check_limit("chunk", chunk, "chunk")
    centre = tuple(make_starts(objective, 1, seed, start)[0].tolist())
    key = (int(keep), int(screen), int(seed), centre, int(chunk))
    cache = objective.memo.setdefault("level_starts", {})
    if key not in cache:
        cache[key] = _level_starts(objective, keep, screen, seed, start, chunk)
    chosen, count, wall_s, compile_s = cache[key]
    return chosen.copy(), count, wall_s, compile_s


def _level_starts(objective, keep, screen, seed, start, chunk):
    levels = radius_levels(objective)
    i_r = objective.free.index("radius")
    shape = [j for j in range(objective.dim) if j != i_r]
    lo, hi = objective.lower, objective.upper
    centre = make_starts(objective, 1, seed, start)[0]
    pts = np.repeat(centre[None], max(1, screen), 0)
    if shape and screen > 1:
        u = halton(screen - 1, len(shape), skip=1000 * int(seed))
        pts[1:, shape] = lo[shape] + (hi[shape] - lo[shape]) * u
    cand = np.repeat(pts[None], len(levels), 0)
    cand[:, :, i_r] = levels[:, None]
    cand = cand.reshape(-1, objective.dim)
    values, wall_s, compile_s = timed_batch(objective, cand, chunk)
    per_level = values.reshape(len(levels), -1)
    best_level = np.argsort(per_level.min(1), kind="stable")[:keep]
    chosen = cand.reshape(len(levels), -1, objective.dim)[
        best_level, per_level[best_level].argmin(1)
    ]
    return chosen, len(cand), wall_s, compile_s


def tune(
    objective: Objective,
    solver: str | Solver = "optimistix-bfgs",
    starts: int | Sequence[Sequence[float]] | np.ndarray = 8,
    seed: int = 0,
    max_steps: int | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    gtol: float | None = None,
    start: Mapping[str, float] | None = None,
    grid: Mapping | None = None,
    record_path: bool | None = None,
    chunk: int = 64,
    radius_levels: bool | str = "auto",
    screen: int = 4,
    inline: bool | None = None,
) -> TuneResult:
    """Minimise ``objective`` with ``solver``: a :class:`~._result.Solver` (its options are
    its fields, e.g. ``MultiStartBFGS(rtol=1e-7)``) or a :data:`SOLVERS` name, built by
    :func:`make_solver` from the options given here (None: the solver's default).

    Gradient solvers start from :func:`make_starts` (``starts`` points, the first the given
    ``start`` or the box centre, the rest Halton points fixed by ``seed``), or — for an
    integer ``starts``, a free radius and an edge-discontinuous kernel with
    ``radius_levels`` ``"auto"``/``True`` — from screened radius levels (module docstring).
    Stop rules: ``rtol``/``atol`` (optimistix Cauchy test), ``gtol`` (L-BFGS-B projected
    gradient: jaxopt, scipy) and ``max_steps`` (all); each solver takes only its own
    (:func:`solver_options`). ``grid`` is the grid spec for ``"grid"`` (default:
    the thesis's resolution, :data:`THESIS_GRID`). ``inline`` (optimistix solvers): compile
    the objective into the solver loop instead of calling its shared value-and-gradient
    program from the loop (slower to compile, no host round trip per step).
    """
    given = {
        "max_steps": max_steps,
        "rtol": rtol,
        "atol": atol,
        "gtol": gtol,
        "record_path": record_path,
        "inline": inline,
        "grid": grid,
    }
    given = {k: v for k, v in given.items() if v is not None}
    if isinstance(solver, Solver):
        if given:
            raise ValueError(
                f"tune: {', '.join(sorted(given))} given with a solver object; set them on "
                f"the solver ({type(solver).__name__}(...))"
            )
    elif solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; valid: {', '.join(SOLVERS)}")
    else:
        solver = make_solver(solver, **given, chunk=chunk)
    if isinstance(solver, GridSearch):
        if not objective.legacy:
            raise ValueError(
                "the grid solver tunes one shared filter's scalar parameters only; separate "
                "filters and learned wavelengths need a gradient solver "
                f"({', '.join(s for s in SOLVERS if s != 'grid')})"
            )
        return solver.run(objective, None)
    # integrated weights are continuous in the radius for every kernel: no screening
    sampled = getattr(objective.evaluator.rep, "weights", "sampled") == "sampled"
    use_levels = (
        radius_levels in (True, "auto")
        and isinstance(starts, int)
        and objective.kind is not None
        and sampled
        and "radius" in objective.free
        and (radius_levels is True or edge_discontinuous(objective.kind))
    )
    if not use_levels:
        return solver.run(objective, make_starts(objective, starts, seed, start))
    points, screened, s_wall, s_compile = level_starts(
        objective, int(starts), screen, seed, start, chunk
    )
    result = solver.run(objective, points)
    return dataclasses.replace(
        result,
        evaluations=result.evaluations + screened,
        screened=screened,
        wall_s=result.wall_s + s_wall,
        compile_s=result.compile_s + s_compile,
    )

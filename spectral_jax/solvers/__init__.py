"""Tuning filter parameters: gradient solvers (optimistix BFGS and L-BFGS, L-BFGS-B from
scipy and from jaxopt) against the thesis's grid search. Each solver is an immutable object
whose fields are its options (:class:`MultiStartBFGS`, ...: a :class:`Solver`), registered
once by name in :data:`SOLVERS`; :func:`tune` runs one on an :class:`Objective` and returns
a frozen :class:`TuneResult`. One solver per file; jaxopt (unmaintained upstream) stays
behind :mod:`._jaxopt`."""

from ._free import FreeTuneResult, free_filter_mapping, tune_free
from ._grid import (
    AUTO_FLOAT32_POINTS,
    THESIS_GRID,
    GridSearch,
    auto_sweep_dtype,
    grid_axes,
    grid_in_bounds,
    grid_points,
    grid_search,
    sweep_objective,
)
from ._held_out import (
    HELD_OUT_KNOBS,
    FreeCandidate,
    HeldOutResult,
    HeldOutSplit,
    KnobScore,
    held_out,
)
from ._jaxopt import JaxoptLBFGSB
from ._objective import (
    TAIL_KINDS,
    VG_OPTIONS,
    Objective,
    default_bounds,
    logits_from_warp,
    lse_tail,
    objective_traces,
    reduce_delta_e,
    smooth_quantile,
    validate_tail,
    value_and_grad_executable,
    warp_from_logits,
)
from ._optimistix import MultiStartBFGS, MultiStartLBFGS
from ._result import ON_BOUND_FRACTION, Solver, TuneResult, halton, make_starts, on_bound
from ._scipy import ScipyLBFGSB
from ._tune import SOLVERS, SolverEntry, make_solver, solver_options, tune

__all__ = [
    "AUTO_FLOAT32_POINTS",
    "auto_sweep_dtype",
    "FreeTuneResult",
    "HELD_OUT_KNOBS",
    "FreeCandidate",
    "HeldOutResult",
    "KnobScore",
    "HeldOutSplit",
    "held_out",
    "GridSearch",
    "JaxoptLBFGSB",
    "MultiStartBFGS",
    "MultiStartLBFGS",
    "ON_BOUND_FRACTION",
    "SOLVERS",
    "TAIL_KINDS",
    "VG_OPTIONS",
    "THESIS_GRID",
    "Objective",
    "ScipyLBFGSB",
    "Solver",
    "SolverEntry",
    "TuneResult",
    "grid_axes",
    "grid_in_bounds",
    "grid_points",
    "grid_search",
    "halton",
    "lse_tail",
    "make_solver",
    "make_starts",
    "default_bounds",
    "objective_traces",
    "on_bound",
    "solver_options",
    "sweep_objective",
    "reduce_delta_e",
    "smooth_quantile",
    "tune",
    "tune_free",
    "free_filter_mapping",
    "validate_tail",
    "value_and_grad_executable",
    "logits_from_warp",
    "warp_from_logits",
]

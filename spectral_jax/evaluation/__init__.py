"""Evaluation: ΔE00 of a representation against the dense reference, and statistics."""

from ._choose import Candidate, cheapest_representation, rank_representations
from ._evaluate import (
    WHITE_MODES,
    Evaluator,
    Prepared,
    check_wavelengths,
    compute_dtype,
    delta_e_from,
    delta_e_program,
    delta_e_traces,
    evaluate,
    resolve_filter,
    resolve_illuminants,
    resolve_reflectances,
    split_filter,
)
from ._stats import STAT_NAMES, summary_statistics

__all__ = [
    "Prepared",
    "delta_e_from",
    "delta_e_program",
    "delta_e_traces",
    "Candidate",
    "cheapest_representation",
    "rank_representations",
    "STAT_NAMES",
    "WHITE_MODES",
    "Evaluator",
    "evaluate",
    "resolve_illuminants",
    "resolve_reflectances",
    "check_wavelengths",
    "compute_dtype",
    "resolve_filter",
    "split_filter",
    "summary_statistics",
]

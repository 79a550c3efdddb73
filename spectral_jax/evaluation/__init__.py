"""Evaluation: ΔE00 of a representation against the dense reference, and statistics.

Names are imported on first use (PEP 562): ``WHITE_MODES`` (:mod:`._modes`) without JAX.
"""

from __future__ import annotations

from .._lazy import lazy_exports

#: public name → the submodule that defines it
_NAMES = {
    "WHITE_MODES": "_modes",
    "Candidate": "_choose",
    "DEFAULT_CANDIDATES": "_choose",
    "cheapest_representation": "_choose",
    "rank_representations": "_choose",
    "STAT_NAMES": "_stats",
    "summary_statistics": "_stats",
    "summary_statistics_batch": "_stats",
    "delta_e_chunked": "_chunked",
    **dict.fromkeys(
        (
            "Evaluator",
            "Prepared",
            "check_wavelengths",
            "compute_dtype",
            "core_representation",
            "delta_e_from",
            "delta_e_program",
            "delta_e_traces",
            "evaluate",
            "resolve_filter",
            "resolve_illuminants",
            "resolve_reflectances",
            "split_filter",
        ),
        "_evaluate",
    ),
}

__all__ = sorted(_NAMES)


__getattr__, __dir__ = lazy_exports(__name__, _NAMES)

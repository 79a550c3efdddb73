"""spectral_jax: choose and tune spectral representations and resampling filters, in JAX.

Layers, bottom to top (each imports only those below it, by their public names; checked by
tests/test_layering.py): ``datasets`` (data in) → ``colorimetry`` → ``filters`` →
``representations`` → ``evaluation`` → ``solvers`` — the library — then ``render`` (the
Mitsuba bridge), ``study`` (configs, runs, reports), ``planner`` (``spectral-jax plan``: a
scene's representation, on the library's public API) and ``cli``; the benchmarks
(``benchmarks/``, ``make bench``) are outside the package, on its public API. Conventions:
SPEC.md (docs/).

Submodules and the names below are imported on first use (PEP 562), so ``import
spectral_jax`` and ``spectral-jax --help`` do not pay for importing JAX.
"""

from __future__ import annotations

from ._lazy import lazy_exports

__version__ = "0.1.0"

_SUBMODULES = (
    "colorimetry",
    "datasets",
    "evaluation",
    "filters",
    "planner",
    "representations",
    "solvers",
    "study",
)
#: public name → the submodule that defines it
_NAMES = {
    "ciede2000": "colorimetry",
    "xyz_to_lab": "colorimetry",
    "Evaluator": "evaluation",
    "cheapest_representation": "evaluation",
    "plan": "planner",
    "read_scene": "planner",
    "evaluate": "evaluation",
    "resolve_illuminants": "evaluation",
    "resolve_reflectances": "evaluation",
    "summary_statistics": "evaluation",
    "REPRESENTATION_METHODS": "representations",
    "representation": "representations",
    "Objective": "solvers",
    "tune": "solvers",
}

__all__ = sorted(
    [
        "REPRESENTATION_METHODS",
        "Evaluator",
        "Objective",
        "cheapest_representation",
        "ciede2000",
        "colorimetry",
        "datasets",
        "evaluate",
        "evaluation",
        "filters",
        "plan",
        "planner",
        "read_scene",
        "representation",
        "representations",
        "resolve_illuminants",
        "resolve_reflectances",
        "summary_statistics",
        "tune",
        "xyz_to_lab",
    ]
)


__getattr__, __dir__ = lazy_exports(__name__, _NAMES, _SUBMODULES)

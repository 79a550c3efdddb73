"""Resampling filters (SPEC §4): kernels, their registry, and the dense → PS-N operator.

A new filter goes in :mod:`._kernels` as one function plus a ``FILTER_SPECS`` entry in
:mod:`._spec` (:class:`KernelSpec`: defaults, domain, tuning bounds, thesis grid,
continuity). The registry and the grid facts (:mod:`._spec`) import NumPy only; the
kernels and the resampling operator import JAX. Names are imported on first use (PEP
562), so reading the registry (e.g. validating a config) does not import JAX.
"""

from __future__ import annotations

from .._lazy import lazy_exports
from ._params import PARAM_CLASS_NAMES  # one class per registry kind (jax-free)

#: public name → the submodule that defines it
_NAMES = {
    **dict.fromkeys(
        (
            "DEFAULT_RADIUS_MAX",
            "EDGE_MODES",
            "FILTER_DOMAINS",
            "FILTER_SPECS",
            "FREE",
            "INDEXED",
            "KINDS",
            "MAX_RADIUS",
            "SHAPE_PARAMETERS",
            "SHAPE_SLOTS",
            "SHAPE_TAKERS",
            "THESIS_EXTENTS",
            "THESIS_GRID",
            "WEIGHT_MODES",
            "KernelSpec",
            "default_radius_bounds",
            "extent_to_radius",
            "filter_defaults",
            "filter_parameter_names",
            "filter_spec",
            "kind_index",
            "min_radius",
            "radius_to_extent",
            "target_spacing",
        ),
        "_spec",
    ),
    **dict.fromkeys(
        (
            "FILTER_KERNELS",
            "indexed_params",
            "kernel",
            "kernel_box",
            "kernel_gaussian",
            "kernel_hamming",
            "kernel_hann",
            "kernel_indexed",
            "kernel_of",
            "kernel_lanczos",
            "kernel_mitchell",
            "kernel_tent",
            "kernel_welch",
            "named_params",
        ),
        "_kernels",
    ),
    **dict.fromkeys(
        (
            "FILTER_PARAMS",
            "FilterParams",
            "check_filter_params",
            "check_tuning_domain",
            "filter_class",
            "make_filter",
            "stack_filters",
            *PARAM_CLASS_NAMES,
        ),
        "_params",
    ),
    "integrated_weights": "_integrated",
    **dict.fromkeys(
        (
            "check_free_weights",
            "free_filter",
            "free_matrix",
            "free_params",
            "free_weights_from",
        ),
        "_free",
    ),
    **dict.fromkeys(
        (
            "FilterDomainWarning",
            "collect_filter_violations",
            "empty_support_message",
            "kernel_offsets",
            "linear_sampling_at",
            "linear_sampling_matrix",
            "padded_geometry",
            "resample",
            "resampling_matrix",
            "nan_gradient",
            "sample_bucket",
            "undefined_factor",
        ),
        "_resample",
    ),
    **dict.fromkeys(("ideal_src", "ideal_src_matrix", "src_factors", "src_fir"), "_src"),
}

__all__ = sorted(_NAMES)


__getattr__, __dir__ = lazy_exports(__name__, _NAMES)

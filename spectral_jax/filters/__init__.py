"""Resampling filters (SPEC §4): kernels, their registry, and the dense → PS-N operator.

A new filter goes in :mod:`._kernels` as one function plus a ``FILTER_KERNELS`` entry.
"""

from ._integrated import WEIGHT_MODES, integrated_weights
from ._kernels import (
    FILTER_KERNELS,
    filter_defaults,
    filter_parameter_names,
    kernel,
    kernel_box,
    kernel_gaussian,
    kernel_hamming,
    kernel_hann,
    kernel_lanczos,
    kernel_mitchell,
    kernel_tent,
    kernel_welch,
)
from ._resample import (
    EDGE_MODES,
    MAX_RADIUS,
    collect_filter_violations,
    extent_to_radius,
    linear_sampling_matrix,
    radius_to_extent,
    resample,
    resampling_matrix,
    target_spacing,
)
from ._src import ideal_src, ideal_src_matrix, src_factors, src_fir

__all__ = [
    "collect_filter_violations",
    "EDGE_MODES",
    "FILTER_KERNELS",
    "MAX_RADIUS",
    "WEIGHT_MODES",
    "extent_to_radius",
    "filter_defaults",
    "filter_parameter_names",
    "ideal_src",
    "integrated_weights",
    "ideal_src_matrix",
    "kernel",
    "kernel_box",
    "kernel_gaussian",
    "kernel_hamming",
    "kernel_hann",
    "kernel_lanczos",
    "kernel_mitchell",
    "kernel_tent",
    "kernel_welch",
    "linear_sampling_matrix",
    "radius_to_extent",
    "resample",
    "resampling_matrix",
    "src_factors",
    "src_fir",
    "target_spacing",
]

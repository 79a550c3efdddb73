"""Colorimetry in pure JAX: spectra → XYZ → CIELAB → CIEDE2000."""

from ._ciede2000 import ciede2000
from ._lab import xyz_to_lab
from ._quadrature import QUADRATURE_WEIGHTS, gauss_wavelengths
from ._xyz import (
    bilinear_xyz,
    hat_functions,
    hat_matrix,
    interpolant_tensor,
    interpolant_tensor_at,
    normalising_factor,
    reconstruction_xyz_at,
    reference_xyz,
    sample_wavelengths,
    spectra_to_xyz,
    white_xyz,
)

__all__ = [
    "QUADRATURE_WEIGHTS",
    "gauss_wavelengths",
    "bilinear_xyz",
    "ciede2000",
    "hat_functions",
    "hat_matrix",
    "interpolant_tensor",
    "interpolant_tensor_at",
    "normalising_factor",
    "reconstruction_xyz_at",
    "reference_xyz",
    "sample_wavelengths",
    "spectra_to_xyz",
    "white_xyz",
    "xyz_to_lab",
]

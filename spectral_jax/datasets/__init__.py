"""Data in: the dense grid, CMFs, illuminants, reflectance sets and user CSV files."""

from ._builtin import (
    BUILTIN_SETS,
    REFLECTANCE_SETS,
    cmfs,
    illuminant,
    illuminant_names,
    is_csv_path,
    reflectances,
    wavelengths,
)
from ._csv import SpectrumExtendedWarning, read_spectra_csv, spectra_from_colour
from ._texture import MixtureTexture

__all__ = [
    "BUILTIN_SETS",
    "REFLECTANCE_SETS",
    "MixtureTexture",
    "cmfs",
    "illuminant",
    "illuminant_names",
    "is_csv_path",
    "read_spectra_csv",
    "reflectances",
    "spectra_from_colour",
    "SpectrumExtendedWarning",
    "wavelengths",
]

"""Mitsuba 3 scene dictionaries for one flat patch lit by a uniform sky (no Mitsuba import).

A spectrum is handed to Mitsuba as explicit ``(wavelength, value)`` pairs,
``{"type": "spectrum", "value": [(λ, v), …]}``: Mitsuba 3.9.1 interpolates it linearly
between its own nodes and takes it as **0 outside them** (evenly spaced nodes become its
``regular`` spectrum, others ``irregular``, with the same interpolation). So any node
positions work — the dense 5 nm grid, PS-N's ``linspace(380, 780, N)`` or learned,
non-uniform wavelengths — and what the renderer integrates is exactly lin(S)·lin(R)·lin(x̄ȳz̄)
over the nodes' span, SPEC §3 ``product: interpolants``. Mitsuba's CIE 1931 table covers
360–830 nm, so nodes outside that range are refused (``ValueError``).

The scene (:func:`patch_scene`): a 1×1-pixel orthographic camera looking straight down at a
large diffuse rectangle under a ``constant`` environment emitter, integrated by the
``direct`` integrator with BSDF sampling only. For a Lambertian surface under a uniform sky,
cosine-weighted BSDF sampling has zero directional variance (every sample's weight is the
albedo at its wavelength), so the only noise left is the 1-D wavelength integral, which the
``ldsampler`` stratifies; emitter sampling (uniform on the sphere) would add Monte Carlo
noise, much larger at the same sample count (docs/config.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

#: Wavelength range of Mitsuba 3's CIE 1931 2° table (nm).
MITSUBA_MIN = 360.0
MITSUBA_MAX = 830.0
#: Defaults of the patch render: samples per pixel and the seeds averaged.
DEFAULT_SPP = 4096
DEFAULT_SEEDS = (0, 1)


def spectrum_pairs_checked(wavelengths, values, where: str = "spectrum"):
    """``(wavelengths, values)`` as float64 arrays after checking them; ``ValueError`` names
    ``where`` for a bad shape, non-finite values, unsorted nodes or nodes outside 360–830 nm."""
    wl = np.asarray(wavelengths, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if wl.ndim != 1 or v.shape != wl.shape:
        raise ValueError(
            f"{where}: wavelengths and values must be 1-D of equal length, got shapes "
            f"{wl.shape} and {v.shape}"
        )
    if wl.size < 2:
        raise ValueError(f"{where}: needs at least 2 (wavelength, value) pairs, got {wl.size}")
    if not (np.all(np.isfinite(wl)) and np.all(np.isfinite(v))):
        raise ValueError(f"{where}: wavelengths and values must be finite")
    if np.any(np.diff(wl) <= 0):
        raise ValueError(f"{where}: wavelengths must be strictly increasing")
    if wl[0] < MITSUBA_MIN or wl[-1] > MITSUBA_MAX:
        raise ValueError(
            f"{where}: wavelengths {wl[0]:g}–{wl[-1]:g} nm leave Mitsuba's CIE 1931 table "
            f"({MITSUBA_MIN:g}–{MITSUBA_MAX:g} nm)"
        )
    return wl, v


def spectrum_dict(wavelengths, values, where: str = "spectrum") -> dict[str, Any]:
    """Mitsuba's ``{"type": "spectrum", "value": [(λ, v), …]}``, linear between the nodes and
    0 outside them (see the module doc)."""
    wl, v = spectrum_pairs_checked(wavelengths, values, where)
    return {"type": "spectrum", "value": [(float(a), float(b)) for a, b in zip(wl, v, strict=True)]}


def spectrum_pairs(spectrum: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The ``(wavelengths, values)`` of a :func:`spectrum_dict` (its inverse)."""
    if spectrum.get("type") != "spectrum" or "value" not in spectrum:
        raise ValueError(f"not a Mitsuba spectrum dictionary: {spectrum!r}")
    pairs = np.asarray(spectrum["value"], dtype=np.float64).reshape(-1, 2)
    return pairs[:, 0], pairs[:, 1]


def patch_scene(
    reflectance: Mapping[str, Any],
    radiance: Mapping[str, Any],
    spp: int = DEFAULT_SPP,
    seed: int = 0,
) -> dict[str, Any]:
    """Scene dictionary: a diffuse patch of ``reflectance`` under a uniform sky of ``radiance``
    (both :func:`spectrum_dict`), seen by one XYZ pixel. Plain data: load with
    ``mitsuba.load_dict`` after ``mitsuba.set_variant("scalar_spectral")``.

    The camera (orthographic, at z = 1 looking down −z) sees a 2×2 window of a 20×20
    rectangle, so every ray hits the patch; ``hdrfilm`` with ``pixel_format: xyz`` and a box
    reconstruction filter keeps the pixel an unweighted mean of its samples.
    """
    if isinstance(spp, bool) or int(spp) != spp or spp < 1:
        raise ValueError(f"spp must be a positive integer, got {spp!r}")
    look = {"origin": [0.0, 0.0, 1.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    return {
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": 0, "bsdf_samples": 1},
        "sensor": {
            "type": "orthographic",
            "to_world": {"look_at": look},
            "film": {
                "type": "hdrfilm",
                "width": 1,
                "height": 1,
                "pixel_format": "xyz",
                "rfilter": {"type": "box"},
            },
            "sampler": {"type": "ldsampler", "sample_count": int(spp), "seed": int(seed)},
        },
        "patch": {
            "type": "rectangle",
            "to_world": {"scale": [10.0, 10.0, 1.0]},
            "bsdf": {"type": "diffuse", "reflectance": dict(reflectance)},
        },
        "sky": {"type": "constant", "radiance": dict(radiance)},
    }

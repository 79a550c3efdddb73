"""Renderer in the loop: Mitsuba 3 (``scalar_spectral``) renders our spectra (issue #11).

:mod:`._scene` builds plain scene dictionaries from explicit ``(wavelength, value)`` pairs
(no Mitsuba needed); :mod:`._render` renders 1×1-pixel patches and normalises them by a
white render. The ``render:`` section of a study config (render.csv and the rendered
ColorChecker figures) is part of the study (:mod:`spectral_jax.study._render`), which calls
this package; this package knows nothing of studies.
Install Mitsuba with ``pip install -e '.[render]'``.
"""

from __future__ import annotations

from .._lazy import lazy_exports

#: public name → the submodule that defines it (imported on first use, PEP 562: the
#: ``render:`` section's keys are checked without importing JAX)
_NAMES = {
    **dict.fromkeys(
        (
            "VARIANT",
            "mitsuba",
            "render_colours",
            "render_raw",
            "render_raw_patches",
            "render_spectra",
            "represented_spectra",
        ),
        "_render",
    ),
    **dict.fromkeys(
        (
            "DEFAULT_SEEDS",
            "DEFAULT_SPP",
            "MITSUBA_MAX",
            "MITSUBA_MIN",
            "patch_scene",
            "spectrum_dict",
            "spectrum_pairs",
        ),
        "_scene",
    ),
}


__getattr__, __dir__ = lazy_exports(__name__, _NAMES)


__all__ = [
    "DEFAULT_SEEDS",
    "DEFAULT_SPP",
    "MITSUBA_MAX",
    "MITSUBA_MIN",
    "VARIANT",
    "mitsuba",
    "patch_scene",
    "render_colours",
    "render_raw",
    "render_raw_patches",
    "render_spectra",
    "represented_spectra",
    "spectrum_dict",
    "spectrum_pairs",
]

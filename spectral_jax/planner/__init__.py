"""Plan a scene's representation: ``spectral-jax plan SCENE.xml --budget B --out DIR``.

An application on the library's public API (it sits above ``study``, whose atomic writes it
uses): :mod:`._scene` reads a Mitsuba 3 XML scene's spectra (no Mitsuba needed),
:mod:`._plan` screens and tunes the candidates and builds ``plan.json`` (SPEC §6), and
:mod:`._report` writes ``plan.json`` and ``report.md``, :mod:`._write` the scene with
the plan's stored spectra (``--write-scene``). Names are imported on first use.
"""

from __future__ import annotations

from .._lazy import lazy_exports

#: public name → the submodule that defines it
_NAMES = {
    "MAX_ENTRIES": "_scene",
    "MAX_FILE_BYTES": "_scene",
    "MAX_VALUE_CHARS": "_scene",
    "Scene": "_scene",
    "SceneSpectrum": "_scene",
    "read_scene": "_scene",
    "PLAN_STATISTICS": "_plan",
    "SCREEN": "_plan",
    "TUNE_SIZES": "_plan",
    "VARIANTS": "_plan",
    "Variant": "_plan",
    "VARIANT_FACTOR": "_plan",
    "plan": "_plan",
    "scene_with": "_plan",
    "plan_report": "_report",
    "write_plan": "_report",
    "write_scene": "_write",
    "constrained_plan": "_write",
    "constrained_variant": "_plan",
    "holdout_check": "_plan",
    "planned_pairs": "_write",
    "render_check": "_render",
}

__all__ = sorted(_NAMES)


__getattr__, __dir__ = lazy_exports(__name__, _NAMES)

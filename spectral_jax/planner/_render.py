"""``--render``: confirm a plan in Mitsuba 3 (``scalar_spectral``, the ``render`` extra).

Each (light, material) pair is rendered as a flat-lit patch (the render bridge's patch
scene) twice: with the scene's own spectra on the 5 nm grid and with what the plan stores
(:func:`~._write.planned_pairs`: PS samples at their wavelengths, else the reconstruction).
Both are scaled by the dense white's render under the scene's light (SPEC §1, white
``reference``), so the rendered ΔE00 is the plan's prediction measured by the renderer; the
gap to the prediction is Mitsuba's own integration (its CMFs, Monte Carlo wavelengths)
against the 5 nm interpolant integral.
"""

from __future__ import annotations

import numpy as np

from ..colorimetry import ciede2000, xyz_to_lab
from ..datasets import wavelengths
from ..evaluation import summary_statistics
from ..render import DEFAULT_SEEDS, DEFAULT_SPP, render_raw_patches
from ._scene import Scene
from ._write import planned_pairs


def render_check(scene: Scene, plan: dict, spp: int = DEFAULT_SPP, seeds=DEFAULT_SEEDS) -> dict:
    """``{"pairs": [[light, material, rendered ΔE00, predicted ΔE00], …], "rendered":
    {mean, q97_5, max}, "gap": {mean_abs, max_abs}, "spp", "seeds"}`` (needs Mitsuba)."""
    if plan.get("method") is None:
        raise ValueError("the plan has no representation to render")
    grid = wavelengths()
    ones = np.ones(grid.size)
    predicted = {(a, m): d for a, m, d in plan["predicted"]["pairs"]}
    rows = []
    for li in scene.lights:
        sky = (grid, li.values)
        white = render_raw_patches(sky, [(grid, ones)], spp, seeds)[0]
        scale = 100.0 / white[1]
        w = white * scale
        ref = render_raw_patches(sky, [(grid, m.values) for m in scene.materials], spp, seeds)
        test = render_raw_patches(
            planned_pairs(plan, "lights", li.name),
            [planned_pairs(plan, "materials", m.name) for m in scene.materials],
            spp,
            seeds,
        )
        de = np.asarray(ciede2000(xyz_to_lab(ref * scale, w), xyz_to_lab(test * scale, w)))
        for m, d in zip(scene.materials, de, strict=True):
            rows.append([li.name, m.name, float(d), float(predicted[(li.name, m.name)])])
    rendered = np.asarray([r[2] for r in rows])
    gap = rendered - np.asarray([r[3] for r in rows])
    stats = summary_statistics(rendered)
    return {
        "pairs": rows,
        "rendered": {k: stats[k] for k in ("mean", "q97_5", "max")},
        "gap": {
            "mean": float(gap.mean()),
            "mean_abs": float(np.abs(gap).mean()),
            "max_abs": float(np.abs(gap).max()),
        },
        "spp": int(spp),
        "seeds": [int(s) for s in seeds],
    }

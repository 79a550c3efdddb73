"""Write the example scene of ``spectral-jax plan``: data/scenes/colorchecker_fl11_led.xml.

The 24 ColorChecker patches (colour-science "ColorChecker N Ohta", 380–780 nm every 5 nm,
inline ``<spectrum value="λ:v, …">`` in diffuse BSDFs, every other one wrapped in
``twosided``) lit by two area lamps whose spectra are .spd files beside the scene: CIE FL11
and LED-B3 (colour-science ``SDS_ILLUMINANTS``, 380–780 nm every 5 nm). A Mitsuba 3 scene
(a camera, one rectangle per patch); ``spectral-jax plan`` reads its lights and materials.

    python experiments/colorchecker_scene.py   # rewrites data/scenes/
"""

from __future__ import annotations

import re
from pathlib import Path

import colour
import numpy as np

OUT = Path(__file__).resolve().parent.parent / "data" / "scenes"
SHAPE = colour.SpectralShape(380, 780, 5)
LAMPS = {"fl11": "FL11", "led_b3": "LED-B3"}


def _values(sd) -> tuple[np.ndarray, np.ndarray]:
    sd = sd.copy().align(SHAPE)
    return np.asarray(sd.wavelengths), np.asarray(sd.values, dtype=np.float64)


def _spd(sd) -> str:
    wl, v = _values(sd)
    return "".join(f"{w:g} {x:.6g}\n" for w, x in zip(wl, v, strict=True))


def _inline(sd) -> str:
    wl, v = _values(sd)
    return ", ".join(f"{w:g}:{x:.6g}" for w, x in zip(wl, v, strict=True))


def _id(i: int, name: str) -> str:
    return f"patch_{i:02d}_" + re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def scene_xml() -> str:
    patches = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    lines = [
        '<scene version="3.0.0">',
        '    <default name="spp" value="64"/>',
        '    <integrator type="path"/>',
        '    <sensor type="orthographic">',
        '        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" '
        'up="0, 1, 0"/></transform>',
        '        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>',
        '        <film type="specfilm"><integer name="width" value="60"/>'
        '<integer name="height" value="40"/></film>',
        "    </sensor>",
    ]
    for k, stem in enumerate(LAMPS):
        lines += [
            f'    <shape type="rectangle" id="lamp_{stem}">',
            f'        <transform name="to_world"><translate value="{3 * k - 1.5}, 0, 4"/>'
            "</transform>",
            f'        <emitter type="area"><spectrum name="radiance" filename="{stem}.spd"/>'
            "</emitter>",
            "    </shape>",
        ]
    for i, (name, sd) in enumerate(patches.items(), start=1):
        pid = _id(i, name)
        bsdf = f'<bsdf type="diffuse"><spectrum name="reflectance" value="{_inline(sd)}"/></bsdf>'
        if i % 2 == 0:
            lines.append(f'    <bsdf type="twosided" id="{pid}">{bsdf}</bsdf>')
        else:
            lines.append(f'    <bsdf type="diffuse" id="{pid}">')
            lines.append(f'        <spectrum name="reflectance" value="{_inline(sd)}"/>')
            lines.append("    </bsdf>")
        x, y = (i - 1) % 6 - 2.5, 1.5 - (i - 1) // 6
        lines += [
            f'    <shape type="rectangle" id="shape_{i:02d}">',
            f'        <transform name="to_world"><scale value="0.45"/><translate value="{x}, '
            f'{y}, 0"/></transform>',
            f'        <ref id="{pid}"/>',
            "    </shape>",
        ]
    lines.append("</scene>")
    return "\n".join(lines) + "\n"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for stem, name in LAMPS.items():
        (OUT / f"{stem}.spd").write_text(_spd(colour.SDS_ILLUMINANTS[name]), encoding="utf-8")
    (OUT / "colorchecker_fl11_led.xml").write_text(scene_xml(), encoding="utf-8")
    print(f"wrote {OUT}/colorchecker_fl11_led.xml, fl11.spd, led_b3.spd")


if __name__ == "__main__":
    main()

"""Figures of the render section: the rendered ColorChecker (thesis Figure A.1) and bars.

sRGB comes from the rendered XYZ with colour-science's ``XYZ_to_sRGB``: XYZ / 100, the
scene's white (the dense white render's chromaticity) adapted to sRGB's D65 by CAT02, sRGB
transfer function, clipped to [0, 1]. Reference and test halves of a patch go through the
same conversion, so what differs between them is the representation alone.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ._io import save_png


def xyz_to_display_srgb(xyz, white) -> np.ndarray:
    """sRGB in [0, 1] (..., 3) of XYZ (Y_white = 100), the scene white adapted to D65 (CAT02)."""
    import colour

    xy_w = colour.XYZ_to_xy(np.asarray(white, dtype=np.float64) / 100.0)
    rgb = colour.XYZ_to_sRGB(
        np.asarray(xyz, dtype=np.float64) / 100.0,
        illuminant=xy_w,
        chromatic_adaptation_transform="CAT02",
    )
    return np.clip(rgb, 0.0, 1.0)


def _de(rows, name: str, ill: str, key: str, product: str | None = None) -> np.ndarray:
    return np.array(
        [
            r[key]
            for r in rows
            if r["name"] == name
            and r["illuminant"] == ill
            and (product is None or r["product"] == product)
        ]
    )


def _checker(ax, ref_rgb, test_rgb, de=None, cols: int = 6):
    """A ColorChecker grid (K patches, ``cols`` wide): left half reference, right half test."""
    k = len(ref_rgb)
    rows = -(-k // cols)
    ax.set_xlim(0, cols)
    ax.set_ylim(rows, 0)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_facecolor("#202020")
    for i in range(k):
        x, y = i % cols + 0.06, i // cols + 0.06
        w = 0.88
        ax.add_patch(_rect((x, y), w / 2, w, ref_rgb[i]))
        ax.add_patch(_rect((x + w / 2, y), w / 2, w, test_rgb[i]))
        if de is not None:
            lum = float(np.dot(test_rgb[i], [0.2126, 0.7152, 0.0722]))
            ax.text(
                x + w - 0.03,
                y + w - 0.05,
                f"{de[i]:.2f}",
                ha="right",
                va="bottom",
                fontsize=6.5,
                color="black" if lum > 0.45 else "white",
            )


def _rect(xy, w, h, colour):
    from matplotlib.patches import Rectangle

    return Rectangle(xy, w, h, facecolor=colour, edgecolor="none")


def checker_figure(result: Mapping, section: Mapping, path: Path) -> Path:
    """Rows: illuminants; columns: the dense render, then each ``figure`` representation
    (patch = dense | representation, its ΔE00 printed on it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names, rows = section["figure"], result["rows"]
    ills = result["illuminants"]
    fig, axes = plt.subplots(
        len(ills),
        1 + len(names),
        figsize=(3.3 * (1 + len(names)), 2.55 * len(ills) + 0.9),
        squeeze=False,
    )
    means = {}
    for i, ill in enumerate(ills):
        w = result["white"][i]
        ref = xyz_to_display_srgb(result["xyz"]["dense"][i], w)
        _checker(axes[i, 0], ref, ref)
        axes[i, 0].set_title(f"{ill}: dense (reference)", fontsize=9)
        axes[i, 0].set_ylabel(ill, fontsize=11)
        for j, name in enumerate(names):
            test = xyz_to_display_srgb(result["xyz"][name][i], w)
            de = _de(rows, name, ill, "de_render", "samples")
            if not de.size:
                de = _de(rows, name, ill, "de_render")
            de = de[: len(ref)]
            means[(ill, name)] = float(de.mean())
            _checker(axes[i, j + 1], ref, test, de)
            axes[i, j + 1].set_title(f"{ill}: {name}, mean ΔE00 {de.mean():.3f}", fontsize=9)
    caption = (
        "Rendered in Mitsuba 3 (scalar_spectral); each patch: left half dense reference, right "
        "half the representation; numbers are ΔE00 (dense white, Y = 100). Mean ΔE00 — "
        + "; ".join(
            f"{ill}: " + ", ".join(f"{n} {means[(ill, n)]:.3f}" for n in names) for ill in ills
        )
        + ". sRGB: CAT02 from the scene white to D65."
    )

    fig.text(
        0.5, 0.005, "\n".join(textwrap.wrap(caption, 150)), ha="center", va="bottom", fontsize=8
    )
    fig.set_layout_engine("tight", rect=(0, 0.06, 1, 1))
    save_png(fig, path, 110)
    return path


def bars_figure(result: Mapping, section: Mapping, path: Path) -> Path:
    """Per patch: ΔE00 rendered and predicted (each product), per illuminant × representation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, ills = result["rows"], result["illuminants"]
    names = [r["name"] for r in section["representations"]]
    k = len(result["labels"])
    fig, axes = plt.subplots(
        len(ills), len(names), figsize=(4.2 * len(names), 2.4 * len(ills) + 0.5), squeeze=False
    )
    x = np.arange(1, k + 1)
    for i, ill in enumerate(ills):
        for j, name in enumerate(names):
            ax = axes[i, j]
            products = sorted({r["product"] for r in rows if r["name"] == name})
            series = [("rendered", _de(rows, name, ill, "de_render", products[0]))]
            series += [
                (f"predicted ({p})", _de(rows, name, ill, "de_predicted", p)) for p in products
            ]
            width = 0.8 / len(series)
            for s, (label, v) in enumerate(series):
                ax.bar(x + (s - (len(series) - 1) / 2) * width, v, width, label=label)
            ax.set_title(f"{ill}: {name}", fontsize=9)
            ax.set_xticks(x[::3])
            ax.tick_params(labelsize=7)
            if j == 0:
                ax.set_ylabel("ΔE00", fontsize=8)
            if i == len(ills) - 1:
                ax.set_xlabel("patch", fontsize=8)
            if i == 0:
                ax.legend(fontsize=6.5, loc="upper right")
    fig.suptitle(
        "Per-patch ΔE00: Mitsuba render vs sj.evaluate (interpolants should match; samples is a "
        "different pipeline)",
        fontsize=10,
    )
    fig.set_layout_engine("tight")
    save_png(fig, path, 100)
    return path


def write_render_figures(result: Mapping, section: Mapping, out: Path) -> list[tuple[str, Path]]:
    """The checker and bar figures as (caption, path)."""
    return [
        (
            "Rendered ColorChecker (thesis Figure A.1): dense reference | representation",
            checker_figure(result, section, out / "render_checker.png"),
        ),
        (
            "Per-patch ΔE00, rendered against predicted",
            bars_figure(result, section, out / "render_bars.png"),
        ),
    ]

"""Optimise entries beyond the thesis's three knobs (issue 9): integrated weights, separate
filters for lights and materials, learned (or Meyer's quadrature) PS wavelengths.

A ``filters:`` entry of the ``optimise:`` section is a *beyond* entry when it uses one of
the keys below (its schema: :class:`~._optimise_schema.BeyondEntry_`); every other entry
keeps the thesis schema::

    filters:
      lanczos_integrated: {kind: lanczos, weights: integrated, tune: [radius, tau]}
      separate_mitchell:                     # separate filters, tuned jointly
        illuminants: {kind: mitchell}        # each side: a filter entry, or none
        reflectances: {kind: mitchell, weights: integrated}
      learned_mitchell:
        kind: mitchell                       # or none: learn the positions alone
        wavelengths: learned                 # uniform | learned | meyer-cmf_sum | meyer-ybar
        endpoints: fixed                     # learned only: fixed (380, 780) or free
        bounds: {wavelengths: [-4, 4]}       # the gap logits' box (z = 0 is uniform)

Learned wavelengths: N − 2 (fixed ends) or N (free ends) logits z; the gaps are
400 nm · softmax([z, 0]), so every iterate is strictly increasing in [380, 780].
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._grid import WAVELENGTHS
from ..filters import filter_parameter_names
from ._io import save_png
from ._schema import BeyondEntry

ROLES = ("illuminants", "reflectances")
#: Wavelength modes that need no quadrature (:func:`wavelength_modes` adds Meyer's).
_PLAIN_MODES = ("uniform", "learned")


def wavelength_modes() -> tuple[str, ...]:
    """``uniform``, ``learned`` and ``meyer-<weight>`` for each quadrature weight of
    :mod:`spectral_jax.colorimetry._quadrature` (imported here: the package imports JAX)."""
    from ..colorimetry import QUADRATURE_WEIGHTS

    return (*_PLAIN_MODES, *(f"meyer-{w}" for w in QUADRATURE_WEIGHTS))


def __getattr__(name: str) -> Any:  # WAVELENGTH_MODES on first use (PEP 562)
    if name == "WAVELENGTH_MODES":
        return wavelength_modes()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Default box of a learned MESE warp's 7 gap logits (issue 23; z = 0 is the linear warp).
WARP_BOUNDS = (-8.0, 8.0)


def is_warp(spec) -> bool:
    """True for an entry that learns a MESE-N warp (``tune: [warp]``, or ``warp`` among its
    tuned names: then :func:`~._optimise_schema.validate_optimise` says it is tuned alone)."""
    if not isinstance(spec, Mapping) or "tune" not in spec:
        return False
    tune = spec["tune"]
    return tune == "warp" or (isinstance(tune, list | tuple) and "warp" in tune)


def entry_is_warp(entry: BeyondEntry) -> bool:
    """True for a validated MESE warp entry (:func:`is_warp`)."""
    return tuple(entry.tune) == ("warp",)


def representation_for(entry: BeyondEntry, n: int, edge: str, product: str):
    """The PS-n representation of a beyond entry (MESE-n for a warp entry)."""
    from ..representations import PointSampling, representation

    if entry_is_warp(entry):
        return representation("MESE", n)

    if entry.separate is not None:
        return PointSampling(n, edge=edge, product=product, separate=entry.separate)
    return PointSampling(n, entry.kind, edge, product, weights=entry.weights)


def fixed_wavelengths(entry: BeyondEntry, n: int) -> tuple[float, ...] | None:
    """Meyer's quadrature nodes for ``meyer-*`` entries, else None."""
    if entry.wavelengths.startswith("meyer-"):
        from ..colorimetry import gauss_wavelengths

        return gauss_wavelengths(n, entry.wavelengths.split("-", 1)[1])
    return None


#: Smallest default radius of beyond entries (target spacings): with learned wavelengths a
#: sample may sit anywhere between two 5 nm nodes, so the support must reach one from every
#: position (half-width > 2.5 nm); 0.5 target spacings is ≥ 2.5 nm for every N ≤ 81.
BEYOND_RADIUS_MIN = 0.5


def full_bounds(entry: BeyondEntry, n: int, default_radius) -> dict:
    """The entry's bounds with the default radius bounds filled in: the per-N defaults
    raised to :data:`BEYOND_RADIUS_MIN`."""
    out = dict(entry.bounds)
    for name in entry.tune:
        if name.rsplit(".", 1)[-1] == "radius" and name not in out:
            lo, hi = default_radius(n)
            out[name] = (max(lo, BEYOND_RADIUS_MIN), hi)
    return out


def describe(entry: BeyondEntry) -> str:
    """One line naming what an entry tunes (report headings)."""
    parts = []
    if entry_is_warp(entry):
        return "MESE, warp learned (9 knots, ends fixed)"
    if entry.separate is not None:
        s = [
            f"{role}: {k or 'none'}{'' if w == 'sampled' else ' (' + w + ')'}"
            for role, (k, w) in zip(ROLES, entry.separate, strict=True)
        ]
        parts.append("separate filters — " + "; ".join(s))
    elif entry.kind is not None:
        parts.append(f"{entry.kind}, weights {entry.weights}")
    else:
        parts.append("no filter")
    if entry.wavelengths == "learned":
        parts.append(f"learned wavelengths ({entry.endpoints} ends)")
    elif entry.wavelengths != "uniform":
        parts.append(f"{entry.wavelengths} wavelengths (Meyer 1988 Gauss nodes)")
    return ", ".join(parts)


def wavelength_figure(names, spectra, rows, path: pathlib.Path, title: str) -> pathlib.Path:
    """The illuminants' spectra (each scaled to peak 1) with sample positions as ticks:
    ``rows`` = [(label, wavelengths), ...] drawn one above another."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for name, s in zip(names, np.asarray(spectra), strict=True):
        ax.plot(WAVELENGTHS, s / max(float(np.max(s)), 1e-12), lw=1, label=name)
    for i, (label, w) in enumerate(rows):
        y = -0.08 - 0.1 * i
        ax.plot(w, np.full(len(w), y), "|", ms=10, mew=1.5, color=f"C{len(names) + i}")
        ax.text(782, y, label, va="center", fontsize=7)
    ax.set(xlabel="wavelength (nm)", ylabel="relative power", title=title, xlim=(375, 860))
    ax.legend(fontsize=7, loc="upper right")
    fig.set_layout_engine("tight")
    save_png(fig, path, 120)
    return path


def radius_sweep_figure(
    evaluators: dict, shape: dict, bounds, path: pathlib.Path, title: str, points: int = 161
) -> tuple[pathlib.Path, dict]:
    """Mean ΔE against the radius for each evaluator (label → Evaluator of one filter kind)
    at fixed ``shape`` parameters; also returns the best radius and mean per label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = np.linspace(bounds[0], bounds[1], points)
    fig, ax = plt.subplots(figsize=(7, 4))
    best = {}
    for label, ev in evaluators.items():
        params = {"radius": r, **{k: np.full(points, v) for k, v in shape.items()}}
        mean = np.asarray(ev.batch(params, chunk=32))
        ax.plot(r, mean, lw=1.2, label=label)
        i = int(np.argmin(mean))
        best[label] = (float(r[i]), float(mean[i]))
    ax.set(xlabel="radius r (target spacings)", ylabel="mean ΔE00", title=title)
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    fig.set_layout_engine("tight")
    save_png(fig, path, 120)
    return path, best


__all__ = [
    "wavelength_modes",
    "WARP_BOUNDS",
    "describe",
    "entry_is_warp",
    "filter_parameter_names",
    "fixed_wavelengths",
    "full_bounds",
    "is_warp",
    "radius_sweep_figure",
    "representation_for",
    "wavelength_figure",
]

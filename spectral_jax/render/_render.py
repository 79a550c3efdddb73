"""Render patches in Mitsuba 3 (``scalar_spectral``) and turn them into normalised XYZ.

Mitsuba is an optional dependency (``pip install -e '.[render]'``); it is imported on first
use. The ``hdrfilm`` XYZ output carries Mitsuba's own scale (1/106.7503 and a float32 round
trip), so colours are only meaningful relative to a **white render**: a reflectance of 1
given the same way. SPEC §1 (``white: reference``) scales by the *dense* illuminant's white:
``XYZ = 100 · raw / Y(dense white render)``, whatever representation the patch went through.

Representations with point samples (PS-N) go to Mitsuba as their samples at their own
wavelengths; the others (RS, CS, RE, LIN), whose stored values are not point values, go
through their reconstruction on the dense 5 nm grid (:func:`represented_spectra`).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import Any

import jax
import numpy as np

from .._grid import WAVELENGTHS
from ..representations import PointSampling, SpikedRepresentation
from ._scene import DEFAULT_SEEDS, DEFAULT_SPP, patch_scene, spectrum_dict, spectrum_pairs_checked

VARIANT = "scalar_spectral"


@functools.cache
def mitsuba():
    """The ``mitsuba`` module with the ``scalar_spectral`` variant set (ImportError with the
    install hint when it is missing)."""
    try:
        import mitsuba as mi
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise ImportError(
            "rendering needs Mitsuba 3: pip install -e '.[render]' (mitsuba==3.9.1)"
        ) from e
    mi.set_variant(VARIANT)
    return mi


def _mitsuba_value(mi, key: str, value):
    """Plain scene data → Mitsuba objects (``to_world`` mappings become transforms)."""
    if key == "to_world" and isinstance(value, Mapping):
        t = mi.ScalarTransform4f()
        if "look_at" in value:
            t = t.look_at(**value["look_at"])
        if "scale" in value:
            t = t.scale(value["scale"])
        return t
    if isinstance(value, Mapping):
        return {k: _mitsuba_value(mi, k, v) for k, v in value.items()}
    return value


def render_raw(
    reflectance: Mapping[str, Any],
    radiance: Mapping[str, Any],
    spp: int = DEFAULT_SPP,
    seeds: Sequence[int] = DEFAULT_SEEDS,
) -> np.ndarray:
    """Mitsuba's raw XYZ (3,) of one patch (spectrum dicts), averaged over ``seeds``."""
    mi = mitsuba()
    out = []
    for seed in seeds:
        scene = mi.load_dict(_mitsuba_value(mi, "", patch_scene(reflectance, radiance, spp, seed)))
        img = np.asarray(mi.render(scene, seed=int(seed)), dtype=np.float64)
        out.append(img.reshape(-1)[:3])
    return np.mean(out, axis=0)


def render_raw_patches(
    illuminant: tuple[Any, Any],
    reflectances: Sequence[tuple[Any, Any]],
    spp: int = DEFAULT_SPP,
    seeds: Sequence[int] = DEFAULT_SEEDS,
) -> np.ndarray:
    """Mitsuba's raw XYZ (K, 3) of patches given as explicit ``(wavelengths, values)`` pairs
    (each may have its own nodes inside 360–830 nm) under ``illuminant`` (a pair too)."""
    if not seeds:
        raise ValueError("seeds: need at least one seed")
    sky = _signed_parts(*spectrum_pairs_checked(*illuminant, "illuminant"))
    patches = [
        _signed_parts(*spectrum_pairs_checked(*r, f"reflectance {i}"))
        for i, r in enumerate(reflectances)
    ]
    out = np.zeros((len(patches), 3))
    for i, parts in enumerate(patches):
        for sign_s, s in sky:
            for sign_r, r in parts:
                out[i] += sign_s * sign_r * render_raw(r, s, spp, seeds)
    return out


def _signed_parts(wavelengths, values) -> list[tuple[float, dict]]:
    """A spectrum as ±(non-negative spectrum dicts): ``[(+1, v⁺), (−1, v⁻)]``, empty parts left
    out. Exact for the renderer, which is linear in each spectrum's node values (the linear
    interpolant of v is lin(v⁺) − lin(v⁻)); Mitsuba's emitters refuse negative values, which
    filters with negative lobes (Mitchell, Lanczos) produce near spikes."""
    pos, neg = np.maximum(values, 0.0), np.maximum(-values, 0.0)
    return [
        (sign, spectrum_dict(wavelengths, part))
        for sign, part in ((1.0, pos), (-1.0, neg))
        if np.any(part > 0)
    ]


def render_spectra(
    illuminant: tuple[Any, Any],
    reflectances: Sequence[tuple[Any, Any]],
    white: tuple[Any, Any] | None = None,
    spp: int = DEFAULT_SPP,
    seeds: Sequence[int] = DEFAULT_SEEDS,
) -> tuple[np.ndarray, np.ndarray]:
    """Render patches from explicit ``(wavelengths, values)`` pairs, normalised by a white.

    Parameters
    ----------
    illuminant
        ``(wavelengths, radiance)`` of the sky (any nodes inside 360–830 nm).
    reflectances
        One ``(wavelengths, values)`` pair per patch; each may have its own nodes.
    white
        The normalising white patch ``(wavelengths, values)`` under the same sky; default
        reflectance 1 on the 5 nm dense grid (380–780 nm), SPEC §1's reference white.

    Returns
    -------
    xyz, white_xyz
        (K, 3) patch XYZ and (3,) white XYZ, both scaled so the white's Y is 100.
    """
    w = white if white is not None else (WAVELENGTHS, np.ones(WAVELENGTHS.size))
    w_raw = render_raw_patches(illuminant, [w], spp, seeds)[0]
    if not w_raw[1] > 0:
        raise ValueError("white render has Y = 0 (is the illuminant black?)")
    raw = render_raw_patches(illuminant, reflectances, spp, seeds)
    scale = 100.0 / w_raw[1]
    return raw * scale, w_raw * scale


@functools.partial(jax.jit, static_argnames=("rep", "role"))
def _encode(rep, role, spectra, params, state):
    """``rep.encode`` compiled once per representation (eager, the spike segmentation of
    CS/RE dispatches hundreds of small ops)."""
    if role is None:
        return rep.encode(spectra, params, state)
    return rep.encode(spectra, params, state, role=role)


def represented_spectra(
    rep, spectra, params: Mapping | None = None, state: Any = None, role: str = "reflectances"
):
    """What the renderer receives for ``spectra`` (K, 81) through representation ``rep``.

    Returns ``(wavelengths, values (K, len(wavelengths)))``: PS-N's samples at its own
    wavelengths (``rep.sample_wavelengths(params)``: linspace or non-uniform) through the
    filter of ``role`` (``"illuminants"`` or ``"reflectances"``, which may differ), or for
    the other methods their reconstruction on the dense 5 nm grid — RS/RE/CS/LIN have no
    point samples to hand over.
    """
    spectra = np.asarray(spectra, dtype=np.float64).reshape(-1, WAVELENGTHS.size)
    if isinstance(rep, PointSampling):
        values = _encode(rep, role, spectra, dict(params or {}), state)
        wl = np.asarray(rep.sample_wavelengths(params), dtype=np.float64)
        return wl, np.asarray(values, dtype=np.float64)
    coeffs = _encode(rep, None, spectra, dict(params or {}), state)
    if isinstance(rep, SpikedRepresentation):
        smooth, spikes = coeffs
        dense = np.asarray(smooth) + np.asarray(spikes)
    elif rep.method == "LIN":
        dense = rep.decode(coeffs, state)
    elif hasattr(rep, "decode"):
        dense = rep.decode(coeffs)
    else:
        raise ValueError(f"{rep.label}: no reconstruction to a dense spectrum to render")
    return WAVELENGTHS.copy(), np.asarray(dense, dtype=np.float64)


def render_colours(
    illuminant,
    reflectances,
    rep=None,
    params: Mapping | None = None,
    spp: int = DEFAULT_SPP,
    seeds: Sequence[int] = DEFAULT_SEEDS,
) -> tuple[np.ndarray, np.ndarray]:
    """XYZ (K, 3) of dense reflectances (K, 81) under a dense illuminant (81,), rendered
    dense (``rep=None``) or through a representation, and the dense white render (3,).

    Every render is scaled by the **dense** white render (Y = 100), so the representation's
    colours are on SPEC §1's reference scale; for a PS representation Mitsuba computes the
    ``product: interpolants`` colour of its samples.
    """
    illuminant = np.asarray(illuminant, dtype=np.float64).reshape(-1)
    refl = np.asarray(reflectances, dtype=np.float64).reshape(-1, WAVELENGTHS.size)
    sky = (WAVELENGTHS, illuminant)
    if rep is None:
        return render_spectra(sky, [(WAVELENGTHS, r) for r in refl], None, spp, seeds)
    w_raw = render_raw_patches(sky, [(WAVELENGTHS, np.ones(WAVELENGTHS.size))], spp, seeds)[0]
    state = rep.prepare(illuminant[None], refl)
    wl_s, s = represented_spectra(rep, illuminant[None], params, state, "illuminants")
    wl_r, r = represented_spectra(rep, refl, params, state, "reflectances")
    raw = render_raw_patches((wl_s, s[0]), [(wl_r, x) for x in r], spp, seeds)
    return raw * (100.0 / w_raw[1]), w_raw * (100.0 / w_raw[1])

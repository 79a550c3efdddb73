"""Does Mitsuba's wider CIE table (360–830 nm) matter for our 380–780 nm spectra? (issue #11)

Mitsuba takes a spectrum as 0 outside its nodes, so our dense spectra (380–780 nm) are
integrated over 380–780 only — exactly SPEC §3's ``interpolants`` reference. This script
renders the 24 ColorChecker patches under CIE A twice: on the dense grid, and extended to
360–830 nm (A from its Planck formula, each reflectance held at its end values), and prints
the ΔE00 between the two (each against its own white render), i.e. what the truncation to
380–780 nm changes in a renderer that would see the whole table. It also prints the largest
difference between Mitsuba's CIE 1931 table and ours on the 5 nm nodes, and the render noise
(seed-to-seed ΔE00) of the project's scene against the same scene with emitter sampling.

Run: ``.venv/bin/python experiments/render_range.py`` (needs the ``render`` extra).
"""

import colour
import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

import spectral_jax as sj  # noqa: E402
from spectral_jax._grid import WAVELENGTHS  # noqa: E402
from spectral_jax.render import mitsuba, render_spectra  # noqa: E402


def main() -> None:
    mi = mitsuba()
    table = np.array([mi.cie1931_xyz(float(w)) for w in WAVELENGTHS])
    gap = np.abs(table - sj.datasets.cmfs()).max()
    print(f"max |Mitsuba CIE 1931 − ours| on 380–780/5 nm: {gap:.2e}")
    _, refl = sj.datasets.reflectances("ohta24")
    refl = np.asarray(refl)
    wide = np.arange(360.0, 830.0 + 2.5, 5.0)
    a_wide = colour.colorimetry.sd_CIE_standard_illuminant_A(
        colour.SpectralShape(360, 830, 5)
    ).values
    a_dense = np.interp(WAVELENGTHS, wide, a_wide)
    xyz_d, w_d = render_spectra((WAVELENGTHS, a_dense), [(WAVELENGTHS, r) for r in refl])
    refl_wide = [np.interp(wide, WAVELENGTHS, r) for r in refl]  # constant beyond the ends
    ones = (wide, np.ones(wide.size))
    xyz_w, w_w = render_spectra((wide, a_wide), [(wide, r) for r in refl_wide], ones)
    de = np.asarray(sj.ciede2000(sj.xyz_to_lab(xyz_d, w_d), sj.xyz_to_lab(xyz_w, w_w)))
    print(
        "CIE A, 24 patches, 380–780 vs 360–830 nm nodes: "
        f"ΔE00 mean {de.mean():.4f}, max {de.max():.4f}"
    )


def noise(spp: int = 4096, emitter_samples: int = 0) -> np.ndarray:
    """Seed-to-seed ΔE00 (seed 0 vs seed 1, each against its own white render) of the 24
    patches under FL11 with the project's scene, or with emitter sampling switched on."""
    from spectral_jax.render import patch_scene, spectrum_dict

    mi = mitsuba()
    _, refl = sj.datasets.reflectances("ohta24")
    sky = spectrum_dict(WAVELENGTHS, sj.datasets.illuminant("FL11"))

    def raw(r, seed):
        d = patch_scene(spectrum_dict(WAVELENGTHS, r), sky, spp, seed)
        d["integrator"]["emitter_samples"] = emitter_samples
        from spectral_jax.render._render import _mitsuba_value

        scene = mi.load_dict(_mitsuba_value(mi, "", d))
        return np.asarray(mi.render(scene, seed=seed), dtype=np.float64).reshape(-1)[:3]

    labs = []
    for seed in (0, 1):
        w = raw(np.ones(81), seed)
        xyz = np.array([raw(r, seed) for r in np.asarray(refl)]) * 100 / w[1]
        labs.append(np.asarray(sj.xyz_to_lab(xyz, w * 100 / w[1])))
    return np.asarray(sj.ciede2000(labs[0], labs[1]))


def print_noise() -> None:
    for spp, es in ((4096, 0), (65536, 0), (65536, 1)):
        d = noise(spp, es)
        what = "BSDF sampling only" if es == 0 else "BSDF + emitter sampling (MIS)"
        print(f"FL11 seed 0 vs 1, {spp} spp, {what}: ΔE00 mean {d.mean():.5f}, max {d.max():.5f}")


if __name__ == "__main__":
    main()
    print_noise()

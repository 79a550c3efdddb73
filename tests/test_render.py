"""Renderer in the loop (issue #11): Mitsuba 3 renders against the predictions.

The scene-builder tests need no Mitsuba; the render tests use it (installed by ``make``
through the ``render`` extra) and are skipped only where it is missing.
"""

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax._grid import WAVELENGTHS
from spectral_jax.render import (
    MITSUBA_MAX,
    MITSUBA_MIN,
    patch_scene,
    render_colours,
    render_spectra,
    represented_spectra,
    spectrum_dict,
    spectrum_pairs,
)
from spectral_jax.representations import representation
from spectral_jax.study import ConfigError, validate_config

TUNED = {"kind": "mitchell", "radius": 3.298, "b": -1.923, "c": -0.699}


# -- scene builder (no Mitsuba) -------------------------------------------------------------
def test_spectrum_dict_round_trip_non_uniform():
    rng = np.random.default_rng(0)
    wl = np.sort(rng.uniform(380, 780, 16))
    v = rng.uniform(-0.2, 1.2, 16)
    d = spectrum_dict(wl, v)
    assert d["type"] == "spectrum" and len(d["value"]) == 16
    w2, v2 = spectrum_pairs(d)
    np.testing.assert_array_equal(w2, wl)
    np.testing.assert_array_equal(v2, v)


@pytest.mark.parametrize(
    "wl, msg",
    [
        ([355.0, 500.0, 700.0], "360–830"),
        ([400.0, 500.0, 835.0], "360–830"),
        ([400.0, 400.0, 700.0], "strictly increasing"),
        ([400.0, np.nan, 700.0], "finite"),
    ],
)
def test_spectrum_dict_rejects_bad_nodes(wl, msg):
    with pytest.raises(ValueError, match=msg):
        spectrum_dict(wl, [0.1, 0.2, 0.3])


def test_range_limits_are_mitsubas_cie_table():
    assert (MITSUBA_MIN, MITSUBA_MAX) == (360.0, 830.0)
    spectrum_dict([360.0, 830.0], [1.0, 1.0])  # the ends themselves are fine


def test_patch_scene_is_plain_data():
    s = patch_scene(spectrum_dict([400, 700], [1, 1]), spectrum_dict([400, 700], [1, 1]), 64, 3)
    assert s["sensor"]["sampler"] == {"type": "ldsampler", "sample_count": 64, "seed": 3}
    assert s["sensor"]["film"]["pixel_format"] == "xyz"
    assert s["integrator"]["type"] == "direct"
    with pytest.raises(ValueError, match="spp"):
        patch_scene(s["patch"]["bsdf"]["reflectance"], s["sky"]["radiance"], 0)


def test_represented_spectra_ps_samples_and_rs_reconstruction():
    _, refl = sj.datasets.reflectances("ohta24")
    ps = representation("PS", 16)
    wl, v = represented_spectra(ps, refl[:2])
    np.testing.assert_allclose(wl, np.linspace(380, 780, 16))
    np.testing.assert_allclose(v, [np.interp(wl, WAVELENGTHS, r) for r in refl[:2]], atol=1e-12)
    wl_n = np.array(
        [380, 400, 430, 470, 500, 520, 540, 560, 580, 600, 620, 640, 660, 700, 740, 780.0]
    )
    wl2, v2 = represented_spectra(ps, refl[:1], {"wavelengths": wl_n})
    np.testing.assert_allclose(wl2, wl_n)
    np.testing.assert_allclose(v2[0], np.interp(wl_n, WAVELENGTHS, refl[0]), atol=1e-12)
    rs = representation("RS", 8)
    wl3, v3 = represented_spectra(rs, refl[:1])
    np.testing.assert_array_equal(wl3, WAVELENGTHS)
    bins = np.clip(np.searchsorted(np.linspace(380, 780, 9), WAVELENGTHS, side="right") - 1, 0, 7)
    np.testing.assert_allclose(v3[0], np.asarray(rs.encode(refl[:1]))[0][bins])


# -- config section -------------------------------------------------------------------------
def _cfg(render):
    return {"name": "r", "illuminants": {"F": ["FL11"]}, "render": render}


@pytest.mark.parametrize(
    "render, msg",
    [
        ({"representations": [{"method": "PS", "samples": 4}], "spp": 100}, "power of two"),
        ({"representations": []}, "non-empty"),
        ({"representations": [{"method": "RS", "samples": 4, "filter": TUNED}]}, "PS"),
        ({"representations": [{"method": "PS", "samples": 4}], "sp": 64}, "did you mean 'spp'"),
        ({"representations": [{"method": "PS", "samples": 4}], "illuminants": ["FL12x"]}, "FL12x"),
        (
            {"representations": [{"method": "PS", "samples": 4, "filter": {"kind": "box"}}]},
            "radius",
        ),
        ({"representations": [{"method": "PS", "samples": 4}], "products": ["dense"]}, "product"),
    ],
)
def test_render_section_errors(render, msg):
    with pytest.raises(ConfigError, match=msg):
        validate_config(_cfg(render))


def test_render_section_defaults():
    cfg = validate_config(_cfg({"representations": [{"method": "PS", "samples": 16}]}))
    r = cfg.render  # the resolved section, frozen (tuples) in the typed config
    assert r["illuminants"] == ("FL11",) and r["reflectances"] == "ohta24"
    assert r["products"] == ("interpolants", "samples") and r["figure"] == ("PS16",)
    assert cfg.to_dict()["render"]["figure"] == ["PS16"]


# -- renders ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mi():
    return pytest.importorskip("mitsuba")


def test_mitsuba_spectrum_is_linear_between_nodes_and_zero_outside(mi):
    from spectral_jax.render import mitsuba

    m = mitsuba()
    tex = m.load_dict(spectrum_dict([400.0, 410.0, 450.0, 700.0], [0.2, 0.8, 0.5, 1.0]))
    si = m.SurfaceInteraction3f()
    si.wavelengths = m.Spectrum([395.0, 405.0, 430.0, 701.0])
    np.testing.assert_allclose(np.asarray(tex.eval(si)), [0.0, 0.5, 0.65, 0.0], atol=1e-6)


@pytest.fixture(scope="module")
def one_patch(mi):
    _, refl = sj.datasets.reflectances("ohta24")
    return refl[[2]], sj.datasets.illuminant("FL11")  # blue sky under FL11


def _lab(xyz, white):
    return np.asarray(sj.xyz_to_lab(xyz, white))


def test_render_matches_interpolants_prediction(one_patch):
    refl, s = one_patch
    xyz_d, white = render_colours(s, refl, spp=1024)
    lab_d = _lab(xyz_d, white)
    rep = representation("PS", 16)
    xyz_t, _ = render_colours(s, refl, rep, {}, spp=1024)
    de = float(sj.ciede2000(lab_d, _lab(xyz_t, white))[0])
    inter = float(sj.evaluate("PS", 16, ["FL11"], refl, product="interpolants")[0, 0])
    samp = float(sj.evaluate("PS", 16, ["FL11"], refl, product="samples")[0, 0])
    assert abs(de - inter) < 0.005, (de, inter)
    assert abs(de - samp) > 0.05, (de, samp)  # the other product is distinguishable


def test_render_with_negative_lobes_matches_prediction(one_patch):
    """The tuned Mitchell filter gives negative samples near FL11's spikes: the sky is
    rendered as the difference of its positive and negative parts."""
    refl, s = one_patch
    rep = representation("PS", 16, filter="mitchell")
    params = {k: v for k, v in TUNED.items() if k != "kind"}
    assert np.min(np.asarray(rep.encode(s[None], params))) < 0
    xyz_d, white = render_colours(s, refl, spp=1024)
    xyz_t, _ = render_colours(s, refl, rep, params, spp=1024)
    de = float(sj.ciede2000(_lab(xyz_d, white), _lab(xyz_t, white))[0])
    inter = float(sj.evaluate("PS", 16, ["FL11"], refl, filter=TUNED, product="interpolants")[0, 0])
    assert abs(de - inter) < 0.005, (de, inter)


def test_dense_render_matches_interpolant_reference(one_patch):
    from spectral_jax.colorimetry import reference_xyz

    refl, s = one_patch
    xyz_d, white = render_colours(s, refl, spp=1024)
    x_ref, w_ref, _ = reference_xyz(refl, s[None], "interpolants")
    np.testing.assert_allclose(white, np.asarray(w_ref)[0], rtol=2e-4)
    de = sj.ciede2000(_lab(x_ref, w_ref), _lab(xyz_d, white))
    assert float(de[0]) < 0.002


def test_non_uniform_wavelengths_render(one_patch):
    refl, s = one_patch
    wl = np.array(
        [380, 400, 430, 470, 500, 520, 540, 560, 580, 600, 620, 640, 660, 700, 740, 780.0]
    )
    xyz_d, white = render_colours(s, refl, spp=1024)
    rep = representation("PS", 16)
    xyz_t, _ = render_colours(s, refl, rep, {"wavelengths": wl}, spp=1024)
    de = float(sj.ciede2000(_lab(xyz_d, white), _lab(xyz_t, white))[0])
    pred = sj.evaluate("PS", 16, ["FL11"], refl, product="interpolants", wavelengths=wl)
    assert abs(de - float(pred[0, 0])) < 0.005


def test_render_spectra_checks_before_rendering(mi):
    with pytest.raises(ValueError, match="360–830"):
        render_spectra(([350.0, 700.0], [1.0, 1.0]), [([400.0, 700.0], [0.5, 0.5])])
    with pytest.raises(ValueError, match="reflectance 0"):
        render_spectra(([400.0, 700.0], [1.0, 1.0]), [([400.0, 900.0], [0.5, 0.5])])


def test_render_section_runs_in_a_study(mi, tmp_path):
    import csv

    from spectral_jax.study import run_study
    from spectral_jax.study._render import RENDER_COLUMNS

    cfg = _cfg(
        {
            "illuminants": ["A"],
            "spp": 256,
            "seeds": [0],
            "representations": [{"method": "PS", "samples": 8}, {"method": "RS", "samples": 8}],
        }
    )
    run_study(cfg, tmp_path, progress=False)
    with open(tmp_path / "render.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == RENDER_COLUMNS
    assert len(rows) == 24 * 3  # PS8 × (interpolants, samples) + RS8 × samples
    assert {(r["method"], r["product"]) for r in rows} == {
        ("PS", "interpolants"),
        ("PS", "samples"),
        ("RS", "samples"),
    }
    inter = [r for r in rows if r["product"] == "interpolants"]
    gap = [abs(float(r["de_render"]) - float(r["de_predicted"])) for r in inter]
    assert max(gap) < 0.005
    assert (tmp_path / "render_checker.png").stat().st_size > 10_000
    assert (tmp_path / "render_bars.png").stat().st_size > 10_000
    assert "Renderer in the loop" in (tmp_path / "report.md").read_text(encoding="utf-8")

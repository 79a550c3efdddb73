"""``spectral-jax plan``: the Mitsuba 3 scene reader, bad scenes, and plan.json round trips.

References are independent of the planner: np.interp of the scene's own numbers, CIELAB and
CIEDE2000 from colour-science, and the renderer's colour integrated here in numpy (the
exact integral of the linear interpolants of what plan.json stores, 3-point Gauss–Legendre
between the breakpoints, exact for the piecewise cubic integrand).
"""

from __future__ import annotations

import dataclasses
import json
import uuid
from pathlib import Path

import colour
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.cli import main
from spectral_jax.planner import (
    MAX_ENTRIES,
    MAX_FILE_BYTES,
    MAX_VALUE_CHARS,
    plan,
    read_scene,
    write_plan,
)

GRID = sj.datasets.wavelengths()
REFL = "400:0.2, 500:0.6, 600:0.3, 700:0.8"
RGB = (0.7, 0.2, 0.1)
LED = sj.datasets.illuminant("LED-B3")


def _spd(values) -> str:
    return "".join(f"{w:g} {v!r}\n" for w, v in zip(GRID, values, strict=True))


def _inline(values) -> str:
    return ", ".join(f"{w:g}:{v!r}" for w, v in zip(GRID, values, strict=True))


def _cyan() -> np.ndarray:
    return 0.1 + 0.7 * np.exp(-0.5 * ((GRID - 490.0) / 40.0) ** 2)


def write_scene(d: Path) -> Path:
    (d / "fl11.spd").write_text(_spd(sj.datasets.illuminant("FL11")))
    (d / "cyan.spd").write_text("# a comment\n" + _spd(_cyan()))
    (d / "lights.xml").write_text(
        '<scene version="3.0.0">\n'
        '  <emitter type="constant" id="sky"><spectrum name="radiance" filename="fl11.spd"/>'
        "</emitter>\n"
        '  <shape type="rectangle" id="lamp"><emitter type="area">'
        f'<spectrum name="radiance" value="{_inline(LED)}"/></emitter></shape>\n'
        "</scene>\n"
    )
    main = d / "main.xml"
    main.write_text(
        '<scene version="3.0.0">\n'
        f'  <default name="refl" value="{REFL}"/>\n'
        '  <include filename="lights.xml"/>\n'
        '  <bsdf type="diffuse" id="mat_default"><spectrum name="reflectance" value="$refl"/>'
        "</bsdf>\n"
        '  <bsdf type="twosided" id="mat_twosided"><bsdf type="diffuse">'
        '<spectrum name="reflectance" filename="cyan.spd"/></bsdf></bsdf>\n'
        '  <shape type="sphere" id="ball"><bsdf type="diffuse">'
        f'<rgb name="reflectance" value="{", ".join(map(str, RGB))}"/></bsdf></shape>\n'
        '  <bsdf type="diffuse" id="mat_bitmap"><texture type="bitmap" name="reflectance">'
        '<string name="filename" value="wood.png"/></texture></bsdf>\n'
        '  <bsdf type="roughconductor" id="metal"><string name="material" value="Au"/></bsdf>\n'
        "</scene>\n"
    )
    return main


@pytest.fixture(scope="module")
def scene_path(tmp_path_factory) -> Path:
    return write_scene(tmp_path_factory.mktemp("scene"))


@pytest.fixture(scope="module")
def scene(scene_path):
    return read_scene(scene_path)


def test_scene_reader(scene):
    assert [s.name for s in scene.lights] == ["sky", "lamp"]
    assert [s.name for s in scene.materials] == ["mat_default", "mat_twosided", "ball"]
    np.testing.assert_array_equal(scene.lights[0].values, sj.datasets.illuminant("FL11"))
    np.testing.assert_allclose(scene.lights[1].values, LED, rtol=0, atol=0)
    wl, v = np.array([[400, 0.2], [500, 0.6], [600, 0.3], [700, 0.8]]).T
    # $refl substituted; linear between the entries, zero outside them (Mitsuba's irregular)
    np.testing.assert_allclose(scene.materials[0].values, np.interp(GRID, wl, v, 0.0, 0.0))
    assert scene.materials[0].values[0] == 0.0 and scene.materials[0].values[-1] == 0.0
    np.testing.assert_allclose(scene.materials[1].values, _cyan(), rtol=1e-15)
    assert scene.materials[1].source == "spd"
    unused = {u["element"].split(": ", 1)[1]: u["reason"] for u in scene.unused}
    assert any("bitmap" in k and "texture" in r for k, r in unused.items()), unused
    assert any("roughconductor" in k and "non-diffuse" in r for k, r in unused.items()), unused
    assert len(scene.unused) == 2


def test_rgb_is_its_sigmoid(scene):
    """The RGB material is the Jakob–Hanika sigmoid whose CIELAB under D65 is the colour's:
    its Lab from colour-science's spectral integration against the sRGB colour's Lab."""
    ball = scene.materials[2]
    assert ball.source == "rgb" and ball.rgb == RGB
    c0, c1, c2 = ball.coefficients
    x = (GRID - 380.0) / 400.0
    z = c0 * x * x + c1 * x + c2
    np.testing.assert_allclose(ball.values, 0.5 + z / (2 * np.sqrt(1 + z * z)), rtol=1e-12)
    shape = colour.SpectralShape(380, 780, 5)
    sd = colour.SpectralDistribution(dict(zip(GRID, ball.values, strict=True)))
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(shape)
    xyz = colour.sd_to_XYZ(sd, cmfs, d65, method="Integration") / 100
    xyz_w = colour.sd_to_XYZ(colour.sd_ones(shape), cmfs, d65, method="Integration") / 100
    lab = colour.XYZ_to_Lab(xyz, colour.XYZ_to_xy(xyz_w))
    srgb = colour.RGB_COLOURSPACES["sRGB"]
    target = colour.XYZ_to_Lab(
        colour.RGB_to_XYZ(np.array(RGB), srgb, apply_cctf_decoding=False),
        colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"],
    )
    assert colour.delta_E(lab, target, method="CIE 2000") < 0.05


def _bad(d: Path, body: str, extra: dict | None = None) -> Path:
    for name, text in (extra or {}).items():
        (d / name).write_text(text)
    p = d / "bad.xml"
    p.write_text(body)
    return p


OK_LIGHT = (
    '<emitter type="constant" id="sky"><spectrum name="radiance" value="380:1, 780:1"/></emitter>'
)
OK_MAT = '<bsdf type="diffuse" id="m"><spectrum name="reflectance" value="0.5"/></bsdf>'
HUGE = "400:1, " * (MAX_VALUE_CHARS // 7 + 10)
BAD = {
    "malformed": (f"<scene>{OK_LIGHT}<bsdf></scene>", {}, "malformed XML"),
    "missing_spd": (
        f'<scene><emitter type="area" id="e"><spectrum name="radiance" filename="no.spd"/>'
        f"</emitter>{OK_MAT}</scene>",
        {},
        "no.spd",
    ),
    "range": (
        f'<scene><emitter type="area" id="e"><spectrum name="radiance" '
        f'value="340:1, 500:1, 700:1"/></emitter>{OK_MAT}</scene>',
        {},
        "outside 360–830 nm",
    ),
    "negative": (
        f'<scene><emitter type="area" id="e"><spectrum name="radiance" '
        f'value="400:1, 500:-0.5, 700:1"/></emitter>{OK_MAT}</scene>',
        {},
        "negative emission",
    ),
    "include_loop": (
        f'<scene>{OK_LIGHT}{OK_MAT}<include filename="a.xml"/></scene>',
        {
            "a.xml": '<scene><include filename="b.xml"/></scene>',
            "b.xml": '<scene><include filename="a.xml"/></scene>',
        },
        "include loop",
    ),
    "huge_value": (
        f'<scene><emitter type="area" id="e"><spectrum name="radiance" value="{HUGE}"/>'
        f"</emitter>{OK_MAT}</scene>",
        {},
        "characters (limit",
    ),
    "huge_spd": (
        f'<scene><emitter type="area" id="e"><spectrum name="radiance" filename="big.spd"/>'
        f"</emitter>{OK_MAT}</scene>",
        {"big.spd": "500 1\n" * (MAX_ENTRIES + 1)},
        "entries",
    ),
    "huge_file": (  # a 10⁸-entry .spd is refused by its size, before it is read
        f'<scene><emitter type="area" id="e"><spectrum name="radiance" filename="big.spd"/>'
        f"</emitter>{OK_MAT}</scene>",
        {"big.spd": "0" * (MAX_FILE_BYTES + 1)},
        "bytes (limit",
    ),
    "entity": (
        '<?xml version="1.0"?><!DOCTYPE s [<!ENTITY a "aaaaaaaaaa">]>'
        f"<scene>{OK_LIGHT}{OK_MAT}</scene>",
        {},
        "document type declarations are refused",
    ),
    "undefined_default": (
        f'<scene>{OK_LIGHT}<bsdf type="diffuse" id="m"><spectrum name="reflectance" '
        'value="$nope"/></bsdf></scene>',
        {},
        "$nope has no <default>",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scene_is_one_line_naming_file_and_element(tmp_path, case):
    body, extra, words = BAD[case]
    path = _bad(tmp_path, body, extra)
    with pytest.raises(ValueError) as info:
        read_scene(path)
    msg = str(info.value)
    assert "\n" not in msg and words in msg, msg
    assert ".xml:" in msg  # file and line
    if case not in ("malformed", "entity"):
        assert "<" in msg  # the element


def test_cli_bad_scene_exits_2_and_writes_nothing(tmp_path, capsys):
    path = _bad(tmp_path, BAD["negative"][0])
    out = tmp_path / "out"
    rc = main(["plan", str(path), "--budget", "1", "--out", str(out), "--no-cache"])
    assert rc == 2 and not out.exists()
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.xml" in err and "negative emission" in err


# -- plans -------------------------------------------------------------------------------


def _lin(nodes, values, x):
    return np.interp(x, nodes, values, left=0.0, right=0.0)


def _renderer_xyz(light_nodes, light, mat_nodes, mat):
    """∫ lin(S)·lin(R)·lin₅(x̄ȳz̄) over 380–780 nm, exactly (Gauss–Legendre per piece)."""
    breaks = np.unique(np.concatenate([GRID, light_nodes, mat_nodes]))
    gx, gw = np.polynomial.legendre.leggauss(3)
    a, b = breaks[:-1, None], breaks[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * gx).ravel()
    w = ((b - a) / 2 * gw).ravel()
    cmf = np.stack([_lin(GRID, c, x) for c in sj.datasets.cmfs().T], axis=1)
    return (w * _lin(light_nodes, light, x) * _lin(mat_nodes, mat, x)) @ cmf


def _lab(xyz, white):
    t = xyz / white
    eps, kappa = 216 / 24389, 24389 / 27
    f = np.where(t > eps, np.cbrt(t), (kappa * t + 16) / 116)
    return np.stack([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def _library_pairs(q, scene) -> np.ndarray:
    """ΔE00 per (light, material) of a PS plan, from what plan.json says, by the library."""
    de = sj.evaluate(
        "PS",
        q["size"],
        scene.light_array(),
        scene.material_array(),
        filter=q["filter"],
        product=q["product"],
        lights=q["lights"],
        wavelengths=q["wavelengths"],
    )
    return np.asarray(de).ravel()


def _predicted_from_stored(p, scene):
    """ΔE00 (light, material) from plan.json's stored values alone, in numpy/colour."""
    wl = np.asarray(p["wavelengths"])
    out = []
    for li in scene.lights:
        if p["lights"] == "dense":
            s_nodes, s = GRID, np.asarray(p["stored"]["lights"][li.name]["stored"])
        else:
            s_nodes, s = wl, np.asarray(p["stored"]["lights"][li.name]["stored"])
        ones = np.ones(GRID.size)
        raw_white = _renderer_xyz(GRID, li.values, GRID, ones)
        k = 100.0 / raw_white[1]
        for m in scene.materials:
            r = np.asarray(p["stored"]["materials"][m.name]["stored"])
            ref = _lab(k * _renderer_xyz(GRID, li.values, GRID, m.values), k * raw_white)
            test = _lab(k * _renderer_xyz(s_nodes, s, wl, r), k * raw_white)
            out.append(float(colour.delta_E(ref, test, method="CIE 2000")))
    return np.asarray(out)


_PLANS: dict = {}


def _small_plan(scene, lights):
    # RS16 meets a loose budget, so PS-N sizes storing less are tuned: PS4 meets it too
    if lights not in _PLANS:
        _PLANS[lights] = plan(
            scene,
            50.0,
            "mean",
            lights,
            screen=(("RS", (16,)),),
            tune_sizes=(4,),
            steps=20,
            starts=2,
        )
    return _PLANS[lights]


# the dense round trip runs by default; the sampled one (the same code path plus the lights'
# own encoding, which other tests cover) is compile-heavy: slow
@pytest.mark.parametrize("lights", [pytest.param("sampled", marks=pytest.mark.slow), "dense"])
def test_plan_round_trips(scene, tmp_path, lights):
    p = _small_plan(scene, lights)
    write_plan(p, tmp_path)
    q = json.loads((tmp_path / "plan.json").read_text())
    assert (tmp_path / "report.md").read_text().startswith("# Plan for")
    assert q["method"] == "PS" and q["size"] == 4 and q["in_sample"] is True
    assert q["filter"]["kind"] == "mitchell" and q["product"] == "interpolants"
    assert q["lights"] == lights and q["unused"] == [dict(u) for u in scene.unused]
    n_l, n_m = len(scene.lights), len(scene.materials)
    light_each = 81 if lights == "dense" else 4
    assert q["storage"]["chosen"] == n_l * light_each + n_m * 4
    assert q["storage"]["chosen_parts"] == {"per_light": light_each, "per_material": 4, "basis": 0}
    assert q["storage"]["cheapest_plain_parts"]["per_material"] == 16
    assert q["storage"]["cheapest_plain"] == "RS16"
    assert q["storage"]["saved"] == q["storage"]["cheapest_plain_stored"] - q["storage"]["chosen"]
    assert all(c["in_sample"] for c in q["candidates"] if c["tuned"])
    pairs = np.asarray([d for _, _, d in q["predicted"]["pairs"]])
    assert q["predicted"]["mean"] == pytest.approx(pairs.mean(), abs=1e-12)
    # the library, given what plan.json says, reproduces the prediction
    np.testing.assert_allclose(_library_pairs(q, scene), pairs, rtol=0, atol=1e-9)
    # and so does the renderer's integral of the stored values alone
    np.testing.assert_allclose(_predicted_from_stored(q, scene), pairs, rtol=0, atol=1e-9)
    # negative stored samples are reported exactly where they occur
    neg = {(n["role"], n["name"]) for n in q["negative_samples"]}
    for role, key in (("light", "lights"), ("material", "materials")):
        for name, rec in q["stored"][key].items():
            assert ((role, name) in neg) == (min(rec["stored"]) < 0)
            assert len(rec["reconstructed"]) == 81


def _pairs_of(q) -> np.ndarray:
    return np.asarray([d for _, _, d in q["predicted"]["pairs"]])


def _json_round_trip(p, tmp_path):
    write_plan(p, tmp_path)
    return json.loads((tmp_path / "plan.json").read_text())


# the learned prefilter and the learned warp: each compiles its own tuning program
@pytest.mark.slow
def test_learned_prefilter_plan_round_trips(scene, tmp_path):
    """A budget the tuned Mitchell misses but comes within the free variant's factor of:
    the walk tunes the (N, 81) prefilter from that kernel, and plan.json's matrix (the
    import step) re-evaluated by the library and integrated from the stored samples alone
    reproduces the prediction."""
    lead = _small_plan(scene, "dense")["predicted"]["mean"]
    p = plan(
        scene,
        0.6 * lead,
        "mean",
        "dense",
        screen=(),
        tune_sizes=(4,),
        steps=20,
        starts=2,
        variants=("mitchell", "free"),
        holdout=True,
    )
    q = _json_round_trip(p, tmp_path)
    assert q["label"] == "PS4+free(tuned)" and q["in_sample"] is True
    # held out: the kernel and the matrix learned on the fitted materials only, scored by
    # the library on the others
    h = q["holdout"]
    assert h["offered"] and np.shape(h["filter"]["weights"]) == (4, 81)
    assert h["held_out"]["mean"] == pytest.approx(_held_out_mean(scene, h), abs=1e-9)
    assert [c["label"] for c in q["candidates"]] == ["PS4+mitchell(tuned)", "PS4+free(tuned)"]
    w = np.asarray(q["filter"]["weights"])
    assert q["filter"]["kind"] == "free" and w.shape == (4, 81)
    # the matrix is applied on import, not stored: PS4's storage, no extra values
    assert q["storage"]["chosen_parts"] == {"per_light": 81, "per_material": 4, "basis": 0}
    for m in scene.materials:
        got = q["stored"]["materials"][m.name]["stored"]
        np.testing.assert_allclose(got, w @ m.values, rtol=0, atol=1e-12)
    pairs = _pairs_of(q)
    assert pairs.mean() <= 0.6 * lead
    np.testing.assert_allclose(_library_pairs(q, scene), pairs, rtol=0, atol=1e-9)
    np.testing.assert_allclose(_predicted_from_stored(q, scene), pairs, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_learned_warp_plan_round_trips(scene, tmp_path):
    """MESE4 with a learned warp, tuned where the untuned MESE4 came within its factor:
    plan.json's warp re-evaluated by the library reproduces the prediction, and the warp's
    phases are counted in the storage."""
    first = plan(scene, 1e-6, "mean", "dense", screen=(("MESE", (4,)),), tune_sizes=())
    plain = first["candidates"][0]
    assert plain["label"] == "MESE4" and first["method"] is None
    p = plan(
        scene,
        0.999 * plain["mean"],
        "mean",
        "dense",
        screen=(("MESE", (4,)),),
        tune_sizes=(),
        steps=20,
        starts=1,
        variants=("mitchell", "warp"),
    )
    q = _json_round_trip(p, tmp_path)
    assert q["label"] == "MESE4+warp(tuned)" and q["in_sample"] is True
    assert len(q["warp"]) == 9 and q["filter"] is None and q["wavelengths"] is None
    assert q["storage"]["chosen_parts"]["warp"] == 9
    assert q["storage"]["chosen"] == plain["stored_total"] + 9
    pairs = _pairs_of(q)
    de = sj.evaluate(
        "MESE", 4, scene.light_array(), scene.material_array(), lights="dense", warp=q["warp"]
    )
    np.testing.assert_allclose(np.asarray(de).ravel(), pairs, rtol=0, atol=1e-9)
    # the warp changes the answer: the linear one gives the untuned score
    assert pairs.mean() < plain["mean"]


def test_variants_are_checked(scene):
    with pytest.raises(ValueError, match="leads and must tune a PS kernel"):
        plan(scene, 1.0, variants=("free", "mitchell"))
    with pytest.raises(ValueError, match="variants"):
        plan(scene, 1.0, variants=("bspline",))


EXAMPLE = Path(__file__).resolve().parent.parent / "data" / "scenes" / "colorchecker_fl11_led.xml"


def test_example_scene_is_the_colorchecker_under_fl11_and_led_b3():
    sc = read_scene(EXAMPLE)
    assert [s.name for s in sc.lights] == ["lamp_fl11", "lamp_led_b3"]
    for s, name in zip(sc.lights, ("FL11", "LED-B3"), strict=True):
        ref = sj.datasets.illuminant(name)
        np.testing.assert_allclose(s.values, ref, rtol=5e-6, atol=1e-9)
    _, ohta = sj.datasets.reflectances("ohta24")
    np.testing.assert_allclose(sc.material_array(), ohta, rtol=5e-6, atol=1e-9)
    assert len({s.name for s in sc.materials}) == 24 and sc.unused == ()
    # the must-show scene: one RGB material (its sigmoid) and one bitmap, listed as unused
    rb = read_scene(EXAMPLE.parent / "rgb_and_bitmap.xml")
    assert [(m.name, m.source) for m in rb.materials] == [("mat_rgb", "rgb")]
    assert [u["reason"] for u in rb.unused] == ["bitmap texture: no single spectrum to model"]


@pytest.mark.slow
def test_example_scene_plan_meets_its_budget(tmp_path):
    p = plan(EXAMPLE, 1.0)
    assert p["method"] is not None and p["predicted"]["mean"] <= 1.0
    best = min((c for c in p["candidates"] if c["mean"] <= 1.0), key=lambda c: c["stored_total"])
    assert p["storage"]["chosen"] == best["stored_total"]


def test_named_lights_and_sets_join_the_scene(scene):
    from spectral_jax.planner import scene_with

    sc = scene_with(scene, ["FL2"], "ohta24")
    assert [s.name for s in sc.lights] == ["sky", "lamp", "FL2"]
    np.testing.assert_array_equal(sc.lights[2].values, sj.datasets.illuminant("FL2"))
    labels, ohta = sj.datasets.reflectances("ohta24")
    assert [s.name for s in sc.materials[3:]] == labels
    np.testing.assert_array_equal(sc.material_array()[3:], ohta)
    alone = scene_with(None, ["A"], "ohta24")
    assert len(alone.lights) == 1 and len(alone.materials) == 24 and alone.unused == ()
    with pytest.raises(ValueError, match="used twice"):
        scene_with(scene, ["FL2", "FL2"], None)
    with pytest.raises(ValueError, match="at least one light"):
        scene_with(None, None, "ohta24")


def test_write_scene_stores_the_plan(scene, tmp_path):
    from spectral_jax.planner import write_scene

    sampled = _small_plan(scene, "sampled")
    assert any(n["role"] == "light" for n in sampled["negative_samples"])  # tuned FL11
    # the constrained variant stores no negative emission and no reflectance above 1, and
    # its predicted ΔE00 is the renderer's integral of exactly those values (numpy/colour)
    c = sampled["constrained"]
    assert c["offered"] and c["rule"].startswith("emission clipped at 0")
    assert min(min(v) for v in c["stored"]["lights"].values()) >= 0
    assert all(0 <= x <= 1 for v in c["stored"]["materials"].values() for x in v)
    clipped = {
        **sampled,
        "stored": {
            role: {n: {"stored": v} for n, v in c["stored"][role].items()}
            for role in ("lights", "materials")
        },
    }
    pairs = np.asarray([d for *_, d in c["predicted"]["pairs"]])
    np.testing.assert_allclose(_predicted_from_stored(clipped, scene), pairs, rtol=0, atol=1e-9)
    base = np.asarray([d for *_, d in sampled["predicted"]["pairs"]])
    assert c["cost"]["mean"] == pytest.approx(pairs.mean() - base.mean(), abs=1e-12)
    with pytest.raises(ValueError, match="negative emission for light "):
        write_scene(scene, sampled, tmp_path / "neg.xml")
    assert not (tmp_path / "neg.xml").exists()
    # the constrained variant is written (no negative emission), exactly its values
    from spectral_jax.planner import constrained_plan

    done = write_scene(scene, constrained_plan(sampled), tmp_path / "clip" / "clipped.xml")
    back = read_scene(done[0])
    wl = np.asarray(sampled["wavelengths"])
    for li in back.lights:
        want = _lin(wl, np.asarray(c["stored"]["lights"][li.name]), GRID)
        np.testing.assert_allclose(li.values, want, rtol=0, atol=1e-12)
    p = _small_plan(scene, "dense")  # lights kept tabulated: they are written unchanged
    written = write_scene(scene, p, tmp_path / "out" / "planned.xml")
    assert {w.name for w in written} == {"planned.xml", "planned.lights.xml"}
    again = read_scene(written[0])
    assert [s.name for s in again.lights] == [s.name for s in scene.lights]
    assert [s.name for s in again.materials] == [s.name for s in scene.materials]
    # the bitmap and the conductor are kept as they were: still listed, the texture's
    # relative filename made absolute (the written scene lives in another folder)
    assert len(again.unused) == 2
    assert str(scene_path_dir(scene) / "wood.png") in written[0].read_text()
    wl = np.asarray(p["wavelengths"])
    for old, new in zip(scene.lights, again.lights, strict=True):
        np.testing.assert_allclose(new.values, old.values, rtol=1e-15, atol=0)
    for old, new in zip(scene.materials, again.materials, strict=True):
        stored = np.asarray(p["stored"]["materials"][old.name]["stored"])
        np.testing.assert_allclose(new.values, _lin(wl, stored, GRID), rtol=0, atol=1e-12)
        assert new.source == "spectrum"


def scene_path_dir(scene) -> Path:
    return Path(scene.path).resolve().parent


def test_render_confirms_the_prediction(scene):
    pytest.importorskip("mitsuba")
    from spectral_jax.planner import render_check

    p = _small_plan(scene, "dense")
    r = render_check(scene, p, spp=256, seeds=(0,))
    assert [(a, m) for a, m, _, _ in r["pairs"]] == [(a, m) for a, m, _ in p["predicted"]["pairs"]]
    assert [d for *_, d in r["pairs"]] == [d for *_, d in p["predicted"]["pairs"]]
    # Mitsuba integrates the same interpolants (its own CMFs, sampled wavelengths): the
    # issue's bound for interpolant-semantics plans, |gap| mean ≤ 0.01
    assert r["gap"]["mean_abs"] <= 0.01 and r["gap"]["max_abs"] <= 0.02, r["gap"]


@pytest.mark.slow
def test_cli_plan_writes_plan_report_and_scene(scene_path, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["plan", str(scene_path), "--budget", "50", "--lights", "dense", "--out", str(out)]
    rc = main([*argv, "--write-scene", str(tmp_path / "planned.xml"), "--no-cache"])
    assert rc == 0, capsys.readouterr().err
    p = json.loads((out / "plan.json").read_text())
    assert p["predicted"]["mean"] <= 50 and (out / "report.md").exists()

    def reasons(sc):
        return [u["reason"] for u in sc.unused]

    assert reasons(read_scene(tmp_path / "planned.xml")) == reasons(read_scene(scene_path))


@pytest.mark.slow
def test_holdout_scores_materials_it_was_not_fitted_to(scene):
    p = plan(
        scene,
        50.0,
        "mean",
        "dense",
        screen=(),
        tune_sizes=(4,),
        steps=20,
        starts=2,
        variants=("mitchell",),
        holdout=True,
    )
    h = p["holdout"]
    names = [m.name for m in scene.materials]
    assert h["offered"] and sorted(h["fitted_on"] + h["scored_on"]) == sorted(names)
    assert not set(h["fitted_on"]) & set(h["scored_on"])
    # the filter tuned on the fitted half, evaluated by the library on the other half
    assert h["held_out"]["mean"] == pytest.approx(_held_out_mean(scene, h), abs=1e-9)
    assert h["meets_budget_held_out"] == (h["held_out"]["mean"] <= 50.0)


def test_stored_programs_load_without_compiling(tmp_path, monkeypatch):
    """A plan's program stored once is loaded (not compiled) in a later process — here, with
    the process's memory cleared — and gives the same values bit for bit; another static
    argument or argument shape is another program; a torn entry is compiled again; a
    static argument the key cannot describe is never stored."""
    import jax
    import jax.numpy as jnp

    from spectral_jax.planner import _programs

    monkeypatch.setattr(_programs, "_store", lambda: tmp_path)
    monkeypatch.setattr(_programs, "_MEMORY", {})
    calls = []
    # a constant no earlier run compiled: an executable that JAX's own persistent cache
    # (on in this process once an in-process CLI test ran) served cannot be serialized
    # again, so stored_program rightly skips it; this test needs fresh compiles
    fresh = uuid.uuid4().int % 2**40 / 2**60

    def compile_for(scale, args):
        def go():
            calls.append(scale)
            return (
                jax.jit(lambda x, y: (jnp.sin(x) * scale + y + fresh, jnp.sum(x)))
                .lower(*args)
                .compile()
            )

        return go

    @dataclasses.dataclass(frozen=True)
    class Static:
        scale: float

    args = (jnp.linspace(0.0, 1.0, 7), jnp.asarray(2.0))
    first = _programs.stored_program("t", Static(3.0), compile_for(3.0, args), args)(*args)
    assert calls == [3.0] and len(list(tmp_path.iterdir())) == 1
    _programs._MEMORY.clear()
    again = _programs.stored_program("t", Static(3.0), compile_for(3.0, args), args)(*args)
    assert calls == [3.0]  # loaded from the store
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    _programs.stored_program("t", Static(4.0), compile_for(4.0, args), args)
    longer = (jnp.linspace(0.0, 1.0, 8), jnp.asarray(2.0))
    _programs.stored_program("t", Static(3.0), compile_for(3.0, longer), longer)
    assert calls == [3.0, 4.0, 3.0] and len(list(tmp_path.iterdir())) == 3
    for f in tmp_path.iterdir():
        f.write_bytes(b"torn")
    _programs._MEMORY.clear()
    out = _programs.stored_program("t", Static(3.0), compile_for(3.0, args), args)(*args)
    assert calls == [3.0, 4.0, 3.0, 3.0]
    np.testing.assert_array_equal(np.asarray(out[0]), np.asarray(first[0]))

    class Opaque:  # hashable, but its repr does not determine it
        pass

    n = len(list(tmp_path.iterdir()))
    _programs.stored_program("t", Opaque(), compile_for(5.0, args), args)
    assert len(list(tmp_path.iterdir())) == n
    # a program with a custom call (LAPACK's here) is compiled, never stored
    m = (jnp.eye(3) * 2.0 + 0.1, jnp.ones(3))

    def solve():
        return jax.jit(jnp.linalg.solve).lower(*m).compile()

    _programs.stored_program("lapack", Static(1.0), solve, m)
    assert not any(f.name.startswith("lapack") for f in tmp_path.iterdir())


def _held_out_mean(scene, h) -> float:
    """The library's mean ΔE00 of a PS4 plan's held-out filter on the materials it was
    scored on (the plan's own figure must equal it)."""
    scored = np.stack([m.values for m in scene.materials if m.name in h["scored_on"]])
    de = sj.evaluate(
        "PS",
        4,
        scene.light_array(),
        scored,
        filter=h["filter"],
        product="interpolants",
        lights="dense",
    )
    return float(np.mean(de))

"""The ``learned:`` section (issue 24): a tiny held-out protocol through ``run_study``; its
CSVs, JSON and report agree with each other and with independent ``sj.evaluate`` calls."""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.study import ConfigError, run_study, run_summary, validate_config

TINY = {
    "name": "tiny_learned",
    "learned": {
        "samples": 8,
        "train": {"illuminants": ["FL2", "A"], "reflectances": "ohta24"},
        "validation": {"illuminants": ["FL7"], "reflectances": "ohta24"},
        "test": {
            "illuminants": ["FL11", "D65"],
            "reflectances": ["ohta24", "absent_atlas.csv"],
            "missing": "skip",
        },
        "knobs": ["mitchell", "free"],
        "starts": 1,
        "kernel_steps": 10,
        "free": {"smoothness": [0, 1], "max_steps": 8, "validate_every": 2, "patience": 2},
    },
}


def _csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("learned")
    # the CLI's figure worker: figures are saved in another process while the report is written
    run_study(TINY, out, progress=False, base_dir=out, figure_worker=True)
    return out


@pytest.mark.slow  # compiles the kernel tuner, tune_free and the scoring programs
def test_tiny_learned_run_is_consistent(run):
    res = json.loads((run / "learned.json").read_text())["results"]
    assert [r["samples"] for r in res] == [8]
    r = res[0]
    ch = r["chosen"]
    # the one-standard-error rule, recomputed from the candidates
    cands = r["candidates"]
    low = min(cands, key=lambda c: c["validation"])
    within = [c for c in cands if c["validation"] <= low["validation"] + low["validation_se"]]
    assert ch["smoothness"] == max(c["smoothness"] for c in within)
    # the early-stopping point is the argmin of the chosen candidate's validation curve
    curve = [
        c for c in _csv(run / "learned_curve.csv") if c["run"] == f"smoothness {ch['smoothness']:g}"
    ]
    its = [int(c["iteration"]) for c in curve]
    assert its == sorted(its) and its[0] == 0
    vals = [float(c["validation"]) for c in curve]
    assert ch["stop"] == its[int(np.argmin(vals))]
    chosen = next(c for c in cands if c["smoothness"] == ch["smoothness"])
    assert float(min(vals)) == pytest.approx(chosen["validation"], abs=1e-12)
    # the long run reaches late_factor × the stop (its last check at or below it)
    long = [int(c["iteration"]) for c in _csv(run / "learned_curve.csv") if c["run"] == "long"]
    assert ch["late_iteration"] == max(i for i in long if i <= 3 * ch["stop"]) or (
        ch["stop"] == 0 and ch["late_iteration"] == max(i for i in long if i <= 2)
    )
    # every CSV number is reproduced by an independent sj.evaluate of the stored filter
    rows = _csv(run / "learned.csv")
    knobs = {k["knob"]: k for k in r["knobs"]}
    assert set(knobs) == {"mitchell", "free", "late"}
    assert {(x["split"], x["reflectances"]) for x in rows} == {
        ("train", "ohta24"),
        ("validation", "ohta24"),
        ("test ohta24", "ohta24"),
    }
    refl = np.asarray(sj.datasets.reflectances("ohta24")[1])
    lights = {"train": ["FL2", "A"], "validation": ["FL7"], "test ohta24": ["FL11", "D65"]}
    assert len(rows) == 3 * sum(len(v) for v in lights.values())
    for name, k in knobs.items():
        filt = dict(k["filter"])
        if filt["kind"] == "free":
            filt["weights"] = np.asarray(filt["weights"])
        for split, ls in lights.items():
            de = np.asarray(sj.evaluate("PS", 8, ls, refl, filter=filt)).mean(axis=1)
            got = [
                float(x["de00"])
                for light in ls
                for x in rows
                if x["knob"] == name and x["split"] == split and x["light"] == light
            ]
            np.testing.assert_allclose(got, de, rtol=0, atol=1e-10)
            assert {x["group"] for x in rows if x["light"] == "FL11"} == {"F"}
    # the free start is the tuned Mitchell: the curve's first train mean is its train mean
    m_train = np.mean([float(x["de00"]) for x in rows if x["knob"] == "mitchell" and
                       x["split"] == "train"])  # fmt: skip
    assert float(curve[0]["train"]) == pytest.approx(m_train, abs=1e-10)
    # the report: only the learned section, with the numbers of the CSV and the figures
    report = (run / "report.md").read_text()
    heads = re.findall(r"^## (.+)$", report, re.M)
    assert heads == ["Learned prefilter: what generalises (held-out protocol)"]
    assert "absent_atlas.csv" in report  # the skipped test set is named
    fl11 = [x for x in rows if x["split"] == "test ohta24" and x["light"] == "FL11"]
    m = next(float(x["de00"]) for x in fl11 if x["knob"] == "mitchell")
    f = next(float(x["de00"]) for x in fl11 if x["knob"] == "free")
    assert f"| FL11 | {m:.4f} | {f:.4f} | {f / m:.3f} |" in report
    assert f"early-stopping point: iteration {ch['stop']}" in report
    for fig in ("learned_curve_ps8.png", "learned_rows_ps8.png"):
        assert f"]({fig})" in report and (run / fig).stat().st_size > 1000
    # a rerun into the finished directory resumes from learned.partial.json: nothing is
    # tuned again (a number changed there comes out in learned.csv)
    path = run / "learned.partial.json"
    partial = json.loads(path.read_text())
    assert [r["samples"] for r in partial["results"]] == [8]
    partial["results"][0]["knobs"][0]["scores"]["train"]["ohta24"]["FL2"] = 123.0
    path.write_text(json.dumps(partial))
    result = run_study(TINY, run, progress=False, base_dir=run)
    assert run_summary(result) == f"held-out knobs → learned.csv; report → {run}/report.md"
    again = _csv(run / "learned.csv")
    assert len(again) == len(rows)
    fl2 = [x for x in again if x["knob"] == "mitchell" and x["split"] == "train"]
    assert [float(x["de00"]) for x in fl2 if x["light"] == "FL2"] == [123.0]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"free": {"smoothnes": 1}}, "learned.free: unknown key 'smoothnes'; did you mean"),
        ({"free": {"smoothness": [1, -1]}}, "learned.free.smoothness: values must be ≥ 0"),
        ({"knobs": ["mitchell", "separate_free"]}, "learned.knobs[1]: knob 'separate_free' needs"),
        ({"knobs": ["mitchel"]}, "learned.knobs[0]: unknown knob 'mitchel'; did you mean"),
        (
            {"train": {"illuminants": ["A"], "reflectances": ["ohta24", "cie2017"]}},
            "learned.train.reflectances: needs exactly one material set",
        ),
        (
            {"validation": {"illuminants": ["FL7"], "reflectances": "x.csv", "missing": "skip"}},
            "learned.validation.missing: only a test set",
        ),
        (
            {"test": {"illuminants": ["FL99"], "reflectances": "ohta24"}},
            "learned.test.illuminants[0]: unknown illuminant 'FL99'",
        ),
        (
            {"test": {"illuminants": ["A"], "reflectances": "absent.csv"}},
            "learned.test.reflectances[0]: CSV file not found",
        ),
        ({"samples": [8, 8]}, "learned.samples: sizes repeat"),
    ],
)
def test_learned_config_errors_name_the_key(tmp_path, change, message):
    bad = {**TINY, "learned": {**TINY["learned"], **change}}
    with pytest.raises(ConfigError) as e:
        validate_config(bad, tmp_path)
    assert str(e.value).startswith(message), str(e.value)


def test_a_learned_config_needs_no_illuminant_groups():
    c = validate_config(TINY)
    assert c.to_dict()["illuminants"] == {} and c.learned["skipped"]
    with pytest.raises(ConfigError, match="missing required key 'illuminants'"):
        validate_config({"name": "x", "scenarios": [{"name": "a", "method": "PS", "samples": 8}]})


def test_held_out_refuses_bad_knobs_before_tuning():
    from spectral_jax.solvers import HeldOutSplit, held_out

    refl = np.asarray(sj.datasets.reflectances("ohta24")[1])
    s = HeldOutSplit(("A",), {"ohta24": refl})
    with pytest.raises(ValueError, match="unknown knob 'mitchel'"):
        held_out(8, s, s, {"test": s}, knobs=["mitchel"])
    with pytest.raises(ValueError, match="knob 'separate_free' needs knob 'free'"):
        held_out(8, s, s, {"test": s}, knobs=["separate_free"])
    with pytest.raises(ValueError, match="late_factor must be ≥ 1"):
        held_out(8, s, s, {"test": s}, knobs=["mitchell"], late_factor=0.5)

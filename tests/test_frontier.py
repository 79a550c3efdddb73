"""Issue 23's frontier and scale: the Pareto-front and cheapest-representation logic on a
hand-made example, the chunked large-K evaluation against the plain evaluator, the
synthetic texture, the optimise section's learned-warp entry, and a tiny run's frontier."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.datasets import MixtureTexture
from spectral_jax.evaluation import Evaluator, delta_e_chunked
from spectral_jax.representations import representation
from spectral_jax.study import ConfigError, pareto_front, run_study
from spectral_jax.study._frontier import Point, cheapest_under, fronts
from spectral_jax.study.optimise import validate_optimise


def _p(label, lights, name, stored, mean):
    return Point(
        label,
        lights,
        name,
        name.rstrip("0123456789"),
        int(stored),
        stored,
        mean,
        2 * mean,
        1.0,
        "scenario",
    )


def test_pareto_front_by_hand():
    # (stored values, mean): the front is the lower-left staircase
    pts = [(4, 5.0), (6, 1.5), (8, 0.7), (8, 0.9), (16, 0.7), (3, 9.0), (6, 1.5), (16, 0.1)]
    # (8, 0.9) is dominated by (8, 0.7); (16, 0.7) by (8, 0.7); the two (6, 1.5) tie: both stay
    assert pareto_front(pts) == {0, 1, 2, 5, 6, 7}
    assert pareto_front([]) == set()
    assert pareto_front([(1, 1.0)]) == {0}


def test_fronts_per_group_and_cheapest_under():
    pts = [
        _p("NF", "dense", "A4", 4, 0.9),  # cheapest under 1 in (NF, dense)
        _p("NF", "dense", "B4", 4, 0.95),  # same cost, higher mean: dominated
        _p("NF", "dense", "C3", 3, 1.2),  # cheaper but not under 1: on the front
        _p("NF", "sampled", "A4", 4, 3.0),  # another group: its own front
        _p("NF", "sampled", "D16", 16, 0.5),
        _p("F", "dense", "E8", 8, 1.5),  # no point under 1 here
    ]
    assert fronts(pts) == {0, 2, 3, 4, 5}
    best = cheapest_under(pts, 1.0)
    assert best[("NF", "dense")].representation == "A4"
    assert best[("NF", "sampled")].representation == "D16"
    assert best[("F", "dense")] is None


def test_texture_slices_are_independent_of_chunking():
    tex = MixtureTexture(7, 11, endmembers=5, seed=3, base="ohta24")
    whole = tex[0 : len(tex)]
    assert whole.shape == (77, 81)
    parts = np.concatenate([tex[a : a + 10] for a in range(0, 77, 10)])
    np.testing.assert_array_equal(parts, whole)
    # convex mixtures of the endmembers: inside their range, weights summing to 1
    w = tex.weights(0, 77)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(whole >= tex.endmembers.min(0) - 1e-12)
    assert np.all(whole <= tex.endmembers.max(0) + 1e-12)
    # smooth: on a 60 × 60 texture neighbouring pixels differ far less than its endmembers
    big = MixtureTexture(60, 60, endmembers=5, seed=3, base="ohta24")
    step = np.abs(np.diff(big[0:3600].reshape(60, 60, 81), axis=1)).mean()
    assert step < 0.1 * np.abs(big.endmembers[:, None] - big.endmembers[None]).mean()
    assert not np.array_equal(MixtureTexture(7, 11, 5, seed=4, base="ohta24")[0:77], whole)


@pytest.mark.parametrize(
    ("rep", "params"),
    [
        pytest.param(
            representation("PS", 8, filter="mitchell"),
            {"radius": 2.0, "b": 0.3, "c": 0.3},
            marks=pytest.mark.slow,  # the same chunk program as MESE's, another body
        ),
        (representation("MESE", 4), {}),
    ],
    ids=["PS8-mitchell", "MESE-4"],
)
def test_chunked_equals_the_evaluator(rep, params):
    """Chunks of 10 over 24 spectra (the last one padded) give the plain evaluator's ΔE."""
    _, refl = sj.datasets.reflectances("ohta24")
    full = np.asarray(Evaluator(rep, ["FL2", "A"], refl).delta_e(params))
    got = delta_e_chunked(rep, ["FL2", "A"], refl, params, chunk=10)
    assert got.shape == full.shape == (2, 24)
    np.testing.assert_allclose(got, full, rtol=0, atol=1e-10)


def test_chunked_refuses_what_it_cannot_chunk():
    _, refl = sj.datasets.reflectances("ohta24")
    with pytest.raises(ValueError, match="LIN3"):
        delta_e_chunked(representation("LIN", 3), ["A"], refl, chunk=10)
    with pytest.raises(ValueError, match="chunk"):
        delta_e_chunked(representation("PS", 4), ["A"], refl, chunk=0)
    bad = np.array(refl)
    bad[17, 3] = np.nan
    with pytest.raises(ValueError, match=r"reflectances\[10:20\]: row 7"):
        delta_e_chunked(representation("PS", 4), ["A"], bad, chunk=10)


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ({"tune": ["warp", "radius"]}, ["learned_warp.tune", "alone"]),
        ({"tune": ["warp"], "bounds": {"warp": [1, 4]}}, ["bounds.warp", "0"]),
        ({"tune": ["warp"], "bounds": {"wrap": [-1, 1]}}, ["wrap"]),
        ({"tune": ["warp"], "start": {}}, ["start"]),
    ],
)
def test_warp_entry_validation(entry, words):
    with pytest.raises(ConfigError) as e:
        validate_optimise({"samples": [4], "filters": {"learned_warp": entry}})
    for w in words:
        assert w in str(e.value)


def test_warp_entry_defaults():
    cfg = validate_optimise({"samples": [4, 6], "filters": {"w": {"tune": ["warp"], "starts": 2}}})
    entry = cfg.filters["w"]
    assert entry.tune == ("warp",) and entry.bounds["warp"] == (-8.0, 8.0) and entry.starts == 2
    assert validate_optimise(cfg.to_dict()) == cfg  # the resolved section validates again


@pytest.mark.parametrize(
    "warp", [False, pytest.param(True, marks=pytest.mark.slow)], ids=["plain", "learned-warp"]
)
def test_tiny_run_frontier(tmp_path, warp):
    """A run comparing two methods with lights dense gets frontier.csv, its figure and its
    section; the scenarios' rows carry the run's own statistics; a tuned warp's row is
    re-evaluated (its mean equals optimise.csv's) and timed."""
    config = {
        "name": "tiny_frontier",
        "reflectances": "ohta24",
        "illuminants": {"F": ["FL2"]},
        "scenarios": [
            {"name": "ps", "method": "PS", "samples": [4], "lights": ["sampled", "dense"]},
            {"name": "rs", "method": "RS", "samples": 4, "lights": "dense"},
        ],
        "optimise": {
            "samples": [4],
            "filters": {"learned_warp": {"tune": ["warp"]}},
            "solvers": ["optimistix-bfgs"],
            "starts": 1,
            "max_steps": 3,
            "heatmap": False,
        },
    }
    if not warp:
        del config["optimise"]
    res = run_study(config, tmp_path, progress=False)
    with open(tmp_path / "frontier.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    by_name = {(r["representation"], r["lights"]): r for r in rows}
    plain = {("PS4", "sampled"), ("PS4", "dense"), ("RS4", "dense")}
    assert set(by_name) == plain | ({("MESE-4 learned warp", "dense")} if warp else set())
    means = {(r["method"], r["params"]["lights"]): r for r in res.rows}
    for (name, lights), method in zip(sorted(plain), ("PS", "PS", "RS"), strict=True):
        row = means[(method, lights)]
        assert float(by_name[(name, lights)]["mean"]) == pytest.approx(row["mean"], abs=1e-12)
        assert float(by_name[(name, lights)]["q97_5"]) == pytest.approx(row["q97_5"], abs=1e-12)
    # RS4 (lights dense) costs what PS4 dense costs and is better: PS4 dense is off the front
    assert float(by_name[("RS4", "dense")]["mean"]) < float(by_name[("PS4", "dense")]["mean"])
    if warp:
        (opt,) = res.optimise["rows"]
        learned = by_name[("MESE-4 learned warp", "dense")]
        assert float(learned["mean"]) == pytest.approx(opt["mean"], abs=1e-9)
        assert len(json.loads(learned["params"])["warp"]) == 9
    assert all(float(r["us_per_pair"]) > 0 for r in rows)
    report = (tmp_path / "report.md").read_text()
    assert "## Storage frontier" in report and "figures/frontier.png" in report
    assert "| F | dense | PS4 |" in report  # dominated by RS4 (same stored values, lower)
    if warp:  # MESE-4 with its warp tuned on these spectra beats RS4 at the same cost
        assert "| F | dense | **MESE-4 learned warp** |" in report
        assert "| F | dense | RS4 |" in report
    else:
        assert "| F | dense | **RS4** |" in report
    assert (tmp_path / "figures" / "frontier.png").read_bytes()[:4] == b"\x89PNG"


def test_free_prefilter_entry_is_a_frontier_candidate(tmp_path):
    """Issue 24, item 5: a ``kind: free`` optimise entry starts at the tuned Mitchell's
    weights (its start mean is Mitchell's tuned mean), is tuned in-sample, writes its
    matrix beside optimise.csv (its row's mean is what ``sj.evaluate`` gives for that
    matrix) and is on the frontier as PS-N with N stored values."""
    lights = ["FL2", "FL11"]
    config = {
        "name": "tiny_free",
        "reflectances": "ohta24",
        "illuminants": {"F": lights},
        "scenarios": [
            {"name": "ps", "method": "PS", "samples": 8},
            {"name": "rs", "method": "RS", "samples": 8, "lights": "dense"},
        ],
        "optimise": {
            "samples": [8],
            "filters": {  # listed before its source: the source is tuned first all the same
                "learned_prefilter": {"kind": "free", "from": "mitchell", "max_steps": 5},
                "mitchell": {"start": {"radius": 2.5, "b": 0.33, "c": 0.33}},
            },
            "solvers": ["scipy-lbfgsb"],
            "starts": 1,
            "max_steps": 3,
            "heatmap": False,
        },
    }
    res = run_study(config, tmp_path, progress=False)
    rows = {r["filter"]: r for r in res.optimise["rows"]}
    free, mitchell = rows["learned_prefilter"], rows["mitchell"]
    summary = json.loads(free["params"])
    assert summary["shape"] == [8, 81] and summary["steps"] == 5
    assert summary["from"] == "mitchell" and summary["fitted"] == "in-sample"
    saved = json.loads((tmp_path / summary["matrix"]).read_text())
    w = np.asarray(saved["filter"]["weights"])
    assert w.shape == (8, 81) and saved["filter"]["kind"] == "free"
    _, refl = sj.datasets.reflectances("ohta24")
    independent = sj.evaluate("PS", 8, lights, refl, filter={"kind": "free", "weights": w})
    assert free["mean"] == pytest.approx(float(independent.mean()), abs=1e-10)
    # the start is the tuned Mitchell itself, and L-BFGS improves on it
    start = sj.filters.free_weights_from("mitchell", 8, json.loads(mitchell["params"]))
    start_mean = sj.evaluate("PS", 8, lights, refl, filter={"kind": "free", "weights": start})
    assert free["start_mean"] == pytest.approx(mitchell["mean"], abs=1e-10)
    assert free["start_mean"] == pytest.approx(float(start_mean.mean()), abs=1e-10)
    assert free["mean"] < 0.9 * mitchell["mean"] and not free["worse_than_baseline"]
    with open(tmp_path / "frontier.csv", newline="") as fh:
        points = {r["representation"]: r for r in csv.DictReader(fh)}
    point = points["PS8 learned prefilter (from mitchell, in-sample)"]
    assert float(point["stored"]) == 8 and point["lights"] == "sampled"
    assert float(point["mean"]) == pytest.approx(free["mean"], abs=1e-10)
    assert "8×81 matrix" in point["params"]
    assert "### Free-form prefilters" in (tmp_path / "report.md").read_text()

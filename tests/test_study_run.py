"""Study runs: batched evaluation, durable resume, --force, config-hash guard, outputs."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from spectral_jax import cli
from spectral_jax.evaluation import delta_e_traces, evaluate
from spectral_jax.study import RESULT_COLUMNS, RunDirError, run_study
from spectral_jax.study import runner as runner_mod

SPEC_COLUMNS = [
    "name",
    "method",
    "samples",
    "label",
    "illuminants",
    "filter",
    "params",
    "white",
    "n",
    "mean",
    "std",
    "median",
    "q2_5",
    "q25",
    "q75",
    "q97_5",
    "max",
    "wall_s",
]

TINY = {
    "name": "tiny",
    "reflectances": "ohta24",
    "illuminants": {"F": ["FL2", "FL11"]},
    "batch_size": 2,
    "scenarios": [
        {"name": "plain", "method": "PS", "samples": 8},
        {
            "name": "filtered",
            "method": "PS",
            "samples": 8,
            "filter": {"kind": "tent", "extent": [3, 5, 7, 9, 11]},
        },
        {"name": "riemann", "method": "RS", "samples": 8},
    ],
}
N_ROWS = 7
REAL_EVALUATE_BATCH = runner_mod._evaluate_batch


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


class Counter:
    """Wraps runner._evaluate_batch: counts parameter sets; can interrupt after n calls."""

    def __init__(self, interrupt_after: int | None = None):
        self.calls, self.param_sets, self.interrupt_after = 0, 0, interrupt_after

    def __call__(self, ev, param_sets, chunk, pad_to):
        if self.interrupt_after is not None and self.calls >= self.interrupt_after:
            raise KeyboardInterrupt
        self.calls += 1
        self.param_sets += len(param_sets)
        return REAL_EVALUATE_BATCH(ev, param_sets, chunk, pad_to)


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    return run_study(TINY, out, progress=False)


def test_results_csv_round_trip(reference_run):
    out = reference_run.out_dir
    with open(out / "results.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        # SPEC §6's columns, then ours: what each row computed in
        assert reader.fieldnames == [*SPEC_COLUMNS, "dtype"] == list(RESULT_COLUMNS)
        rows = list(reader)
    assert {r["dtype"] for r in rows} == {"float64"}  # a small sweep: float64 throughout
    data = json.loads((out / "results.json").read_text())
    assert len(rows) == len(data["rows"]) == N_ROWS
    for c, j in zip(rows, data["rows"], strict=True):
        assert c["name"] == j["name"] and c["label"] == j["label"] == "F"
        assert c["illuminants"] == "FL2+FL11" and c["white"] == "reference"
        assert json.loads(c["params"]) == j["params"]
        assert int(c["samples"]) == j["samples"] and int(c["n"]) == j["n"] == 48
        for k in ("mean", "std", "median", "q2_5", "q25", "q75", "q97_5", "max", "wall_s"):
            assert float(c[k]) == j[k] and math.isfinite(j[k])
    plain = data["rows"][0]
    assert plain["name"] == "plain/PS8" and plain["filter"] == "" and plain["params"] == {}
    # extent 3 at PS8: r = 2.5 · 3 / (400 / 7) = 0.13125 target spacings (SPEC §4)
    assert rows[1]["filter"] == "tent" and json.loads(rows[1]["params"]) == {"radius": 0.13125}
    assert rows[1]["name"] == "filtered/PS8/tent/r=0.13125"
    expected = float(np.mean(evaluate("PS", 8, ["FL2", "FL11"], "ohta24")))
    assert plain["mean"] == pytest.approx(expected, rel=1e-12)


def test_run_metadata_report_and_figures(reference_run):
    out = reference_run.out_dir
    run = json.loads((out / "run.json").read_text())
    for key in (
        "config",
        "config_hash",
        "spectral_jax",
        "git_commit",
        "jax",
        "device",
        "python",
        "started",
        "finished",
    ):
        assert key in run
    assert run["config_hash"] == reference_run.config_hash and run["finished"]
    report = (out / "report.md").read_text()
    assert "Best parameters per filter" in report and "Table 7.1" in report
    assert "NCS" in report and "figures/box_F.png" in report
    for name in ("box_F.png", "filters_F.png", "extent_F.png"):
        assert (out / "figures" / name).read_bytes()[:4] == b"\x89PNG"
    assert not list(out.glob(".*.tmp"))
    pairs = np.load(out / "delta_e.npz")
    assert pairs["F|plain/PS8"].shape == (48,)


def test_group_compiles_once(tmp_path):
    """Each group runs 3 batches of 2 (padded), and PS9 and PS13 share their sample
    bucket's program (Evaluator(pad_samples=True)): one trace for both groups. (A
    max_radius no other test uses, so the program is this test's own.)"""
    cfg = {
        **TINY,
        "scenarios": [
            {
                "name": "h",
                "method": "PS",
                "samples": [9, 13],
                "max_radius": 11.0,
                "filter": {"kind": "hann", "extent": [3, 5, 7, 9, 11]},
            }
        ],
    }
    before = delta_e_traces()
    result = run_study(cfg, tmp_path, progress=False)
    assert delta_e_traces() - before == 1
    assert sorted({r["samples"] for r in result.rows}) == [9, 13] and len(result.rows) == 10


def test_resume_after_interruption(tmp_path, monkeypatch, reference_run):
    first = Counter(interrupt_after=1)
    monkeypatch.setattr(runner_mod, "_evaluate_batch", first)
    with pytest.raises(KeyboardInterrupt):
        run_study(TINY, tmp_path, progress=False)
    lines = (tmp_path / runner_mod.PARTIAL).read_text().splitlines()
    assert len(lines) == 1 and not (tmp_path / "results.csv").exists()
    # a torn line from a crash mid-append is ignored and repaired
    with open(tmp_path / runner_mod.PARTIAL, "a") as fh:
        fh.write('{"config_hash": "torn')
    second = Counter()
    monkeypatch.setattr(runner_mod, "_evaluate_batch", second)
    result = run_study(TINY, tmp_path, progress=False)
    # 7 parameter sets in all (plain, 5 tent radii, RS); the first batch (plain) was kept
    assert second.param_sets == 6 and result.resumed == 1 and result.evaluated == 6
    assert _strip(result.rows) == _strip(reference_run.rows)
    third = Counter()
    monkeypatch.setattr(runner_mod, "_evaluate_batch", third)
    again = run_study(TINY, tmp_path, progress=False)
    assert third.calls == 0 and _strip(again.rows) == _strip(reference_run.rows)
    forced = run_study(TINY, tmp_path, progress=False, force=True)
    assert third.param_sets == 7 and forced.resumed == 0


def test_different_config_needs_force(tmp_path):
    small = {**TINY, "scenarios": TINY["scenarios"][:1]}
    run_study(small, tmp_path, progress=False)
    other = {**small, "white": "represented"}
    with pytest.raises(RunDirError, match="different config.*--force"):
        run_study(other, tmp_path, progress=False)
    assert run_study(other, tmp_path, progress=False, force=True).rows[0]["white"] == (
        "represented"
    )


def test_csv_reflectances_and_several_sets(tmp_path):
    from spectral_jax.datasets import reflectances

    _, arr = reflectances("ohta24")
    lines = ["wavelength,a,b,c"] + [
        f"{380 + 5 * j},{arr[0, j]},{arr[5, j]},{arr[9, j]}" for j in range(81)
    ]
    (tmp_path / "mine.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "c.yaml").write_text(
        "name: csv\nreflectances: [mine.csv, ohta24]\nilluminants: {F: [FL2, FL11]}\n"
        "scenarios:\n  - {name: plain, method: PS, samples: 8}\n"
    )
    result = run_study(tmp_path / "c.yaml", tmp_path / "out", progress=False)
    assert [(r["label"], r["n"]) for r in result.rows] == [("mine/F", 6), ("ohta24/F", 48)]
    expected = float(np.mean(evaluate("PS", 8, ["FL2", "FL11"], arr[[0, 5, 9]])))
    assert result.rows[0]["mean"] == pytest.approx(expected, rel=1e-12)


def test_optimise_section_with_fake_run(tmp_path, monkeypatch):
    """The runner hands run_optimise the typed section as validated (no second validation),
    writes optimise.csv and the report section, and reuses the result on a rerun."""
    from spectral_jax.study import optimise
    from spectral_jax.study._optimise_schema import validate_optimise

    calls = []

    def run_optimise(section, reflectances, groups, white, out_dir, progress):
        calls.append((section, len(reflectances[0]), groups, white))
        row = {
            "method": "PS",
            "samples": 8,
            "label": "F",
            "illuminants": "FL2+FL11",
            "filter": "tent",
            "solver": "fake",
            "params": {"radius": 1.0},
            "mean": 1.5,
            "evaluations": 3,
            "wall_s": 0.1,
            "compile_s": 0.05,
            "on_bound": False,
        }
        return {"rows": [row], "markdown": "FAKE OPTIMISE SUMMARY", "figures": []}

    monkeypatch.setattr(optimise, "run_optimise", run_optimise)
    section = {"samples": 8, "filters": {"tent": None}, "solvers": ["grid"]}
    cfg = {**TINY, "scenarios": TINY["scenarios"][:1], "optimise": section}
    run_study(cfg, tmp_path, progress=False)
    assert calls == [(validate_optimise(section), 24, {"F": ["FL2", "FL11"]}, "reference")]
    with open(tmp_path / "optimise.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == [
        "method",
        "samples",
        "label",
        "illuminants",
        "filter",
        "solver",
        "params",
        "mean",
        "evaluations",
        "wall_s",
        "compile_s",
        "on_bound",
        "unfiltered_mean",
        "start_mean",
        "best_start_mean",
        "worse_than_baseline",
    ]
    assert json.loads(rows[0]["params"]) == {"radius": 1.0} and float(rows[0]["mean"]) == 1.5
    assert "FAKE OPTIMISE SUMMARY" in (tmp_path / "report.md").read_text()
    run_study(cfg, tmp_path, progress=False)  # resumed: optimise result reused
    assert len(calls) == 1


def test_cli(tmp_path, capsys):
    (tmp_path / "c.yaml").write_text(
        "name: cli\nreflectances: ohta24\nilluminants: {F: [FL2, FL11]}\n"
        "scenarios:\n  - {name: plain, method: PS, samples: 8}\n"
    )
    assert (
        cli.main(["run", str(tmp_path / "c.yaml"), "--out", str(tmp_path / "o"), "--no-progress"])
        == 0
    )
    assert Path(tmp_path / "o" / "results.csv").exists()
    (tmp_path / "bad.yaml").write_text(
        "name: cli\nilluminants: {F: [FL2]}\nscenarios:\n  - {name: p, method: PS, "
        "samples: 8, filter: {kind: mitchel, extent: 5}}\n"
    )
    assert cli.main(["run", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "scenarios[0].filter.kind: unknown filter 'mitchel'; did you mean 'mitchell'?" in err


TINY32 = {**TINY, "sweep_dtype": "float32"}


def test_float32_sweeps_float64_answers(tmp_path, reference_run):
    """``sweep_dtype: float32``: the tent sweep's rows are float32 (within 1e-3 of the
    float64 run's), its best set is evaluated again in float64 and equals a direct float64
    evaluation; rows outside sweeps stay float64; the report states the gap; a resumed run
    that lost the re-evaluation redoes the same sets with the same result."""
    from spectral_jax.evaluation import Evaluator
    from spectral_jax.study.config import config_hash, validate_config

    assert config_hash(validate_config(TINY32)) != config_hash(validate_config(TINY))
    result = run_study(TINY32, tmp_path, progress=False)
    by_name = {r["name"]: r for r in result.rows}
    ref = {r["name"]: r for r in reference_run.rows}
    sweep = [r for r in result.rows if r["name"].startswith("filtered/")]
    assert {by_name["plain/PS8"]["dtype"], by_name["riemann/RS8"]["dtype"]} == {"float64"}
    best = min(sweep, key=lambda r: ref[r["name"]]["mean"])
    assert best["dtype"] == "float64"
    assert {r["dtype"] for r in sweep} == {"float32", "float64"}
    for r in sweep:  # float64 rows: the float64 run's to rounding; float32 ones: not
        gap = abs(r["mean"] - ref[r["name"]]["mean"])
        assert gap < 1e-3 and (gap < 1e-12) == (r["dtype"] == "float64")
    _, ill = runner_mod.resolve_illuminants(["FL2", "FL11"])
    _, refl = runner_mod.resolve_reflectances("ohta24")
    s = next(
        s for s in runner_mod.expand_scenarios(validate_config(TINY)) if s.name == best["name"]
    )
    direct = Evaluator(s.representation(), ill, refl).delta_e(s.params)
    assert best["mean"] == pytest.approx(float(np.mean(np.asarray(direct))), rel=1e-12)
    meta = json.loads((tmp_path / "run.json").read_text())
    info = meta["sweep_float32"]
    assert meta["sweep_dtype"] == "float32" and info["reevaluated_sets"] >= 1
    assert 0 < info["max_mean_gap"] < 1e-3
    assert "float32 sweeps, float64 answers" in (tmp_path / "report.md").read_text()
    # lose the float64 records (a kill between the sweep and its re-evaluation): resume
    partial = tmp_path / runner_mod.PARTIAL
    kept = [x for x in partial.read_text().splitlines() if '"dtype":"float64","mean_f32"' not in x]
    partial.write_text("\n".join(kept) + "\n")
    again = run_study(TINY32, tmp_path, progress=False)
    assert _strip(again.rows) == _strip(result.rows)
    redone = json.loads((tmp_path / "run.json").read_text())["sweep_float32"]
    assert redone["reevaluated_sets"] == info["reevaluated_sets"]
    finished = run_study(TINY32, tmp_path, progress=False)  # nothing left to evaluate
    assert finished.evaluated == 0 and _strip(finished.rows) == _strip(result.rows)
    last = json.loads((tmp_path / "run.json").read_text())["sweep_float32"]
    assert last["reevaluated_now"] == 0 and last["reevaluated_sets"] == info["reevaluated_sets"]
    assert last["max_mean_gap"] == info["max_mean_gap"]  # over the run, resumed rows too


def test_reevaluation_finishes_a_set_shared_by_scenarios_after_a_torn_append(tmp_path):
    """Two scenarios share a swept set; an append torn between their float64 rows left one
    float64 and one float32: a resume re-evaluates the set (both rows float64, ``mean_f32``
    the float32 mean, not the float64 one), and a NaN float32 mean ranks nowhere. Synthetic
    rows and a stub evaluator: no JAX."""
    from types import SimpleNamespace

    from spectral_jax.filters import Tent
    from spectral_jax.study.scenarios import Group, Scenario

    def scen(name, r):
        return Scenario(name, name[0], "PS", 8, filter="tent", params=Tent(r))

    names = [("a/3", 3.0), ("a/1", 1.0), ("b/1", 1.0), ("a/2", 2.0)]  # the NaN one first
    g = Group("ohta24", "F", "F", (), [scen(n, r) for n, r in names])
    f32 = {"dtype": "float32", "mean": 1.0}
    done = {
        ("a/1", "F"): {"dtype": "float64", "mean": 1.0002, "mean_f32": 1.0},
        ("b/1", "F"): dict(f32),
        ("a/2", "F"): {**f32, "mean": 1.0005},
        ("a/3", "F"): {**f32, "mean": float("nan")},
    }
    assert runner_mod._reevaluation_todo(g, done) == [Tent(1.0), Tent(2.0)]
    float64_means = {1.0: 1.0002, 2.0: 1.0006}
    ev = SimpleNamespace(delta_e_once=lambda p: np.full((2, 3), float64_means[p.radius]))
    ctx = {
        "config": SimpleNamespace(illuminants={"F": ("FL2", "FL11")}),
        "hash": "h",
        "sweep_dtype": "float32",
    }
    info = runner_mod._reevaluate_sweeps(
        [g], {**ctx, "out": tmp_path}, done, [SimpleNamespace(result=lambda: ev)]
    )
    assert info["reevaluated_sets"] == info["reevaluated_now"] == 2
    assert info["max_mean_gap"] == pytest.approx(2e-4, abs=1e-12)  # 1.0002 − 1.0
    assert [done[(n, "F")]["mean_f32"] for n in ("a/1", "b/1", "a/2")] == [1.0, 1.0, 1.0005]
    assert {done[(n, "F")]["dtype"] for n in ("a/1", "b/1", "a/2")} == {"float64"}
    assert runner_mod._reevaluation_todo(g, done) == []


def test_reevaluation_keeps_going_until_the_best_row_is_float64(tmp_path):
    """20 sets tie within the margin (more than REEVALUATE_MAX) and float64 adds 2e-5 to
    each mean: the 16 best float32 sets go first, then the 4 left whose float32 means beat
    the best float64 one; the sweep's lowest row ends float64. Synthetic rows, no JAX."""
    from types import SimpleNamespace

    from spectral_jax.filters import Tent
    from spectral_jax.study.scenarios import Group, Scenario

    n = runner_mod.REEVALUATE_MAX + 4
    scen = [
        Scenario(f"t/{i}", "t", "PS", 8, filter="tent", params=Tent(float(i))) for i in range(n)
    ]
    g = Group("ohta24", "F", "F", (), scen)
    done = {(s.name, "F"): {"dtype": "float32", "mean": 1.0 + 1e-6 * i} for i, s in enumerate(scen)}
    ev = SimpleNamespace(delta_e_once=lambda p: np.full((2, 3), 1.0 + 1e-6 * p.radius + 2e-5))
    ctx = {
        "config": SimpleNamespace(illuminants={"F": ("FL2", "FL11")}),
        "hash": "h",
        "sweep_dtype": "float32",
        "out": tmp_path,
    }
    first = runner_mod._reevaluation_todo(g, done)
    assert len(first) == runner_mod.REEVALUATE_MAX
    info = runner_mod._reevaluate_sweeps([g], ctx, done, [SimpleNamespace(result=lambda: ev)])
    assert info["reevaluated_now"] == n
    best = min(done.values(), key=lambda r: r["mean"])
    assert best["dtype"] == "float64" and best["name"] == "t/0"


def test_sweep_dtype_auto_and_bad_values():
    from spectral_jax.solvers import auto_sweep_dtype
    from spectral_jax.study import ConfigError
    from spectral_jax.study.config import validate_config
    from spectral_jax.study.runner import sweep_dtype_of

    cfg = validate_config(TINY)
    groups = runner_mod.plan_groups(runner_mod.expand_scenarios(cfg), cfg)
    assert cfg.sweep_dtype == "auto" and sweep_dtype_of(cfg, groups) is None  # 5 swept sets
    assert sweep_dtype_of(validate_config(TINY32), groups) == "float32"
    # the grid's rule, one in the library
    assert auto_sweep_dtype(4095) is None and auto_sweep_dtype(4096) == "float32"
    with pytest.raises(ConfigError, match=r"sweep_dtype: unknown dtype 'f32'"):
        validate_config({**TINY, "sweep_dtype": "f32"})

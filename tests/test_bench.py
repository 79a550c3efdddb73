"""Smoke tests of the benchmarks (``benchmarks/``, ``make bench``): tiny sizes, no timed
assertions. The default test runs sections 1–2 (the numpy/colour-science way against the
evaluator, float32 against float64: an independent reference) through the real driver and
command; every section at once is the ``slow`` variant."""

import json
import math
import re

import numpy as np
import pytest

from benchmarks import bench, cli, report, sections
from spectral_jax.study._outdir import LOCK_NAME, MANIFEST_NAME, file_sha256

HEADINGS = (
    "## 1. numpy/colour-science way vs the JAX evaluator",
    "## 2. float32 vs float64",
    "## 3. Per-stage time and the transcendental bound",
    "## 4. Scaling",
    "## 5. Sharding over local devices",
    "## 6. Speed/accuracy frontier",
    "## 7. A large material set",
)


def _manifest_lists(out, names) -> None:
    """Like a run's outputs: listed in the manifest with their sha256, the lock released."""
    listed = json.loads((out / MANIFEST_NAME).read_text())["files"]
    assert set(listed) == set(names)
    assert all(listed[k] == file_sha256(out / k) for k in listed)
    assert not (out / LOCK_NAME).exists()


def _check_numpy_section(nj: dict, text: str) -> None:
    # the numpy/colour-science way computes the same ΔE00 as the evaluator
    assert nj["max_abs_diff_vs_numpy"] < 1e-9
    assert 0 < nj["f32_f64"]["max_gap_mean"] <= nj["f32_f64"]["max_gap_pair"] < 1e-2
    # the ratios as printed: finite and positive, one per precision
    row = r"^\| JAX `Evaluator.batch` (f64|f32) \| [^|]+ \| \*\*([^×*]+)×\*\*"
    printed = re.findall(row, text, re.M)
    assert [p for p, _ in printed] == ["f64", "f32"]
    assert all(math.isfinite(float(r)) and float(r) > 0 for _, r in printed)
    assert math.isfinite(nj["f32_f64"]["speedup_f32"]) and nj["f32_f64"]["speedup_f32"] > 0


def test_bench_sections_1_and_2(tmp_path):
    res = bench.run_bench(tmp_path, smoke=True, sections=["numpy_vs_jax"])
    text = (tmp_path / "report.md").read_text()
    assert [h for h in HEADINGS if h in text] == list(HEADINGS[:2])  # only what ran
    assert "frontier.png" not in text and not (tmp_path / "frontier.png").exists()
    assert list(res["section_wall_s"]) == ["numpy_vs_jax"]
    saved = json.loads((tmp_path / "bench.json").read_text())
    _check_numpy_section(saved["numpy_vs_jax"], text)
    _manifest_lists(tmp_path, ("report.md", "bench.json"))


@pytest.mark.slow
def test_bench_every_section(tmp_path):
    res = bench.run_bench(tmp_path, quick=True, smoke=True)
    for name in ("report.md", "frontier.png", "bench.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert (tmp_path / "frontier.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (tmp_path / "report.md").read_text()
    assert [h for h in HEADINGS if h in text] == list(HEADINGS)
    saved = json.loads((tmp_path / "bench.json").read_text())
    _check_numpy_section(saved["numpy_vs_jax"], text)
    counts = saved["stages"]["f64"]["transcendentals_per_pair"]
    assert counts.get("atan2", 0) == 0 and counts.get("cosine", 0) == 0
    assert counts["exponential"] >= 1  # Δθ; 3 more per pair for the cube roots
    sc = saved["scale"]  # 600 texture spectra in chunks of 342 (the last one padded)
    (ps,) = sc["methods"].values()
    assert sc["K"] == 600 and ps["chunked_equals_evaluator_K342"] < 1e-9
    assert ps["s_per_pair_big"] > 0 and ps["peak_rss_after_mib"] >= ps["peak_rss_before_mib"]
    rows = res["frontier"]
    assert {r["group"] for r in rows} == {"NF", "F"}
    assert all(np.isfinite(r["mean"]) and r["q97_5"] >= r["mean"] * 0 for r in rows)
    assert report.pareto(rows)  # every group has a front
    _manifest_lists(tmp_path, ("report.md", "bench.json", "frontier.png"))


def test_command_refuses_before_measuring(tmp_path, capsys):
    assert set(cli.SECTION_NAMES) == set(bench.SECTIONS) == set(report.SECTION_MARKDOWN)

    def run(*argv):
        code = cli.main([*map(str, argv)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and err.count("\n") == 0 and err.startswith("benchmarks: error:"), err
        return err

    assert "unknown section 'stage'" in run("--only", "numpy_vs_jax,stage", "--out", tmp_path / "x")
    assert "--scale-k" in run("--scale-k", "0", "--out", tmp_path / "x")
    assert not (tmp_path / "x").exists()
    a_file = tmp_path / "file.txt"
    a_file.write_text("mine")
    assert "exists and is not a directory" in run("--quick", "--out", a_file)
    assert a_file.read_text() == "mine"
    for name in ("report.md", "bench.json"):  # foreign files at an output name: refused
        d = tmp_path / f"d_{name}"
        d.mkdir()
        (d / name).write_text("the user's")
        assert "not written by spectral-jax" in run("--quick", "--out", d)
        assert (d / name).read_text() == "the user's"
        assert sorted(p.name for p in d.iterdir()) == [name]
    with pytest.raises(ValueError, match="unknown 'nope'"):
        bench.run_bench(tmp_path / "y", sections=["nope"])


def test_pareto_front():
    rows = [
        {"group": "F", "s_per_pair": 1.0, "mean": 5.0},
        {"group": "F", "s_per_pair": 2.0, "mean": 1.0},
        {"group": "F", "s_per_pair": 3.0, "mean": 2.0},  # dominated by the second
        {"group": "NF", "s_per_pair": 3.0, "mean": 2.0},
    ]
    assert report.pareto(rows) == {0, 1, 3}


def test_hlo_transcendental_count():
    text = (
        "  %a = f64[3,342]{1,0} atan2(f64[3,342]{1,0} %x, f64[3,342]{1,0} %y)\n"
        "  %b = f32[16]{0} exponential(f32[16]{0} %z)\n"
        "  %c = f64[] sqrt(f64[] %w)\n"
    )
    assert sections.hlo_transcendentals(text) == {"atan2": 1026, "exponential": 16, "sqrt": 1}

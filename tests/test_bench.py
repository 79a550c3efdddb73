"""Smoke test of ``spectral-jax bench``'s output (tiny sizes; no timed assertions)."""

import json

import numpy as np

from spectral_jax import bench


def test_bench_smoke_output(tmp_path):
    res = bench.run_bench(tmp_path, quick=True, smoke=True)
    for name in ("report.md", "frontier.png", "bench.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert (tmp_path / "frontier.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (tmp_path / "report.md").read_text()
    for heading in (
        "## 1. numpy/colour-science way vs the JAX evaluator",
        "## 2. float32 vs float64",
        "## 3. Per-stage time and the transcendental bound",
        "## 4. Scaling",
        "## 5. Sharding over local devices",
        "## 6. Speed/accuracy frontier",
        "## 7. A large material set",
    ):
        assert heading in text
    saved = json.loads((tmp_path / "bench.json").read_text())
    nj = saved["numpy_vs_jax"]
    # The numpy/colour-science way computes the same ΔE00 as the evaluator.
    assert nj["max_abs_diff_vs_numpy"] < 1e-9
    assert nj["f64"]["ratio_vs_numpy"] > 0 and nj["f32"]["ratio_vs_numpy"] > 0
    assert 0 < nj["f32_f64"]["max_gap_pair"] < 1e-2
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
    assert bench.pareto(rows)  # every group has a front
    # like a run's outputs: listed in the manifest with their sha256, the lock released
    from spectral_jax.study._outdir import LOCK_NAME, MANIFEST_NAME, file_sha256

    listed = json.loads((tmp_path / MANIFEST_NAME).read_text())["files"]
    assert set(listed) == {"report.md", "bench.json", "frontier.png"}
    assert all(listed[k] == file_sha256(tmp_path / k) for k in listed)
    assert not (tmp_path / LOCK_NAME).exists()


def test_pareto_front():
    rows = [
        {"group": "F", "s_per_pair": 1.0, "mean": 5.0},
        {"group": "F", "s_per_pair": 2.0, "mean": 1.0},
        {"group": "F", "s_per_pair": 3.0, "mean": 2.0},  # dominated by the second
        {"group": "NF", "s_per_pair": 3.0, "mean": 2.0},
    ]
    assert bench.pareto(rows) == {0, 1, 3}


def test_hlo_transcendental_count():
    text = (
        "  %a = f64[3,342]{1,0} atan2(f64[3,342]{1,0} %x, f64[3,342]{1,0} %y)\n"
        "  %b = f32[16]{0} exponential(f32[16]{0} %z)\n"
        "  %c = f64[] sqrt(f64[] %w)\n"
    )
    assert bench.hlo_transcendentals(text) == {"atan2": 1026, "exponential": 16, "sqrt": 1}

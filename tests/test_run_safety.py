"""Output directories and hostile inputs: one-line exit 2, locks, manifests, kills.

Every CLI case runs ``spectral_jax.cli.main`` in-process (the config validates before the
output directory is touched, so nothing is evaluated); the kill test runs real
subprocesses and SIGKILLs them at random moments.
"""

from __future__ import annotations

import csv
import gzip
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spectral_jax.cli import main
from spectral_jax.study import run_study
from spectral_jax.study._outdir import LOCK_NAME, MANIFEST_NAME, RunLock

TINY = """\
name: tiny
reflectances: ohta24
illuminants:
  F: [FL2]
scenarios:
  - name: plain
    method: PS
    samples: [8, 16]
  - name: f
    method: PS
    samples: 8
    filter:
      kind: [tent, mitchell]
      extent: [3, 5, 7]
      b: [0.0, 3.0]
      c: [0.5, 1.0]
batch_size: 4
"""


@pytest.fixture(scope="module")
def cfg(tmp_path_factory):
    p = tmp_path_factory.mktemp("cfg") / "tiny.yaml"
    p.write_text(TINY)
    return p


@pytest.fixture(scope="module")
def base(cfg, tmp_path_factory):
    """One uninterrupted run of the tiny config (shared: copies are resumed, not redone)."""
    out = tmp_path_factory.mktemp("base") / "run"
    run_study(cfg, out, progress=False)
    return out


def _cli(capsys, *argv):
    code = main(["run", *map(str, argv), "--no-progress"])
    err = capsys.readouterr().err.strip()
    return code, err


def _one_line(err: str) -> bool:
    return err.count("\n") == 0 and "Traceback" not in err and err.startswith("spectral-jax:")


def test_out_failures_are_exit_2_one_line(cfg, tmp_path, capsys):
    a_file = tmp_path / "file.txt"
    a_file.write_text("mine")
    cases = {
        "": "empty path",
        str(a_file): "exists and is not a directory",
        str(a_file / "sub"): "is a file, not a directory",
    }
    for out, expect in cases.items():
        code, err = _cli(capsys, cfg, "--out", out)
        assert code == 2 and _one_line(err) and expect in err, (out, err)
    assert a_file.read_text() == "mine"
    if os.geteuid() != 0:  # root writes anywhere: the read-only case needs a normal user
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        code, err = _cli(capsys, cfg, "--out", ro / "x")
        assert code == 2 and _one_line(err) and "cannot create" in err


def test_validation_errors_write_nothing(tmp_path, capsys):
    bad = {
        "grid": TINY.replace("extent: [3, 5, 7]", "extent: {grid: [1.0, 2.0, 5.0e-324]}"),
        "alpha": TINY.replace("kind: [tent, mitchell]", "kind: gaussian")
        .replace("b: [0.0, 3.0]", "alpha: -1.0")
        .replace("      c: [0.5, 1.0]\n", ""),
        "rs": TINY.replace("samples: [8, 16]", "samples: 1000000000").replace(
            "method: PS\n    samples: 1000000000", "method: RS\n    samples: 1000000000"
        ),
        "max_radius": TINY.replace("    samples: 8\n", "    samples: 8\n    max_radius: 1.0e+9\n"),
        "bc": TINY.replace("b: [0.0, 3.0]", "b: {grid: [-3, 3, 0.0006]}").replace(
            "c: [0.5, 1.0]", "c: {grid: [-3, 3, 0.0006]}"
        ),
        "description": TINY.replace("name: tiny", "name: tiny\ndescription: " + "x" * 20_000),
        "optgrid": TINY
        + "optimise:\n  filters: {mitchell: {tune: [radius, b, c]}}\n"
        + "  grid: {b: [-3, 3, 1.0e-6]}\n",
        "optbounds": TINY
        + "optimise:\n  filters: {gaussian: {tune: [radius, alpha], bounds: {alpha: [-5, -1]}}}\n",
        "heatmap": TINY
        + "optimise:\n  filters: {mitchell: {}}\n  heatmap: {resolution: 1000000}\n",
    }
    expect = {
        "grid": "over the cap 100,000",
        "alpha": "alpha=-1 is outside its domain",
        "rs": "samples: asks for 1,000,000,000",
        "max_radius": "max_radius: asks for 1,000,000,000",
        "bc": "scenarios: asks for",
        "description": "description: asks for 20,000",
        "optgrid": "optimise.grid (mitchell): asks for 1,860,000,310",
        "optbounds": "alpha=-5 is outside its domain",
        "heatmap": "heatmap.resolution: asks for 1,000,000,000,000",
    }
    for name, text in bad.items():
        p = tmp_path / f"{name}.yaml"
        p.write_text(text)
        out = tmp_path / f"out_{name}"
        t0 = time.perf_counter()
        code, err = _cli(capsys, p, "--out", out)
        assert code == 2 and _one_line(err) and expect[name] in err, (name, err)
        assert not out.exists(), name  # nothing written, not even run.json
        assert time.perf_counter() - t0 < 30, name  # no allocation: seconds, not minutes


def test_binary_and_huge_yaml(tmp_path, capsys):
    b = tmp_path / "bin.yaml"
    b.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    code, err = _cli(capsys, b, "--out", tmp_path / "o")
    assert code == 2 and _one_line(err) and str(b) in err
    big = tmp_path / "big.yaml"
    with open(big, "wb") as fh:  # sparse: 50 MB on paper, nothing to read
        fh.truncate(50 * 2**20)
    t0 = time.perf_counter()
    code, err = _cli(capsys, big, "--out", tmp_path / "o")
    assert code == 2 and "over the cap" in err and str(big) in err
    assert time.perf_counter() - t0 < 2


def test_corrupt_and_bomb_gzip(tmp_path, cfg, capsys):
    good = gzip.compress(b"wavelength,a\n" + b"".join(b"%d,0.5\n" % w for w in range(380, 785, 5)))
    corrupt = tmp_path / "corrupt.csv.gz"
    corrupt.write_bytes(good[:20] + bytes(b ^ 0x55 for b in good[20:40]) + good[40:])
    bomb = tmp_path / "bomb.csv.gz"
    bomb.write_bytes(gzip.compress(b"0" * (8 * 2**20)))
    for path, expect in ((corrupt, "corrupt gzip"), (bomb, "decompresses to more than")):
        text = cfg.read_text().replace("reflectances: ohta24", f"reflectances: {path}")
        text = text.replace("name: tiny", "name: tiny\nlimits: {file_bytes: 1000000}")
        p = tmp_path / f"{path.stem}.yaml"
        p.write_text(text)
        code, err = _cli(capsys, p, "--out", tmp_path / "o")
        assert code == 2 and _one_line(err) and expect in err and path.name in err, err
        code = main(
            ["choose", "--illuminants", "FL2", "--reflectances", str(path), "--budget", "1"]
        )
        err = capsys.readouterr().err
        assert code == 2 and path.name in err and "Traceback" not in err


def test_lock_refuses_a_second_run_and_stale_lock_is_harmless(cfg, base, tmp_path, capsys):
    out = tmp_path / "busy"
    shutil.copytree(base, out)
    with RunLock(out):
        t0 = time.perf_counter()
        code, err = _cli(capsys, cfg, "--out", out)
        assert code == 2 and "another run is writing" in err and str(os.getpid()) in err
        assert time.perf_counter() - t0 < 10
    assert not (out / LOCK_NAME).exists()
    (out / LOCK_NAME).write_text('{"pid": 999999, "host": "gone", "since": "x"}\n')  # SIGKILL
    result = run_study(cfg, out, progress=False)
    assert len(result.rows) == 2 + 3 + 3 * 2 * 2 - 1  # one Mitchell set is skipped (below)


def test_manifest_protects_foreign_files_and_force_removes_only_ours(cfg, base, tmp_path, capsys):
    out = tmp_path / "run"
    shutil.copytree(base, out)
    mine = out / "figures" / "my_notes.png"
    mine.write_bytes(b"user figure")
    stale = out / ".results.csv.abcd.tmp"  # what a SIGKILL during the final write leaves
    stale.write_text("partial")
    code, err = _cli(capsys, cfg, "--out", out, "--force")
    assert code == 0, err
    assert mine.read_bytes() == b"user figure" and not stale.exists()
    assert "figures/my_notes.png" not in (out / MANIFEST_NAME).read_text()
    # a user's own report.md where a run would write one: refused, untouched
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    (fresh / "report.md").write_text("my report")
    for extra in ((), ("--force",)):
        code, err = _cli(capsys, cfg, "--out", fresh, *extra)
        assert code == 2 and "not written by spectral-jax" in err and _one_line(err)
    assert (fresh / "report.md").read_text() == "my report"
    assert sorted(p.name for p in fresh.iterdir()) == ["report.md"]


def test_degenerate_weights_are_skipped_and_reported(base):
    out = base
    with open(out / "results.csv", newline="") as fh:
        names = {r["name"] for r in csv.DictReader(fh)}
    assert "f/PS8/mitchell/r=0.13125,b=3,c=1" not in names  # kernel 0 at every node: skipped
    assert "f/PS8/mitchell/r=0.21875,b=3,c=1" in names
    import json

    meta = json.loads((out / "run.json").read_text())
    assert meta["state"] == "finished" and meta["skipped_rows"] == 1
    assert "Skipped parameter sets" in (out / "report.md").read_text()


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(fh)]


# slow: a whole run twice; test_signals, test_study_run keep resume = uninterrupted in make test
@pytest.mark.slow
def test_sigkill_at_a_random_moment_then_resume_equals_uninterrupted(cfg, base, tmp_path):
    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "spectral_jax.cli",
        "run",
        str(cfg),
        "--out",
        str(out),
        "--no-progress",
    ]
    rng = random.Random(int(time.time()))
    kills = 0
    for _ in range(1):  # experiments/kill_resume.py does 20 kills of thesis_filters.yaml
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            p.wait(timeout=rng.uniform(2.0, 8.0))
        except subprocess.TimeoutExpired:
            p.send_signal(signal.SIGKILL)
            p.wait()
            kills += 1
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    got, want = _rows(out / "results.csv"), _rows(base / "results.csv")
    assert [r["name"] for r in got] == [r["name"] for r in want]
    # the baseline ran in this (pytest) process, the resumed run in the CLI: equal to rounding
    # here (CLI against CLI is bit-identical: experiments/kill_resume.py, 20 kills)
    for g, w in zip(got, want, strict=True):
        for k in w:
            try:
                assert float(g[k]) == pytest.approx(float(w[k]), rel=1e-12, abs=1e-12), k
            except ValueError:
                assert g[k] == w[k], k
    assert not list(out.rglob("*.tmp")) and not (out / LOCK_NAME).exists()
    assert '"state": "finished"' in (out / "run.json").read_text()

# ruff: noqa: E501  (case descriptions and API snippets are kept on one line each)
"""Every hostile or careless input of issue #10, run for real; prints a markdown table.

    python experiments/hostile_inputs.py [--work /tmp/hostile] [--issue26]

Each CLI case runs ``python -m spectral_jax.cli`` in a subprocess and records the exit code,
the stderr's last line (and whether it holds a traceback), the wall time, and whether the
output directory was created or changed. API cases run in one subprocess each.
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable

BASE = """\
name: h
reflectances: ohta24
illuminants:
  F: [FL2]
scenarios:
  - name: s
    method: PS
    samples: 16
    filter: {kind: tent, radius: [1.0, 2.0]}
"""


def _cli(args, timeout=600):
    t0 = time.perf_counter()
    p = subprocess.run(
        [PY, "-m", "spectral_jax.cli", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    wall = time.perf_counter() - t0
    err = p.stderr.strip().splitlines()
    last = err[-1] if err else ""
    return p.returncode, last, "Traceback" in p.stderr, wall, p.stdout


def _snapshot(d: Path):
    if not d.exists():
        return None
    return {str(p.relative_to(d)): p.stat().st_mtime_ns for p in d.rglob("*") if p.is_file()}


ROWS: list[tuple[str, str, str]] = []


def row(case: str, result: str, note: str = "") -> None:
    ROWS.append((case, result, note))
    print(f"| {case} | {result} | {note} |", flush=True)


def run_case(work: Path, name: str, case: str, config: str, extra=(), out=None):
    cfg = work / f"{name}.yaml"
    cfg.write_text(config)
    out = out or work / f"out_{name}"
    before = _snapshot(out)
    code, last, tb, wall, _ = _cli(["run", cfg, "--out", out, "--no-progress", *extra])
    after = _snapshot(out)
    written = (
        "no file written"
        if before == after
        else f"files changed: {sorted(set(after or {}) ^ set(before or {}))[:3]}"
    )
    row(
        case, f"exit {code}{' TRACEBACK' if tb else ''}: `{last[:260]}`", f"{wall:.1f} s; {written}"
    )


def api_case(case: str, code: str):
    t0 = time.perf_counter()
    prog = "import jax; jax.config.update('jax_enable_x64', True)\n" + textwrap.dedent(code)
    p = subprocess.run([PY, "-c", prog], cwd=ROOT, capture_output=True, text=True, timeout=600)
    out = p.stdout.strip() or p.stderr.strip().splitlines()[-1:] or [""]
    text = out if isinstance(out, str) else out[0]
    row(case, f"`{' / '.join(text.splitlines())[:300]}`", f"{time.perf_counter() - t0:.1f} s")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default="/tmp/hostile")
    ap.add_argument("--issue26", action="store_true", help="only the cases of issue #26")
    args = ap.parse_args()
    work = Path(args.work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    if args.issue26:
        issue26(work)
        return 0
    print("| case | what it does now | wall, files |\n|---|---|---|")

    # -- 1. budgets ---------------------------------------------------------------------
    run_case(
        work,
        "bc",
        "Mitchell b × c grid 10⁴ × 10⁴",
        BASE.replace(
            "filter: {kind: tent, radius: [1.0, 2.0]}",
            "filter: {kind: mitchell, radius: 2.0, b: {grid: [-3, 3, 0.0006]}, c: {grid: [-3, 3, 0.0006]}}",
        ),
    )
    run_case(
        work,
        "1e7",
        "10⁷ scenarios (radius × b × c lists)",
        BASE.replace(
            "filter: {kind: tent, radius: [1.0, 2.0]}",
            "filter: {kind: mitchell, radius: {grid: [0.5, 10.49, 0.0001]}, b: {grid: [-1, 1, 0.02]}}",
        ),
    )
    opt = BASE + "optimise:\n  samples: 16\n  filters: {mitchell: {tune: [radius, b, c]}}\n"
    run_case(
        work, "optb", "optimise grid `b: [-3, 3, 1.0e-6]`", opt + "  grid: {b: [-3, 3, 1.0e-6]}\n"
    )
    run_case(
        work,
        "heat",
        "optimise `heatmap.resolution: 1000000`",
        opt + "  heatmap: {resolution: 1000000}\n",
    )
    run_case(
        work,
        "maxr",
        "`max_radius: 1.0e+9`",
        BASE.replace("    samples: 16\n", "    samples: 16\n    max_radius: 1.0e+9\n"),
    )
    run_case(
        work,
        "rs",
        "RS `samples: 1000000000`",
        BASE.replace(
            "method: PS\n    samples: 16\n    filter: {kind: tent, radius: [1.0, 2.0]}",
            "method: RS\n    samples: 1000000000",
        ),
    )
    run_case(
        work,
        "denorm",
        "`grid: [1.0, 2.0, 5.0e-324]`",
        BASE.replace("radius: [1.0, 2.0]", "radius: {grid: [1.0, 2.0, 5.0e-324]}"),
    )
    run_case(
        work,
        "lim",
        "10⁴ × 10⁴ grid with `limits: {scenarios: 200000000}` (cap raised; grid_values still applies)",
        "limits: {scenarios: 200000000}\n"
        + BASE.replace(
            "filter: {kind: tent, radius: [1.0, 2.0]}",
            "filter: {kind: mitchell, radius: 2.0, b: {grid: [-3, 3, 0.00001]}}",
        ),
    )

    # -- 2. domains ----------------------------------------------------------------------
    run_case(
        work,
        "alpha",
        "`gaussian alpha: -1`",
        BASE.replace(
            "{kind: tent, radius: [1.0, 2.0]}", "{kind: gaussian, radius: 2.0, alpha: -1.0}"
        ),
    )
    run_case(
        work,
        "tau",
        "`lanczos tau: 0`",
        BASE.replace("{kind: tent, radius: [1.0, 2.0]}", "{kind: lanczos, radius: 2.0, tau: 0.0}"),
    )
    run_case(
        work,
        "smallr",
        "PS16 `radius: 0.05` (no dense node in some supports)",
        BASE.replace("radius: [1.0, 2.0]", "radius: 0.05"),
    )
    run_case(
        work,
        "boundsa",
        "optimise `bounds alpha: [-5, -1]`",
        BASE
        + (
            "optimise:\n  samples: 16\n  filters: {gaussian: {tune: [radius, alpha], "
            "bounds: {alpha: [-5, -1]}}}\n"
        ),
    )
    api_case(
        'all-zero illuminant, `sj.evaluate("PS", 16, np.zeros((1, 81)))`',
        """
        import numpy as np, spectral_jax as sj
        try: sj.evaluate("PS", 16, np.zeros((1, 81)), "ohta24"); print("no error")
        except ValueError as e: print("ValueError:", e)""",
    )
    api_case(
        "`jax.grad` w.r.t. radius at r = 40 and r = −1 (Evaluator, jit)",
        """
        import jax, jax.numpy as jnp, spectral_jax as sj
        from spectral_jax.representations import representation
        _, refl = sj.evaluation.resolve_reflectances("ohta24")
        ev = sj.Evaluator(representation("PS", 16, filter="tent"), jnp.asarray(sj.datasets.illuminant("FL2"))[None], refl)
        g = jax.grad(lambda r: ev.delta_e({"radius": r}).mean())
        for r in (40.0, -1.0):
            try: print(r, "->", float(g(r)))
            except Exception as e: print(f"r={r}: {type(e).__name__}: " + [l for l in str(e).splitlines() if "outside its domain" in l][0].split("EquinoxRuntimeError: ")[-1][:150])""",
    )
    api_case(
        "`sj.evaluate` PS16 tent radius 0.1 vs unfiltered (above min radius 0.0625: a real filter)",
        """
        import spectral_jax as sj
        a = float(sj.evaluate("PS", 16, ["FL2"], "ohta24", filter={"kind": "tent", "radius": 0.1}).mean())
        b = float(sj.evaluate("PS", 16, ["FL2"], "ohta24").mean())
        print(f"tent r=0.1: {a:.6f}, unfiltered: {b:.6f}")""",
    )

    # -- 3. float32 at the extremes ------------------------------------------------------
    api_case(
        "float32 `Evaluator(PS16 mitchell)` b = 1e3, c = −10 (ohta24, FL2): values, grads",
        """
        import jax, jax.numpy as jnp, numpy as np, spectral_jax as sj
        from spectral_jax.representations import representation
        _, refl = sj.evaluation.resolve_reflectances("ohta24")
        ev = sj.Evaluator(representation("PS", 16, filter="mitchell"), jnp.asarray(sj.datasets.illuminant("FL2"), jnp.float32)[None], jnp.asarray(refl, jnp.float32))
        p = {"radius": jnp.float32(2.5), "b": jnp.float32(1e3), "c": jnp.float32(-10)}
        d = ev.delta_e(p); g = jax.grad(lambda p: ev.delta_e(p).mean())(p)
        print("finite values:", bool(np.isfinite(d).all()), "mean", float(d.mean()), "finite grads:", all(bool(np.isfinite(v)) for v in g.values()))""",
    )
    api_case(
        "float32 reflectance 1e30 (PS16 mitchell b=−1, c=0.5; D65 and FL2)",
        """
        import jax, jax.numpy as jnp, numpy as np, spectral_jax as sj
        from spectral_jax.representations import representation
        ill = jnp.stack([jnp.asarray(sj.datasets.illuminant(n), jnp.float32) for n in ("D65", "FL2")])
        refl = jnp.full((1, 81), 1e30, jnp.float32)
        ev = sj.Evaluator(representation("PS", 16, filter="mitchell"), ill, refl)
        p = {"radius": jnp.float32(2.5), "b": jnp.float32(-1), "c": jnp.float32(0.5)}
        d = ev.delta_e(p); g = jax.grad(lambda p: ev.delta_e(p).mean())(p)
        print("values", np.asarray(d).ravel().tolist(), "finite grads:", all(bool(np.isfinite(v)) for v in g.values()))""",
    )
    csv_big = work / "big_value.csv"
    csv_big.write_text(
        "wavelength,a\n"
        + "".join(f"{w},{1e200 if w == 500 else 0.5}\n" for w in range(380, 785, 5))
    )
    run_case(
        work,
        "1e200",
        "CSV value 1e200",
        BASE.replace("reflectances: ohta24", f"reflectances: {csv_big}"),
    )

    # -- 4. output directories -----------------------------------------------------------
    cfg = work / "ok.yaml"
    cfg.write_text(BASE)
    a_file = work / "a_file.txt"
    a_file.write_text("mine")
    for case, out in (
        ("`--out` an existing file", a_file),
        ("`--out` a path under a file", a_file / "sub"),
        ('`--out ""`', ""),
    ):
        code, last, tb, wall, _ = _cli(["run", cfg, "--out", out, "--no-progress"])
        row(
            case,
            f"exit {code}{' TRACEBACK' if tb else ''}: `{last}`",
            f"{wall:.1f} s; file unchanged: {a_file.read_text() == 'mine'}",
        )
    if os.geteuid() == 0:
        row(
            "`--out` a read-only / unwritable directory",
            "not reproducible here: this machine runs as root, which may write anywhere (tests/test_run_safety.py checks it as a normal user)",
            "",
        )
    else:
        ro = work / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        code, last, tb, wall, _ = _cli(["run", cfg, "--out", ro / "x", "--no-progress"])
        row("`--out` under a read-only directory", f"exit {code}: `{last}`", f"{wall:.1f} s")

    # two concurrent runs into one directory (different configs)
    busy = work / "busy"
    other = work / "other.yaml"
    other.write_text(
        BASE.replace("radius: [1.0, 2.0]", "radius: [1.5, 2.5, 3.0]").replace(
            "name: h", "name: other"
        )
    )
    first = subprocess.Popen(
        [PY, "-m", "spectral_jax.cli", "run", str(cfg), "--out", str(busy), "--no-progress"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    for _ in range(600):  # until the first holds the lock
        if (busy / ".spectral-jax.lock").exists():
            break
        time.sleep(0.1)
    code, last, tb, wall, _ = _cli(["run", other, "--out", busy, "--no-progress"])
    out1, err1 = first.communicate()
    row(
        "two runs into one directory at once (second config different)",
        f"second: exit {code} after {wall:.1f} s (process start included): `{last}`; first: exit {first.returncode}, `{out1.strip()}`",
        f"rows in results.csv: {len((busy / 'results.csv').read_text().splitlines()) - 1}",
    )

    # --force and foreign files
    mine = busy / "figures" / "my_own.png"
    mine.write_bytes(b"mine")
    code, last, tb, wall, stdout = _cli(["run", cfg, "--out", busy, "--force", "--no-progress"])
    row(
        "`--force` with the user's own `figures/my_own.png`",
        f"exit {code}: `{stdout.strip()}`",
        f"user file kept: {mine.exists()}",
    )
    fresh = work / "fresh"
    fresh.mkdir()
    (fresh / "report.md").write_text("my report")
    (fresh / "results.csv").write_text("my,csv\n")
    for extra in ((), ("--force",)):
        code, last, tb, wall, _ = _cli(["run", cfg, "--out", fresh, "--no-progress", *extra])
        row(
            f"user's own `report.md`/`results.csv` in `--out` {' '.join(extra)}",
            f"exit {code}: `{last}`",
            f"files: {sorted(p.name for p in fresh.iterdir())}, report kept: {(fresh / 'report.md').read_text() == 'my report'}",
        )
    stale = busy / ".results.json.deadbeef.tmp"
    stale.write_text("left by a SIGKILL")
    meta = json.loads((busy / "run.json").read_text())
    meta["state"], meta["finished"] = "running", None
    (busy / "run.json").write_text(json.dumps(meta))
    code, last, tb, wall, stdout = _cli(["run", cfg, "--out", busy, "--no-progress"])
    state = json.loads((busy / "run.json").read_text())["state"]
    row(
        "rerun after a SIGKILL in the final write (stale `.results.json.*.tmp`, run.json `running`)",
        f"exit {code}: `{stdout.strip()}`",
        f"temp file removed: {not stale.exists()}; run.json state: {state}",
    )

    # -- 5. input files -------------------------------------------------------------------
    good = gzip.compress(b"wavelength,a\n" + b"".join(b"%d,0.5\n" % w for w in range(380, 785, 5)))
    corrupt = work / "corrupt.csv.gz"
    corrupt.write_bytes(good[:20] + bytes(b ^ 0x55 for b in good[20:40]) + good[40:])
    run_case(
        work,
        "gz",
        "corrupt gzip block (`run`)",
        BASE.replace("reflectances: ohta24", f"reflectances: {corrupt}"),
    )
    code, last, tb, wall, _ = _cli(
        ["choose", "--illuminants", "FL2", "--reflectances", corrupt, "--budget", "1"]
    )
    row(
        "corrupt gzip block (`choose`)",
        f"exit {code}{' TRACEBACK' if tb else ''}: `{last}`",
        f"{wall:.1f} s",
    )
    bomb = work / "bomb.csv.gz"
    with gzip.open(bomb, "wb", compresslevel=1) as fh:
        block = b"0" * (1 << 20)
        for _ in range(600):
            fh.write(block)
    run_case(
        work,
        "bomb",
        f"gzip bomb ({bomb.stat().st_size:,} bytes → 600 MiB)",
        BASE.replace("reflectances: ohta24", f"reflectances: {bomb}"),
    )
    long_label = "L" * 150 + " é/?*" + "x" * 150
    run_case(
        work,
        "label",
        "300-character illuminant label with odd characters",
        BASE.replace("  F: [FL2]", f'  "{long_label.replace("/", "|")}": [FL2]'),
    )
    figs = (
        sorted(p.name for p in (work / "out_label" / "figures").glob("*.png"))
        if (work / "out_label").exists()
        else []
    )
    row("… its figure names", f"`{figs}`", f"longest {max(map(len, figs), default=0)} characters")
    binary = work / "binary.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe" * 100)
    code, last, tb, wall, _ = _cli(["run", binary, "--out", work / "o_bin", "--no-progress"])
    row("binary YAML", f"exit {code}{' TRACEBACK' if tb else ''}: `{last}`", f"{wall:.1f} s")
    big = work / "big.yaml"
    with open(big, "w") as fh:
        fh.write(BASE)
        fh.write("# " + "x" * 100 + "\n" * 1)
        fh.write(("#" + "y" * 99 + "\n") * 500_000)
    code, last, tb, wall, _ = _cli(["run", big, "--out", work / "o_big", "--no-progress"])
    row(
        f"50 MB YAML ({big.stat().st_size:,} bytes)",
        f"exit {code}: `{last}`",
        f"{wall:.1f} s (process start included)",
    )
    desc = work / "desc.yaml"
    desc.write_text(BASE.replace("name: h", "name: h\ndescription: " + "d" * 50_000_000))
    code, last, tb, wall, _ = _cli(["run", desc, "--out", work / "o_desc", "--no-progress"])
    row("50 MB `description`", f"exit {code}: `{last}`", f"{wall:.1f} s")
    desc2 = work / "desc2.yaml"
    desc2.write_text(BASE.replace("name: h", "name: h\ndescription: " + "d" * 2_000_000))
    code, last, tb, wall, _ = _cli(["run", desc2, "--out", work / "o_desc", "--no-progress"])
    row(
        "2 MB `description` (file under the 4 MiB config cap)",
        f"exit {code}: `{last}`",
        f"{wall:.1f} s; out dir created: {(work / 'o_desc').exists()}",
    )
    for cands in ("LIN50", "PS8,LIN50"):
        code, last, tb, wall, stdout = _cli(
            [
                "choose",
                "--illuminants",
                "FL2,FL7,FL11",
                "--reflectances",
                "ohta24",
                "--budget",
                "1",
                "--candidates",
                cands,
            ]
        )
        skipped = [l for l in stdout.splitlines() if "dropped" in l]
        row(
            f"`choose --candidates {cands}` on 24 spectra",
            f"exit {code}: stderr `{last}`; stdout `{skipped}`",
            f"{wall:.1f} s",
        )

    # -- 6. chunk / batch_size -------------------------------------------------------------
    means = {}
    for chunk in (64, 7):
        c = work / f"chunk{chunk}.yaml"
        c.write_text(
            BASE.replace("radius: [1.0, 2.0]", "radius: {grid: [0.5, 6.0, 0.05]}")
            + f"chunk: {chunk}\nbatch_size: 50\n"
        )
        _cli(["run", c, "--out", work / f"o_chunk{chunk}", "--no-progress"])
        import csv

        with open(work / f"o_chunk{chunk}" / "results.csv") as fh:
            means[chunk] = [float(r["mean"]) for r in csv.DictReader(fh)]
    diffs = [abs(a - b) for a, b in zip(means[64], means[7], strict=True)]
    row(
        "`chunk: 64` vs `chunk: 7` (111 tent radii, float64)",
        f"max |Δ mean| = {max(diffs):.3g}; equal in {sum(d == 0 for d in diffs)} of {len(diffs)} rows",
        "docs say 'equal to rounding'",
    )
    issue26(work)
    return 0


def _tree(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_bytes() for p in d.rglob("*") if p.is_file()}


def _signal_case(work: Path, name: str, config: str, sig: int, delay: float) -> None:
    import signal as _signal

    cfg = work / f"{name}.yaml"
    cfg.write_text(config)
    out = work / f"out_{name}"
    cmd = [PY, "-m", "spectral_jax.cli", "run", str(cfg), "--out", str(out), "--no-progress"]
    p = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    time.sleep(delay)
    t0 = time.perf_counter()
    p.send_signal(sig)
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
    dt = time.perf_counter() - t0
    state = (
        json.loads((out / "run.json").read_text())["state"]
        if (out / "run.json").exists()
        else "no run.json"
    )
    lock = (out / ".spectral-jax.lock").exists()
    lines = err.strip().splitlines()
    row(
        f"{_signal.Signals(sig).name} after {delay:g} s ({name})",
        f"rc {p.returncode} in {dt:.2f} s; {len(lines)} stderr line(s): `{(lines or [''])[-1][:120]}`",
        f"run.json {state}; lock {'LEFT' if lock else 'released'}",
    )


def issue26(work: Path) -> None:
    """The cases of issue #26 (deletion confined, resume key, signals, blocking files, caps,
    float32 gradients)."""
    import signal as _signal

    print("\n| issue #26 case | what it does now | notes |\n|---|---|---|")
    done = work / "i26_done"
    _cli(["run", _write(work, "i26.yaml", BASE), "--out", done, "--no-progress"])
    outside = work / "i26_outside"
    outside.mkdir()
    (outside / "x.txt").write_text("keep")
    for entry in ("../i26_outside/x.txt", str(outside / "x.txt")):
        d = work / "i26_m"
        shutil.rmtree(d, ignore_errors=True)
        shutil.copytree(done, d)
        m = json.loads((d / ".spectral-jax-manifest.json").read_text())
        m["files"][entry] = None
        (d / ".spectral-jax-manifest.json").write_text(json.dumps(m))
        before = _tree(d)
        code, last, tb, wall, _ = _cli(
            ["run", work / "i26.yaml", "--out", d, "--force", "--no-progress"]
        )
        row(
            f"manifest entry `{entry[-40:]}` + `--force`",
            f"exit {code}{' TRACEBACK' if tb else ''}: `{last[:200]}`",
            f"outside file {'kept' if (outside / 'x.txt').exists() else 'DELETED'}; run dir {'unchanged' if _tree(d) == before else 'CHANGED'}",
        )
    # files a user writes into DIR while a run writes there
    d = work / "i26_during"
    cfg = _write(
        work,
        "i26_slow.yaml",
        BASE.replace("radius: [1.0, 2.0]", "radius: {grid: [0.5, 6.0, 0.01]}"),
    )
    p = subprocess.Popen(
        [PY, "-m", "spectral_jax.cli", "run", str(cfg), "--out", str(d), "--no-progress"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    while not (d / "run.json").exists() and p.poll() is None:
        time.sleep(0.05)
    (d / "my_notes.txt").write_text("notes")
    (d / "analysis").mkdir()
    (d / "analysis" / "keep.csv").write_text("a\n")
    p.wait()
    code, last, tb, wall, _ = _cli(["run", cfg, "--out", d, "--force", "--no-progress"])
    kept = (d / "my_notes.txt").exists() and (d / "analysis" / "keep.csv").exists()
    row(
        "user files written during a run, then `--force`",
        f"exit {code}",
        "user files kept" if kept else "user files DELETED",
    )
    # nested run directories
    x = work / "i26_X"
    _cli(["run", work / "i26.yaml", "--out", x / "sub", "--no-progress"])
    sub = _tree(x / "sub")
    _cli(["run", work / "i26_slow.yaml", "--out", x, "--no-progress"])
    code, last, tb, wall, _ = _cli(
        ["run", work / "i26_slow.yaml", "--out", x, "--force", "--no-progress"]
    )
    row(
        "run into X/sub, another config into X, X `--force`",
        f"exit {code}",
        "X/sub unchanged" if _tree(x / "sub") == sub else "X/sub CHANGED",
    )
    # bench --out
    a_file = work / "i26_file.txt"
    a_file.write_text("mine")
    code, last, tb, wall, _ = _cli(["bench", "--quick", "--out", a_file])
    row(
        "`bench --out EXISTING_FILE`",
        f"exit {code}{' TRACEBACK' if tb else ''}: `{last[:160]}`",
        f"{wall:.1f} s",
    )
    b = work / "i26_bench"
    b.mkdir()
    (b / "report.md").write_text("my report")
    code, last, tb, wall, _ = _cli(["bench", "--quick", "--out", b])
    row(
        "`bench --quick --out D` with the user's D/report.md",
        f"exit {code}: `{last[:160]}`",
        "report.md kept"
        if (b / "report.md").read_text() == "my report"
        else "report.md OVERWRITTEN",
    )
    # resume under the other precision
    r = work / "i26_prec"
    _cli(["run", work / "i26.yaml", "--out", r, "--no-x64", "--no-progress"])
    code, last, tb, wall, _ = _cli(["run", work / "i26.yaml", "--out", r, "--no-progress"])
    row("run under `--no-x64`, rerun without", f"exit {code}: `{last[:200]}`", f"{wall:.1f} s")
    # signals
    for sig, delay in ((_signal.SIGTERM, 0.5), (_signal.SIGINT, 3.0), (_signal.SIGTERM, 6.0)):
        _signal_case(
            work,
            f"i26_sig{delay:g}",
            BASE.replace("radius: [1.0, 2.0]", "radius: {grid: [0.5, 6.0, 0.01]}"),
            sig,
            delay,
        )
    render = "name: r\nilluminants:\n  F: [FL2]\nrender:\n  reflectances: ohta24\n  illuminants: [FL2]\n  products: [interpolants]\n  spp: 262144\n  seeds: [0]\n  representations: [{name: PS16, method: PS, samples: 16}]\n"
    _signal_case(work, "i26_render", render, _signal.SIGTERM, 14.0)
    # blocking and odd input files
    fifo = work / "i26.csv"
    os.mkfifo(fifo)
    (work / "zero.csv").symlink_to("/dev/zero")
    (work / "dir.csv").mkdir()
    (work / "loop.csv").symlink_to(work / "loop.csv")
    for path in (fifo, work / "zero.csv", work / "dir.csv", work / "loop.csv"):
        try:
            code, last, tb, wall, _ = _cli(
                ["choose", "--illuminants", "FL2", "--budget", "1", "--reflectances", path],
                timeout=20,
            )
            row(
                f"`choose --reflectances {path.name or path}`",
                f"exit {code}: `{last[:160]}`",
                f"{wall:.1f} s",
            )
        except subprocess.TimeoutExpired:
            row(f"`choose --reflectances {path.name}`", "HANG (killed after 20 s)", "")
    # caps, schema
    opt = BASE + "optimise:\n  filters: {mitchell: {tune: [b, c]}}\n"
    bomb = 'a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n' + "".join(
        f"{q}: &{q} [{', '.join([f'*{p}'] * 9)}]\n"
        for p, q in zip("abcdefgh", "bcdefghi", strict=True)
    )
    caps = {
        "render `samples: 5000`": render.replace("samples: 16", "samples: 5000"),
        "`chunk: 1000000000`": BASE + "chunk: 1000000000\n",
        "`optimise.starts: 1000000000`": opt + "  starts: 1000000000\n",
        "`optimise.screen: 1000000000`": opt + "  screen: 1000000000\n",
        "`optimise.seed: 1.0e+30`": opt + "  seed: 1.0e+30\n",
        "514-byte alias bomb in `description`": "x: {"
        + bomb.replace("\n", ", ").rstrip(", ")
        + "}\n"
        + BASE.replace("name: h", "name: h\ndescription: *i"),
        "20,000 nested `[`": BASE + "description: " + "[" * 20000 + "]" * 20000 + "\n",
        "5,000-deep block sequence": BASE + "description:\n  " + "- " * 5000 + "x\n",
        "`? [a, b]` as a key": BASE + "? [a, b]\n: 1\n",
        "`samples: 1.0e+300`": BASE.replace("samples: 16", "samples: 1.0e+300"),
    }
    for i, (case, text) in enumerate(caps.items()):
        run_case(work, f"i26_cap{i}", case, text)
    code, last, tb, wall, _ = _cli(
        ["choose", "--illuminants", "FL2", "--budget", "1", "--candidates", "PS99999999"]
    )
    row("`choose --candidates PS99999999`", f"exit {code}: `{last[:160]}`", f"{wall:.1f} s")
    # caps and overflow, Python API
    api = "import numpy as np, spectral_jax as sj\n"
    for case, code_text in {
        "`sj.evaluate('PS', 10**7, …)`": "sj.evaluate('PS', 10**7, ['A'], 'ohta24')",
        "`sj.evaluate('RS', 100000, …)`": "sj.evaluate('RS', 100000, ['A'], 'ohta24')",
        "1e38 float32 reflectances": "sj.evaluate('PS', 8, ['A'], np.full((2, 81), 1e38, np.float32))",
        "1e300 float64 reflectances": "sj.evaluate('PS', 8, ['A'], np.full((2, 81), 1e300))",
        "complex reflectances": "sj.evaluate('PS', 8, ['A'], np.ones((2, 81), complex))",
        "`['A', np.ones(81)]` as illuminants": "sj.evaluate('PS', 8, ['A', np.ones(81)], 'ohta24')",
    }.items():
        api_case(
            case,
            api
            + f"try:\n    {code_text}\n    print('ACCEPTED')\nexcept ValueError as e:\n    print('ValueError:', e)\n",
        )
    api_case(
        "Gaussian r = 2, PS16, FL2, ohta24: d/dα at α = 1e-6, float32 vs float64",
        api
        + "import jax, jax.numpy as jnp\nfrom spectral_jax.evaluation import resolve_illuminants, resolve_reflectances\n"
        "ill = np.asarray(resolve_illuminants(['FL2'])[1]); refl = np.asarray(resolve_reflectances('ohta24')[1])\n"
        "g = lambda dt: float(jax.grad(lambda a: jnp.mean(sj.evaluate('PS', 16, ill.astype(dt), refl.astype(dt), filter={'kind': 'gaussian', 'radius': 2.0, 'alpha': a})))(jnp.asarray(1e-6, dt)))\n"
        "print(f'float32 {g(np.float32):.5f}, float64 {g(np.float64):.5f}')\n",
    )


def _write(work: Path, name: str, text: str) -> Path:
    p = work / name
    p.write_text(text)
    return p


if __name__ == "__main__":
    sys.exit(main())

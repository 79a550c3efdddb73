# ruff: noqa: E501  (case descriptions and API snippets are kept on one line each)
"""Every hostile or careless input of issue #10, run for real; prints a markdown table.

    python experiments/hostile_inputs.py [--work /tmp/hostile]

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
    work = Path(ap.parse_args().work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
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
    return 0


if __name__ == "__main__":
    sys.exit(main())

# ruff: noqa: E501  (case descriptions and API snippets are kept on one line each)
"""Every hostile or careless input of issues #10 and #26, run for real; prints markdown tables.

    python experiments/hostile_inputs.py [--work /tmp/hostile] [--issue26 [--write]]

``--issue26`` runs only issue #26's cases, each judged against the promise (exit status,
one line, no traceback, time, nothing outside ``--out`` touched); ``--write`` also writes
them to docs/hostile.md. Exit 1 if any of them fails.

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
    ap.add_argument(
        "--write",
        action="store_true",
        help="write the issue #26 cases' table to docs/hostile.md (with --issue26)",
    )
    args = ap.parse_args()
    work = Path(args.work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    if args.issue26:
        issue26(work)
        if args.write:
            write_doc(
                ROOT / "docs" / "hostile.md",
                "python experiments/hostile_inputs.py --issue26 --write",
            )
        failed = [c["case"] for c in CASES if not c["ok"]]
        print(f"\n{len(CASES) - len(failed)} of {len(CASES)} cases pass; failing: {failed}")
        return 1 if failed else 0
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


# -- issue #26: every case with a verdict ----------------------------------------------------

#: The promise every refusal keeps: an exit status, one stderr line, no traceback, within
#: this many seconds (process start and JAX import included), nothing outside touched.
#: Judged on the process's CPU seconds (its own work, whatever else the machine runs) and
#: a wall time under :data:`WALL_CAP_S` (a process that waits or hangs uses no CPU); both
#: are shown.
LIMIT_S = 5.0
WALL_CAP_S = 60.0

#: (case, exit status or API outcome, stderr/stdout line, wall and CPU seconds, outside files
#: intact, verdict) of each issue #26 case, in order.
CASES: list[dict] = []


def _run(args, env=None, timeout=120, stdin=None, module="spectral_jax.cli") -> dict:
    """One CLI process (``python -m module``; ``benchmarks`` for ``make bench``'s command):
    exit code, stderr lines, traceback seen, wall and CPU seconds."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    try:
        p = subprocess.run(
            [PY, "-m", module, *map(str, args)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            errors="replace",
            timeout=timeout,
            env=None if env is None else {**os.environ, **env},
        )
        code, err, out = p.returncode, p.stderr, p.stdout
    except subprocess.TimeoutExpired as e:
        code, err, out = "HANG", (e.stderr or b"").decode(errors="replace"), ""
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    lines = [line for line in err.strip().splitlines() if line.strip()]
    return {
        "code": code,
        "lines": lines,
        "tb": "Traceback" in err,
        "wall": wall,
        "cpu": cpu,
        "stdout": out,
    }


class _Outside:
    """Files outside every ``--out``: checked unchanged after each case."""

    def __init__(self, work: Path):
        self.dir = work / "i26_outside"
        self.dir.mkdir(exist_ok=True)
        (self.dir / "x.txt").write_text("keep")
        (self.dir / "sub").mkdir(exist_ok=True)
        (self.dir / "sub" / "y.csv").write_text("a\n1\n")
        self.before = _tree(self.dir)

    def intact(self) -> bool:
        return self.dir.exists() and _tree(self.dir) == self.before


def record(case: str, outcome: str, line: str, wall: float, cpu: float | None, ok: bool, why=""):
    CASES.append(
        {
            "case": case,
            "outcome": outcome,
            "line": line.replace("|", "\\|").replace("\n", " ⏎ ")[:240],
            "wall": wall,
            "cpu": cpu,
            "ok": ok,
            "why": why,
        }
    )
    mark = "pass" if ok else f"FAIL ({why})"
    cpu_text = "" if cpu is None else f", {cpu:.1f} s CPU"
    print(f"| {case} | {outcome} | `{line[:160]}` | {wall:.1f} s{cpu_text} | {mark} |", flush=True)


def cli_case(
    outside: _Outside,
    case: str,
    args,
    codes=(2,),
    env=None,
    extra_ok: bool = True,
    extra_why: str = "",
    lines: int | None = 1,
    limit: float | None = LIMIT_S,
    result: dict | None = None,
) -> dict:
    """Run (or take ``result``), judge by the promise, record."""
    r = result if result is not None else _run(args, env=env)
    why = []
    if r["code"] not in codes:
        why.append(f"exit {r['code']}, want {'/'.join(map(str, codes))}")
    if r["tb"]:
        why.append("traceback")
    if lines is not None and len(r["lines"]) != lines:
        why.append(f"{len(r['lines'])} stderr lines")
    if limit is not None and (r["cpu"] > limit or r["wall"] > WALL_CAP_S):
        why.append(
            f"{r['cpu']:.1f} s CPU, {r['wall']:.1f} s wall (limits {limit:g}, {WALL_CAP_S:g})"
        )
    if not outside.intact():
        why.append("OUTSIDE FILES CHANGED")
    if not extra_ok:
        why.append(extra_why)
    last = r["lines"][-1] if r["lines"] else (r["stdout"].strip().splitlines() or [""])[-1]
    record(case, f"exit {r['code']}", last, r["wall"], r["cpu"], not why, "; ".join(why))
    return r


def config_case(outside, work: Path, name: str, case: str, config: str, codes=(2,), **kw):
    """A config refused (or run) by ``run``: no output directory left when refused."""
    cfg = _write(work, f"{name}.yaml", config)
    out = work / f"out_{name}"
    r = _run(["run", cfg, "--out", out, "--no-progress"])
    left = out.exists() and any(out.iterdir()) if r["code"] == 2 else False
    return cli_case(
        outside,
        case,
        None,
        codes,
        result=r,
        extra_ok=not left,
        extra_why=f"left {sorted(p.name for p in out.iterdir())[:3] if left else ''} in --out",
        **kw,
    )


def api_verdict(outside, case: str, code: str, expect: str, x64: bool = True) -> None:
    """A Python snippet that prints one line; the case passes if the line starts with
    ``expect`` (the snippet catches what it expects) and the process printed no
    traceback."""
    prog = ("import jax; jax.config.update('jax_enable_x64', True)\n" if x64 else "") + code
    t0 = time.perf_counter()
    try:
        p = subprocess.run([PY, "-c", prog], cwd=ROOT, capture_output=True, text=True, timeout=300)
        out, err = p.stdout.strip(), p.stderr
    except subprocess.TimeoutExpired:
        out, err = "HANG", ""
    wall = time.perf_counter() - t0
    line = (out.splitlines() or [""])[-1]
    why = []
    if not line.startswith(expect):
        why.append(f"want `{expect}`")
    if "Traceback" in err or "Traceback" in out:
        why.append("traceback")
    if not outside.intact():
        why.append("OUTSIDE FILES CHANGED")
    record(case, "Python", line, wall, None, not why, "; ".join(why))


def _signal_case(outside, work: Path, name: str, config: str, sig: int, when: str) -> None:
    """SIGINT/SIGTERM at a phase of the run, not after a fixed delay: ``when`` is a time
    after the start (``"0.3"`` s) or ``"run.json"`` (evaluation starting: the directory
    held) or ``"rows"`` (rows written to results.partial.jsonl, mid-evaluation) or
    ``"render"`` (run.json written by a render-only config, then 3 s into rendering). The
    config is far too long to finish first; if it did, the case fails as not exercised."""
    import signal as _signal

    cfg = _write(work, f"{name}.yaml", config)
    out = work / f"out_{name}"
    cmd = [PY, "-m", "spectral_jax.cli", "run", str(cfg), "--out", str(out), "--no-progress"]
    p = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    t_start = time.perf_counter()

    def ready() -> bool:
        if when[0].isdigit():
            return time.perf_counter() - t_start >= float(when)
        if when == "rows":
            part = out / "results.partial.jsonl"
            return part.exists() and part.stat().st_size > 0
        if not (out / "run.json").exists():
            return False
        if when == "render":
            return time.perf_counter() - ready.t_json >= 3.0 if ready.t_json else False
        return True

    ready.t_json = None
    deadline = t_start + 300
    while p.poll() is None and not ready() and time.perf_counter() < deadline:
        if when == "render" and ready.t_json is None and (out / "run.json").exists():
            ready.t_json = time.perf_counter()
        time.sleep(0.005 if when[0].isdigit() else 0.05)
    alive = p.poll() is None
    at = time.perf_counter() - t_start
    caught = _catches(p.pid, sig)
    t0 = time.perf_counter()
    if alive:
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
    lines = [line for line in err.strip().splitlines() if line.strip()]
    want = 128 + sig
    why = []
    if not alive:
        why.append("the run ended before the signal: case not exercised")
    if p.returncode != want:
        why.append(f"rc {p.returncode}, want {want}")
    if dt > 2.0:
        why.append(f"{dt:.2f} s to exit (over 2 s)")
    if len(lines) != 1 or "Traceback" in err:
        why.append(f"{len(lines)} stderr lines")
    if state not in ("interrupted", "no run.json"):
        why.append(f"run.json {state}")
    if lock:
        why.append("lock LEFT")
    if not outside.intact():
        why.append("OUTSIDE FILES CHANGED")
    labels = {
        "rows": "mid-evaluation (rows written)",
        "run.json": "as evaluation starts (run.json written)",
        "render": "3 s into a render",
    }
    label = labels[when] if when in labels else f"{float(when):g} s after the start"
    if not caught and alive:
        why.append("Python had not yet run the package's first line (SIGTERM not caught yet)")
    record(
        f"{_signal.Signals(sig).name} {label}",
        f"rc {p.returncode} after {dt:.2f} s (sent at {at:.1f} s); run.json {state}; lock "
        f"{'LEFT' if lock else 'released'}",
        (lines or [""])[-1],
        dt,
        None,
        not why,
        "; ".join(why),
    )


def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` now (/proc's SigCgt mask; True
    where there is no /proc)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    except OSError:
        pass
    return True


def issue26(work: Path) -> None:
    """The cases of issue #26 (deletion confined, resume key, signals, blocking files, caps,
    float32 gradients, compiled out-of-domain values, XLA_FLAGS), each judged."""
    import signal as _signal

    print(
        "\n| issue #26 case | outcome | last line | wall | verdict |\n|---|---|---|---|---|",
        flush=True,
    )
    outside = _Outside(work)
    done = work / "i26_done"
    _run(["run", _write(work, "i26.yaml", BASE), "--out", done, "--no-progress"], timeout=600)
    for entry in ("../i26_outside/x.txt", str(outside.dir / "x.txt"), "../i26_outside/sub/y.csv"):
        d = work / "i26_m"
        shutil.rmtree(d, ignore_errors=True)
        shutil.copytree(done, d)
        m = json.loads((d / ".spectral-jax-manifest.json").read_text())
        m["files"][entry] = None
        (d / ".spectral-jax-manifest.json").write_text(json.dumps(m))
        before = _tree(d)
        r = _run(["run", work / "i26.yaml", "--out", d, "--force", "--no-progress"])
        cli_case(
            outside,
            f"manifest entry `{entry[-40:]}` + `--force`",
            None,
            result=r,
            extra_ok=_tree(d) == before,
            extra_why="run dir CHANGED",
        )
    # a symlink in the manifest pointing outside
    d = work / "i26_link"
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(done, d)
    (d / "link.txt").symlink_to(outside.dir / "x.txt")
    m = json.loads((d / ".spectral-jax-manifest.json").read_text())
    m["files"]["link.txt"] = None
    (d / ".spectral-jax-manifest.json").write_text(json.dumps(m))
    r = _run(["run", work / "i26.yaml", "--out", d, "--force", "--no-progress"])
    cli_case(outside, "manifest entry a symlink to an outside file + `--force`", None, result=r)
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
    r = _run(["run", cfg, "--out", d, "--force", "--no-progress"], timeout=600)
    kept = (d / "my_notes.txt").exists() and (d / "analysis" / "keep.csv").exists()
    cli_case(
        outside,
        "user files written during a run, then `--force` (a full run: no time limit)",
        None,
        codes=(0,),
        result=r,
        lines=None,
        limit=None,
        extra_ok=kept,
        extra_why="user files DELETED",
    )
    # nested run directories
    x = work / "i26_X"
    _run(["run", work / "i26.yaml", "--out", x / "sub", "--no-progress"], timeout=600)
    sub = _tree(x / "sub")
    _run(["run", work / "i26_slow.yaml", "--out", x, "--no-progress"], timeout=600)
    r = _run(["run", work / "i26_slow.yaml", "--out", x, "--force", "--no-progress"], timeout=600)
    cli_case(
        outside,
        "run into X/sub, another config into X, X `--force` (full runs: no time limit)",
        None,
        codes=(0,),
        result=r,
        lines=None,
        limit=None,
        extra_ok=_tree(x / "sub") == sub,
        extra_why="X/sub CHANGED",
    )
    # make bench's --out (python -m benchmarks)
    a_file = work / "i26_file.txt"
    a_file.write_text("mine")
    r = _run(["--quick", "--out", a_file], module="benchmarks")
    cli_case(outside, "`python -m benchmarks --out EXISTING_FILE`", None, result=r)
    b = work / "i26_bench"
    b.mkdir()
    (b / "report.md").write_text("my report")
    r = _run(["--quick", "--out", b], module="benchmarks")
    cli_case(
        outside,
        "`python -m benchmarks --quick --out D` with the user's D/report.md",
        None,
        result=r,
        extra_ok=(b / "report.md").read_text() == "my report",
        extra_why="report.md OVERWRITTEN",
    )
    # resume under the other precision, both ways
    for first, second, label in (
        (["--no-x64"], [], "run under `--no-x64`, rerun without"),
        ([], ["--no-x64"], "run in float64, rerun under `--no-x64`"),
    ):
        r_dir = work / f"i26_prec{len(first)}"
        _run(["run", work / "i26.yaml", "--out", r_dir, "--no-progress", *first], timeout=600)
        before = _tree(r_dir)
        r = _run(["run", work / "i26.yaml", "--out", r_dir, "--no-progress", *second])
        cli_case(
            outside,
            label,
            None,
            result=r,
            extra_ok=_tree(r_dir) == before,
            extra_why="run dir CHANGED",
        )
    # signals at each phase (a run far too long to finish first)
    long_run = BASE.replace("radius: [1.0, 2.0]", "radius: {grid: [0.5, 6.0, 0.001]}")
    for sig, when in (
        (_signal.SIGTERM, "0.3"),
        (_signal.SIGINT, "0.6"),
        (_signal.SIGTERM, "1.0"),
        (_signal.SIGTERM, "run.json"),
        (_signal.SIGINT, "run.json"),
        (_signal.SIGTERM, "rows"),
        (_signal.SIGINT, "rows"),
    ):
        _signal_case(outside, work, f"i26_sig_{sig}_{when}", long_run, sig, when)
    render = "name: r\nilluminants:\n  F: [FL2]\nrender:\n  reflectances: ohta24\n  illuminants: [FL2]\n  products: [interpolants]\n  spp: 262144\n  seeds: [0]\n  representations: [{name: PS16, method: PS, samples: 16}]\n"
    _signal_case(outside, work, "i26_render", render, _signal.SIGTERM, "render")
    # blocking and odd input files
    fifo = work / "i26.csv"
    os.mkfifo(fifo)
    (work / "zero.csv").symlink_to("/dev/zero")
    (work / "dir.csv").mkdir()
    (work / "loop.csv").symlink_to(work / "loop.csv")
    for path in (fifo, work / "zero.csv", work / "dir.csv", work / "loop.csv"):
        cli_case(
            outside,
            f"`choose --reflectances {path.name}` ({'FIFO' if path == fifo else path.name})",
            ["choose", "--illuminants", "FL2", "--budget", "1", "--reflectances", path],
        )

    # CSV spectra: a NUL in a name, wavelengths shifted off the nodes
    def _spectra_csv(path: Path, shift: float, names: list[str]) -> Path:
        rows = [",".join(["nm", *names])]
        rows += [",".join([repr(380.0 + 5 * i + shift)] + ["0.5"] * len(names)) for i in range(81)]
        path.write_text("\n".join(rows) + "\n")
        return path

    for i, (case, shift, names, codes) in enumerate(
        (
            ("CSV reflectance name with a NUL byte", 0.0, ["a\x00b", "c"], (2,)),
            ("CSV wavelengths shifted by 1e-5 nm (off the nodes)", 1e-5, ["a", "b"], (2,)),
        )
    ):
        csv_path = _spectra_csv(work / f"i26_csv{i}.csv", shift, names)
        config_case(
            outside,
            work,
            f"i26_csv{i}",
            case,
            BASE.replace("reflectances: ohta24", f"reflectances: {csv_path}"),
            codes,
        )
    shifted = _spectra_csv(work / "i26_csv_ok.csv", 1e-7, ["a", "b"])
    cfg = _write(
        work, "i26_csv_ok.yaml", BASE.replace("reflectances: ohta24", f"reflectances: {shifted}")
    )
    r = _run(["run", cfg, "--out", work / "out_i26_csv_ok", "--no-progress"], timeout=600)
    cli_case(
        outside,
        "CSV wavelengths shifted by 1e-7 nm (within the node tolerance: runs; no time limit)",
        None,
        codes=(0,),
        result=r,
        lines=None,
        limit=None,
    )
    # configs that cannot run: refused at validation (no run.json), by key path
    nan_csv = work / "i26_nan.csv"
    nan_csv.write_text(
        "nm,a,b\n" + "".join(f"{w},0.5,{'nan' if w == 500 else 0.4}\n" for w in range(380, 781, 5))
    )
    opt_grid = (
        BASE.split("scenarios:")[0]
        + "optimise:\n  samples: 8\n  solvers: [grid]\n  heatmap: false\n"
    )
    for i, (case, text) in enumerate(
        {
            "`tune: [b]` without radius": opt_grid
            + "  filters: {mitchell: {tune: [b]}}\n  grid: {b: [-1, 1, 1]}\n",
            "bounds that exclude every grid point": opt_grid
            + "  filters: {mitchell: {tune: [radius, b], bounds: {b: [5, 6]}}}\n  grid: {extent: [3, 5, 2], b: [-1, 1, 1]}\n",
            "render CSV with NaN": render.replace(
                "reflectances: ohta24", f"reflectances: {nan_csv}"
            ),
            "`generalise.test` CSV with NaN": opt_grid
            + f"  filters: {{tent: {{tune: [radius]}}}}\n  grid: {{extent: [3, 5, 2]}}\n  generalise: {{train: ohta24, test: [{nan_csv}]}}\n",
        }.items()
    ):
        config_case(outside, work, f"i26_v{i}", case, text)
    # a full disk while results.json is written (os.fsync fails from then on)
    disk = work / "i26_full"
    api_verdict(
        outside,
        "disk full while writing results.json (exit 2, run.json failed, no temp/lock, rerun 0)",
        "import contextlib, errno, io, json, os, tempfile\nfrom pathlib import Path\nfrom spectral_jax.cli import main\n"
        "full, mk, fs = [False], tempfile.mkstemp, os.fsync\n"
        "def mkstemp(*a, **k):\n    full[0] |= str(k.get('prefix', '')).startswith('.results.json.')\n    return mk(*a, **k)\n"
        "def fsync(fd):\n    if full[0]:\n        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))\n    return fs(fd)\n"
        "tempfile.mkstemp, os.fsync = mkstemp, fsync\n"
        f"cfg = Path({str(work / 'i26.yaml')!r}); out = Path({str(disk)!r})\n"
        "err = io.StringIO()\nwith contextlib.redirect_stderr(err):\n    code = main(['run', str(cfg), '--out', str(out), '--no-progress'])\n"
        "tempfile.mkstemp, os.fsync = mk, fs\n"
        "state = json.loads((out / 'run.json').read_text())['state']\n"
        "left = sorted(p.name for p in out.iterdir() if p.name.endswith(('.tmp', '.lock')))\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    again = main(['run', str(cfg), '--out', str(out), '--no-progress'])\n"
        "ok = code == 2 and state == 'failed' and not left and again == 0 and err.getvalue().strip().count(chr(10)) == 0\n"
        "print(('ok: ' if ok else 'WRONG: ') + f'exit {code}: {err.getvalue().strip()} / run.json {state}; temp/lock files left: {left}; rerun exit {again}')\n",
        "ok: ",
    )
    # caps, schema
    opt = BASE + "optimise:\n  filters: {mitchell: {}}\n"
    bomb = 'a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n' + "".join(
        f"{q}: &{q} [{', '.join([f'*{p}'] * 9)}]\n"
        for p, q in zip("abcdefgh", "bcdefghi", strict=True)
    )
    bomb_map = "x: {" + bomb.replace("\n", ", ").rstrip(", ") + "}\n"
    caps = {
        "render `samples: 5000`": render.replace("samples: 16", "samples: 5000"),
        "`chunk: 1000000000`": BASE + "chunk: 1000000000\n",
        "`optimise.starts: 1000000000`": opt + "  starts: 1000000000\n",
        "`optimise.screen: 1000000000`": opt + "  screen: 1000000000\n",
        "`optimise.seed: 1.0e+30`": opt + "  seed: 1.0e+30\n",
        "514-byte alias bomb in `description`": bomb_map
        + BASE.replace("name: h", "name: h\ndescription: *i"),
        "alias bomb in `reflectances`": bomb_map
        + BASE.replace("reflectances: ohta24", "reflectances: *i"),
        "alias bomb in `radius: {grid: …}`": bomb_map
        + BASE.replace("radius: [1.0, 2.0]", "radius: {grid: *i}"),
        "20,000 nested `[`": BASE + "description: " + "[" * 20000 + "]" * 20000 + "\n",
        "5,000-deep block sequence": BASE + "description:\n  " + "- " * 5000 + "x\n",
        "5,000-deep flow mapping": BASE + "description: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n",
        "`? [a, b]` as a key": BASE + "? [a, b]\n: 1\n",
        "`samples: 1.0e+300`": BASE.replace("samples: 16", "samples: 1.0e+300"),
        "`samples: 1e300`": BASE.replace("samples: 16", "samples: 1e300"),
        "`samples: -10**300` (an int)": BASE.replace("samples: 16", "samples: -1" + "0" * 300),
        "`optimise.seed: 10**300` (an int)": opt + "  seed: 1" + "0" * 300 + "\n",
        "`bounds: {b: [0, 10**300]}` (an int)": BASE
        + "optimise:\n  filters: {mitchell: {tune: [radius, b], bounds: {b: [0, 1"
        + "0" * 300
        + "]}}}\n",
        "`chunk:` a 5,000-digit integer": BASE + "chunk: " + "9" * 5000 + "\n",
        "`radius: True` (scenario)": BASE.replace("radius: [1.0, 2.0]", "radius: True"),
        "`radius: True` (render)": render.replace(
            "samples: 16}", "samples: 16, filter: {kind: tent, radius: True}}"
        ),
        "`radius: 1_0`": BASE.replace("radius: [1.0, 2.0]", "radius: 1_0"),
        "`samples: 1_6`": BASE.replace("samples: 16", "samples: 1_6"),
        "`radius: 1:30` (YAML 1.1 sexagesimal)": BASE.replace("radius: [1.0, 2.0]", "radius: 1:30"),
    }
    for i, (case, text) in enumerate(caps.items()):
        config_case(outside, work, f"i26_cap{i}", case, text)
    merge = BASE.replace("  - name: s\n", "  - &s\n    name: s\n") + "  - <<: *s\n    name: s2\n"
    r = _run(
        ["run", _write(work, "i26_merge.yaml", merge), "--out", work / "o_merge", "--no-progress"],
        timeout=600,
    )
    cli_case(
        outside,
        "merge key `<<: *anchor` (runs; no time limit)",
        None,
        codes=(0,),
        result=r,
        lines=None,
        limit=None,
    )
    for case, args in (
        ("`choose --candidates PS99999999`", ["--candidates", "PS99999999"]),
        ("`choose --candidates RS100000`", ["--candidates", "RS100000"]),
    ):
        cli_case(outside, case, ["choose", "--illuminants", "FL2", "--budget", "1", *args])
    cli_case(
        outside,
        "`--limit config_bytes=1e300` (a cap raised beyond any file: accepted, runs; no limit)",
        ["run", work / "i26.yaml", "--out", work / "o_lim", "--limit", "config_bytes=1e300"],
        codes=(0,),
        lines=None,
        limit=None,
    )
    cli_case(
        outside,
        "`--limit scenarios=0.5`",
        ["run", work / "i26.yaml", "--out", work / "o_lim", "--limit", "scenarios=0.5"],
    )
    # the environment: a backend that does not exist, flags XLA aborts on
    for case, env in (
        ("`JAX_PLATFORMS=tpu`", {"JAX_PLATFORMS": "tpu"}),
        ("`XLA_FLAGS=--no_such_flag=1`", {"XLA_FLAGS": "--no_such_flag=1"}),
        ("`XLA_FLAGS=garbage` (no dashes)", {"XLA_FLAGS": "garbage"}),
        (
            "`XLA_FLAGS=--xla_cpu_prefer_vector_width=abc` (a bad value)",
            {"XLA_FLAGS": "--xla_cpu_prefer_vector_width=abc"},
        ),
    ):
        out = work / "o_env"
        r = _run(["run", work / "i26.yaml", "--out", out, "--no-progress"], env=env)
        cli_case(
            outside,
            case,
            None,
            result=r,
            extra_ok=not out.exists(),
            extra_why="--out created",
        )
    # caps and overflow, Python API
    api = "import numpy as np, spectral_jax as sj\n"
    for case, code_text in {
        "`sj.evaluate('PS', 10**7, …)`": "sj.evaluate('PS', 10**7, ['A'], 'ohta24')",
        "`sj.evaluate('RS', 100000, …)`": "sj.evaluate('RS', 100000, ['A'], 'ohta24')",
        "1e38 float32 reflectances": "sj.evaluate('PS', 8, ['A'], np.full((2, 81), 1e38, np.float32))",
        "1e300 float64 reflectances": "sj.evaluate('PS', 8, ['A'], np.full((2, 81), 1e300))",
        "1e38 float32 illuminant": "sj.evaluate('PS', 8, np.full((1, 81), 1e38, np.float32), 'ohta24')",
        "complex reflectances": "sj.evaluate('PS', 8, ['A'], np.ones((2, 81), complex))",
        "object-array reflectances": "sj.evaluate('PS', 8, ['A'], np.ones((2, 81), object))",
        "`['A', np.ones(81)]` as illuminants": "sj.evaluate('PS', 8, ['A', np.ones(81)], 'ohta24')",
        "string `b: '0.3'`": "sj.evaluate('PS', 8, ['A'], 'ohta24', filter={'kind': 'mitchell', 'radius': 2.0, 'b': '0.3'})",
        "string `radius: '2.0'`": "sj.evaluate('PS', 8, ['A'], 'ohta24', filter={'kind': 'tent', 'radius': '2.0'})",
        "complex radius": "sj.evaluate('PS', 8, ['A'], 'ohta24', filter={'kind': 'tent', 'radius': 2 + 1j})",
        "object-array radius": "sj.evaluate('PS', 8, ['A'], 'ohta24', filter={'kind': 'tent', 'radius': np.array(2.0, dtype=object)})",
        "2-D radius": "sj.evaluate('PS', 8, ['A'], 'ohta24', filter={'kind': 'tent', 'radius': np.ones((2, 2))})",
        "`Evaluator.batch` with a string array": "sj.Evaluator(sj.representation('PS', 8, filter='tent'), ['FL2'], 'ohta24').batch({'radius': np.array(['2.0'])})",
        "`Evaluator.batch` with empty arrays": "sj.Evaluator(sj.representation('PS', 8, filter='tent'), ['FL2'], 'ohta24').batch({'radius': np.array([])})",
        "`Evaluator.batch` with a 2-D radius": "sj.Evaluator(sj.representation('PS', 8, filter='tent'), ['FL2'], 'ohta24').batch({'radius': np.ones((2, 2))})",
        "`Evaluator.delta_e` at radius −1 (eager)": "sj.Evaluator(sj.representation('PS', 8, filter='tent'), ['FL2'], 'ohta24').delta_e({'radius': -1.0})",
        "`sj.evaluate` at Mitchell b = 3, c = 1, extent 3 (a support that cancels)": "sj.evaluate('PS', 16, ['FL2'], 'ohta24', filter={'kind': 'mitchell', 'extent': 3, 'b': 3.0, 'c': 1.0})",
    }.items():
        api_verdict(
            outside,
            case,
            api
            + f"try:\n    {code_text}\n    print('ACCEPTED')\nexcept ValueError as e:\n    print('ValueError:', e)\n",
            "ValueError:",
        )
    # out of domain under transforms: eager grad a ValueError; jit/vmap NaN and one warning
    api_verdict(
        outside,
        "`jax.grad` of `sj.evaluate` at radius −1",
        api + "import jax, jax.numpy as jnp\n"
        "f = lambda r: jnp.mean(sj.evaluate('PS', 8, ['A'], 'ohta24', filter={'kind': 'tent', 'radius': r}))\n"
        "try:\n    jax.grad(f)(-1.0)\n    print('ACCEPTED')\nexcept ValueError as e:\n    print('ValueError:', e)\n",
        "ValueError:",
    )
    nan_rule = (
        api + "import io, contextlib, warnings, jax, jax.numpy as jnp\n"
        "f = lambda r: jnp.mean(sj.evaluate('PS', 8, ['A'], 'ohta24', filter={{'kind': 'tent', 'radius': r}}))\n"
        "err = io.StringIO()\n"
        "with contextlib.redirect_stderr(err):\n"
        "    v, g = {call}\n"
        "    v, g = np.asarray(v), np.asarray(g)\n"
        "lines = [l for l in err.getvalue().splitlines() if l.strip()]\n"
        "ok = np.all(np.isnan(v[{bad}])) and np.all(np.isnan(g[{bad}])) and len(lines) == 1 and 'FilterDomainWarning' in lines[0] and 'radius=' in lines[0]\n"
        "print(('NaN value and gradient; 1 line: ' if ok else f'WRONG: v={{v}} g={{g}} {{len(lines)}} lines: ') + ' / '.join(lines)[:300])\n"
    )
    for case, call, bad in (
        (
            "`jax.jit(jax.value_and_grad(f))` at radius −1",
            "jax.jit(jax.value_and_grad(f))(-1.0)",
            "...",
        ),
        (
            "`jax.vmap(jax.value_and_grad(f))` at radii [2, −1, 40]",
            "jax.vmap(jax.value_and_grad(f))(jnp.array([2.0, -1.0, 40.0]))",
            "1:",
        ),
        (
            "`jax.grad(jax.jit(f))` at radius 40",
            "(jax.jit(f)(40.0), jax.grad(jax.jit(f))(40.0))",
            "...",
        ),
    ):
        api_verdict(
            outside, case, nan_rule.format(call=call, bad=bad), "NaN value and gradient; 1 line: "
        )
    grad_cmp = (
        api
        + "import jax, jax.numpy as jnp\nfrom spectral_jax.evaluation import resolve_illuminants, resolve_reflectances\n"
        "ill = np.asarray(resolve_illuminants(['FL2'])[1]); refl = np.asarray(resolve_reflectances('ohta24')[1])\n"
        "def g(dt, f, name, x):\n"
        "    def loss(v):\n"
        "        return jnp.mean(sj.evaluate('PS', 16, ill.astype(dt), refl.astype(dt), filter={{**f, name: v}}))\n"
        "    return float(jax.grad(loss)(jnp.asarray(x, dt)))\n"
        "a, b = g(np.float32, {f}, {name!r}, {x}), g(np.float64, {f}, {name!r}, {x})\n"
        "rel = abs(a - b) / abs(b)\n"
        "print(('within 1e-2: ' if rel <= 1e-2 else 'OFF: ') + f'float32 {{a:.5f}}, float64 {{b:.5f}}, relative gap {{rel:.2e}}')\n"
    )
    for case, f, name, x in (
        (
            "Gaussian r = 2, PS16, FL2, ohta24: d/dα at α = 1e-6, float32 vs float64",
            "{'kind': 'gaussian', 'radius': 2.0}",
            "alpha",
            1e-6,
        ),
        (
            "Gaussian r = 2: d/dα at α = 1e-5, float32 vs float64",
            "{'kind': 'gaussian', 'radius': 2.0}",
            "alpha",
            1e-5,
        ),
        (
            "Mitchell extent 3, c = 1: d/db at b = 2.95 (edge of the documented float32 domain)",
            "{'kind': 'mitchell', 'extent': 3, 'c': 1.0}",
            "b",
            2.95,
        ),
    ):
        api_verdict(outside, case, grad_cmp.format(f=f, name=name, x=x), "within 1e-2: ")


def write_doc(path: Path, command: str) -> None:
    """docs/hostile.md from :data:`CASES` (generated: regenerate, do not edit)."""
    import platform

    passed = sum(c["ok"] for c in CASES)
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    lines = [
        "# Hostile inputs (issue #26)",
        "",
        f"Generated by `{command}` — do not edit; rerun it. Each case runs for real (the CLI in",
        "a subprocess, API snippets in their own process). The promise judged: the expected exit",
        "status (2 for a refusal, 130/143 for SIGINT/SIGTERM, 0 where the input is valid), one",
        f"stderr line and no traceback, within {LIMIT_S:g} s (process start and the JAX import",
        f"included; judged on the process's CPU seconds, with its wall time under {WALL_CAP_S:g} s:",
        "this machine is shared, and a process that waits or hangs uses no CPU, so both are",
        "shown; signals: exit within 2 s of the signal, wall clock), no output directory left by a",
        "refusal, and files outside every `--out` (a sentinel directory, checked after every",
        "case) unchanged. API cases pass when their one line is the expected outcome (a",
        "`ValueError`, or the documented NaN rule with one `FilterDomainWarning` line); they",
        "are not timed (several compile a program: their wall times are shown).",
        "",
        f"**{passed} of {len(CASES)} cases pass**"
        f" ({sum(c['wall'] <= LIMIT_S for c in CASES)} within {LIMIT_S:g} s of wall time too)."
        f" Machine: {platform.machine()}, "
        f"{os.cpu_count()} CPUs"
        + (f", load average {load[0]:.1f} at the end (shared with other work)" if load else "")
        + "; wall times include waiting for the CPU.",
        "",
        "| case | outcome | last line | wall | verdict |",
        "|---|---|---|---|---|",
    ]
    for c in CASES:
        cpu = "" if c["cpu"] is None else f" ({c['cpu']:.1f} s CPU)"
        verdict = "pass" if c["ok"] else f"**FAIL**: {c['why']}"
        lines.append(
            f"| {c['case']} | {c['outcome']} | `{c['line']}` | {c['wall']:.1f} s{cpu} | {verdict} |"
        )
    path.write_text("\n".join(lines) + "\n")


def _write(work: Path, name: str, text: str) -> Path:
    p = work / name
    p.write_text(text)
    return p


if __name__ == "__main__":
    sys.exit(main())

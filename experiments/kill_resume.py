"""Interruption safety: SIGKILL a study run at random moments, rerun, compare.

    python experiments/kill_resume.py [--config configs/thesis_filters.yaml] [--kills 20]
                                      [--work runs/kill_resume] [--seed 0]

1. An uninterrupted run into WORK/base (in the background, timed).
2. Into WORK/killed: start ``spectral-jax run``, SIGKILL it after a random delay (uniform in
   [1 s, ``--max-delay``], default 60 % of the first attempt's measured length once known),
   repeat until ``--kills`` kills have landed on a live process, then rerun to completion.
3. Compare: results.csv cell by cell except ``wall_s`` (exactly, and the largest absolute
   difference of numeric cells), optimise.csv and render.csv likewise, no temp files left,
   no lock file, run.json ``state: finished``.

Prints a summary; exit 1 if the results differ.
"""

from __future__ import annotations

import argparse
import csv
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cmd(config: Path, out: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "spectral_jax.cli",
        "run",
        str(config),
        "--out",
        str(out),
        "--no-progress",
    ]


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8") if path.exists() else ""


def _count(path: Path) -> int:
    if not path.exists():
        return 0
    with open(path, "rb") as fh:
        return sum(1 for _ in fh)


def _rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


#: Columns that time the run rather than describe its result.
TIMING_COLUMNS = ("wall_s", "compile_s")


def compare(a: Path, b: Path, name: str) -> tuple[int, int, float]:
    """(rows, differing cells, max |numeric difference|) of ``name`` in two run dirs."""
    ra, rb = _rows(a / name), _rows(b / name)
    if len(ra) != len(rb):
        return len(ra), -1, float("inf")
    diff, worst = 0, 0.0
    for x, y in zip(ra, rb, strict=True):
        for k in x:
            if k in TIMING_COLUMNS or x[k] == y.get(k):
                continue
            diff += 1
            try:
                worst = max(worst, abs(float(x[k]) - float(y[k])))
            except (TypeError, ValueError):
                worst = float("inf")
    return len(ra), diff, worst


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=str(ROOT / "configs/thesis_filters.yaml"))
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--work", default=str(ROOT / "runs/kill_resume"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-delay", type=float, default=None)
    ap.add_argument(
        "--late", type=int, default=3, help="kills landed after evaluation (final writes)"
    )
    ap.add_argument("--reuse-base", action="store_true", help="keep a finished WORK/base")
    ap.add_argument(
        "--signal",
        choices=("KILL", "INT", "TERM", "mixed"),
        default="KILL",
        help="what each interruption sends (mixed: SIGINT or SIGTERM at random); INT/TERM "
        "must end the run within 2 s with 130/143 and run.json 'interrupted'",
    )
    args = ap.parse_args()
    rng = random.Random(args.seed)
    config, work = Path(args.config).resolve(), Path(args.work)
    base, killed = work / "base", work / "killed"
    reuse = args.reuse_base and '"state": "finished"' in _text(base / "run.json")
    for d in (killed,) if reuse else (base, killed):
        shutil.rmtree(d, ignore_errors=True)
    work.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    base_proc = subprocess.Popen(
        ["true"] if reuse else _cmd(config, base),
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    kills, attempts, delays, codes, graceful = 0, 0, [], [], []
    max_delay = args.max_delay
    while kills < args.kills:
        attempts += 1
        delay = rng.uniform(1.0, max_delay or 60.0)
        p = subprocess.Popen(
            _cmd(config, killed), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        started = time.perf_counter()
        if kills >= args.kills - args.late:  # land in the final writes: after evaluation
            base_records = _count(base / "results.partial.jsonl")
            while p.poll() is None and _count(killed / "results.partial.jsonl") < base_records:
                time.sleep(0.5)
            delay = rng.uniform(0.0, 20.0)
        try:
            code = p.wait(timeout=delay)
            codes.append(code)  # finished (or failed) before the kill
            if code == 0:
                break  # completed: nothing left to interrupt
        except subprocess.TimeoutExpired:
            name = args.signal if args.signal != "mixed" else rng.choice(("INT", "TERM"))
            sig = getattr(signal, f"SIG{name}")
            t_sig = time.perf_counter()
            p.send_signal(sig)
            try:
                rc = p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                rc = p.wait()
            if sig != signal.SIGKILL:
                meta = _text(killed / "run.json")
                ok = rc == 128 + sig and time.perf_counter() - t_sig < 2.0
                ok = ok and ('"interrupted"' in meta or not meta)
                ok = ok and not (killed / ".spectral-jax.lock").exists()
                graceful.append((name, rc, round(time.perf_counter() - t_sig, 2), ok))
            kills += 1
            delays.append(round(time.perf_counter() - started, 1))
        if max_delay is None and base_proc.poll() is not None:
            max_delay = 0.6 * (time.perf_counter() - t0)
    t_final = time.perf_counter()
    final = subprocess.run(_cmd(config, killed), cwd=ROOT, capture_output=True, text=True)
    final_s = time.perf_counter() - t_final
    base_err = base_proc.communicate()[1]
    base_s = time.perf_counter() - t0 if base_proc.returncode is None else None

    leftovers = [str(p.relative_to(killed)) for p in killed.rglob("*.tmp")]
    lock = (killed / ".spectral-jax.lock").exists()
    import json

    state = (
        json.loads((killed / "run.json").read_text())["state"]
        if (killed / "run.json").exists()
        else None
    )
    n, diff, worst = compare(base, killed, "results.csv")
    on, odiff, oworst = compare(base, killed, "optimise.csv")
    rn, rdiff, rworst = compare(base, killed, "render.csv")
    print(
        f"config: {config.relative_to(ROOT)}; kills landed: {kills} (attempts {attempts}); "
        f"kill delays (s): {delays}"
    )
    print(f"exit codes of attempts that ended before their kill: {codes}")
    if graceful:
        print(f"signals (name, rc, seconds to exit, ok): {graceful}")
    print(
        f"baseline exit {base_proc.returncode}"
        f"{(' ' + base_err.strip()[-200:]) if base_proc.returncode else ''}; "
        f"final rerun exit {final.returncode} in {final_s:.0f} s: {final.stdout.strip()[-200:]}"
    )
    print(
        f"results.csv: {n} rows, {diff} differing cells (wall_s, compile_s excluded), "
        f"max |Δ| = {worst:g}"
    )
    if on:
        print(f"optimise.csv: {on} rows, {odiff} differing cells, max |Δ| = {oworst:g}")
    if rn:
        print(f"render.csv: {rn} rows, {rdiff} differing cells, max |Δ| = {rworst:g}")
    print(
        f"temp files left: {leftovers or 'none'}; lock file left: {lock}; run.json state: {state}"
    )
    del base_s
    # a render-only config writes no results.csv rows: its render.csv is what must be equal
    ok = final.returncode == 0 and base_proc.returncode == 0 and n + on + rn > 0
    ok = ok and diff in (0,) and odiff in (0,) and rdiff in (0,)
    ok = ok and not leftovers and not lock and state == "finished"
    ok = ok and all(g[-1] for g in graceful)
    print("RESULT:", "equal to an uninterrupted run" if ok else "DIFFERENT / FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

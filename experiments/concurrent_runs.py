"""Two runs into one directory at once: the second is refused at once, the first completes.

    python experiments/concurrent_runs.py [--work /tmp/concurrent]

The first run is made long (PS-N for 30 values of N: one compile each); the second (a
different config) starts once the first holds the lock. Prints both exit codes, the
second's message and wall time, whether the first was still running when the second was
refused, and whether the first's results are its own (no rows of the second).
"""

from __future__ import annotations

import argparse
import csv
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIRST = """\
name: first
reflectances: ohta24
illuminants: {F: [FL2, FL7, FL11]}
scenarios:
  - name: long
    method: PS
    samples: {grid: [4, 33, 1]}
    filter: {kind: tent, radius: [1.0, 2.0]}
"""
SECOND = (
    FIRST.replace("name: first", "name: second")
    .replace("name: long", "name: other")
    .replace("[1.0, 2.0]", "[1.5]")
)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default="/tmp/concurrent")
    work = Path(ap.parse_args().work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    (work / "first.yaml").write_text(FIRST)
    (work / "second.yaml").write_text(SECOND)
    out = work / "out"

    def cmd(name):
        return [
            sys.executable,
            "-m",
            "spectral_jax.cli",
            "run",
            str(work / f"{name}.yaml"),
            "--out",
            str(out),
            "--no-progress",
        ]

    first = subprocess.Popen(
        cmd("first"), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    while not (out / ".spectral-jax.lock").exists() and first.poll() is None:
        time.sleep(0.1)
    t0 = time.perf_counter()
    second = subprocess.run(cmd("second"), cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    first_running = first.poll() is None
    # the refusal itself, without the process start: time a run_study call in-process
    sys.path.insert(0, str(ROOT))
    from spectral_jax.study import RunDirError, run_study

    t1 = time.perf_counter()
    try:
        run_study(work / "second.yaml", out, progress=False)
        refused = "NOT refused"
    except RunDirError as e:
        refused = f"RunDirError after {time.perf_counter() - t1:.2f} s: {e}"
    still = first.poll() is None
    out1, err1 = first.communicate()
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = {r["name"].split("/")[0] for r in rows}
    print(
        f"second run: exit {second.returncode} after {wall:.1f} s (process start included): "
        f"{second.stderr.strip().splitlines()[-1]}"
    )
    print(f"first still running when the second was refused: {first_running}")
    print(f"in-process second attempt while the first ran ({still}): {refused}")
    print(f"first run: exit {first.returncode}: {out1.strip()}")
    print(f"first's results.csv: {len(rows)} rows, scenario names {sorted(names)}")
    ok = (
        second.returncode == 2 and first_running and first.returncode == 0 and names == {"long"}
    )  # no rows of the second
    print("RESULT:", "second refused at once, first completed" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

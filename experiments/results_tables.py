"""The quickstart's optimise table and the evaluator's throughput in ``docs/results.md``,
written from a run's own files (so the numbers there come from a command, not a hand).

    spectral-jax run configs/quickstart.yaml --out /tmp/qs
    python -m benchmarks --quick --only numpy_vs_jax --out /tmp/bench   # make bench's code
    python experiments/results_tables.py --quickstart /tmp/qs --bench /tmp/bench --write

Without ``--write`` the two markdown blocks are printed.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results.md"


def _git() -> str:
    out = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    )
    return out.stdout.strip() or "unknown"


def _stamp(path: Path) -> str:
    t = datetime.datetime.fromtimestamp(path.stat().st_mtime, datetime.UTC)
    return t.strftime("%Y-%m-%d %H:%M UTC")


def quickstart_block(run: Path) -> str:
    """The quickstart's solvers side by side, from ``run/optimise.csv``."""
    rows = list(csv.DictReader(open(run / "optimise.csv", newline="", encoding="utf-8")))
    meta = json.loads((run / "run.json").read_text(encoding="utf-8"))
    table: dict[tuple[str, str], dict[str, tuple[float, int]]] = {}
    for r in rows:
        target = f"{r['label']}: {r['illuminants']}"
        table.setdefault((target, r["solver"]), {})[r["filter"]] = (
            float(r["mean"]),
            int(r["evaluations"]),
        )
    kinds = list(dict.fromkeys(r["filter"] for r in rows))
    head = "| target | solver | " + " | ".join(f"{k} mean | evaluations" for k in kinds) + " |"
    lines = [
        f"PS16, per illuminant class, from `spectral-jax run configs/quickstart.yaml --out DIR` "
        f"(`optimise.csv` of a run finished {_stamp(run / 'optimise.csv')}, git {_git()}, "
        f"{meta.get('machine', {}).get('cpu_count', 2)}-core CPU, "
        f"{'float64' if meta.get('x64', True) else 'float32'}); the grid is the thesis's "
        "resolution (extents 3…21, b/c step 0.2, τ step 0.05):",
        "",
        head,
        "|" + "---|" * (2 + 2 * len(kinds)),
    ]
    for (target, solver), cells in table.items():
        vals = " | ".join(
            f"{cells[k][0]:.4f} | {cells[k][1]}" if k in cells else "— | —" for k in kinds
        )
        lines.append(f"| {target} | {solver} | {vals} |")
    return "\n".join(lines)


def bench_block(out: Path) -> str:
    """Section 1–2 of a ``make bench`` (``python -m benchmarks``) run, from ``out/bench.json``."""
    d = json.loads((out / "bench.json").read_text(encoding="utf-8"))
    nj, m = d["numpy_vs_jax"], d["machine"]
    gap = nj["f32_f64"]
    load = "/".join(f"{x:.1f}" for x in m["loadavg_1_5_15"])
    return "\n".join(
        [
            f"`python -m benchmarks --{d['mode']}` ({_stamp(out / 'bench.json')}, git {_git()}, "
            f"{m['cpu_count']}-core CPU, load average {load} at its end), PS16 + Mitchell under "
            f"F, K = {nj['K']} ({nj['I'] * nj['K']:,} pairs per parameter set):",
            "",
            "| way | µs per parameter set | ratio vs numpy |",
            "| --- | --- | --- |",
            f"| numpy + colour-science (data loaded once, vectorised over reflectances) | "
            f"{nj['numpy_s_per_set'] * 1e6:.0f} | 1 |",
            f"| JAX `Evaluator.batch`, float64 | {nj['f64']['steady_s_per_set'] * 1e6:.0f} | "
            f"{nj['f64']['ratio_vs_numpy']:.1f}× |",
            f"| JAX `Evaluator.batch`, float32 | {nj['f32']['steady_s_per_set'] * 1e6:.0f} | "
            f"{nj['f32']['ratio_vs_numpy']:.1f}× |",
            "",
            f"float32 is {gap['speedup_f32']:.2f}× faster than float64; over "
            f"{gap['parameter_sets']} random parameter sets the mean ΔE differs by at most "
            f"{gap['max_gap_mean']:.1e} and a single pair by at most {gap['max_gap_pair']:.1e}. "
            f"The largest |ΔE| between the numpy way and JAX (float64) is "
            f"{nj['max_abs_diff_vs_numpy']:.1e}. The bench's own report has the per-stage "
            "times, the transcendental bound, K and N scaling and the speed/accuracy frontier.",
        ]
    )


def replace_block(text: str, name: str, block: str) -> str:
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    if begin not in text or end not in text:
        raise SystemExit(f"docs/results.md: markers {begin} … {end} not found")
    start, stop = text.index(begin), text.index(end) + len(end)
    return text[:start] + f"{begin}\n{block}\n{end}" + text[stop:]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quickstart", type=Path, help="a finished quickstart run directory")
    p.add_argument(
        "--bench", type=Path, help="a `make bench` (python -m benchmarks) output directory"
    )
    p.add_argument("--write", action="store_true", help="update docs/results.md")
    args = p.parse_args(argv)
    blocks = {}
    if args.quickstart:
        blocks["quickstart"] = quickstart_block(args.quickstart)
    if args.bench:
        blocks["bench"] = bench_block(args.bench)
    if not args.write:
        print("\n\n".join(blocks.values()))
        return 0
    text = RESULTS.read_text(encoding="utf-8")
    for name, block in blocks.items():
        text = replace_block(text, name, block)
    RESULTS.write_text(text, encoding="utf-8")
    print(f"→ {RESULTS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Side-by-side table of issue 9's knobs from the two beyond runs' optimise.csv files.

Usage: python experiments/beyond_table.py RUN_DIR [GENERALISE_RUN_DIR]
(RUN_DIR from configs/optimise_beyond.yaml, GENERALISE_RUN_DIR from
configs/optimise_beyond_generalise.yaml). Prints a Markdown table: per N and entry the best
mean, its evaluations, the unfiltered and best-start means, the flag, and — from the
generalisation run — the training mean on aces190 and the held-out means, read from the
report's generalisation table.
"""

from __future__ import annotations

import csv
import pathlib
import re
import sys


def best_rows(path: pathlib.Path) -> dict:
    out: dict = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            key = (int(row["samples"]), row["filter"])
            if key not in out or float(row["mean"]) < float(out[key]["mean"]):
                out[key] = row
    return out


def held_out(report: pathlib.Path) -> dict:
    """(N, entry) → {"train": mean, test set: mean} from the report's generalisation table."""
    out: dict = {}
    pat = re.compile(r"^\| (\S+) \| (\d+) \| [^|]+ \| [^|]+ \| ([\d.]+) \| ([^|]+) \| ([\d.]+) \|$")
    for line in report.read_text().splitlines():
        m = pat.match(line.strip())
        if m:
            d = out.setdefault((int(m[2]), m[1]), {"train": float(m[3])})
            d[m[4].strip()] = float(m[5])
    return out


def main(argv: list[str]) -> None:
    run = pathlib.Path(argv[1])
    rows = best_rows(run / "optimise.csv")
    gen = held_out(pathlib.Path(argv[2]) / "report.md") if len(argv) > 2 else {}
    tests = sorted({k for d in gen.values() for k in d if k != "train"})
    head = [
        "N",
        "entry",
        "mean ΔE00 (builtin)",
        "evaluations",
        "unfiltered",
        "best start",
        "flag",
        "train aces190",
        *tests,
    ]
    print("| " + " | ".join(head) + " |")
    print("|" + " --- |" * len(head))
    for (n, entry), r in sorted(rows.items()):
        g = gen.get((n, entry), {})
        cells = [
            str(n),
            entry,
            f"{float(r['mean']):.4f}",
            r["evaluations"],
            f"{float(r['unfiltered_mean']):.4f}",
            f"{float(r['best_start_mean']):.4f}",
            "worse_than_baseline" if r["worse_than_baseline"] == "true" else "",
            f"{g['train']:.4f}" if g else "–",
            *(f"{g[t]:.4f}" if t in g else "–" for t in tests),
        ]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv)

"""Run (or read) the two thesis configs and write their tables beside the thesis's.

    python experiments/run_thesis.py [--runs runs] [--run] [--write]

``--run`` runs ``configs/thesis_methods.yaml`` and ``configs/thesis_filters.yaml`` into
``RUNS/thesis_methods`` and ``RUNS/thesis_filters`` (resuming what is there), as
``spectral-jax run CONFIG --out DIR`` does; without it the runs must exist. The script
prints the summary (the must-show figures of issue 8, Tables 6.1/6.2, A.1/A.2 and 7.1 in
the thesis's layout, the five conclusions checked on both runs together); ``--write`` also
puts it into ``docs/results.md`` and the results table into ``README.md`` between their
``<!-- thesis:begin -->`` / ``<!-- thesis:end -->`` markers. Every number comes from the
runs' ``results.json`` and ``spectral_jax.study._thesis`` — none is typed here.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {
    "methods": ROOT / "configs" / "thesis_methods.yaml",
    "filters": ROOT / "configs" / "thesis_filters.yaml",
}
BEGIN, END = "<!-- thesis:begin -->", "<!-- thesis:end -->"
ONE_PARAMETER = ("box", "tent", "welch", "hann", "hamming")


def load(run_dir: Path) -> tuple[list[dict], dict]:
    """Rows (params as dicts) and run.json of a finished run."""
    data = json.loads((run_dir / "results.json").read_text(encoding="utf-8"))
    meta = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    return data["rows"], meta


def _best(rows, label: str, n: int, kind: str | None) -> Mapping | None:
    from spectral_jax.study._analysis import is_thesis_variant

    cand = [
        r
        for r in rows
        if r["label"] == label
        and r["method"] == "PS"
        and int(r["samples"]) == n
        and (r["filter"] or None) == kind
        and is_thesis_variant(r)
    ]
    return min(cand, key=lambda r: r["mean"]) if cand else None


def must_show(filters: list[dict]) -> str:
    """Issue 8's checks on the filter run: PS16 F best extents (box, Welch, Hann: thesis 5, 7,
    9), Mitchell's best grid mean < 0.80, NF one-parameter filters within 10 % of unfiltered."""
    from spectral_jax.study import _thesis
    from spectral_jax.study._analysis import row_extent

    lines = ["| check | ours | thesis (NCS) | holds |", "|---|---|---|---|"]
    for kind in ("box", "welch", "hann", "tent"):
        r = _best(filters, "F", 16, kind)
        t = _thesis.THESIS_TABLE_A_2[(16, kind)].get("extent")
        e = row_extent(r)
        lines.append(
            f"| PS16 F best grid extent, {kind} | e = {e:g} ({r['mean']:.3f}) | e = {t} | "
            f"{'yes' if e == t else 'no'} |"
        )
    m = _best(filters, "F", 16, "mitchell")
    p = m["params"]
    lines.append(
        f"| PS16 F Mitchell best grid mean < 0.80 | {m['mean']:.3f} (e = {row_extent(m):g}, "
        f"b = {p['b']:g}, c = {p['c']:g}) | "
        f"{_thesis.cell_text(_thesis.THESIS_TABLE_A_2[(16, 'mitchell')])} | "
        f"{'yes' if m['mean'] < 0.80 else 'no'} |"
    )
    plain = _best(filters, "NF", 16, None)["mean"]
    for kind in ONE_PARAMETER:
        r = _best(filters, "NF", 16, kind)
        change = 100 * (r["mean"] / plain - 1)
        t = _thesis.THESIS_TABLE_A_1[(16, kind)]
        lines.append(
            f"| PS16 NF {kind} within 10 % of unfiltered ({plain:.3f}) | {r['mean']:.3f} "
            f"(e = {row_extent(r):g}, {change:+.1f} %) | {_thesis.cell_text(t)} | "
            f"{'yes' if abs(change) <= 10 else 'no'} |"
        )
    return "\n".join(lines)


def readme_table(methods: list[dict], filters: list[dict]) -> str:
    """The README's results table: ours beside the thesis's, NF and F."""
    from spectral_jax.study import _thesis
    from spectral_jax.study._analysis import extent_text, thesis_method_value

    def method(label: str, name: str, n: int, basis: str | None = None) -> Mapping | None:
        for r in methods:
            if r["label"] == label and r["method"] == name and int(r["samples"]) == n:
                if basis is None or r["params"].get("basis") == basis:
                    return r
        return None

    def cell(r, thesis_value=None) -> tuple[str, str]:
        if r is None:
            return "—", "—"
        text = f"{r['mean']:.3f}"
        if r["filter"]:
            shape = ", ".join(
                f"{k} = {r['params'][k]:g}" for k in ("alpha", "tau", "b", "c") if k in r["params"]
            )
            text += f" (e = {extent_text(r)}{', ' + shape if shape else ''})"
        t = thesis_value if thesis_value is not None else thesis_method_value(r)
        if isinstance(t, Mapping):
            t = _thesis.cell_text(t) if r["filter"] else _thesis.number_text(t.get("mean"))
        return text, t or "—"

    specs = [
        ("PS16 unfiltered", lambda lab: method(lab, "PS", 16)),
        ("PS16 Mitchell, best of the thesis grid", lambda lab: _best(filters, lab, 16, "mitchell")),
        ("PS16 Lanczos, best of the thesis grid", lambda lab: _best(filters, lab, 16, "lanczos")),
        ("PS16 tent, best of the thesis grid", lambda lab: _best(filters, lab, 16, "tent")),
        ("PS32 unfiltered", lambda lab: method(lab, "PS", 32)),
        ("RS16", lambda lab: method(lab, "RS", 16)),
        ("RE16", lambda lab: method(lab, "RE", 16)),
        ("CS15 (Fourier, the thesis's)", lambda lab: method(lab, "CS", 15, "fourier")),
        ("CS15 (cosine, our default)", lambda lab: method(lab, "CS", 15, "cosine")),
    ]
    lines = [
        "| | NF ours | NF thesis (NCS) | F ours | F thesis (NCS) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, get in specs:
        cells = []
        for label in ("NF", "F"):
            r = get(label)
            t = None
            if r is not None and r["filter"]:
                t = _thesis.filters_table(label).get((16, r["filter"]))
            cells += list(cell(r, t))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def reductions(filters: list[dict]) -> str:
    """One sentence: the best grid filter's reduction of PS-N's mean under F, ours and the
    thesis's (Tables A.2/7.1)."""
    from spectral_jax.study._analysis import extent_text, improvements, thesis_best
    from spectral_jax.study._thesis import THESIS_TABLE_A_2

    parts = []
    for d in improvements(filters):
        if d["label"] != "F" or d["variant"]:
            continue
        n, b = d["samples"], d["best"]
        t = thesis_best("F", n)
        none = _best(filters, "F", n, None)
        t_none = THESIS_TABLE_A_2[(n, "none")]["mean"]
        t_red = 100 * (t_none - t[1]["mean"]) / t_none if t else None
        parts.append(
            f"PS{n}'s by {d['reduction']:.1f} % ({none['mean']:.3f} → {b['mean']:.3f}, "
            f"{b['filter']} e = {extent_text(b)}; thesis {t_red:.1f} %, {t[0]})"
        )
    return "Under F the best grid filter cuts " + "; ".join(parts) + "."


def machine(meta: Mapping) -> str:
    return (
        f"jax {meta.get('jax')} on {meta.get('device')}, x64 {meta.get('x64')}, "
        f"git {str(meta.get('git_commit') or 'n/a')[:8]}, {meta.get('started')}"
    )


def summary(runs: Path) -> tuple[str, str]:
    """(docs/results.md section, README table block) from the two runs."""
    from spectral_jax.study._conclusions import check_conclusions, conclusions_markdown
    from spectral_jax.study.report import (
        table_7_1_layout,
        thesis_filter_layouts,
        thesis_methods_tables,
    )

    methods, m_meta = load(runs / "thesis_methods")
    filters, f_meta = load(runs / "thesis_filters")
    rel = {k: (runs / f"thesis_{k}").as_posix() for k in CONFIGS}
    head = [
        "## The thesis side by side (`configs/thesis_methods.yaml`, `configs/thesis_filters.yaml`)",
        "",
        f"Written by `python experiments/run_thesis.py --write` (`--run` also runs them) from "
        f"`spectral-jax run configs/thesis_methods.yaml --out {rel['methods']}` "
        f"({len(methods)} rows; {machine(m_meta)}) and "
        f"`spectral-jax run configs/thesis_filters.yaml --out {rel['filters']}` "
        f"({len(filters)} rows; {machine(f_meta)}), on this project's 2-core CPU machine. "
        "The thesis measured the NCS atlas (1,927 colours, not public); we measure the 342 "
        "`builtin` reflectances, so compare positions and rankings, not digits. Extents e "
        "are the thesis's (dense 5 nm samples, r = 2.5·e/Δ_N, SPEC §4).",
        "",
        "### Issue 8's checks (thesis_filters)",
        "",
        must_show(filters),
        "",
        thesis_methods_tables(methods).split("\n", 1)[1].strip(),  # without its ## title
        "",
        "### Tables A.1/A.2 side by side",
        "",
        thesis_filter_layouts(filters),
        "",
        "### Table 7.1 side by side",
        "",
        table_7_1_layout(filters),
        "",
        conclusions_markdown(check_conclusions(methods + filters)).replace(
            "## The thesis's conclusions, checked on this run",
            "### The thesis's conclusions, checked on both runs together",
        ),
    ]
    readme = (
        f"Mean ΔE00 on `builtin` (342 reflectances) beside the thesis's (NCS, 1,927 colours), "
        f"written by `python experiments/run_thesis.py --write` from `spectral-jax run "
        f"configs/thesis_methods.yaml` and `configs/thesis_filters.yaml` (this project's 2-core "
        f"CPU machine, float64; {f_meta.get('started', '')[:10]}); e is the thesis's extent "
        "(r = 2.5·e/Δ_N); ours and thesis Mitchell/Lanczos/tent are each one's best grid "
        "point:\n\n" + readme_table(methods, filters) + "\n\n" + reductions(filters)
    )
    return "\n".join(head), readme


def replace_block(path: Path, block: str, fallback_after: str | None = None) -> None:
    """Put ``block`` between the markers in ``path`` (appended if the markers are absent)."""
    text = path.read_text(encoding="utf-8")
    new = f"{BEGIN}\n{block}\n{END}"
    if BEGIN in text and END in text:
        start, stop = text.index(BEGIN), text.index(END) + len(END)
        text = text[:start] + new + text[stop:]
    else:
        text = text.rstrip("\n") + "\n\n" + new + "\n"
    path.write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=Path, default=Path("runs"), help="folder of the two runs")
    p.add_argument("--run", action="store_true", help="run (or resume) both configs first")
    p.add_argument("--write", action="store_true", help="update docs/results.md and README.md")
    args = p.parse_args(argv)
    import jax

    jax.config.update("jax_enable_x64", True)
    if args.run:
        from spectral_jax.study import run_study

        for which, config in CONFIGS.items():
            run_study(config, args.runs / f"thesis_{which}", progress=True)
    docs, readme = summary(args.runs)
    print(docs)
    print()
    print(readme)
    if args.write:
        replace_block(ROOT / "docs" / "results.md", docs)
        replace_block(ROOT / "README.md", readme)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""report.md: the thesis-shaped tables of a run, its figures and the optimise section.

Tables: per label, the statistics of every scenario outside big sweeps (Tables 6.1/6.2);
the best parameters of each filter kind per N and label (Tables A.1/A.2); the improvement
of the best filter over unfiltered PS at the same N and label (Table 7.1). Where a label's
illuminants are exactly the thesis's set of a class (NF: A, B, C; F: F2, F7, F11), the
thesis's printed numbers (:mod:`spectral_jax.study._thesis`) stand beside ours in
``thesis (NCS)`` columns with our/thesis ratios, and Tables 6.1/6.2, A.1/A.2 and 7.1 are
repeated in the thesis's own layout. The thesis used the NCS atlas, this project public
data, so agreement is in kind, not digits. The report ends with the thesis's five
conclusions, each checked on this run (:mod:`._conclusions`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..filters import SHAPE_PARAMETERS
from . import _thesis
from ._analysis import (
    best_per_filter,
    extent_text,
    filter_params,
    grid_edges,
    headline_rows,
    improvements,
    is_thesis_variant,
    label_classes,
    labels,
    row_extent,
    sweep_ranges,
    thesis_best,
    thesis_filter_value,
    thesis_method_value,
)
from ._conclusions import check_conclusions, conclusions_markdown
from ._schema import StudyConfig
from ._values import format_number

MAX_TABLE_ROWS = 200
DATA_NOTE = (
    f"The thesis ({_thesis.SHORT_CITATION}) evaluated the {_thesis.DATA} atlas (not public); "
    "this project uses public data (colour-science's sets or your CSV), so compare trends and "
    "orders of magnitude, not digits; `thesis (NCS)` columns print the thesis's own numbers."
)
#: Header of every column that prints a thesis number.
THESIS_COLUMN = "thesis (NCS)"
RATIO_COLUMN = "ours/thesis"
#: Marks a best setting on the edge of its swept grid (Tables A.1/A.2).
EDGE_MARK = "†"
#: Filters in the order of the thesis's Tables A.1/A.2.
FILTER_ORDER = (
    "none",
    "box",
    "tent",
    "welch",
    "gaussian",
    "mitchell",
    "lanczos",
    "hann",
    "hamming",
)


def _f(v: Any, digits: int = 3) -> str:
    return "—" if v is None else f"{float(v):.{digits}f}"


def table(header: Sequence[str], body: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in body]
    return "\n".join(lines)


def params_text(params: Mapping[str, Any], samples: int | None = None) -> str:
    """``r=0.46875 (e=5), b=-1, c=0.5`` — the radius (target spacings) with the thesis's
    extent e = r·Δ_N/2.5 beside it (needs N; without ``samples`` the radius alone)."""
    parts = []
    for k, v in params.items():
        if k == "radius":
            e = f" (e={extent_text(v, samples)})" if samples is not None else ""
            parts.append(f"r={format_number(round(float(v), 6))}{e}")
        else:
            parts.append(f"{k}={format_number(v)}")
    return ", ".join(parts)


def _named_class(label: str, klass: str) -> str:
    """``NF`` for a label named after its class, else ``day (NF)``."""
    return label if label == klass else f"{label} ({klass})"


def ratio_text(ours: float | None, thesis: float | None) -> str:
    """ours / thesis to two decimals, ``—`` when either is missing."""
    if ours is None or not thesis:
        return "—"
    return f"{float(ours) / float(thesis):.2f}"


def change_text(unfiltered: float, filtered: float, digits: int = 1) -> str:
    """The signed change of a mean against the unfiltered one: ``−85.3 %`` when the filter
    reduces it, ``+29.0 % (worse)`` when it increases it (``—`` without an unfiltered mean)."""
    if not unfiltered:
        return "—"
    pct = 100.0 * (float(filtered) / float(unfiltered) - 1.0)
    text = f"{pct:+.{digits}f} %".replace("-", "−")
    return f"{text} (worse)" if pct > 0 else text


def our_cell_text(row: Mapping) -> str:
    """Our row in the thesis's cell format: ``mean (σ) e=… shape=…``."""
    cell = {"mean": row["mean"], "std": row["std"]}
    if row["filter"]:
        e = row_extent(row)
        cell["extent"] = e if not float(e).is_integer() else int(e)
        cell.update({k: v for k, v in row["params"].items() if k in SHAPE_PARAMETERS})
    text = _thesis.cell_text(cell)
    if row["filter"] and not float(cell["extent"]).is_integer():
        text = text.replace(
            f"e={_thesis.number_text(cell['extent'], 0)}", f"e={cell['extent']:.1f}"
        )
    return text


def _dtype_text(meta: Mapping) -> str:
    """``float64 (x64 True)`` / ``float32 (x64 False)``: what the run computed in (run.json's
    ``x64``; the CLI's ``--x64/--no-x64``)."""
    x64 = meta.get("x64")
    if x64 is None:
        return "dtype not recorded"
    return f"{'float64' if x64 else 'float32'} (x64 {bool(x64)})"


def _header(config: StudyConfig, meta: Mapping) -> str:
    sets = ", ".join(f"`{name}`" for name in config.set_names)
    groups = "; ".join(f"{k}: {', '.join(v)}" for k, v in config.illuminants.items())
    # only what this run used: a render-only config evaluates neither the config's
    # reflectance sets nor its illuminant groups (its section names what it rendered)
    scenarios = bool(meta.get("scenarios")) or bool(meta.get("rows"))
    evaluated = scenarios or config.optimise is not None
    lines = [f"# {config.name}", "", *([config.description, ""] if config.description else [])]
    if evaluated:
        lines.append(
            f"- reflectances: {sets}; illuminant groups (all pairs of a group pooled): {groups}"
        )
    if scenarios:
        lines.append(
            f"- white: {config.white}; scenarios: {meta.get('scenarios')}, rows: "
            f"{meta.get('rows')} (evaluated now {meta.get('evaluated_rows')}, resumed "
            f"{meta.get('resumed_rows')})"
        )
    elif evaluated:
        lines.append(f"- white: {config.white}")
    lines += [
        f"- spectral_jax {meta.get('spectral_jax')} (git {meta.get('git_commit') or 'n/a'}), "
        f"jax {meta.get('jax')} on {meta.get('device')}, {_dtype_text(meta)}, "
        f"python {meta.get('python')}",
        f"- started {meta.get('started')}, evaluated in {_f(meta.get('eval_wall_s'), 1)} s "
        f"(wall, this invocation); config hash `{str(meta.get('config_hash'))[:16]}`",
    ]
    if evaluated:
        lines.append(f"- {DATA_NOTE}")
    if scenarios:
        lines.append(
            "- ΔE00 statistics over all (illuminant, reflectance) pairs of a label; σ is the "
            "population standard deviation; full data in `results.csv`."
        )
    sweep = _sweep_text(meta)
    if sweep:
        lines.append(sweep)
    return "\n".join(lines)


def _sweep_text(meta: Mapping) -> str:
    """The float32-sweeps line (``sweep_dtype``), with the measured float32–float64 gap;
    none for a float32 run (``--no-x64``: its sweeps are float32 too, nothing is evaluated
    again in float64, and run.json has no ``sweep_float32``)."""
    info = meta.get("sweep_float32")
    if meta.get("sweep_dtype") != "float32" or not info:
        return ""
    gap = info.get("max_mean_gap")
    return (
        "- float32 sweeps, float64 answers (`sweep_dtype`): parameter sweeps computed in "
        f"float32; each sweep's sets within {info.get('margin', 0):g} of its lowest float32 "
        f"mean (at most {info.get('max_sets')}) evaluated again in float64: "
        f"{info.get('reevaluated_sets', 0)} set(s) ({info.get('reevaluated_now', 0)} in this "
        "invocation), so each sweep's best "
        "row in the tables below is float64; largest float32–float64 gap of a mean among them "
        f"{'—' if gap is None else f'{gap:.1e}'}. `results.csv`'s `dtype` column says which "
        "rows are which."
    )


def scenario_tables(rows: list[Mapping]) -> str:
    """Per label: statistics of each scenario outside parameter sweeps and of the best
    setting of each sweep (Tables 6.1/6.2), with the thesis's mean where it has one."""
    if not rows:  # a run without scenarios (optimise or render only): no section
        return ""
    out = [
        "## Results per scenario (Tables 6.1/6.2)",
        "\nScenarios outside parameter sweeps, and the best setting of each sweep.",
    ]
    headline = headline_rows(rows)
    classes = label_classes(rows)
    for label in labels(rows):
        has_thesis = classes.get(label) is not None
        chosen = [r for r in headline if r["label"] == label]
        swept = sum(1 for r in rows if r["label"] == label) - len(chosen)
        out.append(f"\n### {label}\n")
        if not chosen:
            out.append("Only parameter sweeps here; see the best-parameter table below.")
            continue
        header = ["scenario", "n", "mean", "σ", "median", "q2.5", "q25", "q75", "q97.5", "max"]
        if has_thesis:
            header += [THESIS_COLUMN, RATIO_COLUMN]
        body = []
        for r in chosen[:MAX_TABLE_ROWS]:
            cells = [
                f"`{r['name']}`",
                r["n"],
                *(
                    _f(r[k])
                    for k in ("mean", "std", "median", "q2_5", "q25", "q75", "q97_5", "max")
                ),
            ]
            if has_thesis:
                t = thesis_method_value(r)
                t_mean = t.get("mean") if t else None
                cells += [_thesis.number_text(t_mean), ratio_text(r["mean"], t_mean)]
            body.append(cells)
        out.append(table(header, body))
        if len(chosen) > MAX_TABLE_ROWS:
            out.append(f"\n({len(chosen) - MAX_TABLE_ROWS} more rows in results.csv)")
        if swept:
            out.append(
                f"\n{swept} further rows of parameter sweeps are summarised below "
                "and listed in results.csv."
            )
    if not any(classes.values()):
        out.append(
            "\nNo thesis counterpart: no label has exactly the thesis's illuminants "
            "(NF: A, B, C; F: FL2, FL7, FL11)."
        )
    return "\n".join(out)


def thesis_methods_tables(rows: list[Mapping]) -> str:
    """Tables 6.1/6.2 in the thesis's layout (its row order, by its mean): our statistics of
    each method beside the thesis's, for labels with the thesis's illuminants."""
    classes = label_classes(rows)
    out = []
    stats = ("mean", "std", "median", "q2_5", "q25", "q75", "q97_5")
    for label in labels(rows):
        klass = classes.get(label)
        if klass is None:
            continue
        ours = {
            (r["method"], int(r["samples"])): r
            for r in rows
            if r["label"] == label and not r["filter"] and is_thesis_variant(r)
        }
        table_t = _thesis.methods_table(klass)
        if not set(ours) & set(table_t):
            continue
        order = sorted((k for k in table_t if k in ours), key=lambda k: ours[k]["mean"])
        rank = {k: i + 1 for i, k in enumerate(order)}
        body = []
        for t_rank, (key, t) in enumerate(table_t.items(), 1):
            r = ours.get(key)
            body.append(
                [
                    f"{key[0]}{key[1]}",
                    *((_f(r[k]) for k in stats) if r else ["—"] * len(stats)),
                    rank.get(key, "—"),
                    *(_thesis.number_text(t[k]) for k in stats),
                    t_rank,
                    ratio_text(r["mean"] if r else None, t["mean"]),
                ]
            )
        number = "6.1" if klass == "NF" else "6.2"
        header = [
            "method",
            "mean",
            "σ",
            "median",
            "q2.5",
            "q25",
            "q75",
            "q97.5",
            "our rank",
            *(
                f"{THESIS_COLUMN} {h}"
                for h in ("mean", "σ", "median", "q2.5", "q25", "q75", "q97.5")
            ),
            "thesis rank",
            RATIO_COLUMN,
        ]
        out += [
            f"\n### Table {number} side by side — {_named_class(label, klass)}\n",
            "Rows in the thesis's order (its means ascending); ranks among the methods both "
            "have. CS: Sun's periodic Fourier basis, as in the thesis.\n",
            table(header, body),
        ]
    if not out:
        return ""
    return "## The thesis's Tables 6.1/6.2 side by side\n" + "\n".join(out)


def _edge_value(name: str, value: float, samples: int) -> str:
    return f"e={extent_text(value, samples)}" if name == "radius" else f"{name}={value:g}"


def edge_notes(edges: Mapping[tuple, Mapping], ranges: Mapping[tuple, Mapping], label: str):
    """Footnote lines for the label's best settings on the edge of their grid."""
    notes = []
    for key, flags in edges.items():
        if key[0] != label:
            continue
        _, n, var, kind = key
        parts = []
        for name, end in flags.items():
            lo, hi, count = ranges[key][name]
            value = lo if end == "first" else hi
            parts.append(
                f"{_edge_value(name, value, n)} is the {end} of its {count} swept values "
                f"({_edge_value(name, lo, n)} … {_edge_value(name, hi, n)})"
            )
        what = f"PS{n} {kind}" + (f" [{var}]" if var else "")
        notes.append(f"{EDGE_MARK} {what}: " + "; ".join(parts) + ".")
    if notes:
        notes.append(
            f"{EDGE_MARK}: the best setting lies on the edge of the grid swept here, so the "
            "optimum may lie beyond it; widen that parameter's grid to find out."
        )
    return notes


def best_filter_tables(rows: list[Mapping]) -> str:
    """Per label: each filter kind's lowest-mean parameters per N (Tables A.1/A.2), the
    unfiltered PS row as ``none``, the thesis's printed best beside them. A best setting on
    the first or last value of a swept parameter is marked :data:`EDGE_MARK`, with a
    footnote naming the parameter and its grid."""
    best = best_per_filter(rows)
    out = ["## Best parameters per filter (Tables A.1/A.2)"]
    if not best:  # no filtered PS scenario: no section
        return ""
    ranges = sweep_ranges(rows)
    edges = grid_edges(best, ranges)
    classes = label_classes(rows)
    plain = {
        (r["label"], int(r["samples"])): r
        for r in rows
        if r["method"] == "PS" and not r["filter"] and is_thesis_variant(r)
    }
    for label in labels(rows):
        klass = classes.get(label)
        entries = [(k, r) for k, r in best.items() if k[0] == label]
        if not entries:
            continue
        entries += [
            ((label, n, "", None), plain[(label, n)])
            for n in sorted({k[1] for k, _ in entries})
            if (label, n) in plain
        ]
        entries.sort(key=lambda kr: (kr[0][1], kr[0][2], FILTER_ORDER.index(kr[0][3] or "none")))
        show_var = any(k[2] for k, _ in entries)
        header = [
            "N",
            "filter",
            *(["variant"] if show_var else []),
            "best parameters",
            "mean",
            "σ",
            "median",
            "q97.5",
            "max",
        ]
        if klass:
            header += [THESIS_COLUMN, RATIO_COLUMN]
        body = []
        for (_, n, var, kind), r in entries:
            mark = f" {EDGE_MARK}" if (label, n, var, kind) in edges else ""
            cells = [
                n,
                kind or "none",
                *([var or "—"] if show_var else []),
                params_text(filter_params(r), n) + mark if kind else "unfiltered",
                *(_f(r[k]) for k in ("mean", "std", "median", "q97_5", "max")),
            ]
            if klass:
                t = thesis_filter_value(klass, n, kind) if not var else None
                cells += [_thesis.cell_text(t), ratio_text(r["mean"], t and t.get("mean"))]
            body.append(cells)
        out += [f"\n### {label}\n", table(header, body)]
        notes = edge_notes(edges, ranges, label)
        if notes:
            out += ["", "\n".join(f"{line}  " for line in notes).rstrip()]
        layout = _filter_layout(label, klass, entries, edges)
        if layout:
            out += ["", layout]
    return "\n".join(out)


def _filter_layout(label: str, klass: str | None, entries, edges: Mapping | None = None) -> str:
    """Table A.1/A.2 in the thesis's layout: filters × N, our cell beside the thesis's; our
    best settings on the edge of their grid (``edges``, :func:`grid_edges`) marked."""
    if klass is None:
        return ""
    cells = {(n, kind or "none"): r for (_, n, var, kind), r in entries if not var}
    marked = {(n, kind) for (lab, n, var, kind) in edges or {} if lab == label and not var}
    ns = sorted(
        {n for n, _ in cells if any((n, k) in _thesis.filters_table(klass) for k in FILTER_ORDER)}
    )
    if not ns:
        return ""
    number = "A.1" if klass == "NF" else "A.2"
    header = ["filter"]
    for n in ns:
        header += [f"PS{n} ours", f"PS{n} {THESIS_COLUMN}"]
    body = []
    for kind in FILTER_ORDER:
        if not any((n, kind) in cells for n in ns):
            continue
        row = [kind]
        for n in ns:
            r = cells.get((n, kind))
            mark = f" {EDGE_MARK}" if (n, kind) in marked else ""
            row += [
                our_cell_text(r) + mark if r else "—",
                _thesis.cell_text(thesis_filter_value(klass, n, kind)),
            ]
        body.append(row)
    note = (
        f"\n\n{EDGE_MARK}: our best grid point is the first or last value of a parameter "
        "swept in this run; the optimum may lie beyond the grid."
        if any((n, kind) in marked for n in ns for kind in FILTER_ORDER)
        else ""
    )
    return (
        f"Table {number} layout, {_named_class(label, klass)}: mean (σ) and the best grid point "
        "(extent e in dense 5 nm samples, r = 2.5·e/Δ_N):\n\n" + table(header, body) + note
    )


def improvement_table(rows: list[Mapping]) -> str:
    """Best filtered PS vs unfiltered PS at the same N and label (Table 7.1), with the
    thesis's unfiltered and best-filter means where it has them."""
    title = "## Improvement from filtering (Table 7.1)"
    has_filtered = any(r["method"] == "PS" and r["filter"] for r in rows)
    if not has_filtered:  # no section
        return ""
    items = improvements(rows)
    if not items:
        return (
            f"{title}\n\nNeeds an unfiltered PS scenario (method: PS, no filter) at the "
            "same N and label as the filtered ones; this config has none."
        )
    classes = label_classes(rows)
    has_thesis = any(classes.get(d["label"]) for d in items)
    show_var = any(d["variant"] for d in items)
    header = [
        "label",
        "N",
        *(["variant"] if show_var else []),
        "unfiltered mean",
        "best filter",
        "parameters",
        "mean",
        "change vs unfiltered",
    ]
    if has_thesis:
        header += [
            f"{THESIS_COLUMN} unfiltered",
            f"{THESIS_COLUMN} best filter",
            f"{THESIS_COLUMN} change",
            RATIO_COLUMN,
        ]
    body = []
    for d in items:
        b = d["best"]
        cells = [
            d["label"],
            d["samples"],
            *([d["variant"] or "—"] if show_var else []),
            _f(d["unfiltered"]["mean"]),
            b["filter"],
            params_text(filter_params(b), d["samples"]),
            _f(b["mean"]),
            change_text(d["unfiltered"]["mean"], b["mean"]),
        ]
        if has_thesis:
            klass = classes.get(d["label"]) if not d["variant"] else None
            none = thesis_filter_value(klass, d["samples"], None)
            tb = thesis_best(klass, d["samples"])
            t_none = none.get("mean") if none else None
            if tb and t_none:
                cells += [
                    _thesis.number_text(t_none),
                    f"{tb[0]} {_thesis.number_text(tb[1]['mean'])}",
                    change_text(t_none, tb[1]["mean"], 2),
                    ratio_text(b["mean"], tb[1]["mean"]),
                ]
            else:
                cells += [_thesis.number_text(t_none), "—", "—", "—"]
        body.append(cells)
    text = (
        f"{title}\n\nChange of the mean ΔE00 from unfiltered PS to the best filter at the same "
        "N and label: negative is a reduction; positive, marked (worse), means even the best "
        f"filter tried is worse than no filter.\n\n{table(header, body)}"
    )
    if has_thesis:
        text += (
            "\n\nThesis columns: its unfiltered PS-N and its best legible filter at that N "
            "(Tables A.1/A.2); ours/thesis compares the best filtered means."
        )
    layout = _table_7_1(rows)
    if layout:
        text += "\n\n" + layout
    fig = _thesis.THESIS_FIGURE_A_1
    text += (
        f"\n\nFor reference, the thesis's Figure A.1 (a ColorChecker rendered with point "
        f"sampling): mean ΔE00 {_thesis.number_text(fig['without'])} without and "
        f"{_thesis.number_text(fig['with'])} with the ideal sampling-rate conversion and a "
        f"low-pass filter ({_thesis.number_text(fig['change_pct'], 2)} %); no counterpart here."
    )
    return text


def _table_7_1(rows: list[Mapping]) -> str:
    """Table 7.1's layout (PS16 under F: unfiltered, Mitchell, Lanczos, tent), ours and the
    thesis's, where the run has PS16 under the thesis's F illuminants."""
    t71 = _thesis.THESIS_TABLE_7_1
    n, klass = t71["samples"], t71["class"]
    ours: dict[str, Mapping] = {}
    classes = label_classes(rows)
    for r in rows:
        if r["method"] != "PS" or int(r["samples"]) != n or not is_thesis_variant(r):
            continue
        if classes.get(r["label"]) != klass:
            continue
        kind = r["filter"] or "none"
        if kind not in ours or r["mean"] < ours[kind]["mean"]:
            ours[kind] = r
    if "none" not in ours or not set(t71["filters"]) & set(ours):
        return ""
    base = ours["none"]["mean"]
    header = ["", "none", *t71["filters"]]
    our_cells = [_f(base)]
    thesis_cells = [_thesis.number_text(t71["none"])]
    ratio_cells = [ratio_text(base, t71["none"])]
    for kind, t in t71["filters"].items():
        r = ours.get(kind)
        our_cells.append(f"{_f(r['mean'])} ({change_text(base, r['mean'], 2)})" if r else "—")
        thesis_cells.append(
            f"{_thesis.number_text(t['mean'])} ({_thesis.number_text(t['change_pct'], 2)} %)"
        )
        ratio_cells.append(ratio_text(r["mean"] if r else None, t["mean"]))
    body = [["ours", *our_cells], [THESIS_COLUMN, *thesis_cells], [RATIO_COLUMN, *ratio_cells]]
    return f"Table 7.1 layout (PS{n}, {klass}, best grid setting of each filter):\n\n" + table(
        header, body
    )


def thesis_filter_layouts(rows: list[Mapping]) -> str:
    """Only the Table A.1/A.2 layout tables of :func:`best_filter_tables` (for summaries)."""
    best = best_per_filter(rows)
    classes = label_classes(rows)
    plain = {
        (r["label"], int(r["samples"])): r
        for r in rows
        if r["method"] == "PS" and not r["filter"] and is_thesis_variant(r)
    }
    edges = grid_edges(best, sweep_ranges(rows))
    parts = []
    for label in labels(rows):
        entries = [(k, r) for k, r in best.items() if k[0] == label]
        entries += [((label, n, "", None), r) for (lab, n), r in plain.items() if lab == label]
        layout = _filter_layout(label, classes.get(label), entries, edges)
        if layout:
            parts.append(layout)
    return "\n\n".join(parts)


def table_7_1_layout(rows: list[Mapping]) -> str:
    """Table 7.1 in the thesis's layout (public form of the improvement section's table)."""
    return _table_7_1(rows)


def _figures_md(figures: list[tuple[str, Path]], base: Path) -> str:
    if not figures:  # no section
        return ""
    parts = ["## Figures"]
    for caption, path in figures:
        rel = os.path.relpath(path, base)
        parts.append(f"\n**{caption}**\n\n![{caption}]({Path(rel).as_posix()})")
    return "\n".join(parts)


def segmentation_table(counts: list[Mapping]) -> str:
    """Spectra segmented as spiky by each CS/RE rule (SPEC §3 pitfall a)."""
    if not counts:
        return ""
    body = [[c["rule"], c["data"], c["spectra"], c["segmented"]] for c in counts]
    return (
        "## Spike segmentation (CS, RE)\n\nSpectra in which the relative-gradient rule finds "
        "at least one spike (guards in `spectral_jax/representations/_segmentation.py`).\n\n"
        + table(["rule (threshold)", "data", "spectra", "segmented"], body)
    )


def run_summary(result) -> str:
    """The line the command line prints after a run: what it wrote, and where (only the files
    this run produced: no "0 rows" after a render-only run)."""
    out, parts = result.out_dir, []
    learned = getattr(result.config, "learned", None) is not None
    if result.rows or not (
        result.optimise is not None or result.config.render is not None or learned
    ):
        parts.append(
            f"{len(result.rows)} rows ({result.evaluated} evaluated, {result.resumed} resumed) "
            "→ results.csv"
        )
    if result.optimise is not None:
        parts.append(f"{len(result.optimise.get('rows') or [])} tuned → optimise.csv")
    if result.config.render is not None:
        parts.append("render → render.csv")
    if learned:
        parts.append("held-out knobs → learned.csv")
    return f"{'; '.join(parts)}; report → {out}/report.md"


def render_report(
    config: StudyConfig,
    meta: Mapping,
    rows: list[Mapping],
    figures: list[tuple[str, Path]],
    optimise: Mapping | None,
    base: Path | None = None,
    segmentation: list[Mapping] | None = None,
) -> str:
    """The whole report.md text; it ends with the thesis's conclusions checked on this run."""
    base = base or (figures[0][1].parent.parent if figures else Path("."))
    sections = [
        _header(config, meta),
        scenario_tables(rows),
        thesis_methods_tables(rows),
        best_filter_tables(rows),
        improvement_table(rows),
        segmentation_table(segmentation or []),
        _figures_md(figures, base),
    ]
    if optimise is not None:
        md = str(optimise.get("markdown") or "").strip()
        sections.append(md if md.startswith("#") else f"## Optimisation\n\n{md or '(none)'}")
    opt_rows = list(optimise.get("rows") or []) if optimise is not None else []
    conclusions = check_conclusions(rows, opt_rows)
    if any(c.status != "not testable" for c in conclusions):  # else the run has no thesis shape
        sections.append(conclusions_markdown(conclusions))
    return "\n\n".join(s for s in sections if s) + "\n"

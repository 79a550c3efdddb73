"""The markdown of the ``optimise:`` section (pure: tuning results in, text out).

:func:`optimise_markdown` writes, per (N, filter): every solver's result beside its honest
baselines (:func:`comparison_table`), the thesis side by side (:func:`side_by_side_table`:
the thesis's printed best, the thesis grid on our data, the gradient optimum), how the
tuned parameters move between targets (:func:`parameter_table`), the figures and the
generalisation table. :func:`beyond_markdown` summarises the beyond-thesis entries.
``items`` below are ``(target, results, free)`` triples: a target's text
(``label: ILL1+ILL2``), its :class:`~spectral_jax.solvers.TuneResult` per solver and the
tuned parameter names.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..filters import THESIS_GRID, default_radius_bounds, extent_to_radius, radius_to_extent
from . import _beyond
from ._schema import OptimiseSection
from ._thesis import DATA, EXTENTS, filters_table, illuminant_class, number_text


def _fmt_value(v) -> str:
    if isinstance(v, list | tuple):
        return "[" + ", ".join(f"{x:.1f}" for x in v) + "]"
    return f"{v:.3f}"


def _fmt_params(params: Mapping[str, float], names) -> str:
    keys = ["wavelengths" if k in ("wavelengths", "wavelengths+ends") else k for k in names]
    if "wavelengths" in params and "wavelengths" not in keys:
        keys.append("wavelengths")  # fixed (Meyer) positions
    return ", ".join(f"{k}={_fmt_value(params[k])}" for k in keys)


def _num(v, fmt=".4f") -> str:
    return "–" if v is None else format(v, fmt)


def comparison_table(items) -> str:
    head = (
        "| target | solver | mean ΔE00 | unfiltered | start | best start | vs grid | "
        "evaluations | % of grid evals | wall s | compile s | tuned parameters | on bound | "
        "flag |"
    )
    lines = [head, "|" + " --- |" * 14]
    for target, results, free in items:
        grid = next((r for r in results if r.solver == "grid"), None)
        for r in results:
            dv = f"{r.mean - grid.mean:+.4f}" if grid else "–"
            pct = f"{100 * r.evaluations / grid.evaluations:.1f}" if grid else "–"
            b = r.baseline
            lines.append(
                f"| {target} | {r.solver} | {r.mean:.4f} | {_num(b.get('unfiltered'))} | "
                f"{_num(b.get('start'))} | {_num(b.get('best_start'))} | {dv} | "
                f"{r.evaluations} | {pct} | "
                f"{r.wall_s:.2f} | {r.compile_s:.2f} | {_fmt_params(r.params, free)} | "
                f"{'yes' if r.on_bound else 'no'} | "
                f"{'**worse_than_baseline**' if b.get('worse') else ''} |"
            )
    return "\n".join(lines)


def _extent_text(radius: float, n: int) -> str:
    """The thesis extent of a radius at PS-n: an integer on its grid, else one decimal."""
    e = float(radius_to_extent(radius, n))
    return f"{round(e)}" if abs(e - round(e)) < 1e-6 else f"{e:.1f}"


def _thesis_cell(cfg: OptimiseSection, kind: str, n: int, illums: list[str]) -> dict | None:
    """The thesis's printed best setting (Table A.1/A.2) for this target, or None when the
    target has no counterpart (not the thesis's NF/F illuminant set, another product)."""
    klass = illuminant_class(illums)
    if klass is None or cfg.product != "samples":
        return None
    return filters_table(klass).get((n, kind))


def side_by_side_table(cfg: OptimiseSection, kind: str, n: int, items) -> str:
    """Per target three rows: the thesis's printed best (NCS), the thesis grid evaluated on
    our data, and the best gradient optimum, each with the thesis's mean and our/thesis."""
    thesis_grid = {**THESIS_GRID, **cfg.grid_spec()} == THESIS_GRID
    grid_name = "thesis grid, our data" if thesis_grid else "configured grid, our data"
    bounds = getattr(cfg.filters.get(kind), "bounds", None)
    lo, hi = (bounds or {}).get("radius", default_radius_bounds(n))
    if thesis_grid and (lo > extent_to_radius(3, n) + 1e-12 or hi < extent_to_radius(21, n)):
        grid_name = f"thesis grid inside radius bounds [{lo:g}, {hi:g}], our data"
    e_lo, e_hi = min(EXTENTS), max(EXTENTS)
    lines = [
        f"| target | setting | mean ΔE00 | thesis ({DATA.split(',')[0]}) | ours/thesis | "
        "extent e | radius r | shape parameters | note |",
        "|" + " --- |" * 9,
    ]
    for target, results, free in items:
        illums = target.rsplit(": ", 1)[-1].split("+")
        cell = _thesis_cell(cfg, kind, n, illums)
        t_mean = cell.get("mean") if cell else None
        t_text = "—" if t_mean is None else f"{t_mean:.3f}"
        if cell:
            e = cell.get("extent")
            digits = {"alpha": 2, "tau": 2, "b": 1, "c": 1}  # as the thesis prints them
            shape = ", ".join(
                f"{k}={number_text(cell[k], d)}" for k, d in digits.items() if k in cell
            )
            lines.append(
                f"| {target} | thesis's printed best ({DATA}) | {t_text} | {t_text} | – | "
                f"{e if e is not None else '—'} | "
                f"{f'{extent_to_radius(e, n):.4f}' if e is not None else '—'} | "
                f"{shape or '–'} | Table A.{1 if 'A' in illums else 2} |"
            )
        grid = next((r for r in results if r.solver == "grid"), None)
        gradient = [r for r in results if r.solver != "grid"]
        chosen = [(grid_name, grid)] if grid else []
        if gradient:
            best = min(gradient, key=lambda r: r.mean)
            chosen.append((f"gradient optimum ({best.solver})", best))
        for name, r in chosen:
            radius = r.params.get("radius")
            shape = ", ".join(f"{k}={r.params[k]:.3f}" for k in free if k != "radius")
            note = ""
            if radius is not None:
                e = float(radius_to_extent(radius, n))
                if e > e_hi + 1e-6 or e < e_lo - 1e-6:
                    note = f"outside the thesis's grid (e = {e_lo}…{e_hi})"
            ratio = "—" if not t_mean else f"{r.mean / t_mean:.2f}"
            lines.append(
                f"| {target} | {name} | {r.mean:.4f} | {t_text} | {ratio} | "
                f"{_extent_text(radius, n) if radius is not None else '–'} | "
                f"{f'{radius:.4f}' if radius is not None else '–'} | {shape or '–'} | "
                f"{note} |"
            )
    return "\n".join(lines)


def parameter_table(items) -> str:
    """Best result (lowest mean over solvers) per target: how parameters move."""
    free = items[0][2]
    lines = [
        "| target | best solver | mean ΔE00 | " + " | ".join(free) + " |",
        "|" + " --- |" * (3 + len(free)),
    ]
    for target, results, _ in items:
        best = min(results, key=lambda r: r.mean)
        vals = " | ".join(
            _fmt_value(best.params["wavelengths" if k.startswith("wavelengths") else k])
            for k in free
        )
        lines.append(f"| {target} | {best.solver} | {best.mean:.4f} | {vals} |")
    return "\n".join(lines)


def meyer_targets(done: Mapping) -> dict[tuple[int, str], list[str]]:
    """(N, target) → illuminant names of every tuned target with a result: the rows of the
    Meyer-wavelength table of :func:`beyond_markdown` (its means are computed by the caller)."""
    out: dict[tuple[int, str], list[str]] = {}
    for (_, n), items in done.items():
        for target, results, _ in items:
            if results:
                out.setdefault((n, target), target.rsplit(": ", 1)[-1].split("+"))
    return out


def _on_set(set_name: str) -> str:
    """`` on `ohta24` `` for a heading, or nothing without a set name."""
    return f" — reflectances `{Path(set_name).name}`" if set_name else ""


def beyond_markdown(
    cfg: OptimiseSection,
    done: Mapping,
    unfiltered: Mapping,
    skipped: list[str],
    meyer: Mapping[tuple[int, str], tuple[float, float]],
    set_name: str = "",
) -> str:
    """Side-by-side summary of the beyond entries: every entry's best mean per (N, target)
    beside the uniform unfiltered PS-N and Meyer's Gauss wavelengths unfiltered, and the
    flags explained. ``unfiltered`` maps (N, illuminant names) to the unfiltered mean,
    ``meyer`` maps :func:`meyer_targets`' keys to the unfiltered means at Meyer's
    wavelengths (weight x̄+ȳ+z̄, weight ȳ), ``skipped`` names the targets without a grid;
    ``set_name`` (a run with several reflectance sets) goes into the heading."""
    parts = [
        "",
        "## Beyond the thesis: integrated weights, separate filters, learned wavelengths"
        + _on_set(set_name),
    ]
    parts += [
        "",
        "Every tuned mean beside its baselines: PS-N unfiltered at uniform wavelengths, "
        "Meyer's (1988) Gaussian-quadrature wavelengths unfiltered (weight x̄+ȳ+z̄ and ȳ on "
        "380–780 nm), and, per entry, its first and best start.",
        "",
        "| N | target | entry | what | best mean ΔE00 | unfiltered | best start | "
        "evaluations | solver | flag |",
        "|" + " --- |" * 10,
    ]
    meyer_rows = {}
    flags = []
    for (kind, n), items in done.items():
        entry = cfg.beyond.get(kind)
        what = _beyond.describe(entry) if entry else f"{kind} (thesis schema)"
        for target, results, _ in items:
            if not results:
                continue
            best = min(results, key=lambda r: r.mean)
            b = best.baseline
            illums = target.rsplit(": ", 1)[-1].split("+")
            warp = entry is not None and _beyond.entry_is_warp(entry)
            if not warp:  # Meyer's wavelengths are PS-N's baselines
                meyer_rows.setdefault((n, target), illums)
            parts.append(
                f"| {n} | {target} | {kind} | {what} | {best.mean:.4f} | "
                f"{_num(b.get('unfiltered'))} | {_num(b.get('best_start'))} | "
                f"{best.evaluations} | {best.solver} | "
                f"{'worse_than_baseline' if b.get('worse') else ''} |"
            )
            for r in results:
                if r.baseline.get("worse"):
                    flags.append(
                        f"- {'MESE' if warp else 'PS'}{n} {kind}, {target}, {r.solver}: "
                        f"{r.mean:.4f} is "
                        f"{r.baseline['why']} (unfiltered {r.baseline['unfiltered']:.4f}, best "
                        f"start {_num(r.baseline.get('best_start'))}): the solver stopped "
                        "before reaching the better point (a local minimum or the step "
                        "limit); the better start's value is the honest one to use."
                    )
            sweep = best.baseline.get("sweep")
            if sweep:
                (rs, ms), (ri, mi) = sweep["sampled"], sweep["integrated"]
                parts.append(
                    f"| {n} | {target} | {kind} | radius sweep at the tuned shape: best "
                    f"sampled r = {rs:.3f} ({ms:.4f}), integrated r = {ri:.3f} ({mi:.4f}) | "
                    "– | – | – | – | sweep | |"
                )
    if meyer_rows:
        parts += [
            "",
            "Meyer's wavelengths without a filter (samples product, linear reconstruction "
            "between the nodes, zero outside them):",
            "",
            "| N | target | uniform unfiltered | Meyer x̄+ȳ+z̄ | Meyer ȳ |",
            "|" + " --- |" * 5,
        ]
        for (n, target), illums in meyer_rows.items():
            cmf_sum, ybar = meyer[(n, target)]
            unf = _num(unfiltered.get((n, tuple(illums))))
            parts.append(f"| {n} | {target} | {unf} | {cmf_sum:.4f} | {ybar:.4f} |")
    if skipped:
        parts += [
            "",
            "Grid search not run (no thesis grid for separate filters or learned "
            "wavelengths): " + ", ".join(sorted(set(skipped))) + ".",
        ]
    if flags:
        parts += ["", "Flagged results (`worse_than_baseline`):", "", *flags]
    else:
        parts += ["", "No tuned result is worse than its unfiltered mean or its best start."]
    return "\n".join(parts) + "\n"


def optimise_markdown(
    cfg: OptimiseSection,
    done: Mapping,
    gen_rows: list[tuple],
    figures: list[Path],
    out_dir: Path,
    heatmaps: Sequence[Path] = (),
    set_name: str = "",
) -> str:
    """The section's markdown; ``figures`` and ``heatmaps`` (the Mitchell (b, c) slices, a
    subset of ``figures``) are linked relative to ``out_dir``; ``set_name`` (a run with
    several reflectance sets, each tuned on its own) goes into the heading."""
    parts = [
        "## Filter tuning: gradient solvers vs the thesis's grid search" + _on_set(set_name),
        "",
    ]
    tail = cfg.tail_dict()
    parts.append(
        f"Objective: {'mean ΔE00' if tail is None else 'mean ΔE00 + tail ' + json.dumps(tail)}"
        f"; reported means are always the plain mean ΔE00. Solvers: "
        f"{', '.join(cfg.solvers)}; {cfg.starts} starts (seed {cfg.seed}), at most "
        f"{cfg.max_steps} steps. Grid: the thesis's resolution unless configured. "
        "Evaluations count objective evaluations (grid: grid points); wall time excludes "
        "compilation (0 when an already compiled program was reused)."
    )
    for (kind, n), items in done.items():
        beyond = kind in cfg.beyond
        title = f"{kind} — {_beyond.describe(cfg.beyond[kind])}" if beyond else kind
        warp = beyond and _beyond.entry_is_warp(cfg.beyond[kind])
        parts += ["", f"### {'MESE' if warp else 'PS'}{n}, {title}", ""]
        if warp:
            parts += ["The `unfiltered` column is MESE-N with the linear warp.", ""]
        parts.append(comparison_table(items))
        parts += (
            []
            if beyond
            else [
                "",
                f"The thesis side by side, PS{n} {kind} (extent e in dense 5 nm samples, "
                "r = 2.5·e/Δ_N; the thesis's data differ, so compare positions, not digits):",
                "",
                side_by_side_table(cfg, kind, n, items),
            ]
        )
        if len(items) > 1:
            parts += [
                "",
                f"Tuned parameters by target (best solver), PS{n} {kind}:",
                "",
                parameter_table(items),
            ]
    maps = [f for f in figures if f in set(heatmaps)]
    others = [f for f in figures if f not in set(heatmaps)]
    if maps:
        parts += ["", "### Mitchell: mean ΔE00 over (b, c) at each solver's own radius", ""]
        parts.append(
            "One panel per solver: the (b, c) slice at the radius that solver found, with its "
            "optimum (a point on that slice). Gradient paths move in (radius, b, c); the "
            "dashed line is their projection onto the slice (the radius varies along it, "
            "from the legend's first to its last value). White dots: the grid's (b, c) "
            "points, drawn only on the grid solver's slice (its radius is a grid radius)."
        )
        parts += ["", *(f"![{f.stem}]({f.relative_to(out_dir).as_posix()})" for f in maps)]
    if others:
        parts += ["", "### Figures", ""]
        parts += [f"![{f.stem}]({f.relative_to(out_dir).as_posix()})" for f in others]
    if gen_rows:
        g = cfg.generalise
        parts += [
            "",
            f"### Generalisation: tuned on {g.train}",
            "",
            "| filter | N | illuminants | solver | train mean | test set | test mean |",
            "|" + " --- |" * 7,
        ]
        parts += [
            f"| {k} | {n} | {il} | {s} | {tr:.4f} | {t} | {te:.4f} |"
            for k, n, il, s, tr, t, te in gen_rows
        ]
    return "\n".join(parts) + "\n"

"""The ``optimise:`` section of a run config: gradient tuning of PS-N filters side by side
with the thesis's grid search.

Schema (every key optional except ``filters``; defaults shown)::

    optimise:
      samples: [8, 16]            # N of PS-N (int or list)
      product: samples            # or interpolants (SPEC §3)
      edge: zero                  # or renormalize (SPEC §4)
      filters:                    # kind → what to tune
        mitchell:
          tune: [radius, b, c]    # default: radius and all shape parameters of the kind
          bounds: {b: [-3, 3], c: [-3, 3]}   # defaults: DEFAULT_BOUNDS; radius per N:
                                  #   default_radius_bounds(N), around the whole thesis grid
          start: {radius: 2.5, b: 0.33, c: 0.33}                  # first start (else centre)
          fixed: {}               # values of parameters not tuned (else the kind's defaults)
        lanczos:  {tune: [radius, tau], bounds: {radius: [0.1, 10.5], tau: [0.05, 5]}}
        gaussian: {tune: [radius, alpha], bounds: {alpha: [1e-4, 5]}}
        learned_prefilter:        # PS-N's (N, 81) matrix from the tuned entry it names
          {kind: free, from: mitchell, smoothness: 1.0, max_steps: 200}   # (in-sample)
      per: [label, illuminant]    # label: each group jointly; illuminant: each one alone
      solvers: [optimistix-bfgs, jaxopt-lbfgsb, grid]
      starts: 8                   # gradient starts (centre/start + Halton, fixed by seed)
      seed: 0
      max_steps: 200
      rtol: 1.0e-6                # optimistix Cauchy test
      atol: 1.0e-8
      gtol: 1.0e-6                # jaxopt projected-gradient norm
      screen: 4                   # shape points per radius level (edge-discontinuous kernels)
      tail: null                  # or {kind: lse, weight: w, temperature: t}
                                  #    {kind: q97.5, weight: w, bandwidth: h}
      grid:                       # thesis resolution: [start, stop, step], stop included;
        extent: [3, 21, 2]        #   extent e → radius 2.5·e/Δ_N per N (or radius: [...]);
                                  #   explicit values: {values: [...]}
        b: [-3, 3, 0.2]
        c: [-3, 3, 0.2]
        tau: [0.05, 5, 0.05]
        alpha: [0.05, 5, 0.05]
      heatmap: {resolution: 41}   # Mitchell (b, c) slices, one per solver at its own radius
                                  #   (figures/optimise_PS<N>_mitchell_<target>.png); false: none
      generalise: {train: aces190, test: [cie2017]}   # tune on one set, score on others

A ``kind: free`` entry (issue 24) runs after the entry it names, from that entry's best
result per target (:func:`_free_job`); its row's ``params`` summarise the run and name the
JSON file under ``weights/`` that holds the matrix.

``tail`` changes what is minimised; the reported ``mean`` is always the plain mean ΔE00.
With ``generalise`` the tuning uses the ``train`` set (the spectra whose labels start with
``train:``, else the named dataset) and every result is also scored on each ``test`` set.

This module holds the tuning loop (:func:`run_optimise`, which takes the typed
:class:`~._schema.OptimiseSection` as validated); the schema is :mod:`._optimise_schema`
(:func:`validate_optimise`, jax-free, re-exported here), the section's tables and markdown
are in :mod:`._optimise_tables`, its Mitchell heat map in :mod:`.figures`
(:func:`~.figures.mitchell_heatmap`).
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
from collections.abc import Mapping

import numpy as np

from ..colorimetry import gauss_wavelengths
from ..datasets import reflectances as load_reflectances
from ..evaluation import Evaluator, resolve_illuminants
from ..filters import (  # noqa: F401 - DEFAULT_RADIUS_MAX re-exported
    DEFAULT_RADIUS_MAX,
    FREE,
    default_radius_bounds,
    filter_parameter_names,
    free_weights_from,
)
from ..representations import PointSampling
from ..solvers import (
    Objective,
    TuneResult,
    auto_sweep_dtype,
    grid_in_bounds,
    make_solver,
    sweep_objective,
    tune,
    tune_free,
)
from . import _beyond
from ._columns import OPTIMISE_COLUMNS
from ._io import atomic_write_json, safe_file_stem
from ._optimise_schema import (  # noqa: F401 - the schema, re-exported under its old home
    DEFAULT_BOUNDS,
    SOLVER_NAMES,
    validate_optimise,
)
from ._optimise_tables import (
    beyond_markdown,
    meyer_targets,
    optimise_markdown,
    side_by_side_table,
)
from ._schema import BeyondEntry, FreeEntry, OptimiseSection
from .figures import mitchell_heatmap

#: The columns of optimise.csv (SPEC §6), in order.
COLUMNS = OPTIMISE_COLUMNS
#: Where the section's figures go, relative to the run directory (as the study's own).
FIGURES_DIR = "figures"
#: Where the free entries' learned matrices go (JSON), relative to the run directory.
WEIGHTS_DIR = "weights"
#: The ``solver`` of a free entry's optimise.csv row.
FREE_SOLVER = "tune_free"
#: The thesis side-by-side table (:mod:`._optimise_tables`), under its earlier name.
_side_by_side_table = side_by_side_table


def as_section(section: OptimiseSection | Mapping) -> OptimiseSection:
    """The typed section as it is; a raw ``optimise:`` mapping validated once."""
    return section if isinstance(section, OptimiseSection) else validate_optimise(section)


# -- running ------------------------------------------------------------------------------


def _subset(reflectances: tuple[list[str], np.ndarray], name: str) -> np.ndarray:
    """The spectra of set ``name`` (labels ``name:…``), else the named dataset."""
    labels, arr = reflectances
    if name == "builtin":
        return np.asarray(arr)
    idx = [i for i, lab in enumerate(labels) if str(lab).startswith(f"{name}:")]
    if idx:
        return np.asarray(arr)[idx]
    return load_reflectances(name)[1]


def _targets(groups: Mapping[str, list[str]], per: list[str]) -> list[tuple[str, list[str]]]:
    """(label, illuminants) pairs: each group jointly and/or each illuminant alone."""
    out = []
    for label, names in groups.items():
        if "label" in per:
            out.append((label, list(names)))
        if "illuminant" in per:
            out.extend((label, [n]) for n in names if len(names) > 1 or "label" not in per)
    return out


def _row(
    n: int, label: str, illums: list[str], kind: str, r: TuneResult, method: str = "PS"
) -> dict:
    b = r.baseline
    return {
        "method": method,
        "samples": n,
        "label": label,
        "illuminants": "+".join(illums),
        "filter": kind,
        "solver": r.solver,
        "params": json.dumps(r.evaluated or r.params, sort_keys=True),
        "mean": r.mean,
        "evaluations": r.evaluations,
        "wall_s": r.wall_s,
        "compile_s": r.compile_s,
        "on_bound": r.on_bound,
        "unfiltered_mean": b.get("unfiltered"),
        "start_mean": b.get("start"),
        "best_start_mean": b.get("best_start"),
        "worse_than_baseline": b.get("worse"),
    }


def progress_jobs(jobs: list, enabled: bool, stream=None):
    """``jobs`` wrapped in a tqdm bar on ``stream`` (stderr) when ``enabled`` and the stream
    is a terminal; the list itself otherwise (no bar in logs or CI, as docs/config.md says)."""
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    if not enabled or not (callable(isatty) and isatty()):
        return jobs
    from tqdm import tqdm

    return tqdm(jobs, desc="optimise", leave=False, file=stream, dynamic_ncols=True)


def _objective_for(cfg: OptimiseSection, n: int, kind: str, illums, train, white: str):
    """(objective, illuminant spectra, representation) of one job of the section."""
    spec = cfg.filters[kind]
    _, s = resolve_illuminants(list(illums))
    fixed_w = None
    if isinstance(spec, BeyondEntry):
        rep = _beyond.representation_for(spec, n, cfg.edge, cfg.product)
        bounds = _beyond.full_bounds(spec, n, default_radius_bounds)
        fixed_w = _beyond.fixed_wavelengths(spec, n)
    else:
        rep = PointSampling(n, kind, cfg.edge, cfg.product)
        bounds = dict(spec.bounds)
        if "radius" in spec.tune and "radius" not in bounds:
            bounds["radius"] = default_radius_bounds(n)
    objective = Objective(
        Evaluator(rep, s, train, white),
        list(spec.tune),
        bounds,
        dict(spec.fixed),
        cfg.tail_dict(),
        wavelengths=fixed_w,
    )
    return objective, s, rep


def compile_ahead(
    section: OptimiseSection | Mapping,
    reflectances: tuple[list[str], np.ndarray],
    groups: dict[str, list[str]],
    white: str,
) -> list:
    """Callables that compile the section's value-and-gradient programs, what its solvers
    compile around them (:meth:`~spectral_jax.solvers.Solver.compile`) and its large
    grids' float32 sweep programs (one per distinct objective key), for a runner to run in
    worker threads while it sweeps; the tunes then find them compiled
    (``solvers._result.compiled`` is thread-safe; jit caches are shared)."""
    cfg = as_section(section)
    gradient = any(s != "grid" for s in cfg.solvers)
    options = {"max_steps": cfg.max_steps, "rtol": cfg.rtol, "atol": cfg.atol, "gtol": cfg.gtol}
    solvers = [make_solver(name, **options) for name in cfg.solvers]
    gen = cfg.generalise
    train = _subset(reflectances, gen.train) if gen else np.asarray(reflectances[1])
    jobs, seen = [], set()
    for n in cfg.samples:
        for kind in (k for k in cfg.filters if k not in cfg.free):  # tune_free: no ahead
            for _, illums in _targets(groups, cfg.per):
                if (n, kind, len(illums)) not in seen:  # the key decides the program
                    seen.add((n, kind, len(illums)))
                    jobs.append((n, kind, illums))

    def job(n, kind, illums):
        def compile_one() -> None:
            objective = _objective_for(cfg, n, kind, illums, train, white)[0]
            if gradient:
                objective.compile_value_and_grad()
            for solver in solvers:  # e.g. the optimistix loop around that program
                solver.compile(objective)
            if "grid" in cfg.solvers and objective.legacy:
                points = grid_in_bounds(objective, cfg.grid_spec())[1]
                if auto_sweep_dtype(len(points)) == "float32":
                    centre = (objective.lower + objective.upper) / 2
                    sweep_objective(objective, "float32").value_batch(centre[None])

        return compile_one

    return [job(*j) for j in jobs]


def run_optimise(
    section: OptimiseSection | Mapping,
    reflectances: tuple[list[str], np.ndarray],
    groups: dict[str, list[str]],
    white: str,
    out_dir: pathlib.Path,
    progress: bool = True,
    tag: str = "",
) -> dict:
    """Run the section: ``{"rows": [...optimise.csv rows], "markdown": str, "figures": [...]}``.

    ``groups`` maps labels to illuminant names; ``reflectances`` is (labels, array (K, 81));
    ``tag`` (e.g. the reflectance set's name when a run has several) prefixes figure names.
    Figures are written to ``out_dir/figures/``. ``progress`` shows a progress bar on
    stderr, only when stderr is a terminal (never in logs or CI).
    """
    cfg = as_section(section)
    out_dir = pathlib.Path(out_dir)
    fig_dir = out_dir / FIGURES_DIR
    fig_dir.mkdir(parents=True, exist_ok=True)
    gen = cfg.generalise
    train = _subset(reflectances, gen.train) if gen else np.asarray(reflectances[1])
    tests = {t: _subset(reflectances, t) for t in gen.test} if gen else {}
    targets = _targets(groups, cfg.per)
    kinds = [k for k in cfg.filters if k not in cfg.free] + list(cfg.free)  # sources first
    jobs = [(n, kind, t) for n in cfg.samples for kind in kinds for t in targets]
    jobs = progress_jobs(jobs, progress)
    rows, figures, heatmaps, done = [], [], [], {}
    gen_rows, skipped, unfiltered = [], [], {}
    best_of, free_done = {}, []  # (entry, N, label, illuminants) → its best TuneResult
    for n, kind, (label, illums) in jobs:
        spec = cfg.filters[kind]
        if isinstance(spec, FreeEntry):
            src = best_of.get((spec.source, n, label, tuple(illums)))
            key = (n, tuple(illums))
            out = _free_job(cfg, spec, n, label, illums, src, train, tests, white, out_dir, tag)
            if out is None:  # e.g. a grid-only section whose source has no grid
                free_done.append({"filter": kind, "samples": n, "label": label,
                                  "illuminants": "+".join(illums), "mean": None})  # fmt: skip
                continue
            row, test_means = out
            row["unfiltered_mean"] = unfiltered.get(key)
            base = [b for b in (row["unfiltered_mean"], row["start_mean"]) if b is not None]
            row["worse_than_baseline"] = row["mean"] > min(base) + _BASELINE_SLACK
            rows.append(row)
            free_done.append(row)
            gen_rows += [
                (kind, n, "+".join(illums), row["solver"], row["mean"], t, m)
                for t, m in test_means.items()
            ]
            continue
        beyond = isinstance(spec, BeyondEntry)
        objective, s, rep = _objective_for(cfg, n, kind, illums, train, white)
        warp = beyond and _beyond.entry_is_warp(spec)
        key = (n, tuple(illums), "MESE") if warp else (n, tuple(illums))
        if key not in unfiltered:  # the honest baseline: PS-N uniform unfiltered (MESE-n:
            # the linear warp)
            plain = rep if warp else PointSampling(n, None, cfg.edge, cfg.product)
            unfiltered[key] = float(Evaluator(plain, s, train, white).mean())
        test_evaluators = {t: Evaluator(rep, s, refl, white) for t, refl in tests.items()}
        results = []
        for solver in cfg.solvers:
            if solver == "grid" and not objective.legacy:
                skipped.append(f"PS{n} {kind} ({'+'.join(illums)})")
                continue
            r = tune(
                objective,
                solver,
                starts=spec.starts or cfg.starts,
                seed=cfg.seed,
                max_steps=cfg.max_steps,
                rtol=cfg.rtol,
                atol=cfg.atol,
                gtol=cfg.gtol,
                start=dict(spec.start),
                grid=cfg.grid_spec(),
                screen=cfg.screen,
            )
            r = dataclasses.replace(r, baseline=_baseline(objective, r, unfiltered[key]))
            results.append(r)
            rows.append(_row(n, label, illums, kind, r, "MESE" if warp else "PS"))
            old = best_of.get((kind, n, label, tuple(illums)))
            if old is None or r.mean < old.mean:
                best_of[(kind, n, label, tuple(illums))] = r
            for tname, test_ev in test_evaluators.items():
                test_mean = float(test_ev.mean(objective.evaluator_params(r.theta)))
                shown = pathlib.Path(tname).name  # a CSV by its file name
                gen_rows.append((kind, n, "+".join(illums), r.solver, r.mean, shown, test_mean))
        target = f"{label}: {'+'.join(illums)}"
        done.setdefault((kind, n), []).append((target, results, list(spec.tune)))
        if beyond and results:
            made, sweep = _beyond_figures(
                cfg, kind, spec, n, label, illums, s, objective, results, fig_dir, tag
            )
            figures += made
            if sweep is not None:  # the best result carries its radius sweep to the report
                i = min(range(len(results)), key=lambda j: results[j].mean)
                results[i] = dataclasses.replace(
                    results[i], baseline={**results[i].baseline, "sweep": sweep}
                )
        if kind == "mitchell" and cfg.heatmap and {"b", "c"} <= set(spec.tune):
            safe = "".join(ch if ch.isalnum() or ch in "+-_." else "_" for ch in tag)
            prefix = f"optimise_{safe}_" if tag else "optimise_"
            name = f"{prefix}PS{n}_mitchell_{safe_file_stem(label + '_' + '+'.join(illums))}.png"
            heatmaps.append(
                mitchell_heatmap(
                    objective,
                    results,
                    cfg.grid_spec(),
                    cfg.heatmap,
                    fig_dir / name,
                    f"PS{n} Mitchell, {target}",
                )
            )
            figures.append(heatmaps[-1])
    markdown = optimise_markdown(cfg, done, gen_rows, figures, out_dir, heatmaps, tag)
    if free_done:
        markdown += _free_markdown(cfg, free_done)
    if cfg.beyond:
        ps_done = {k: v for k, v in done.items() if not _is_warp_kind(cfg, k[0])}
        meyer = _meyer_means(cfg, ps_done, train, white)
        markdown += beyond_markdown(cfg, done, unfiltered, skipped, meyer, tag)
    return {"rows": rows, "markdown": markdown, "figures": figures}


def free_weights_path(tag: str, n: int, name: str, label: str, illums) -> str:
    """Where a free entry's learned matrix goes, relative to the run directory."""
    safe = "".join(ch if ch.isalnum() or ch in "+-_." else "_" for ch in tag)
    stem = safe_file_stem(label + "_" + "+".join(illums))
    return f"{WEIGHTS_DIR}/optimise_{safe + '_' if tag else ''}PS{n}_{name}_{stem}.json"


def _free_job(cfg, spec: FreeEntry, n, label, illums, src, train, tests, white, out_dir, tag):
    """One ``kind: free`` job (issue 24): the (N, 81) matrix starts at the weights of the
    source entry's best result on this target and is tuned by
    :func:`~spectral_jax.solvers.tune_free` on the same spectra and lights (in-sample; no
    validation set, so the last iterate is kept). Writes the matrix to its JSON sidecar;
    returns (its optimise.csv row without the unfiltered baseline, {test set: mean}), or
    None when the source has no result."""
    if src is None:
        return None
    source = cfg.filters[spec.source]
    kind = source.kind
    weights = getattr(source, "weights", "sampled")
    shape = {k: v for k, v in src.evaluated.items() if k in filter_parameter_names(kind)}
    w0 = free_weights_from(kind, n, shape, cfg.edge, weights)
    _, s = resolve_illuminants(list(illums))
    rep = PointSampling(n, FREE, cfg.edge, cfg.product)
    ev = Evaluator(rep, s, train, white)
    r = tune_free(
        ev,
        {"weights": w0},
        None,
        smoothness=spec.smoothness,
        rows=spec.rows,
        rows_weight=spec.rows_weight,
        bandwidth=spec.bandwidth,
        tail=cfg.tail_dict(),
        max_steps=spec.max_steps or cfg.max_steps,
    )
    w = np.asarray(r.params["weights"], dtype=float)
    mean = float(ev.mean({"weights": w}))  # re-evaluated, as every tuned row's mean
    test_means = {
        pathlib.Path(t).name: float(Evaluator(rep, s, refl, white).mean({"weights": w}))
        for t, refl in tests.items()
    }
    path = free_weights_path(tag, n, spec.name, label, illums)
    summary = {
        "from": spec.source,
        "start": shape | ({} if weights == "sampled" else {"weights": weights}),
        "matrix": path,
        "shape": list(w.shape),
        "smoothness": spec.smoothness,
        "rows": spec.rows,
        "bandwidth": spec.bandwidth,
        "steps": r.iterations,
        "stopped": r.stopped,
        "fitted": "in-sample",
    }
    atomic_write_json(
        pathlib.Path(out_dir) / path,
        {
            **summary,
            "samples": n,
            "edge": cfg.edge,
            "product": cfg.product,
            "label": label,
            "illuminants": list(illums),
            "mean": mean,
            "curve": r.curve,
            "filter": {"kind": FREE, "weights": w.tolist()},
        },
    )
    row = {
        "method": "PS",
        "samples": n,
        "label": label,
        "illuminants": "+".join(illums),
        "filter": spec.name,
        "solver": FREE_SOLVER,
        "params": json.dumps(summary, sort_keys=True),
        "mean": mean,
        "evaluations": r.evaluations,
        "wall_s": r.wall_s,
        "compile_s": r.compile_s,
        "on_bound": False,
        "start_mean": r.curve[0]["train"],
        "best_start_mean": r.curve[0]["train"],
    }
    return row, test_means


def _free_markdown(cfg: OptimiseSection, done: list[dict]) -> str:
    """The free-form prefilter entries' table: per target the start (the source entry's
    tuned kernel), the learned matrix's mean, the unfiltered baseline and the run."""
    parts = [
        "",
        "### Free-form prefilters (PS-N, `kind: free`)",
        "",
        "Each (N, 81) matrix starts at the weights of the entry it names (its best tuned "
        "result on the same target) and is tuned by L-BFGS (`spectral_jax.solvers."
        "tune_free`) on this section's spectra and lights: **in-sample** — no validation "
        "set, the last iterate is kept (held-out scores and early stopping: a `learned:` "
        "section, `configs/learned_prefilter.yaml`). Stored values stay N per spectrum; "
        "the matrix belongs to the renderer's import step. Start mean: the first iterate, "
        "the source's kernel weights (with `rows: sum` or a `bandwidth`, projected onto "
        "them). Each matrix is in the JSON file named in its row.",
        "",
        "| N | target | entry | from | start mean | learned mean | unfiltered | smoothness "
        "| steps | evaluations | wall s | matrix |",
        "|" + " --- |" * 12,
    ]
    for row in done:
        target = f"{row['label']}: {row['illuminants']}"
        spec = cfg.filters[row["filter"]]
        if row["mean"] is None:
            parts.append(
                f"| {row['samples']} | {target} | {row['filter']} | {spec.source} | – | not "
                "run: its source has no result | – | – | – | – | – | – |"
            )
            continue
        p = json.loads(row["params"])
        flag = " (worse_than_baseline)" if row["worse_than_baseline"] else ""
        parts.append(
            f"| {row['samples']} | {target} | {row['filter']} | {spec.source} | "
            f"{row['start_mean']:.4f} | {row['mean']:.4f}{flag} | "
            f"{_fmt(row['unfiltered_mean'])} | {p['smoothness']:g} | {p['steps']} "
            f"({p['stopped']}) | {row['evaluations']} | {row['wall_s']:.2f} | "
            f"`{p['matrix']}` |"
        )
    return "\n".join(parts) + "\n"


def _fmt(v) -> str:
    return "–" if v is None else f"{v:.4f}"


def _is_warp_kind(cfg: OptimiseSection, kind: str) -> bool:
    entry = cfg.beyond.get(kind)
    return entry is not None and _beyond.entry_is_warp(entry)


def _meyer_means(cfg, done, train, white) -> dict[tuple[int, str], tuple[float, float]]:
    """Unfiltered PS-N means at Meyer's Gauss wavelengths (weight x̄+ȳ+z̄, weight ȳ) for each
    (N, target) of :func:`~._optimise_tables.meyer_targets`: the beyond table's baselines."""
    out = {}
    for (n, target), illums in meyer_targets(done).items():
        _, s = resolve_illuminants(illums)
        ev = Evaluator(PointSampling(n, None, cfg.edge, cfg.product), s, train, white)
        out[(n, target)] = tuple(
            float(ev.mean({"wavelengths": np.asarray(gauss_wavelengths(n, w))}))
            for w in ("cmf_sum", "ybar")
        )
    return out


#: Slack for the worse-than-baseline flag (round-off of re-evaluations).
_BASELINE_SLACK = 1e-9


def _baseline(objective: Objective, r: TuneResult, unfiltered: float) -> dict:
    """Unfiltered mean, the first start's and the best start's mean, and the flag: a tuned
    mean above the unfiltered mean or above its best start (a solver that made things
    worse, or a start already better than the optimum it reports)."""
    saved = dict(objective.counts)
    if objective.tail is None:  # the objective is the mean: reuse its compiled program
        starts = [objective.value_and_grad(np.asarray(x))[0] for x in r.starts]
    else:
        starts = [objective.mean(np.asarray(x)) for x in r.starts]
    objective.counts.update(saved)  # report values, not solver evaluations
    first = starts[0] if starts else None
    best = min(starts) if starts else None
    reasons = []
    if r.mean > unfiltered + _BASELINE_SLACK:
        reasons.append("above unfiltered")
    if best is not None and r.mean > best + _BASELINE_SLACK:
        reasons.append("above its best start")
    return {
        "unfiltered": unfiltered,
        "start": first,
        "best_start": best,
        "worse": bool(reasons),
        "why": "; ".join(reasons),
    }


def _beyond_figures(cfg, kind, spec, n, label, illums, s, objective, results, fig_dir, tag):
    """Learned/Meyer wavelengths on the illuminants' spectra; for a shared integrated
    filter, mean ΔE against the radius with sampled and integrated weights (in ``fig_dir``).
    Returns (figure paths, the radius sweep's data or None)."""
    out, sweep = [], None
    safe = "".join(ch if ch.isalnum() or ch in "+-_." else "_" for ch in tag)
    stem = f"optimise_{safe + '_' if tag else ''}PS{n}_{kind}_" + safe_file_stem(
        label + "_" + "+".join(illums)
    )
    best = min(results, key=lambda r: r.mean)
    if spec.wavelengths != "uniform":
        rows = [
            (f"{spec.wavelengths} ({best.mean:.3f})", best.params["wavelengths"]),
            ("uniform", list(np.linspace(380, 780, n))),
            ("Meyer, x̄+ȳ+z̄", list(gauss_wavelengths(n, "cmf_sum"))),
            ("Meyer, ȳ", list(gauss_wavelengths(n, "ybar"))),
        ]
        out.append(
            _beyond.wavelength_figure(
                illums,
                s,
                rows,
                fig_dir / f"{stem}_wavelengths.png",
                f"PS{n} sample wavelengths, {kind} ({label})",
            )
        )
    rep = objective.evaluator.rep
    if spec.separate is None and spec.kind is not None and spec.weights != "sampled":
        shape = {k: v for k, v in best.params.items() if k not in ("radius", "wavelengths")}
        evs = {}
        for weights in ("sampled", "integrated"):
            r2 = PointSampling(n, spec.kind, rep.edge, rep.product, weights=weights)
            evs[weights] = Evaluator(
                r2, objective.evaluator.illuminants, objective.evaluator.reflectances
            )
        lo, hi = objective.bounds.get("radius", default_radius_bounds(n))
        path, sweep = _beyond.radius_sweep_figure(
            evs,
            shape,
            (lo, min(hi, 6.0)),
            fig_dir / f"{stem}_radius_sweep.png",
            f"PS{n} {spec.kind} ({label}), shape at the integrated optimum",
        )
        out.append(path)
    return out, sweep

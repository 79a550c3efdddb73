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

``tail`` changes what is minimised; the reported ``mean`` is always the plain mean ΔE00.
With ``generalise`` the tuning uses the ``train`` set (the spectra whose labels start with
``train:``, else the named dataset) and every result is also scored on each ``test`` set.

This module holds the schema (:func:`validate_optimise`) and the tuning loop
(:func:`run_optimise`); the section's tables and markdown are in :mod:`._optimise_tables`,
its Mitchell heat map in :mod:`.figures` (:func:`~.figures.mitchell_heatmap`).
"""

from __future__ import annotations

import difflib
import json
import math
import pathlib
import sys
from collections.abc import Mapping

import numpy as np

from ..datasets import REFLECTANCE_SETS, is_csv_path
from ..datasets import reflectances as load_reflectances
from ..evaluation import Evaluator, resolve_illuminants
from ..filters import (
    EDGE_MODES,
    FILTER_KERNELS,
    FILTER_SPECS,
    MAX_RADIUS,
    SHAPE_PARAMETERS,
    extent_to_radius,
    filter_parameter_names,
    filter_spec,
)
from ..representations import PointSampling
from ..representations.point import PRODUCT_MODES
from ..solvers import SOLVERS, THESIS_GRID, Objective, TuneResult, tune, validate_tail
from . import _beyond
from ._columns import OPTIMISE_COLUMNS
from ._errors import ConfigError, check_keys, expect_type
from ._io import safe_file_stem
from ._optimise_tables import (
    beyond_markdown,
    meyer_targets,
    optimise_markdown,
    side_by_side_table,
)
from .figures import mitchell_heatmap

#: The columns of optimise.csv (SPEC §6), in order.
COLUMNS = OPTIMISE_COLUMNS
#: Where the section's figures go, relative to the run directory (as the study's own).
FIGURES_DIR = "figures"
#: The thesis side-by-side table (:mod:`._optimise_tables`), under its earlier name.
_side_by_side_table = side_by_side_table
#: Default bounds of the shape parameters: a view of the registry
#: (``filters.FILTER_SPECS[kind].bounds``, their one home); the radius default depends on N
#: (:func:`default_radius_bounds`).
DEFAULT_BOUNDS = {p: b for spec in FILTER_SPECS.values() for p, b in spec.bounds.items()}
SECTION_KEYS = (
    "samples",
    "product",
    "edge",
    "filters",
    "per",
    "solvers",
    "starts",
    "seed",
    "max_steps",
    "rtol",
    "atol",
    "gtol",
    "screen",
    "tail",
    "grid",
    "heatmap",
    "generalise",
)
FILTER_KEYS = ("tune", "bounds", "start", "fixed")
#: Upper end of the default radius bounds (target spacings).
DEFAULT_RADIUS_MAX = 10.5


def default_radius_bounds(samples: int) -> tuple[float, float]:
    """Default radius bounds at PS-``samples``: from the thesis grid's narrowest radius
    (extent e = 3, r = 2.5·3/Δ_N) or 0.5 if that is smaller, to 10.5 target spacings. They
    contain the whole thesis grid (e = 3…21 is r = 0.06…0.39 at PS4, 0.28…1.97 at PS16) and
    the continuous optima, several of which lie beyond e = 21. Not lower: at e = 2 a target
    sample on a dense node sees that node alone (its neighbours sit on the support's edge),
    so Mitchell at its bound b = 3 (k(0) = 0) would have no weights at all."""
    return (min(0.5, float(extent_to_radius(3, samples))), DEFAULT_RADIUS_MAX)


PER_VALUES = ("label", "illuminant")
GRID_KEYS = ("extent", "radius", *SHAPE_PARAMETERS)
_NUMBER = (int, float)


def _closest(value, valid) -> str:
    close = difflib.get_close_matches(str(value), list(valid), n=1, cutoff=0.0)
    return f"; did you mean {close[0]!r}?" if close else ""


def _choice(value, valid, where: str) -> str:
    if value not in valid:
        raise ConfigError(
            f"{where}: unknown value {value!r}{_closest(value, valid)} (valid: {', '.join(valid)})"
        )
    return value


def _set_or_csv(value, where: str) -> str:
    """A built-in set name or an existing .csv/.csv.gz path (relative to the config file)."""
    if is_csv_path(value):
        if not pathlib.Path(value).is_file():
            raise ConfigError(f"{where}: no such file {value!r}")
        return value
    return _choice(value, REFLECTANCE_SETS, where)


def _as_list(value, where: str) -> list:
    if isinstance(value, str | int | float) and not isinstance(value, bool):
        return [value]
    return list(expect_type(value, list | tuple, where, "a value or a list"))


def _number(value, where: str, positive: bool = False) -> float:
    expect_type(value, _NUMBER, where, "a number")
    if not np.isfinite(value) or (positive and value <= 0):
        raise ConfigError(
            f"{where}: expected a {'positive ' if positive else ''}finite number, got {value!r}"
        )
    return float(value)


def _integer(value, where: str, minimum: int) -> int:
    expect_type(value, int, where, "an integer")
    if value < minimum:
        raise ConfigError(f"{where}: expected an integer ≥ {minimum}, got {value}")
    return int(value)


def _validate_filter(kind: str, spec, where: str, samples: list[int]) -> dict:
    """One ``filters.<kind>`` entry; a radius without given bounds gets
    :func:`default_radius_bounds` per N at run time (left out of ``bounds`` here)."""
    spec = {} if spec is None else spec
    check_keys(spec, FILTER_KEYS, where)
    names = filter_parameter_names(kind)
    tuned = _as_list(spec.get("tune", list(names)), f"{where}.tune")
    if not tuned:
        raise ConfigError(f"{where}.tune: at least one parameter")
    for name in tuned:
        if name not in names:
            raise ConfigError(
                f"{where}.tune: unknown parameter {name!r} of {kind}{_closest(name, names)} "
                f"(valid: {', '.join(names)})"
            )
    bounds = dict(spec.get("bounds") or {})
    check_keys(bounds, tuned, f"{where}.bounds")
    out_bounds = {}
    for name in tuned:
        if name == "radius" and name not in bounds:
            continue  # per N: default_radius_bounds
        b = bounds.get(name, filter_spec(kind).bounds.get(name))
        w = f"{where}.bounds.{name}"
        if b is None:
            raise ConfigError(f"{w}: no default bounds; give [lo, hi]")
        if not isinstance(b, list | tuple) or len(b) != 2:
            raise ConfigError(f"{w}: expected [lo, hi], got {b!r}")
        lo, hi = (_number(x, w) for x in b)
        if lo >= hi:
            raise ConfigError(f"{w}: lo must be < hi, got [{lo}, {hi}]")
        if name == "radius" and (lo <= 0 or hi > MAX_RADIUS):
            raise ConfigError(f"{w}: radius bounds must lie in (0, {MAX_RADIUS}], got {b!r}")
        out_bounds[name] = (lo, hi)
    start = dict(spec.get("start") or {})
    check_keys(start, tuned, f"{where}.start")
    for name, v in start.items():
        v = _number(v, f"{where}.start.{name}")
        boxes = (
            [out_bounds[name]]
            if name in out_bounds
            else [default_radius_bounds(n) for n in samples]
        )
        for lo, hi in boxes:
            if not lo <= v <= hi:
                raise ConfigError(
                    f"{where}.start.{name}: {v} is outside the bounds [{lo:g}, {hi:g}]"
                )
        start[name] = v
    fixed = dict(spec.get("fixed") or {})
    check_keys(fixed, [n for n in names if n not in tuned], f"{where}.fixed")
    fixed = {k: _number(v, f"{where}.fixed.{k}") for k, v in fixed.items()}
    if "radius" in fixed and fixed["radius"] <= 0:
        raise ConfigError(f"{where}.fixed.radius: must be > 0")
    return {"tune": tuned, "bounds": out_bounds, "start": start, "fixed": fixed}


def _validate_grid(grid, where: str) -> dict:
    grid = {} if grid is None else grid
    check_keys(grid, GRID_KEYS, where)
    out = {}
    for key, v in grid.items():
        w = f"{where}.{key}"
        if isinstance(v, Mapping):
            check_keys(v, ["values"], w)
            v = v.get("values")
            if not isinstance(v, list | tuple) or not v:
                raise ConfigError(f"{w}.values: expected a non-empty list of numbers")
            out[key] = {"values": [_number(x, w) for x in v]}
            continue
        if not isinstance(v, list | tuple) or not v:
            raise ConfigError(f"{w}: expected [start, stop, step] or a list of values")
        vals = [_number(x, w) for x in v]
        if len(v) == 3 and (vals[2] <= 0 or vals[1] < vals[0]):
            raise ConfigError(f"{w}: [start, stop, step] needs step > 0 and stop ≥ start")
        out[key] = tuple(vals) if len(v) == 3 else list(vals)
    return out


def validate_optimise(section: dict, where: str = "optimise") -> dict:
    """Check an ``optimise:`` section; return it normalised (defaults filled in).

    Raises :class:`ConfigError` naming the bad key (and the closest valid key or value).
    """
    section = {k: v for k, v in section.items() if k != "_beyond"}  # our own output
    check_keys(section, SECTION_KEYS, where)
    if "filters" not in section:
        raise ConfigError(f"{where}: missing key 'filters'")
    out: dict = {}
    out["samples"] = [
        _integer(n, f"{where}.samples", 2)
        for n in _as_list(section.get("samples", [16]), f"{where}.samples")
    ]
    out["product"] = _choice(section.get("product", "samples"), PRODUCT_MODES, f"{where}.product")
    out["edge"] = _choice(section.get("edge", "zero"), EDGE_MODES, f"{where}.edge")
    filters = section["filters"]
    if not isinstance(filters, Mapping) or not filters:
        raise ConfigError(f"{where}.filters: expected a non-empty mapping kind → settings")
    # beyond-thesis entries (integrated / separate / learned wavelengths) stay as given in
    # ``filters`` (so the output validates again) and are normalised into ``_beyond``
    out["filters"], out["_beyond"] = {}, {}
    for kind, spec in filters.items():
        if _beyond.is_beyond(kind, spec):
            out["_beyond"][kind] = _beyond.validate_entry(
                kind, spec, f"{where}.filters.{kind}", out["samples"], _validate_filter
            )
            out["filters"][kind] = spec
            continue
        _choice(kind, list(FILTER_KERNELS), f"{where}.filters")
        out["filters"][kind] = _validate_filter(
            kind, spec, f"{where}.filters.{kind}", out["samples"]
        )
    out["per"] = [
        _choice(p, PER_VALUES, f"{where}.per")
        for p in _as_list(section.get("per", ["label"]), f"{where}.per")
    ]
    out["solvers"] = [
        _choice(s, list(SOLVERS), f"{where}.solvers")
        for s in _as_list(section.get("solvers", list(SOLVERS)), f"{where}.solvers")
    ]
    if not out["per"] or not out["solvers"]:
        raise ConfigError(f"{where}: 'per' and 'solvers' need at least one entry")
    out["starts"] = _integer(section.get("starts", 8), f"{where}.starts", 1)
    out["seed"] = _integer(section.get("seed", 0), f"{where}.seed", 0)
    out["max_steps"] = _integer(section.get("max_steps", 200), f"{where}.max_steps", 1)
    out["screen"] = _integer(section.get("screen", 4), f"{where}.screen", 1)
    for key, default in (("rtol", 1e-6), ("atol", 1e-8), ("gtol", 1e-6)):
        out[key] = _number(section.get(key, default), f"{where}.{key}", positive=True)
    try:
        out["tail"] = validate_tail(section.get("tail"))
    except ValueError as e:
        raise ConfigError(f"{where}.tail: {e}") from None
    out["grid"] = _validate_grid(section.get("grid"), f"{where}.grid")
    for kind, spec in out["filters"].items():
        if kind in out["_beyond"]:
            continue
        for name in spec["tune"]:
            if name != "radius" and name not in {**THESIS_GRID, **out["grid"]}:
                raise ConfigError(f"{where}.grid: no grid for {kind} parameter {name!r}")
    heat = section.get("heatmap", {"resolution": 41})
    if heat is True:
        heat = {"resolution": 41}
    if heat not in (False, None):
        check_keys(heat, ["resolution"], f"{where}.heatmap")
        heat = {
            "resolution": _integer(heat.get("resolution", 41), f"{where}.heatmap.resolution", 2)
        }
    out["heatmap"] = heat or None
    gen = section.get("generalise")
    if gen is not None:
        check_keys(gen, ["train", "test"], f"{where}.generalise")
        if "train" not in gen or "test" not in gen:
            raise ConfigError(f"{where}.generalise: needs 'train' and 'test'")
        train = _set_or_csv(gen["train"], f"{where}.generalise.train")
        tests = [
            _set_or_csv(t, f"{where}.generalise.test")
            for t in _as_list(gen["test"], f"{where}.generalise.test")
        ]
        gen = {"train": train, "test": tests}
    out["generalise"] = gen
    legacy = {k: v for k, v in out["filters"].items() if k not in out["_beyond"]}
    _check_budgets_and_domains({**out, "filters": legacy}, where)
    return out


def _grid_count(v) -> float:
    """Number of values of one grid axis spec without building it."""
    if isinstance(v, Mapping):
        v = v["values"] if "values" in v else (v["start"], v["stop"], v["step"])
    if isinstance(v, tuple) and len(v) == 3:
        ratio = (v[1] - v[0]) / v[2]
        return math.floor(ratio + 1e-9) + 1 if math.isfinite(ratio) else math.inf
    return len(v)


def _check_budgets_and_domains(out: dict, where: str) -> None:
    """Sizes against :mod:`spectral_jax._limits` and parameters against the kernels' domains
    (``filters.FILTER_DOMAINS``; PS-N's smallest usable radius), before anything runs."""
    from .._limits import check_limit
    from ..filters._kernels import check_tuning_domain
    from ..filters._resample import min_radius

    check_limit("samples", max(out["samples"]), f"{where}.samples", ConfigError)
    if out["heatmap"]:
        res = out["heatmap"]["resolution"]
        check_limit("heatmap_cells", res * res, f"{where}.heatmap.resolution", ConfigError)
    spec = {**THESIS_GRID, **out["grid"]}
    for kind, f in out["filters"].items():
        at = f"{where}.filters.{kind}"
        try:
            check_tuning_domain(kind, f["bounds"], f["fixed"], at)
        except ValueError as e:
            raise ConfigError(str(e)) from None
        lo_r = f["bounds"]["radius"][0] if "radius" in f["bounds"] else f["fixed"].get("radius")
        for n in out["samples"]:
            if lo_r is not None and not lo_r > min_radius(n):
                raise ConfigError(
                    f"{at}: radius {lo_r:g} on PS{n} leaves target samples with no dense "
                    f"node in the support; PS{n} needs radius > {min_radius(n):.4g}"
                )
        if "grid" in out["solvers"]:
            points = 1.0
            for name in f["tune"]:
                key = name if name != "radius" or "radius" in spec else "extent"
                points *= _grid_count(spec[key])
            check_limit("grid_points", points, f"{where}.grid ({kind})", ConfigError)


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


def _row(n: int, label: str, illums: list[str], kind: str, r: TuneResult) -> dict:
    b = r.baseline
    return {
        "method": "PS",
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


def run_optimise(
    section: dict,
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
    cfg = validate_optimise(section)
    out_dir = pathlib.Path(out_dir)
    fig_dir = out_dir / FIGURES_DIR
    fig_dir.mkdir(parents=True, exist_ok=True)
    gen = cfg["generalise"]
    train = _subset(reflectances, gen["train"]) if gen else np.asarray(reflectances[1])
    tests = {t: _subset(reflectances, t) for t in gen["test"]} if gen else {}
    targets = _targets(groups, cfg["per"])
    jobs = [(n, kind, t) for n in cfg["samples"] for kind in cfg["filters"] for t in targets]
    jobs = progress_jobs(jobs, progress)
    rows, figures, heatmaps, done = [], [], [], {}
    gen_rows, skipped, unfiltered = [], [], {}
    for n, kind, (label, illums) in jobs:
        beyond = kind in cfg["_beyond"]
        spec = cfg["_beyond"][kind] if beyond else cfg["filters"][kind]
        _, s = resolve_illuminants(illums)
        fixed_w = None
        if beyond:
            rep = _beyond.representation_for(spec, n, cfg["edge"], cfg["product"])
            bounds = _beyond.full_bounds(spec, n, default_radius_bounds)
            fixed_w = _beyond.fixed_wavelengths(spec, n)
        else:
            rep = PointSampling(n, kind, cfg["edge"], cfg["product"])
            bounds = dict(spec["bounds"])
            if "radius" in spec["tune"] and "radius" not in bounds:
                bounds["radius"] = default_radius_bounds(n)
        objective = Objective(
            Evaluator(rep, s, train, white),
            spec["tune"],
            bounds,
            spec["fixed"],
            cfg["tail"],
            wavelengths=fixed_w,
        )
        key = (n, tuple(illums))
        if key not in unfiltered:  # the honest baseline: PS-N, uniform, no filter
            plain = PointSampling(n, None, cfg["edge"], cfg["product"])
            unfiltered[key] = float(Evaluator(plain, s, train, white).mean())
        test_evaluators = {t: Evaluator(rep, s, refl, white) for t, refl in tests.items()}
        results = []
        for solver in cfg["solvers"]:
            if solver == "grid" and not objective.legacy:
                skipped.append(f"PS{n} {kind} ({'+'.join(illums)})")
                continue
            r = tune(
                objective,
                solver,
                starts=cfg["starts"],
                seed=cfg["seed"],
                max_steps=cfg["max_steps"],
                rtol=cfg["rtol"],
                atol=cfg["atol"],
                gtol=cfg["gtol"],
                start=spec["start"],
                grid=cfg["grid"],
                screen=cfg["screen"],
            )
            r.baseline = _baseline(objective, r, unfiltered[key])
            results.append(r)
            rows.append(_row(n, label, illums, kind, r))
            for tname, test_ev in test_evaluators.items():
                test_mean = float(test_ev.mean(objective.evaluator_params(r.theta)))
                shown = pathlib.Path(tname).name  # a CSV by its file name
                gen_rows.append((kind, n, "+".join(illums), r.solver, r.mean, shown, test_mean))
        target = f"{label}: {'+'.join(illums)}"
        done.setdefault((kind, n), []).append((target, results, list(spec["tune"])))
        if beyond and results:
            figures += _beyond_figures(
                cfg, kind, spec, n, label, illums, s, objective, results, fig_dir, tag
            )
        if kind == "mitchell" and cfg["heatmap"] and {"b", "c"} <= set(spec["tune"]):
            safe = "".join(ch if ch.isalnum() or ch in "+-_." else "_" for ch in tag)
            prefix = f"optimise_{safe}_" if tag else "optimise_"
            name = f"{prefix}PS{n}_mitchell_{safe_file_stem(label + '_' + '+'.join(illums))}.png"
            heatmaps.append(
                mitchell_heatmap(
                    objective,
                    results,
                    cfg["grid"],
                    cfg["heatmap"]["resolution"],
                    fig_dir / name,
                    f"PS{n} Mitchell, {target}",
                )
            )
            figures.append(heatmaps[-1])
    markdown = optimise_markdown(cfg, done, gen_rows, figures, out_dir, heatmaps)
    if cfg["_beyond"]:
        meyer = _meyer_means(cfg, done, train, white)
        markdown += beyond_markdown(cfg, done, unfiltered, skipped, meyer)
    return {"rows": rows, "markdown": markdown, "figures": figures}


def _meyer_means(cfg, done, train, white) -> dict[tuple[int, str], tuple[float, float]]:
    """Unfiltered PS-N means at Meyer's Gauss wavelengths (weight x̄+ȳ+z̄, weight ȳ) for each
    (N, target) of :func:`~._optimise_tables.meyer_targets`: the beyond table's baselines."""
    from ..colorimetry._quadrature import gauss_wavelengths

    out = {}
    for (n, target), illums in meyer_targets(done).items():
        _, s = resolve_illuminants(illums)
        ev = Evaluator(PointSampling(n, None, cfg["edge"], cfg["product"]), s, train, white)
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
    filter, mean ΔE against the radius with sampled and integrated weights (in ``fig_dir``)."""
    out = []
    safe = "".join(ch if ch.isalnum() or ch in "+-_." else "_" for ch in tag)
    stem = f"optimise_{safe + '_' if tag else ''}PS{n}_{kind}_" + safe_file_stem(
        label + "_" + "+".join(illums)
    )
    best = min(results, key=lambda r: r.mean)
    if spec["wavelengths"] != "uniform":
        from ..colorimetry._quadrature import gauss_wavelengths

        rows = [
            (f"{spec['wavelengths']} ({best.mean:.3f})", best.params["wavelengths"]),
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
    if spec["separate"] is None and spec["kind"] is not None and spec["weights"] != "sampled":
        shape = {k: v for k, v in best.params.items() if k not in ("radius", "wavelengths")}
        evs = {}
        for weights in ("sampled", "integrated"):
            r2 = PointSampling(n, spec["kind"], rep.edge, rep.product, weights=weights)
            evs[weights] = Evaluator(
                r2, objective.evaluator.illuminants, objective.evaluator.reflectances
            )
        lo, hi = objective.bounds.get("radius", default_radius_bounds(n))
        path, sweep = _beyond.radius_sweep_figure(
            evs,
            shape,
            (lo, min(hi, 6.0)),
            fig_dir / f"{stem}_radius_sweep.png",
            f"PS{n} {spec['kind']} ({label}), shape at the integrated optimum",
        )
        best.baseline["sweep"] = sweep
        out.append(path)
    return out

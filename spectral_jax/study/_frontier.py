"""The storage frontier of a run (issue 23): every representation the run evaluated — its
scenarios and its tuned optimise entries (PS filters, learned PS wavelengths, learned MESE
warps) — as stored values against mean and q97.5 ΔE00 and the measured time per
(spectrum × light) pair, per illuminant label and lights setting; a table, a Pareto plot
and ``frontier.csv``.

A run gets this section when it compares at least two methods and at least one of its rows
keeps the lights dense (``lights: dense``, or a method whose lights are always dense): the
question the frontier answers is what to store in a renderer that tabulates its lights.

Stored values are the reflectance's (SPEC §3: lights' cost apart): N for PS, RS, LIN,
MESE, SIGMOID; for CS and RE N plus two per spike, averaged over the run's reflectances
(their spike rule counts the spikes). Times come from the library's public evaluator:
``Evaluator.delta_e`` of the representation on the label's data, compiled once, the best of
a few calls, divided by the pairs it computes; one measurement per representation (its
program does not depend on the lights' values), on the first label that evaluates it.

The Pareto front (:func:`pareto_front`) is taken per (label, lights) over (stored values,
mean ΔE00): a point is on it when no other point has at most its stored values and at most
its mean, one of them strictly less.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..evaluation import Evaluator, summary_statistics
from ._io import csv_text, save_png

#: The columns of ``frontier.csv``, in order.
FRONTIER_COLUMNS = (
    "label",
    "lights",
    "representation",
    "method",
    "samples",
    "stored",
    "mean",
    "q97_5",
    "us_per_pair",
    "source",
    "params",
)
#: The mean ΔE00 under which :func:`cheapest_under` names the cheapest representation.
LIMIT = 1.0
#: Timed calls per representation (after one warm-up call); the best one counts.
REPEATS = 5
#: Methods whose lights are always dense (they represent reflectances only).
DENSE_ONLY = ("SIGMOID",)


@dataclasses.dataclass(frozen=True)
class Point:
    """One row of the frontier (a representation under one label and lights setting)."""

    label: str
    lights: str
    representation: str
    method: str
    samples: int
    stored: float
    mean: float
    q97_5: float
    us_per_pair: float
    source: str
    params: str = ""

    def as_row(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def pareto_front(points: Sequence[tuple[float, float]]) -> set[int]:
    """Indices of the points (cost, error) that no other point dominates (both ≤, one <).
    Equal points are all on the front."""
    keep = set()
    for i, (x, y) in enumerate(points):
        if not any(
            (a <= x and b <= y) and (a < x or b < y) for j, (a, b) in enumerate(points) if j != i
        ):
            keep.add(i)
    return keep


def fronts(points: Sequence[Point]) -> set[int]:
    """Indices of ``points`` on the Pareto front of their own (label, lights) group over
    (stored values, mean ΔE00)."""
    keep: set[int] = set()
    for key in dict.fromkeys((p.label, p.lights) for p in points):
        idx = [i for i, p in enumerate(points) if (p.label, p.lights) == key]
        front = pareto_front([(points[i].stored, points[i].mean) for i in idx])
        keep |= {idx[j] for j in front}
    return keep


def cheapest_under(points: Sequence[Point], limit: float = LIMIT) -> dict[tuple, Point | None]:
    """Per (label, lights): the point with the fewest stored values whose mean ΔE00 is below
    ``limit`` (ties: the lower mean), None where no point is."""
    out: dict[tuple, Point | None] = {}
    for p in points:
        key = (p.label, p.lights)
        best = out.get(key)
        if p.mean < limit and (best is None or (p.stored, p.mean) < (best.stored, best.mean)):
            out[key] = p
        else:
            out.setdefault(key, None)
    return out


def _lights_of(rep) -> str:
    return "dense" if rep.method in DENSE_ONLY else str(getattr(rep, "lights", "sampled"))


def wants_frontier(rows: Sequence[Mapping], representation: Callable) -> bool:
    """True when the rows compare ≥ 2 methods and one keeps the lights dense
    (``representation(row)`` builds a row's representation)."""
    if len({r["method"] for r in rows}) < 2:
        return False
    return any(_lights_of(representation(r)) == "dense" for r in rows)


def rep_label(rep, source: str = "") -> str:
    """``PS16 interpolants``, ``RS8``, ``MESE-6 learned warp``: what a frontier row names."""
    method = rep.method
    name = f"{method}-{rep.samples}" if method in ("MESE", "SIGMOID") else f"{method}{rep.samples}"
    if getattr(rep, "product", "samples") == "interpolants":
        name += " interpolants"
    return f"{name} {source}".strip()


def time_per_pair(ev: Evaluator, params: Mapping, repeats: int = REPEATS) -> float:
    """Seconds per (spectrum × light) pair of ``ev.delta_e(params)``: one warm-up call
    (compiles), then the best of ``repeats`` calls, over the I × K pairs it returns."""
    import jax

    jax.block_until_ready(ev.delta_e(params))
    best = math.inf
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        jax.block_until_ready(ev.delta_e(params))
        best = min(best, time.perf_counter() - t0)
    pairs = len(ev.illuminant_labels) * len(ev.reflectance_labels)
    return best / pairs


def mean_stored(rep, reflectances) -> float:
    """The reflectance's stored values averaged over ``reflectances``: N, plus two per spike
    for a method that keeps spikes (CS, RE: its ``mask`` marks them)."""
    mask = getattr(rep, "mask", None)
    if rep.method not in ("CS", "RE") or mask is None or not getattr(rep, "spikes", True):
        return float(rep.samples)
    spikes = np.asarray(mask(np.asarray(reflectances))).sum(axis=-1)
    return float(rep.samples + 2.0 * spikes.mean())


@dataclasses.dataclass
class Candidate:
    """A representation to put on the frontier: evaluated already (``stats``) or to be
    evaluated with ``params`` (a tuned entry)."""

    label: str
    rep: Any
    params: dict
    source: str
    stats: Mapping | None = None
    shown: str = ""


def build_points(
    candidates: Sequence[Candidate],
    data: Callable[[str], tuple[Any, Any]],
    repeats: int = REPEATS,
    workers: int | None = None,
) -> list[Point]:
    """Evaluate (where needed), time and price every candidate. ``data(label)`` gives the
    (illuminants, reflectances) arrays of a label. The programs compile first, in
    ``workers`` threads (XLA compiles without the GIL); the timed calls then run one at a
    time, after every compilation has finished."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    evaluators: dict[Any, Evaluator] = {}
    jobs = []
    for c in candidates:
        key = (c.rep, tuple(sorted(c.params)))  # one program per representation and params
        if key not in evaluators:
            evaluators[key] = Evaluator(c.rep, *data(c.label))
            jobs.append((evaluators[key], c.params))
        if c.stats is None:  # a tuned entry: evaluated on its own label's data
            jobs.append((Evaluator(c.rep, *data(c.label)), c.params))
    workers = workers or max(1, min(2, os.cpu_count() or 1))
    with ThreadPoolExecutor(workers, "spectral-jax-frontier") as pool:
        results = list(pool.map(lambda j: np.asarray(j[0].delta_e(j[1])), jobs))
    evaluated = iter(results)
    times, stored, points = {}, {}, []
    seen: set = set()
    for c in candidates:
        key = (c.rep, tuple(sorted(c.params)))
        if key not in seen:
            seen.add(key)
            next(evaluated)  # the compiling call's values (its stats, if any, come below)
        stats = c.stats if c.stats is not None else summary_statistics(next(evaluated))
        if key not in times:
            times[key] = time_per_pair(evaluators[key], c.params, repeats)
        if c.rep not in stored:
            stored[c.rep] = mean_stored(c.rep, data(c.label)[1])
        points.append(
            Point(
                label=c.label,
                lights=_lights_of(c.rep),
                representation=rep_label(c.rep, c.source),
                method=c.rep.method,
                samples=int(c.rep.samples),
                stored=stored[c.rep],
                mean=float(stats["mean"]),
                q97_5=float(stats["q97_5"]),
                us_per_pair=times[key] * 1e6,
                source=c.source or "scenario",
                params=c.shown,
            )
        )
    return points


def frontier_table(points: Sequence[Point]) -> str:
    """The full table: per (label, lights), sorted by stored values; bold: on the front."""
    front = fronts(points)
    lines = [
        "| label | lights | representation | stored values | mean ΔE00 | q97.5 | µs per pair |",
        "|---|---|---|---|---|---|---|",
    ]
    order = sorted(
        range(len(points)),
        key=lambda i: (points[i].label, points[i].lights, points[i].stored, points[i].mean),
    )
    labels = list(dict.fromkeys(p.label for p in points))
    order.sort(key=lambda i: labels.index(points[i].label))
    for i in order:
        p = points[i]
        name = f"**{p.representation}**" if i in front else p.representation
        stored = f"{p.stored:g}" if float(p.stored).is_integer() else f"{p.stored:.2f}"
        lines.append(
            f"| {p.label} | {p.lights} | {name} | {stored} | {p.mean:.3f} | {p.q97_5:.3f} | "
            f"{p.us_per_pair:.3f} |"
        )
    return "\n".join(lines)


def _point_text(p: Point) -> str:
    return (
        f"**{p.representation}** ({p.stored:g} stored values, mean {p.mean:.3f}, q97.5 "
        f"{p.q97_5:.3f}, {p.us_per_pair:.3f} µs per pair)"
    )


def frontier_cheapest_text(points: Sequence[Point], limit: float = LIMIT) -> list[str]:
    """One line per (label, lights): the cheapest representation under ``limit``, and the
    cheapest one that is not tuned on the scored spectra (a scenario row) when that differs."""
    plain = cheapest_under([p for p in points if p.source == "scenario"], limit)
    out = []
    for key, p in cheapest_under(points, limit).items():
        label, lights = key
        if p is None:
            out.append(f"- {label}, lights {lights}: none under {limit:g} mean ΔE00.")
            continue
        line = f"- {label}, lights {lights}: {_point_text(p)}"
        q = plain.get(key)
        if p.source != "scenario":
            line += "; untuned: " + (_point_text(q) if q is not None else "none")
        out.append(line + ".")
    return out


def frontier_pivot_table(points: Sequence[Point]) -> str:
    """The compact table (README): one row per representation, mean ΔE00 per label and
    lights setting, and its time per pair (lights sampled / dense)."""
    cols = list(dict.fromkeys((p.label, p.lights) for p in points))
    cols.sort(key=lambda c: (c[0], c[1] != "sampled"))
    labels = list(dict.fromkeys(p.label for p in points))
    cols.sort(key=lambda c: labels.index(c[0]))
    reps: dict[str, dict] = {}
    for p in points:
        r = reps.setdefault(p.representation, {"stored": p.stored, "method": p.method})
        r[(p.label, p.lights)] = p.mean
        r.setdefault(("t", p.lights), p.us_per_pair)
    head = ["representation", "stored values"] + [f"{a} lights {b}" for a, b in cols]
    head.append("µs per pair (sampled / dense)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, r in sorted(reps.items(), key=lambda kv: (kv[1]["method"], kv[1]["stored"], kv[0])):
        cells = [
            name,
            f"{r['stored']:g}" if float(r["stored"]).is_integer() else f"{r['stored']:.2f}",
        ]
        cells += [f"{r[c]:.3f}" if c in r else "—" for c in cols]
        t = [f"{r[('t', m)]:.3f}" if ("t", m) in r else "—" for m in ("sampled", "dense")]
        cells.append(" / ".join(t))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: Marker per method in the figure.
MARKERS = {
    "PS": "o",
    "RS": "s",
    "RE": "D",
    "CS": "^",
    "LIN": "v",
    "MESE": "P",
    "SIGMOID": "*",
}


def frontier_figure(points: Sequence[Point], path: Path) -> Path:
    """Stored values (x) against mean ΔE00 (y, log): one panel per label, one marker per
    method (filled: lights dense, open: sampled), the Pareto front of each (label, lights)
    as a line."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    labels = list(dict.fromkeys(p.label for p in points))
    fig, axes = plt.subplots(1, len(labels), figsize=(6.4 * len(labels), 4.8), squeeze=False)
    front = fronts(points)
    methods = list(dict.fromkeys(p.method for p in points))
    for ax, label in zip(axes[0], labels, strict=True):
        for m_i, method in enumerate(methods):
            for lights in ("sampled", "dense"):
                sel = [
                    p for p in points if (p.label, p.method, p.lights) == (label, method, lights)
                ]
                if not sel:
                    continue
                colour = f"C{m_i % 10}"
                ax.scatter(
                    [p.stored for p in sel],
                    [max(p.mean, 1e-4) for p in sel],
                    marker=MARKERS.get(method, "x"),
                    s=36,
                    facecolors=colour if lights == "dense" else "none",
                    edgecolors=colour,
                    label=f"{method} (lights {lights})",
                    zorder=3,
                )
        for lights, style in (("sampled", "k--"), ("dense", "k-")):
            fr = sorted(
                (
                    p
                    for i, p in enumerate(points)
                    if i in front and (p.label, p.lights) == (label, lights)
                ),
                key=lambda p: (p.stored, p.mean),
            )
            if fr:
                ax.plot(
                    [p.stored for p in fr],
                    [max(p.mean, 1e-4) for p in fr],
                    style,
                    lw=1,
                    label=f"Pareto front, lights {lights}",
                    zorder=2,
                )
        ax.axhline(LIMIT, color="grey", lw=0.6, ls=":")
        ax.set_yscale("log")
        ax.set_xlabel("stored values per reflectance")
        ax.set_ylabel("mean ΔE00")
        ax.set_title(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][-1].legend(fontsize=6, loc="upper right", ncol=2)
    fig.set_layout_engine("tight")
    save_png(fig, path, 110)
    return path


def frontier_markdown(points: Sequence[Point], figure: Path | None, out_dir: Path) -> str:
    lines = [
        "",
        "## Storage frontier: stored values against ΔE00 and time",
        "",
        "Every representation of this run, its scenarios and its tuned optimise entries "
        "(tuned on this run's reflectances: in-sample), per label and lights setting "
        "(`sampled`: the thesis's setting, lights through the method; `dense`: lights on the "
        "5 nm grid, only the reflectance represented). Stored values are the reflectance's "
        "(CS, RE: N plus two per spike, averaged over the reflectances). Time: "
        "`Evaluator.delta_e` of the representation (encode, product, XYZ, Lab, ΔE00; the "
        "run's dtype; the encode included, so SIGMOID-3's time holds its per-reflectance "
        "fit and LIN's its projection), best of "
        f"{REPEATS} calls after a compiling one, per (spectrum × light) pair, measured on "
        "this machine in this run, once per representation. Bold: on the Pareto front of "
        "its (label, lights) group over (stored values, mean). Also in `frontier.csv`.",
        "",
        f"Cheapest representation under {LIMIT:g} mean ΔE00 (fewest stored values; a tuned "
        "entry was tuned on these spectra, so the cheapest untuned one stands beside it):",
        "",
        *frontier_cheapest_text(points),
        "",
    ]
    if figure is not None:
        lines += [f"![frontier]({figure.relative_to(out_dir).as_posix()})", ""]
    lines += [frontier_table(points), ""]
    return "\n".join(lines)


def frontier_csv(points: Sequence[Point]) -> str:
    return csv_text([p.as_row() for p in points], FRONTIER_COLUMNS)


def read_frontier(path: Path) -> list[Point]:
    """The points of a ``frontier.csv`` (for the README table,
    ``experiments/frontier_table.py``)."""
    import csv

    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        out.append(
            Point(
                label=r["label"],
                lights=r["lights"],
                representation=r["representation"],
                method=r["method"],
                samples=int(r["samples"]),
                stored=float(r["stored"]),
                mean=float(r["mean"]),
                q97_5=float(r["q97_5"]),
                us_per_pair=float(r["us_per_pair"]),
                source=r["source"],
                params=r["params"],
            )
        )
    return out


def params_text(params: Mapping) -> str:
    """A tuned entry's parameters as compact JSON (wavelengths/warp rounded)."""

    def rnd(v):
        if isinstance(v, list | tuple):
            return [round(float(x), 4) for x in v]
        return round(float(v), 4)

    return json.dumps({k: rnd(v) for k, v in params.items()}, sort_keys=True)


def _tuned_source(name: str, entry) -> str:
    """What a tuned optimise entry adds to its representation's name."""
    from . import _beyond
    from ._schema import BeyondEntry, FreeEntry

    if isinstance(entry, FreeEntry):
        return f"learned prefilter (from {entry.source}, in-sample)"
    if isinstance(entry, BeyondEntry):
        if _beyond.entry_is_warp(entry):
            return "learned warp"
        what = entry.kind or "unfiltered"
        if entry.separate is not None:
            what = "separate filters"
        if entry.wavelengths == "learned":
            return f"{what} (tuned) + learned wavelengths"
        if entry.wavelengths != "uniform":
            return f"{what} (tuned), {entry.wavelengths} wavelengths"
        weights = "" if entry.weights == "sampled" else f", {entry.weights} weights"
        return f"{what} (tuned{weights})"
    return f"{name} (tuned)"


def _free_candidate(r: Mapping, cfg, out_dir: Path | None) -> tuple[Any, dict, str]:
    """(representation, params, shown) of a ``kind: free`` entry's row: PS-N with the
    learned (N, 81) matrix read from the JSON file its params name (N stored values; the
    matrix is the renderer's import step)."""
    from ..filters import FREE
    from ..representations import PointSampling

    summary = json.loads(r["params"])
    if out_dir is None:
        raise ValueError(f"frontier: {r['filter']!r} needs the run directory for its matrix")
    spec = json.loads((Path(out_dir) / summary["matrix"]).read_text(encoding="utf-8"))
    rep = PointSampling(int(r["samples"]), FREE, cfg.edge, cfg.product)
    rows, cols = summary["shape"]
    shown = (
        f"{rows}×{cols} matrix from {summary['from']}, smoothness {summary['smoothness']:g}, "
        f"{summary['steps']} steps, in-sample ({summary['matrix']})"
    )
    return rep, {"weights": np.asarray(spec["filter"]["weights"], dtype=float)}, shown


def run_candidates(
    config, scenarios, rows: Sequence[Mapping], opt: Mapping | None, out_dir: Path | None = None
) -> list:
    """Candidates of a run: each (label, representation)'s best scenario row, and each
    tuned optimise entry's best solver per (N, label); a free-form prefilter's matrix is
    read from its file in ``out_dir`` (the run directory)."""
    from ..representations import PointSampling
    from . import _beyond
    from ._schema import BeyondEntry, FreeEntry

    by_name = {s.name: s for s in scenarios}
    best: dict[tuple, Candidate] = {}
    for r in rows:
        s = by_name[r["name"]]
        rep = s.representation()
        key = (r["label"], rep, s.filter)
        if key in best and best[key].stats["mean"] <= r["mean"]:
            continue
        source = "" if s.filter is None else f"{s.filter} (given)"
        params = s.params.named() if s.params is not None else {}
        best[key] = Candidate(r["label"], rep, params, source, r, "")
    out = list(best.values())
    if opt is None or config.optimise is None:
        return out
    cfg = config.optimise
    tuned: dict[tuple, Mapping] = {}
    for r in opt.get("rows", []):
        key = (r["label"], r["filter"], int(r["samples"]))
        if key not in tuned or r["mean"] < tuned[key]["mean"]:
            tuned[key] = r
    for (label, name, n), r in tuned.items():
        entry = cfg.filters[name]
        if isinstance(entry, FreeEntry):
            rep, params, shown = _free_candidate(r, cfg, out_dir)
            out.append(Candidate(label, rep, params, _tuned_source(name, entry), None, shown))
            continue
        if isinstance(entry, BeyondEntry):
            rep = _beyond.representation_for(entry, n, cfg.edge, cfg.product)
        else:
            rep = PointSampling(n, name, cfg.edge, cfg.product)
        params = json.loads(r["params"])
        out.append(
            Candidate(label, rep, params, _tuned_source(name, entry), None, params_text(params))
        )
    return out


def write_frontier(ctx: Mapping, scenarios, rows, opt, out_dir: Path) -> str:
    """The frontier of a finished run: ``frontier.csv``, ``figures/frontier.png`` and the
    report's section (empty when :func:`wants_frontier` says the run has none)."""
    from ._io import atomic_write_text
    from .scenarios import row_label

    config = ctx["config"]
    by_name = {s.name: s for s in scenarios}
    if not rows or not wants_frontier(rows, lambda r: by_name[r["name"]].representation()):
        return ""
    sets = config.set_names
    arrays = {
        row_label(name, label, len(sets)): (
            ctx["data"].illuminants[label],
            ctx["data"].reflectances[name][1],
        )
        for name in sets
        for label in config.illuminants
    }
    candidates = run_candidates(config, scenarios, rows, opt, out_dir)
    points = build_points(candidates, arrays.__getitem__)
    atomic_write_text(out_dir / "frontier.csv", frontier_csv(points))
    figure = frontier_figure(points, out_dir / "figures" / "frontier.png")
    return frontier_markdown(points, figure, out_dir)

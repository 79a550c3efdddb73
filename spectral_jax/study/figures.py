"""PNG figures of a study (matplotlib, Agg backend), shaped like the thesis's figures.

* ``box_<label>.png`` — ΔE distribution per scenario at one label (Figures 6.1/6.2);
  whiskers at the 2.5 % and 97.5 % quantiles, as in the tables. Scenarios outside sweeps
  and the best setting of each sweep appear, where their per-pair ΔE was kept (groups of
  at most ``PAIRS_LIMIT`` parameter sets).
* ``filters_<label>.png`` — each filter kind at its best parameters, kernel against x in
  target sample spacings, one panel per N (Figure 4.3).
* ``optimise_PS<N>_mitchell_<target>.png`` (written by the ``optimise:`` section,
  :func:`mitchell_heatmap`) — mean ΔE over (b, c) of a tuned Mitchell filter, one panel per
  solver at that solver's own radius; gradient paths projected onto the slice, labelled so.
* ``extent_<label>.png`` — mean ΔE against the thesis's extent e (dense 5 nm samples,
  r = 2.5·e/Δ_N) per filter kind, the best over the shape parameters at each extent, one
  panel per N (Figures 6.3/6.4); the unfiltered PS mean is the dashed line. For a label
  with the thesis's illuminants a star marks each filter's best extent in the thesis
  (Table A.1/A.2), placed on our curve: the thesis's data (NCS) differ, so the star shows
  the position of its optimum, not its height.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ._analysis import (
    best_per_filter,
    extent_curves,
    extent_text,
    filter_params,
    headline_rows,
    label_classes,
    labels,
    thesis_filter_value,
    unfiltered_means,
)
from ._io import safe_file_stem, save_png

MAX_BOXES = 40


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def import_pyplot() -> None:
    """Import matplotlib's pyplot (Agg) now: a slow import that a runner does in its
    compile-ahead pool while the sweeps run, rather than when the figures are due."""
    _pyplot()


def _slug(label: str) -> str:
    """File-name part for a label: safe characters, length-capped, hashed when changed."""
    return safe_file_stem(label)


def short_name(row: Mapping) -> str:
    """Scenario name without its config-scenario prefix, for axis labels."""
    return row["name"].split("/", 1)[-1]


def box_plot(headline: list[Mapping], pairs: Mapping, label: str, path: Path) -> Path | None:
    """Box plot of per-pair ΔE of the label's headline scenarios with kept pairs."""
    chosen = [r for r in headline if r["label"] == label and (r["name"], label) in pairs]
    if not chosen:
        return None
    chosen = chosen[:MAX_BOXES]
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(6, 0.45 * len(chosen) + 2), 4.5))
    ax.boxplot(
        [pairs[(r["name"], label)] for r in chosen],
        whis=(2.5, 97.5),
        showfliers=False,
        showmeans=True,
    )
    ax.set_xticks(
        range(1, len(chosen) + 1),
        [short_name(r) for r in chosen],
        rotation=60,
        ha="right",
        fontsize=7,
    )
    ax.set_yscale("log")
    ax.set_ylabel("ΔE00 (whiskers 2.5–97.5 %, ▲ mean)")
    ax.set_title(f"ΔE00 distribution per scenario — {label}")
    ax.grid(axis="y", alpha=0.3)
    fig.set_layout_engine("tight")  # laid out when saved (by the painter)
    return save_png(fig, path)


def _panels(samples: list[int]):
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(samples), figsize=(4.2 * len(samples), 3.8), squeeze=False)
    return fig, dict(zip(samples, axes[0], strict=True))


def _curve(kind: str, radius: float, params: Mapping) -> tuple[np.ndarray, np.ndarray]:
    """(x, kernel(x)) over the support of ``kind`` at ``radius`` (801 points)."""
    from ..filters import kernel_of, make_filter

    x = np.linspace(-radius * 1.05, radius * 1.05, 801)
    return x, np.asarray(kernel_of(make_filter(kind, {"radius": radius, **params}), x))


def warm_filter_shapes() -> None:
    """Compile the kernel-curve program of :func:`filter_shapes` now (a runner does so in its
    compile-ahead pool, so the figures do not wait for it)."""
    _curve("tent", 1.0, {})


def filter_shapes(best_rows: Mapping[tuple, Mapping], label: str, path: Path) -> Path | None:
    """Each filter kind at its best parameters (per N), kernel against x (every kind through
    one compiled program: :func:`~spectral_jax.filters.kernel_of`)."""
    best = {k: r for k, r in best_rows.items() if k[0] == label}
    if not best:
        return None
    ns = sorted({k[1] for k in best})
    fig, axes = _panels(ns)
    for (_, n, var, kind), r in best.items():
        p = filter_params(r)
        radius = float(p.pop("radius"))
        x, y = _curve(kind, radius, p)
        tag = f" [{var}]" if var else ""
        e = extent_text(radius, n)
        axes[n].plot(x, y, label=f"{kind} e={e} r={radius:.3g}{tag} ({r['mean']:.3f})")
    for n, ax in axes.items():
        ax.set_title(f"PS{n}, {label}: best filters")
        ax.set_xlabel("x (target sample spacings)")
        ax.axhline(0, color="k", lw=0.5)
        ax.legend(fontsize=6)
    fig.set_layout_engine("tight")  # laid out when saved (by the painter)
    return save_png(fig, path)


def _plain_log_labels(minor: bool = False):
    """Log-axis tick labels as plain numbers (``0.6``, ``20``) instead of ``6×10⁻¹``."""
    from ._mpl import plain_log_labels

    return plain_log_labels(minor)


def extent_sweep(
    all_curves: Mapping[tuple, Mapping],
    plain: Mapping[tuple, float],
    label: str,
    path: Path,
    thesis_class: str | None = None,
) -> Path | None:
    """Mean ΔE against the thesis's extent e per filter kind (best over shape parameters);
    with ``thesis_class`` each filter's best extent in the thesis is starred on our curve."""
    curves = {k: v for k, v in all_curves.items() if k[0] == label}
    if not curves:
        return None
    ns = sorted({k[1] for k in curves})
    fig, axes = _panels(ns)
    for (_, n, var, kind), c in curves.items():
        tag = f" [{var}]" if var else ""
        (line,) = axes[n].plot(list(c), list(c.values()), marker="o", ms=3, label=f"{kind}{tag}")
        t = thesis_filter_value(thesis_class, n, kind) if not var else None
        e = t.get("extent") if t else None
        if e is not None and float(e) in c:
            axes[n].plot(
                [e],
                [c[float(e)]],
                marker="*",
                ms=13,
                color=line.get_color(),
                mec="k",
                mew=0.6,
                ls="none",
                zorder=5,
            )
    for n, ax in axes.items():
        for (lab, m, _), mean in plain.items():
            if lab == label and m == n:
                ax.axhline(mean, color="k", ls="--", lw=1, label="no filter")
        if thesis_class is not None:
            ax.plot(
                [],
                [],
                marker="*",
                ms=10,
                color="w",
                mec="k",
                ls="none",
                label="thesis's best e (position only)",
            )
        ax.set_title(f"PS{n}, {label}  (r = 2.5·e/Δ_N)")
        ax.set_xlabel("thesis extent e (dense 5 nm samples)")
        xs = sorted({e for k, c in curves.items() if k[1] == n for e in c})
        if len(xs) <= 12:
            ax.set_xticks(xs, [f"{e:g}" for e in xs])
        ax.set_ylabel("mean ΔE00 (best shape parameters)")
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(_plain_log_labels())
        ax.yaxis.set_minor_formatter(_plain_log_labels(minor=True))
        ax.grid(alpha=0.3, which="both")
    # one legend below the panels: the curves stay uncovered
    handles, names = max((ax.get_legend_handles_labels() for ax in axes.values()), key=len)
    w, h = fig.get_size_inches()
    ncol = max(1, min(len(names), int(w / 1.15)))
    extra = 0.25 * -(-len(names) // ncol) + 0.2
    fig.set_size_inches(w, h + extra)
    fig.legend(handles, names, loc="lower center", ncol=ncol, fontsize=7, frameon=False)
    fig.set_layout_engine("tight", rect=(0, extra / (h + extra), 1, 1))
    return save_png(fig, path)


def heatmap_panels(results: Sequence, free: Sequence[str]) -> list[dict]:
    """The panels of :func:`mitchell_heatmap`, one per solver result, in order.

    Each panel is the (b, c) slice at that result's own parameters (its radius and any
    other parameter; only b and c vary), so the result's optimum lies on it. ``path_bc`` is
    the result's path (iterates of ``free``) projected onto (b, c) and ``radius_span`` the
    radius at its first and last iterate (None when the radius is not tuned or the path has
    one point, e.g. the grid search). ``grid`` is True for the grid solver: only on its
    slice do the grid's (b, c) points sit at a radius the grid evaluated.
    """
    free = list(free)
    i_b, i_c = free.index("b"), free.index("c")
    i_r = free.index("radius") if "radius" in free else None
    panels = []
    for r in results:
        path = np.asarray(r.path, dtype=float).reshape(-1, len(free)) if len(r.path) else None
        moved = path is not None and len(path) > 1
        span = None
        if moved and i_r is not None:
            span = (float(path[0, i_r]), float(path[-1, i_r]))
        panels.append(
            {
                "solver": r.solver,
                "mean": float(r.mean),
                "radius": float(r.params["radius"]),
                "point": (float(r.params["b"]), float(r.params["c"])),
                "others": {k: v for k, v in r.params.items() if k not in ("b", "c")},
                "path_bc": path[:, [i_b, i_c]] if moved else None,
                "radius_span": span,
                "grid": r.solver == "grid",
            }
        )
    return panels


def _slice_key(others: Mapping) -> tuple:
    return tuple(
        sorted((k, np.round(np.asarray(v, dtype=float), 12).tobytes()) for k, v in others.items())
    )


def mitchell_heatmap(
    objective,
    results: Sequence,
    grid_spec: Mapping,
    resolution: int,
    path: Path,
    title: str,
) -> Path:
    """Mean ΔE00 over (b, c) of a tuned Mitchell filter: one panel per solver, each the
    slice at that solver's own radius (:func:`heatmap_panels`), on one log colour scale.

    A solver's optimum (★) lies on its own slice; a gradient path moves in (radius, b, c)
    and is drawn dashed as its projection onto the slice, with the radius at both ends in
    the legend. The grid's (b, c) points appear on the grid solver's slice only. Cost: one
    batched evaluation of ``resolution²`` parameter sets per distinct slice, in float32 from
    :data:`~spectral_jax.solvers._grid.AUTO_FLOAT32_POINTS` sets in all (as a grid sweep).
    """
    from matplotlib.colors import LogNorm

    from ..solvers import AUTO_FLOAT32_POINTS, grid_axes, sweep_objective

    panels = heatmap_panels(results, objective.free)
    (b_lo, b_hi), (c_lo, c_hi) = objective.bounds["b"], objective.bounds["c"]
    bs, cs = np.linspace(b_lo, b_hi, resolution), np.linspace(c_lo, c_hi, resolution)
    bb, cc = np.meshgrid(bs, cs, indexing="ij")
    size = bb.size
    slices: dict[tuple, tuple[int, Mapping]] = {}  # distinct slices: one evaluation each
    for p in panels:
        slices.setdefault(_slice_key(p["others"]), (len(slices), p["others"]))
    columns: dict[str, list] = {}
    for _, others in slices.values():
        for k, v in others.items():
            v = np.asarray(v, dtype=float)
            columns.setdefault(k, []).append(np.broadcast_to(v, (size, *v.shape)))
    params = {k: np.concatenate(v) for k, v in columns.items()}
    params["b"] = np.tile(bb.ravel(), len(slices))
    params["c"] = np.tile(cc.ravel(), len(slices))
    # a picture: swept as grid search sweeps (float32 from AUTO_FLOAT32_POINTS sets, the
    # program the grid compiled; its float32 gap is far below what a picture shows, README
    # 'float32 accuracy'), not the answers
    dtype = "float32" if len(params["b"]) >= AUTO_FLOAT32_POINTS else None
    ev = sweep_objective(objective, dtype).evaluator
    means = np.asarray(ev.batch(params, chunk=64), float).reshape(-1, *bb.shape)
    lo = max(float(np.nanmin(means)), 1e-6)
    norm = LogNorm(vmin=lo, vmax=max(float(np.nanquantile(means, 0.9)), lo * 1.01))
    g = grid_axes(["b", "c"], grid_spec)
    gb, gc = np.meshgrid(g["b"], g["c"], indexing="ij")
    plt = _pyplot()
    fig, axes = plt.subplots(
        1, len(panels), figsize=(4.4 * len(panels) + 1.0, 4.6), squeeze=False, layout="constrained"
    )
    im = None
    for ax, p in zip(axes[0], panels, strict=True):
        mean = means[slices[_slice_key(p["others"])][0]]
        im = ax.pcolormesh(bs, cs, mean.T, shading="auto", cmap="viridis", norm=norm)
        if p["grid"]:
            ax.plot(
                gb.ravel(),
                gc.ravel(),
                ".",
                color="white",
                ms=3,
                alpha=0.8,
                label="grid (b, c) points",
            )
        if p["path_bc"] is not None:
            pb, span = p["path_bc"], p["radius_span"]
            if len(objective.free) == 2:  # only b and c tuned: the path lies on the slice
                label = "path (only b, c tuned: on this slice)"
            else:
                label = "path projected onto this slice"
                label += f", r {span[0]:.3f} → {span[1]:.3f}" if span else ""
            ax.plot(
                pb[:, 0], pb[:, 1], "--", marker="o", ms=2.5, color="tab:red", lw=1, label=label
            )
        ax.plot(
            *p["point"],
            "*",
            ms=13,
            color="tab:orange",
            mec="k",
            mew=0.6,
            label=f"{p['solver']} optimum ({p['mean']:.3f})",
        )
        ax.set(
            xlabel="b",
            ylabel="c",
            xlim=(b_lo, b_hi),
            ylim=(c_lo, c_hi),
            title=f"{p['solver']}: slice at its radius r = {p['radius']:.4f}",
        )
        ax.legend(fontsize=7, loc="upper right")
    fig.colorbar(im, ax=list(axes[0]), label="mean ΔE00 (log scale)")
    fig.suptitle(title)
    return save_png(fig, path, 120)


def write_figures(rows: list[Mapping], pairs: Mapping, fig_dir: Path) -> list[tuple[str, Path]]:
    """All figures of a run as (caption, path); kinds without data are skipped."""
    headline, best = headline_rows(rows), best_per_filter(rows)
    curves, plain = extent_curves(rows), unfiltered_means(rows)
    classes = label_classes(rows)
    out = []
    for label in labels(rows):
        slug = _slug(label)
        for caption, path in (
            (
                f"ΔE00 per scenario, {label}",
                box_plot(headline, pairs, label, fig_dir / f"box_{slug}.png"),
            ),
            (f"Best filters, {label}", filter_shapes(best, label, fig_dir / f"filters_{slug}.png")),
            (
                f"Mean ΔE00 against the thesis's extent e, {label} (Figures 6.3/6.4)"
                + (
                    f"; ★ = the thesis's best extent per filter (Table "
                    f"{'A.1' if classes[label] == 'NF' else 'A.2'}), drawn on our curve: "
                    "its data (NCS) differ, so the star shows the position, not the height"
                    if classes.get(label)
                    else ""
                ),
                extent_sweep(
                    curves, plain, label, fig_dir / f"extent_{slug}.png", classes.get(label)
                ),
            ),
        ):
            if path is not None:
                out.append((caption, path))
    return out

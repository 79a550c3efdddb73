"""The report of ``make bench``: ``report.md`` (one section per measurement that ran) and
``frontier.png``, from the dict :func:`benchmarks.bench.run_bench` returns.
"""

from __future__ import annotations

from pathlib import Path

from spectral_jax.study import atomic_write_with

from .sections import GROUPS


def pareto(rows: list[dict]) -> set[int]:
    """Indices of rows on the (time, mean) Pareto front within each group."""
    keep = set()
    for i, r in enumerate(rows):
        dominated = any(
            o["group"] == r["group"]
            and o["s_per_pair"] <= r["s_per_pair"]
            and o["mean"] <= r["mean"]
            and (o["s_per_pair"] < r["s_per_pair"] or o["mean"] < r["mean"])
            for o in rows
        )
        if not dominated:
            keep.add(i)
    return keep


def plot_frontier(rows: list[dict], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    front = pareto(rows)
    fig, axes = plt.subplots(1, len(GROUPS), figsize=(6.2 * len(GROUPS), 4.6), squeeze=False)
    for ax, group in zip(axes[0], GROUPS, strict=True):
        idx = [i for i, r in enumerate(rows) if r["group"] == group]
        for i in idx:
            r = rows[i]
            x, y = r["s_per_pair"] * 1e9, max(r["mean"], 1e-4)
            ax.scatter(x, y, color="C3" if i in front else "C0", s=28, zorder=3)
            ax.annotate(r["method"], (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
        fr = sorted((rows[i] for i in idx if i in front), key=lambda r: r["s_per_pair"])
        ax.plot([r["s_per_pair"] * 1e9 for r in fr], [max(r["mean"], 1e-4) for r in fr], "C3-")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time per (illuminant, reflectance) pair [ns], JAX, float64")
        ax.set_ylabel("mean ΔE00")
        ax.set_title(f"{group} ({', '.join(GROUPS[group])}): red = Pareto front")
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    atomic_write_with(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)
    return path


def scale_markdown(sc: dict) -> list[str]:
    """Section 7 of the report."""
    lines = [
        f"## 7. A large material set: K = {sc['K']:,} spectra, chunked over K",
        "",
        f"A synthetic hyperspectral texture (`datasets.MixtureTexture`: smooth mixtures of 16 "
        f"built-in reflectances; {sc['dense_set_mib']:.0f} MiB if held as float64) made "
        f"chunk by chunk ({sc['chunk']:,} spectra) and evaluated with "
        f"`evaluation.delta_e_chunked` under F; making the texture took {sc['texture_s']:.2f} s "
        "(timed as it was made, and taken off the per-pair cost). K = 342: `Evaluator.delta_e` on "
        "`builtin` (its reference precomputed), and `delta_e_chunked` on the same 342 "
        "(reference and test in one program).",
        "",
        "Per pair: the best of the calls at K = 342 against the best full chunk at K = "
        f"{sc['K']:,} (the least disturbed by other work on the machine), their medians "
        "beside; `whole` is the big run's wall time less the texture's, over all its pairs.",
        "",
        "| representation | ns per pair, K = 342 (Evaluator; best / median) | K = 342 "
        f"(chunked call) | K = {sc['K']:,} (chunk; best / median) | ratio (best / median) | "
        "whole run [ns per pair] (ratio) | mean ΔE00 | q97.5 | RSS before → after [MiB] | "
        "peak RSS before → after [MiB] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in sc["methods"].items():
        lines.append(
            f"| {name} | {r['s_per_pair_K342_evaluator'] * 1e9:.1f} / "
            f"{r['s_per_pair_K342_evaluator_median'] * 1e9:.1f} | "
            f"{r['s_per_pair_K342_chunked'] * 1e9:.1f} | "
            f"{r['s_per_pair_big_best_chunk'] * 1e9:.1f} / "
            f"{r['s_per_pair_big_median_chunk'] * 1e9:.1f} | **{r['ratio_vs_K342']:.2f}×** / "
            f"{r['ratio_vs_K342_median']:.2f}× | "
            f"{r['s_per_pair_big'] * 1e9:.1f} ({r['ratio_vs_K342_whole']:.2f}×) | "
            f"{r['mean']:.3f} | {r['q97_5']:.3f} | "
            f"{r['rss_before_mib']:.0f} → {r['rss_after_mib']:.0f} | "
            f"{r['peak_rss_before_mib']:.0f} → {r['peak_rss_after_mib']:.0f} |"
        )
    lines += [
        "",
        "Chunked at K = 342 equals the evaluator to "
        + ", ".join(
            f"{r['chunked_equals_evaluator_K342']:.1e} ({n})" for n, r in sc["methods"].items()
        )
        + " (largest |ΔE| difference).",
        "",
    ]
    return lines


def _f(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def _numpy_markdown(nj: dict) -> list[str]:
    """Sections 1 and 2: the numpy/colour-science way against JAX, float32 against float64."""
    lines = [
        f"## 1. numpy/colour-science way vs the JAX evaluator (PS16 Mitchell, F, K = {nj['K']})",
        "",
        "| way | s per parameter set | ratio vs numpy | first call (compile + run) [s] |",
        "| --- | --- | --- | --- |",
        f"| numpy + colour-science | {_f(nj['numpy_s_per_set'])} | 1 | — |",
    ]
    for name in ("f64", "f32"):
        r = nj[name]
        lines.append(
            f"| JAX `Evaluator.batch` {name} | {_f(r['steady_s_per_set'])} | "
            f"**{r['ratio_vs_numpy']:.1f}×** | {r['first_call_s']:.2f} |"
        )
    g = nj["f32_f64"]
    return lines + [
        "",
        f"Largest |ΔE| between the numpy way and JAX (float64): {nj['max_abs_diff_vs_numpy']:.2e}.",
        "",
        "## 2. float32 vs float64",
        "",
        f"float32 is {g['speedup_f32']:.2f}× faster; over {g['parameter_sets']} random "
        f"parameter sets (r ∈ [1.5, 4], b ∈ [−2, 2], c ∈ [−1.5, 1.5]) the mean ΔE differs by "
        f"at most {g['max_gap_mean']:.2e}, a single pair by at most {g['max_gap_pair']:.2e} "
        f"({g['pairs_checked']} pairs).",
        "",
    ]


def _stages_markdown(st: dict) -> list[str]:
    """Section 3: per-stage time and the transcendental bound."""
    lines = ["## 3. Per-stage time and the transcendental bound (per parameter set)", ""]
    names = list(st["f64"]["stages_s_per_set"])
    if "f32" not in st:
        st = {**st, "f32": st["f64"]}  # smoke mode measures float64 only
    lines += ["| stage | float64 [µs] | float32 [µs] |", "| --- | --- | --- |"]
    for n in names:
        lines.append(
            f"| {n} | {st['f64']['stages_s_per_set'][n] * 1e6:.1f} | "
            f"{st['f32']['stages_s_per_set'][n] * 1e6:.1f} |"
        )
    lines.append(
        f"| whole batched evaluator | {st['f64']['batch_s_per_set'] * 1e6:.1f} | "
        f"{st['f32']['batch_s_per_set'] * 1e6:.1f} |"
    )
    lines += ["", "| op (elements per pair) | float64 | float32 | unit cost f64 / f32 [ns] |"]
    lines += ["| --- | --- | --- | --- |"]
    ops = sorted(
        set(st["f64"]["transcendentals_per_pair"]) | set(st["f32"]["transcendentals_per_pair"])
    )
    for op in ops:
        a = st["f64"]["transcendentals_per_pair"].get(op, 0)
        b = st["f32"]["transcendentals_per_pair"].get(op, 0)
        ua = st["f64"]["unit_cost_ns"].get(op, float("nan"))
        ub = st["f32"]["unit_cost_ns"].get(op, float("nan"))
        lines.append(f"| {op} | {a:.1f} | {b:.1f} | {ua:.2f} / {ub:.2f} |")
    return lines + [
        "",
        f"Bound (Σ count × unit cost): float64 {st['f64']['bound_s_per_set'] * 1e6:.1f} µs "
        f"per set = {st['f64']['fraction_of_bound']:.0%} of the measured time; float32 "
        f"{st['f32']['bound_s_per_set'] * 1e6:.1f} µs = {st['f32']['fraction_of_bound']:.0%}. "
        "(The atan2 and sine of CIEDE2000 are polynomial here, so XLA counts them as "
        "multiply-adds and divisions.)",
        "",
    ]


def _scaling_markdown(sc: dict) -> list[str]:
    """Section 4: time per pair against K, per set against N."""
    lines = [
        "## 4. Scaling",
        "",
        "| K (spectra) | ns per pair | relative to the smallest K |",
        "| --- | --- | --- |",
    ]
    for k, v in sc["s_per_pair_by_K"].items():
        lines.append(f"| {k} | {v * 1e9:.1f} | {sc['relative_per_pair_by_K'][k]:.2f} |")
    lines += ["", "| PS-N (Mitchell) | µs per parameter set (K as above, F) |", "| --- | --- |"]
    for n, v in sc["s_per_set_by_N"].items():
        lines.append(f"| PS{n} | {v * 1e6:.1f} |")
    return [*lines, ""]


def _sharding_markdown(sh: dict) -> list[str]:
    """Section 5: one device against all local devices."""
    lines = ["## 5. Sharding over local devices", ""]
    if sh["local_devices"] == 1:
        lines.append(
            "One local device. Run `XLA_FLAGS=--xla_force_host_platform_device_count=2 "
            "make bench` (CPU) or on several GPUs to measure the scaling."
        )
    else:
        lines.append(
            f"{sh['local_devices']} devices: {sh['s_one_device']:.3f} s on one, "
            f"{sh['s_all_devices']:.3f} s on all: speedup {sh['speedup']:.2f}×, efficiency "
            f"{sh['efficiency']:.0%}; equal to one device: {sh['equal_to_one_device']}."
        )
    return [*lines, ""]


def _frontier_markdown(rows: list[dict]) -> list[str]:
    """Section 6: the speed/accuracy table and its plot."""
    lines = [
        "## 6. Speed/accuracy frontier",
        "",
        "Time per (illuminant, reflectance) pair of the whole evaluation (encode, product, "
        "XYZ, Lab, ΔE00; float64, `Evaluator.delta_e`). PS Mitchell (tuned): a float32 grid "
        "sweep over (radius, b, c), its best points re-evaluated in float64 (the gap is the "
        "largest |f32 − f64| seen there). Bold: on the Pareto front of its group.",
        "",
        "| group | method | mean ΔE00 | q97.5 | ns per pair | tuned params | f32 gap |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    front = pareto(rows)
    for i, r in enumerate(rows):
        name = f"**{r['method']}**" if i in front else r["method"]
        gap = "" if r["f32_sweep_gap"] is None else f"{r['f32_sweep_gap']:.1e}"
        params = ", ".join(f"{k}={v:g}" for k, v in r["params"].items())
        lines.append(
            f"| {r['group']} | {name} | {r['mean']:.3f} | {r['q97_5']:.3f} | "
            f"{r['s_per_pair'] * 1e9:.1f} | {params} | {gap} |"
        )
    return [*lines, "", "![frontier](frontier.png)", ""]


#: result key → its report section(s), in report order
SECTION_MARKDOWN = {
    "numpy_vs_jax": _numpy_markdown,
    "stages": _stages_markdown,
    "scaling": _scaling_markdown,
    "sharding": _sharding_markdown,
    "frontier": _frontier_markdown,
    "scale": scale_markdown,
}


def report_markdown(res: dict) -> str:
    """``report.md``: the run's machine, then the sections it measured (only those)."""
    m = res["machine"]
    lines = [
        "# spectral-jax benchmarks (`make bench`)",
        "",
        f"Mode `{res['mode']}`; device `{m['device']}` ({m['local_devices']} local device(s)), "
        f"{m['cpu_count']} CPU cores, load average {m['loadavg_1_5_15']} at the end; "
        f"jax {m['jax']}, Python {m['python']}. Wall time {res['wall_s']:.1f} s; peak RSS "
        f"{res['peak_rss_mib']:.0f} MiB. Every number below was measured in this run.",
        "",
    ]
    for key, section in SECTION_MARKDOWN.items():
        if key in res:
            lines += section(res[key])
    lines += [
        "Section wall times [s]: "
        + ", ".join(f"{k} {v:.1f}" for k, v in res["section_wall_s"].items()),
        "",
    ]
    return "\n".join(lines)

"""What generalises, for every knob (issue 24, Build item 4 and its must-show).

One train / validation / test protocol for every tunable knob of PS-N (``product:
samples``, float64, sampled kernel weights):

- **train**: lights FL1, FL2, FL4, FL5, FL6, FL7, FL8, FL10, FL11, A, D65, LED-B1, LED-B4
  × ``aces190``;
- **validation**: lights FL3, FL9, LED-B3, B × ``aces190``;
- **test**: lights FL12, FL3.15, FL3.8, LED-B5, LED-V1, HP1, C × ``cie2017`` and × the
  Munsell atlas (``../shared/datasets/munsell_matte_uef_1nm.csv.gz`` when present).

Knobs, each tuned on the training data only: Mitchell (radius, b, c) and Lanczos
(radius, τ) by scipy L-BFGS-B from several starts; separate Mitchell filters for lights
and materials (6 parameters, started at the shared optimum); learned wavelengths with a
Mitchell filter (N − 2 wavelength logits + 3, started at the shared optimum and the
uniform grid); and the free-form N × 81 prefilter started at the tuned Mitchell's weights,
tuned with :func:`spectral_jax.solvers.tune_free` (L-BFGS, early stopping on the
validation data). Its one hyperparameter, the smoothness weight (a penalty on each row's
second differences), is chosen from ``--smoothness`` on the validation data by the
one-standard-error rule: each candidate is early-stopped at its validation minimum; the
largest smoothness whose validation mean is within one standard error (of the best
candidate's validation mean, over its light × material pairs) of the lowest is chosen —
among candidates the validation cannot tell apart, the most regular. The test data choose
nothing. The chosen candidate is then run again (deterministic, same start) to 3× its
stopping iteration to show what stopping saves. Two more knobs take the chosen smoothness
without a choice of their own: separate free matrices for lights and materials (both
started at the Mitchell's), and the free-form prefilter at the learned wavelengths (held
fixed; started at that knob's Mitchell weights at those wavelengths).

``run --samples N`` writes ``DIR/knobs_ps<N>.json`` (every number of the doc) and the
figures ``DIR/curve_ps<N>.png`` and ``DIR/rows_ps<N>.png``; ``doc`` writes the Markdown
(default ``docs/learned_prefilter.md``) from those JSON files only.

Run (from the repository root):
``python experiments/generalise_knobs.py run --samples 16``;
``python experiments/generalise_knobs.py run --samples 8``;
``python experiments/generalise_knobs.py doc``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import spectral_jax as sj  # noqa: E402
from spectral_jax.evaluation import Evaluator  # noqa: E402
from spectral_jax.representations import PointSampling  # noqa: E402
from spectral_jax.solvers import Objective, default_bounds, tune, tune_free  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TRAIN = "FL1 FL2 FL4 FL5 FL6 FL7 FL8 FL10 FL11 A D65 LED-B1 LED-B4".split()
VALID = "FL3 FL9 LED-B3 B".split()
TEST = "FL12 FL3.15 FL3.8 LED-B5 LED-V1 HP1 C".split()
MUNSELL = ROOT.parent / "shared/datasets/munsell_matte_uef_1nm.csv.gz"
FIGURES = ROOT / "docs/figures/learned_prefilter"
DOC = ROOT / "docs/learned_prefilter.md"


def is_f(light: str) -> bool:
    """The CIE F series (FL…) is "F"; every other light (A, B, C, D65, LEDs, HP1) "NF"."""
    return light.startswith("FL")


def data_sets() -> dict[str, tuple[list[str], np.ndarray]]:
    aces = np.asarray(sj.datasets.reflectances("aces190")[1])
    sets = {
        "train": (TRAIN, aces),
        "validation": (VALID, aces),
        "test cie2017": (TEST, np.asarray(sj.datasets.reflectances("cie2017")[1])),
    }
    if MUNSELL.exists():
        sets["test munsell"] = (TEST, np.asarray(sj.datasets.read_spectra_csv(MUNSELL)[1]))
    return sets


def per_light(rep, params, sets) -> dict[str, dict[str, float]]:
    """split → light → mean ΔE00 over that split's materials."""
    out = {}
    for split, (lights, refl) in sets.items():
        d = np.asarray(Evaluator(rep, lights, refl).delta_e(params)).mean(axis=1)
        out[split] = {light: float(v) for light, v in zip(lights, d, strict=True)}
    return out


def kernel_knob(rep, free, sets, starts, start=None, bounds=None) -> tuple[dict, dict]:
    """Tune ``free`` of ``rep`` on the training data; (row, evaluator params)."""
    t0 = time.perf_counter()
    box = {name: default_bounds(rep, name) for name in free}
    box.update(bounds or {})
    lights, refl = sets["train"]
    objective = Objective(Evaluator(rep, lights, refl), tuple(free), box)
    r = tune(
        objective, "scipy-lbfgsb", starts=starts, start=start, max_steps=200, record_path=False
    )
    params = objective.evaluator_params(r.theta)
    row = {
        "parameters": int(objective.dim),
        "params": r.params,
        "on_bound": bool(r.on_bound),
        "tuned_s": time.perf_counter() - t0,
        "per_light": per_light(rep, params, sets),
    }
    return row, params


def run(args) -> None:
    n = args.samples
    t_all = time.perf_counter()
    for name in TRAIN + VALID + TEST:
        sj.datasets.illuminant(name)  # a missing name is a ValueError here, not later
    sets = data_sets()
    if "test munsell" not in sets:
        print(f"(no Munsell atlas at {MUNSELL}: skipped)")
    knobs: dict[str, dict] = {}

    mitchell = PointSampling(n, filter="mitchell")
    knobs["Mitchell"], mp = kernel_knob(mitchell, ("radius", "b", "c"), sets, args.starts)
    mp = {k: float(v) for k, v in mp.items()}
    print(f"PS{n} Mitchell {knobs['Mitchell']['params']}", flush=True)
    knobs["Lanczos"], _ = kernel_knob(
        PointSampling(n, filter="lanczos"), ("radius", "tau"), sets, args.starts
    )
    print(f"PS{n} Lanczos {knobs['Lanczos']['params']}", flush=True)
    sep = PointSampling.with_filters(n, "mitchell", "mitchell")
    names = [f"{side}.{p}" for side in ("illuminants", "reflectances") for p in mp]
    knobs["separate Mitchell (lights | materials)"], _ = kernel_knob(
        sep, names, sets, max(2, args.starts // 2), start={k: mp[k.split(".")[1]] for k in names}
    )
    print(f"PS{n} separate {knobs['separate Mitchell (lights | materials)']['params']}")
    knobs["learned wavelengths + Mitchell"], wlp = kernel_knob(
        mitchell,
        ("radius", "b", "c", "wavelengths"),
        sets,
        max(2, args.starts // 2),
        start=mp,
        bounds={"wavelengths": (-4.0, 4.0)},
    )
    print(f"PS{n} learned wavelengths {knobs['learned wavelengths + Mitchell']['params']}")

    # the free-form prefilter: one early-stopped run per smoothness candidate
    free_rep = PointSampling(n, filter="free")
    w0 = sj.filters.free_weights_from("mitchell", n, mp)
    train_ev = Evaluator(free_rep, *sets["train"])
    valid_ev = Evaluator(free_rep, *sets["validation"])
    candidates = []
    for s in args.smoothness:
        t0 = time.perf_counter()
        r = tune_free(
            train_ev,
            {"weights": w0},
            valid_ev,
            smoothness=s,
            max_steps=args.max_steps,
            validate_every=args.validate_every,
            patience=args.patience,
            keep_checkpoints=True,
        )
        d = np.asarray(valid_ev.delta_e(r.params))
        candidates.append(
            {
                "smoothness": s,
                "best_iteration": r.best_iteration,
                "iterations": r.iterations,
                "stopped": r.stopped,
                "train": r.train_mean,
                "validation": r.validation_mean,
                "validation_se": float(np.std(d) / np.sqrt(d.size)),
                "wall_s": time.perf_counter() - t0,
                "curve": r.curve,
                "weights": np.asarray(r.params["weights"]).tolist(),
                "result": r,
            }
        )
        print(
            f"PS{n} free, smoothness {s:g}: stop at {r.best_iteration} of {r.iterations} "
            f"({r.stopped}), train {r.train_mean:.4f}, validation {r.validation_mean:.4f}, "
            f"{time.perf_counter() - t0:.0f} s",
            flush=True,
        )
    best = min(candidates, key=lambda c: c["validation"])
    within = [
        c for c in candidates if c["validation"] <= best["validation"] + best["validation_se"]
    ]
    chosen = max(within, key=lambda c: c["smoothness"])
    stop = chosen["best_iteration"]
    late_steps = max(3 * stop, args.validate_every)
    long, rerun = chosen["result"], False
    if long.iterations < late_steps and long.stopped != "converged":
        # again from the same start to 3× the stopping point, no patience: same iterates
        t0 = time.perf_counter()
        long, rerun = (
            tune_free(
                train_ev,
                {"weights": w0},
                valid_ev,
                smoothness=chosen["smoothness"],
                max_steps=late_steps,
                validate_every=args.validate_every,
                keep_checkpoints=True,
            ),
            True,
        )
        print(f"PS{n} rerun to {late_steps}: {time.perf_counter() - t0:.0f} s", flush=True)
    late_it = max(it for it in long.checkpoints if it <= late_steps)
    same = np.allclose(long.checkpoints[stop]["weights"], chosen["weights"], rtol=0, atol=1e-9)
    print(f"PS{n} 3× the stop: the check at {late_it}; same iterate at {stop}: {same}")
    w = np.asarray(chosen["weights"])
    label = f"free-form {n} × 81 (smoothness {chosen['smoothness']:g}, stop {stop})"
    knobs[label] = {
        "parameters": int(w.size),
        "per_light": per_light(free_rep, {"weights": w}, sets),
        "tuned_s": float(sum(c["wall_s"] for c in candidates)),
    }
    knobs[f"free-form at 3× ({late_it} iterations)"] = {
        "parameters": int(w.size),
        "per_light": per_light(free_rep, long.checkpoints[late_it], sets),
    }
    # separate free matrices for lights and materials, at the chosen smoothness
    t0 = time.perf_counter()
    sep_free = PointSampling.with_filters(n, "free", "free")
    rs = tune_free(
        Evaluator(sep_free, *sets["train"]),
        {"illuminants": {"weights": w0}, "reflectances": {"weights": w0}},
        Evaluator(sep_free, *sets["validation"]),
        smoothness=chosen["smoothness"],
        max_steps=args.max_steps,
        validate_every=args.validate_every,
        patience=args.patience,
    )
    knobs[
        f"separate free-form (lights | materials; smoothness {chosen['smoothness']:g}, "
        f"stop {rs.best_iteration})"
    ] = {
        "parameters": 2 * int(w.size),
        "per_light": per_light(sep_free, rs.params, sets),
        "tuned_s": time.perf_counter() - t0,
    }
    print(
        f"PS{n} separate free: stop at {rs.best_iteration} of {rs.iterations}, validation "
        f"{rs.validation_mean:.4f} ({time.perf_counter() - t0:.0f} s)",
        flush=True,
    )
    # the free-form prefilter at the learned wavelengths (held fixed), at the chosen smoothness
    t0 = time.perf_counter()
    wl = np.asarray(wlp["wavelengths"], float)
    kp = {k: float(v) for k, v in wlp.items() if k != "wavelengths"}
    w_wl = sj.filters.free_weights_from("mitchell", n, kp, wavelengths=wl)
    rw = tune_free(
        train_ev,
        {"weights": w_wl, "wavelengths": wl},
        valid_ev,
        smoothness=chosen["smoothness"],
        max_steps=args.max_steps,
        validate_every=args.validate_every,
        patience=args.patience,
    )
    knobs[
        f"free-form at the learned wavelengths (smoothness {chosen['smoothness']:g}, "
        f"stop {rw.best_iteration})"
    ] = {
        "parameters": int(w.size) + n - 2,
        "per_light": per_light(free_rep, rw.params, sets),
        "tuned_s": time.perf_counter() - t0,
    }
    print(
        f"PS{n} free at learned wavelengths: stop at {rw.best_iteration} of {rw.iterations}, "
        f"validation {rw.validation_mean:.4f} ({time.perf_counter() - t0:.0f} s)",
        flush=True,
    )
    # after the choice, for the reader only: every candidate on the test data
    tests = {k: v for k, v in sets.items() if k.startswith("test")}
    for c in candidates:
        c["test"] = per_light(free_rep, {"weights": np.asarray(c["weights"])}, tests)
    out = {
        "samples": n,
        "args": {
            k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items() if k != "func"
        },
        "split": {
            "train": [TRAIN, "aces190"],
            "validation": [VALID, "aces190"],
            "test": [TEST, [k.split()[1] for k in sets if k.startswith("test")]],
        },
        "materials": {k: int(len(v[1])) for k, v in sets.items()},
        "mitchell": mp,
        "knobs": knobs,
        "candidates": [
            {k: v for k, v in c.items() if k not in ("weights", "result")} for c in candidates
        ],
        "chosen": {
            "smoothness": chosen["smoothness"],
            "lowest_validation": best["smoothness"],
            "threshold": best["validation"] + best["validation_se"],
            "label": label,
            "stop": stop,
            "late_iteration": late_it,
            "rerun": rerun,
            "rerun_same_iterate": bool(same),
        },
        "long_curve": long.curve,
        "weights": chosen["weights"],
        "wall_s": time.perf_counter() - t_all,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"knobs_ps{n}.json").write_text(json.dumps(out, indent=1, default=float))
    figures(args.out, n, w0, w, long, chosen["smoothness"], stop, late_it, candidates)
    print(f"PS{n} wall time {time.perf_counter() - t_all:.0f} s")


def figures(out: Path, n, w0, w, long, smoothness, stop, late_it, candidates) -> None:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    its = [c["iteration"] for c in long.curve]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(its, [c["train"] for c in long.curve], label=f"train, smoothness {smoothness:g}")
    ax.plot(
        its, [c["validation"] for c in long.curve], label=f"validation, smoothness {smoothness:g}"
    )
    for c in candidates:
        if c["smoothness"] != smoothness:
            ci = [p["iteration"] for p in c["curve"]]
            ax.plot(
                ci,
                [p["validation"] for p in c["curve"]],
                lw=0.6,
                alpha=0.6,
                label=f"validation, smoothness {c['smoothness']:g}",
            )
    ax.axvline(stop, color="k", ls="--", lw=0.8, label=f"early stop ({stop})")
    ax.axvline(late_it, color="grey", ls=":", lw=0.8, label=f"3× ({late_it})")
    ax.set(
        xlabel="L-BFGS iteration",
        ylabel="mean ΔE00",
        yscale="log",
        title=f"PS{n} free-form prefilter",
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / f"curve_ps{n}.png", dpi=110)
    plt.close(fig)
    lam = np.arange(380, 781, 5)
    cols = 4
    fig, axes = plt.subplots(
        int(np.ceil(n / cols)),
        cols,
        figsize=(11, 1.7 * np.ceil(n / cols) + 0.8),
        sharex=True,
        sharey=True,
    )
    for i, ax in enumerate(np.ravel(axes)):
        if i >= n:
            ax.axis("off")
            continue
        ax.plot(lam, w0[i], color="grey", lw=1, label="tuned Mitchell (start)")
        ax.plot(lam, w[i], color="C3", lw=1, label="learned")
        ax.plot(lam, 5 * (w[i] - w0[i]), color="C0", lw=0.7, ls=":", label="5 × difference")
        ax.set_title(f"sample {i} ({380 + i * 400 / (n - 1):.0f} nm)", fontsize=8)
    np.ravel(axes)[0].legend(fontsize=7)
    fig.supxlabel("dense wavelength (nm)")
    fig.supylabel("weight")
    fig.tight_layout()
    fig.savefig(out / f"rows_ps{n}.png", dpi=100)
    plt.close(fig)


def group_means(d: dict[str, float]) -> tuple[float, float]:
    nf = [v for k, v in d.items() if not is_f(k)]
    f = [v for k, v in d.items() if is_f(k)]
    return float(np.mean(nf)), float(np.mean(f))


def doc(args) -> None:
    runs = [json.loads(p.read_text()) for p in sorted(args.out.glob("knobs_ps*.json"))]
    runs.sort(key=lambda r: -r["samples"])
    if not runs:
        raise SystemExit(f"no knobs_ps*.json in {args.out}: run first")
    rel = args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out
    figs = Path("figures") / rel.name if rel.parts[:1] == ("docs",) else rel
    lines = [
        "# Learned prefilter and what generalises (issue 24)",
        "",
        "Generated by `experiments/generalise_knobs.py` (every number below is from its JSON "
        "output; nothing edited by hand):",
        "",
        "```",
        *[
            f"python experiments/generalise_knobs.py run --samples {r['samples']} "
            f"--smoothness {' '.join(f'{s:g}' for s in r['args']['smoothness'])} "
            f"--max-steps {r['args']['max_steps']} --patience {r['args']['patience']} "
            f"--validate-every {r['args']['validate_every']} --starts {r['args']['starts']}"
            f"   # {r['wall_s'] / 60:.0f} min"
            for r in runs
        ],
        "python experiments/generalise_knobs.py doc",
        "```",
        "",
        "PS-N, `product: samples`, float64, mean CIEDE2000 per light over the materials.",
        "",
        "## Protocol",
        "",
        f"- **train**: {', '.join(TRAIN)} × `aces190` ({runs[0]['materials']['train']});",
        f"- **validation**: {', '.join(VALID)} × `aces190`;",
        f"- **test**: {', '.join(TEST)} × `cie2017` ({runs[0]['materials']['test cie2017']}) "
        + (
            f"and × Munsell matte ({runs[0]['materials']['test munsell']} chips, UEF; "
            "`../shared/datasets`, not shipped)."
            if "test munsell" in runs[0]["materials"]
            else "(the Munsell atlas was absent)."
        ),
        "",
        "(the issue's default split). Every knob is tuned on the training data only. The "
        "free-form prefilter's stopping iteration is its validation minimum (checked every "
        f"{runs[0]['args']['validate_every']} iterations; a run ends after "
        f"{runs[0]['args']['patience']} checks without improvement). Its smoothness weight "
        "(a penalty on each row's second differences) is chosen on the validation data by "
        "the one-standard-error rule: the largest candidate whose validation mean at its "
        "stop is within one standard error (of the best candidate's validation mean, over "
        "its light × material pairs) of the lowest — among candidates the validation cannot "
        "tell apart, the most regular (the standard error treats the pairs as independent; "
        "they are not — the same materials under every light — so it is if anything too "
        "small, and the rule too strict). The test data choose nothing. F = the CIE F series "
        "(FL…); NF = every other light (A, B, C, D65, LEDs, HP1).",
        "",
        "What was seen before this rule was fixed (so the reader can judge): an earlier run "
        "(`experiments/learned_prefilter.py`, no smoothness, stop by validation) missed the "
        "must-show under C by 0.002 ΔE00 on the test set, and one with smoothness 1 met "
        "it. The rule and the candidate list were then fixed before this script's first "
        "run, from validation numbers only (smoothness 0 and 1 differ by less than one "
        "standard error on validation); the test numbers of the candidates are not "
        "used by the rule; they are shown after it, in a table of their own. Two things "
        "were changed after a first run of this script: the candidate 100 was added "
        "because PS8 chose 10, the largest candidate then, on validation (a grid edge); "
        "and the knob 'free-form at the learned wavelengths' was added after that run "
        "showed the PS8 learned prefilter above the Mitchell under HP1 on the test set, "
        "while the learned wavelengths were far below it there — so that row is a "
        "test-informed idea, scored by the same protocol, and chooses nothing for the "
        "must-show rows.",
        "",
    ]
    summary_at = len(lines)
    summary = ["## Summary", ""]
    for r in runs:
        n = r["samples"]
        knobs = r["knobs"]
        ch = r["chosen"]
        mitchell = knobs["Mitchell"]["per_light"]
        learned = knobs[ch["label"]]["per_light"]
        late = knobs[next(k for k in knobs if k.startswith("free-form at 3×"))]["per_light"]
        lines += [
            f"## PS{n}",
            "",
            f"### Choosing the smoothness on validation (PS{n})",
            "",
            f"Threshold (lowest validation + 1 SE): {ch['threshold']:.4f}; lowest validation "
            f"at smoothness {ch['lowest_validation']:g}.",
            "",
            "| smoothness | stop iteration | iterations run | train | validation | ± 1 SE |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for c in r["candidates"]:
            mark = " **chosen**" if c["smoothness"] == ch["smoothness"] else ""
            lines.append(
                f"| {c['smoothness']:g}{mark} | {c['best_iteration']} | {c['iterations']} "
                f"({c['stopped']}) | {c['train']:.4f} | {c['validation']:.4f} | "
                f"{c['validation_se']:.4f} |"
            )
        top_s = max(c["smoothness"] for c in r["candidates"])
        if ch["smoothness"] == top_s:
            lines += [
                "",
                "The chosen smoothness is the largest candidate: a grid edge, the validation "
                "optimum may lie beyond it (the grid was not extended further).",
            ]
        tests = [k for k in mitchell if k.startswith("test")]
        head = " | ".join(f"{t.split()[1]}: Mitchell | learned | ratio | @3×" for t in tests)
        lines += [
            "",
            f"### Must-show: learned vs the tuned Mitchell on the test lights (PS{n})",
            "",
            f"Learned = the free-form prefilter stopped at iteration {ch['stop']} "
            f"(smoothness {ch['smoothness']:g}); @3× = the same run continued to iteration "
            f"{ch['late_iteration']}"
            + (
                f" (rerun from the same start without patience; its iterate at {ch['stop']} is "
                f"the early-stopped one: {ch['rerun_same_iterate']})."
                if ch["rerun"]
                else " (the same run)."
            ),
            "",
            f"| light | {head} |",
            "| --- |" + " --- | --- | --- | --- |" * len(tests),
        ]
        for light in TEST:
            cells = []
            for t in tests:
                m, lv, la = mitchell[t][light], learned[t][light], late[t][light]
                cells.append(f"{m:.4f} | {lv:.4f} | {lv / m:.3f} | {la:.4f}")
            lines.append(f"| {light} | " + " | ".join(cells) + " |")
        cells, verdict = [], []
        for t in tests:
            m = float(np.mean(list(mitchell[t].values())))
            lv = float(np.mean(list(learned[t].values())))
            la = float(np.mean(list(late[t].values())))
            cells.append(f"**{m:.4f}** | **{lv:.4f}** | **{lv / m:.3f}** | **{la:.4f}**")
            below = sum(learned[t][k] < mitchell[t][k] for k in TEST)
            verdict.append(
                f"{t.split()[1]}: learned below Mitchell under {below} of {len(TEST)} test "
                f"lights; mean ratio {lv / m:.3f} "
                f"({'meets' if below == len(TEST) and lv <= 0.5 * m else 'misses'} the "
                "must-show: every light below and mean ≤ 0.5×); at 3× the stop the mean "
                f"is {la:.4f} ({la / lv:.2f}× the early-stopped one)."
            )
        lines += ["| mean | " + " | ".join(cells) + " |", ""]
        lines += [f"- {v}" for v in verdict]
        summary += [
            f"- PS{n}, free-form prefilter (smoothness {ch['smoothness']:g} chosen on "
            f"validation, early stop at {ch['stop']}) — {v}"
            for v in verdict
        ]
        t0_ = tests[0]
        if all("test" in c for c in r["candidates"]):
            never = [
                light
                for light in TEST
                if all(c["test"][t0_][light] >= mitchell[t0_][light] for c in r["candidates"])
            ]
            if never:
                summary.append(
                    f"- PS{n}: under {', '.join(never)} no smoothness candidate's free-form "
                    f"prefilter (uniform wavelengths) is below the tuned Mitchell on "
                    f"{t0_.split()[1]}, so no choice of the smoothness meets the must-show."
                )
        means = {
            name: float(np.mean([k["per_light"][t0_][light] for light in TEST]))
            for name, k in knobs.items()
        }
        top = min(means, key=means.get)
        summary.append(
            f"- PS{n}: lowest test mean on {t0_.split()[1]}: {top} ({means[top]:.4f}; tuned "
            f"Mitchell {means['Mitchell']:.4f})."
        )
        if all("test" in c for c in r["candidates"]):
            lines += [
                "",
                f"After the choice, for the reader only (these numbers chose nothing): every "
                f"smoothness candidate early-stopped on validation, scored on the test data "
                f"(PS{n}; mean over test lights, and under how many of the {len(TEST)} the "
                "learned filter is below the tuned Mitchell).",
                "",
                "| smoothness | stop | "
                + " | ".join(f"{t.split()[1]} mean | below" for t in tests)
                + " |",
                "| --- | --- |" + " --- | --- |" * len(tests),
            ]
            for c in r["candidates"]:
                cells = []
                for t in tests:
                    d = c["test"][t]
                    below = sum(d[k] < mitchell[t][k] for k in TEST)
                    cells.append(f"{np.mean(list(d.values())):.4f} | {below} of {len(TEST)}")
                mark = " (chosen)" if c["smoothness"] == ch["smoothness"] else ""
                lines.append(
                    f"| {c['smoothness']:g}{mark} | {c['best_iteration']} | "
                    + " | ".join(cells)
                    + " |"
                )
        lines += [
            "",
            f"### What generalises, every knob (PS{n}; mean ΔE00 over lights, NF / F)",
            "",
            "| knob | parameters | train NF | train F | validation NF | validation F | "
            + " | ".join(f"test {t.split()[1]} NF | test {t.split()[1]} F" for t in tests)
            + " |",
            "| --- | --- |" + " --- |" * (4 + 2 * len(tests)),
        ]
        for name, k in knobs.items():
            cells = []
            for split in ("train", "validation", *tests):
                nf, f = group_means(k["per_light"][split])
                cells += [f"{nf:.4f}", f"{f:.4f}"]
            lines.append(f"| {name} | {k['parameters']} | " + " | ".join(cells) + " |")
        splits = ("train", "validation", *tests)
        lines += [
            "",
            f"The same, every light of the split weighted equally (PS{n}); gap = the first "
            "test set's mean over the validation mean (the test lights are harder for "
            "every knob: read each gap against the tuned Mitchell's):",
            "",
            "| knob | "
            + " | ".join(splits)
            + " | gap | "
            + " | ".join(f"below Mitchell, {t}" for t in tests)
            + " |",
            "| --- |" + " --- |" * (len(splits) + 1 + len(tests)),
        ]
        overall = {
            name: {sp: float(np.mean(list(k["per_light"][sp].values()))) for sp in splits}
            for name, k in knobs.items()
        }
        for name, o in overall.items():
            lines.append(
                f"| {name} | "
                + " | ".join(f"{o[sp]:.4f}" for sp in splits)
                + f" | {o[tests[0]] / o['validation']:.2f} | "
                + " | ".join(
                    "—"
                    if name == "Mitchell"
                    else f"{sum(knobs[name]['per_light'][t][k] < mitchell[t][k] for k in TEST)}"
                    f" of {len(TEST)}"
                    for t in tests
                )
                + " |"
            )
        ref = overall[ch["label"]]
        fooled = [
            name
            for name, o in overall.items()
            if o["validation"] < ref["validation"] and o[tests[0]] > ref[tests[0]]
        ]
        lines += [
            "",
            (
                f"Validation misleads for: {', '.join(fooled)} — below the chosen free-form "
                "prefilter on validation, above it on the test lights × "
                f"{tests[0].split()[1]}."
                if fooled
                else "No knob is below the chosen free-form prefilter on validation and "
                "above it on the test data."
            ),
        ]
        for t in tests:
            lines += [
                "",
                f"Per test light × {t.split()[1]}, every knob (PS{n}):",
                "",
                "| knob | " + " | ".join(TEST) + " | mean |",
                "| --- |" + " --- |" * (len(TEST) + 1),
            ]
            for name, k in knobs.items():
                d = k["per_light"][t]
                lines.append(
                    f"| {name} | "
                    + " | ".join(f"{d[light]:.4f}" for light in TEST)
                    + f" | {np.mean([d[light] for light in TEST]):.4f} |"
                )
        lines += [
            "",
            f"Tuned parameters (PS{n}): "
            + "; ".join(
                f"{name}: "
                + ", ".join(
                    f"{p}={np.round(v, 1).tolist() if isinstance(v, list) else round(v, 4)}"
                    for p, v in k["params"].items()
                )
                + (" (on a bound of its box)" if k.get("on_bound") else "")
                for name, k in knobs.items()
                if "params" in k
            )
            + ".",
            "",
            f"![PS{n} iteration curve]({figs}/curve_ps{n}.png)",
            "",
            f"![PS{n} learned rows beside the tuned Mitchell]({figs}/rows_ps{n}.png)",
            "",
        ]
    lines[summary_at:summary_at] = [*summary, ""]
    args.doc.write_text("\n".join(lines))
    print(f"wrote {args.doc}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    sub = ap.add_subparsers(required=True)
    r = sub.add_parser("run", help="tune every knob at one N; write JSON and figures")
    r.add_argument("--samples", type=int, default=16)
    r.add_argument("--smoothness", type=float, nargs="+", default=[0.0, 0.1, 1.0, 10.0, 100.0])
    r.add_argument("--max-steps", type=int, default=1500)
    r.add_argument("--validate-every", type=int, default=20)
    r.add_argument("--patience", type=int, default=15, help="checks without improvement")
    r.add_argument("--starts", type=int, default=6)
    r.add_argument("--out", type=Path, default=FIGURES)
    r.set_defaults(func=run)
    d = sub.add_parser("doc", help="write the Markdown from the JSON files")
    d.add_argument("--out", type=Path, default=FIGURES)
    d.add_argument("--doc", type=Path, default=DOC)
    d.set_defaults(func=doc)
    args = ap.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()

"""Learned free-form prefilter against tuned Mitchell on held-out lights (issue 24).

Default split: train lights FL1, FL2, FL4, FL5, FL6, FL7, FL8, FL10, FL11, A, D65, LED-B1,
LED-B4 with ``aces190``; validation lights FL3, FL9, LED-B3, B with ``aces190``; test
lights FL12, FL3.15, FL3.8, LED-B5, LED-V1, HP1, C with ``cie2017`` (and the Munsell atlas
when ``../shared/datasets`` has it). Steps, PS-N (``--samples``, default 16), product
``samples``, float64:

1. Mitchell (radius, b, c) tuned on the training data (scipy L-BFGS-B, several starts,
   default bounds of the study);
2. the free (N, 81) matrix started at that Mitchell's weights and tuned on the same
   training data with L-BFGS (``sj.solvers.tune_free``), validated every
   ``--validate-every`` iterations on the validation data; the best iterate is kept;
3. both scored on the test lights and materials, per light; plus the free filter at 3× the
   early-stopping iteration (the nearest check at or after it), to show what stopping saves.

With ``--out DIR``: ``curve.png`` (train and validation ΔE00 against iterations, the
stopping point marked), ``rows.png`` (the learned rows beside the Mitchell weights they
started from) and ``learned.json`` (the split, the tuned Mitchell, the learned matrix, the
curve and the per-light tables).

Run: ``.venv/bin/python experiments/learned_prefilter.py [--samples 16] [--max-steps 1500]
[--smoothness 0] [--rows none|penalty|sum] [--out DIR]``.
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
from spectral_jax.solvers import Objective, tune, tune_free  # noqa: E402
from spectral_jax.study.optimise import default_radius_bounds  # noqa: E402

TRAIN = "FL1 FL2 FL4 FL5 FL6 FL7 FL8 FL10 FL11 A D65 LED-B1 LED-B4".split()
VALID = "FL3 FL9 LED-B3 B".split()
TEST = "FL12 FL3.15 FL3.8 LED-B5 LED-V1 HP1 C".split()
MUNSELL = Path(__file__).resolve().parents[2] / "shared/datasets/munsell_matte_uef_1nm.csv.gz"


def per_light(ev: Evaluator, params) -> np.ndarray:
    """Mean ΔE00 per illuminant (I,)."""
    return np.asarray(ev.delta_e(params)).mean(axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--max-steps", type=int, default=1500)
    ap.add_argument("--validate-every", type=int, default=10)
    ap.add_argument("--starts", type=int, default=6)
    ap.add_argument("--smoothness", type=float, default=0.0)
    ap.add_argument("--rows", choices=("none", "penalty", "sum"), default="none")
    ap.add_argument("--out", type=Path, default=None, help="write figures and JSON here")
    args = ap.parse_args()
    n = args.samples
    t_all = time.perf_counter()
    for name in TRAIN + VALID + TEST:
        sj.datasets.illuminant(name)  # a missing name is a ValueError here, not later
    aces = sj.datasets.reflectances("aces190")[1]
    cie = sj.datasets.reflectances("cie2017")[1]
    tests = {"cie2017": cie}
    if MUNSELL.exists():
        tests["munsell"] = sj.datasets.read_spectra_csv(MUNSELL)[1]
    else:
        print(f"(no Munsell atlas at {MUNSELL}: skipped)")

    # 1. tuned Mitchell on the training data
    t0 = time.perf_counter()
    mitchell_rep = PointSampling(n, filter="mitchell")
    bounds = {"radius": default_radius_bounds(n), "b": (-3.0, 3.0), "c": (-3.0, 3.0)}
    objective = Objective(Evaluator(mitchell_rep, TRAIN, aces), tuple(bounds), bounds)
    m = tune(objective, "scipy-lbfgsb", starts=args.starts, max_steps=200, record_path=False)
    mp = {k: m.params[k] for k in ("radius", "b", "c")}
    print(
        f"PS{n} Mitchell tuned on train: radius={mp['radius']:.4f} b={mp['b']:.4f} "
        f"c={mp['c']:.4f}, train mean {m.mean:.4f} ({time.perf_counter() - t0:.1f} s)"
    )

    # 2. the free matrix from it, early-stopped on validation
    t0 = time.perf_counter()
    free_rep = PointSampling(n, filter="free")
    w0 = sj.filters.free_weights_from("mitchell", n, mp)
    r = tune_free(
        Evaluator(free_rep, TRAIN, aces),
        {"weights": w0},
        Evaluator(free_rep, VALID, aces),
        smoothness=args.smoothness,
        rows=None if args.rows == "none" else args.rows,
        max_steps=args.max_steps,
        validate_every=args.validate_every,
        keep_checkpoints=True,
    )
    print(
        f"free prefilter: {r.iterations} L-BFGS iterations ({r.stopped}), {r.evaluations} "
        f"evaluations, {time.perf_counter() - t0:.1f} s (compile {r.compile_s:.1f} s)"
    )
    print("iteration curve (train / validation mean ΔE00):")
    for c in r.curve[:: max(1, len(r.curve) // 15)]:
        print(f"  {c['iteration']:5d}  {c['train']:.4f}  {c['validation']:.4f}")
    stop = r.best_iteration
    later = [it for it in sorted(r.checkpoints) if it >= 3 * stop]
    late_it = later[0] if later else max(r.checkpoints)
    print(
        f"early stopping at iteration {stop}: train {r.train_mean:.4f}, validation "
        f"{r.validation_mean:.4f}; 3× that is {3 * stop}: using the check at {late_it}"
        + ("" if later else " (the run ended before 3×)")
    )
    late = r.checkpoints[late_it]

    # 3. per light, per material set
    cols = ("Mitchell", "learned", f"learned @{late_it}")
    tables = {}
    for split, lights, sets in (
        ("train", TRAIN, {"aces190": aces}),
        ("validation", VALID, {"aces190": aces}),
        ("test", TEST, tests),
    ):
        for set_name, refl in sets.items():
            kern = per_light(Evaluator(mitchell_rep, lights, refl), mp)
            free_ev = Evaluator(free_rep, lights, refl)
            free, free_late = per_light(free_ev, r.params), per_light(free_ev, late)
            tables[f"{split} × {set_name}"] = {
                light: dict(zip(cols, map(float, v), strict=True))
                for light, v in zip(lights, zip(kern, free, free_late, strict=True), strict=True)
            }
            print(f"\n{split} lights × {set_name} (PS{n}, mean ΔE00):")
            print(f"  {'light':8s} " + " ".join(f"{c:>15s}" for c in cols) + "   ratio")
            for i, light in enumerate(lights):
                row = (kern[i], free[i], free_late[i])
                print(
                    f"  {light:8s} "
                    + " ".join(f"{v:15.4f}" for v in row)
                    + f"   {free[i] / kern[i]:.3f}"
                )
            means = (kern.mean(), free.mean(), free_late.mean())
            print(
                f"  {'mean':8s} "
                + " ".join(f"{v:15.4f}" for v in means)
                + f"   {means[1] / means[0]:.3f}"
            )
            if split == "test":
                below = int(np.sum(free < kern))
                print(f"  learned below Mitchell under {below} of {len(lights)} test lights")
    if args.out is not None:
        write_outputs(args.out, n, mp, w0, r, late_it, tables, vars(args))
    print(f"\nwall time {time.perf_counter() - t_all:.1f} s")


def write_outputs(out: Path, n: int, mitchell, w0, r, late_it, tables, args) -> None:
    """curve.png, rows.png and learned.json in ``out``."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    its = [c["iteration"] for c in r.curve]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(its, [c["train"] for c in r.curve], label="train (13 lights × aces190)")
    ax.plot(its, [c["validation"] for c in r.curve], label="validation (4 lights × aces190)")
    ax.axvline(r.best_iteration, color="k", ls="--", lw=0.8, label="early stop")
    ax.axvline(late_it, color="grey", ls=":", lw=0.8, label="3× early stop")
    ax.set(xlabel="L-BFGS iteration", ylabel="mean ΔE00", yscale="log", title=f"PS{n} learned")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=120)
    plt.close(fig)
    lam = np.arange(380, 781, 5)
    w = np.asarray(r.params["weights"])
    fig, axes = plt.subplots(4, int(np.ceil(n / 4)), figsize=(12, 7), sharex=True, sharey=True)
    for i, ax in enumerate(axes.flat):
        if i >= n:
            ax.axis("off")
            continue
        ax.plot(lam, w0[i], color="grey", lw=1, label="Mitchell (start)")
        ax.plot(lam, w[i], color="C3", lw=1, label="learned")
        ax.set_title(f"sample {i} ({380 + i * 400 / (n - 1):.0f} nm)", fontsize=8)
    axes.flat[0].legend(fontsize=7)
    fig.supxlabel("dense wavelength (nm)")
    fig.supylabel("weight")
    fig.tight_layout()
    fig.savefig(out / "rows.png", dpi=110)
    plt.close(fig)
    doc = {
        "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in args.items()},
        "split": {"train": TRAIN, "validation": VALID, "test": TEST},
        "mitchell": mitchell,
        "best_iteration": r.best_iteration,
        "late_iteration": late_it,
        "iterations": r.iterations,
        "weights": w.tolist(),
        "curve": r.curve,
        "tables": tables,
    }
    (out / "learned.json").write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()

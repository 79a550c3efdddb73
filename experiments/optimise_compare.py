"""Gradient tuning vs the thesis's grid search on the full builtin set (PS16, F).

Tunes Mitchell (radius, b, c) and Lanczos (radius, tau) under F jointly (FL2+FL7+FL11) with
optimistix BFGS and jaxopt L-BFGS-B, runs the thesis-resolution grid (extent 3..21 step 2 →
radius 2.5·e/Δ_N, SPEC §4; b, c in [−3, 3] step 0.2; tau in [0.05, 5] step 0.05), then
Mitchell alone under FL2 and FL7, and prints a side-by-side table. Run: ``.venv/bin/python
experiments/optimise_compare.py [--starts 6]``.
"""

from __future__ import annotations

import argparse
import time

import jax

jax.config.update("jax_enable_x64", True)

import spectral_jax as sj  # noqa: E402
from spectral_jax.evaluation import Evaluator, resolve_illuminants  # noqa: E402
from spectral_jax.representations import PointSampling  # noqa: E402
from spectral_jax.solvers import Objective, tune  # noqa: E402
from spectral_jax.study.optimise import default_radius_bounds  # noqa: E402

#: Radius bounds: the per-N default (from e = 2 to 10.5 spacings), around the whole thesis grid.
RADIUS = default_radius_bounds(16)
BOUNDS = {
    "mitchell": {"radius": RADIUS, "b": (-3.0, 3.0), "c": (-3.0, 3.0)},
    "lanczos": {"radius": RADIUS, "tau": (0.05, 5.0)},
}
SOLVERS = ("optimistix-bfgs", "jaxopt-lbfgsb", "grid")


def run(kind: str, illuminants: list[str], refl, starts: int) -> list:
    """All solvers on one objective; returns (TuneResult, seconds of the whole tune) pairs."""
    _, s = resolve_illuminants(illuminants)
    objective = Objective(
        Evaluator(PointSampling(16, kind), s, refl), tuple(BOUNDS[kind]), BOUNDS[kind]
    )
    out = []
    for solver in SOLVERS:
        t0 = time.perf_counter()
        r = tune(objective, solver, starts=starts, record_path=False)
        out.append((r, time.perf_counter() - t0))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--starts", type=int, default=6)
    args = ap.parse_args()
    _, refl = sj.datasets.reflectances("builtin")
    cases = [
        ("mitchell", ["FL2", "FL7", "FL11"]),
        ("lanczos", ["FL2", "FL7", "FL11"]),
        ("mitchell", ["FL2"]),
        ("mitchell", ["FL7"]),
    ]
    print(
        "| filter | illuminants | solver | mean ΔE00 | evaluations | % grid | wall s | "
        "compile s | total s | params | on bound |"
    )
    print("|" + " --- |" * 11)
    for kind, illums in cases:
        results = run(kind, illums, refl, args.starts)
        grid = results[-1][0]
        for r, total_s in results:
            params = ", ".join(f"{k}={v:.4f}" for k, v in r.params.items())
            print(
                f"| {kind} | {'+'.join(illums)} | {r.solver} | {r.mean:.4f} | "
                f"{r.evaluations} | {100 * r.evaluations / grid.evaluations:.2f} | "
                f"{r.wall_s:.2f} | {r.compile_s:.2f} | {total_s:.2f} | {params} | "
                f"{r.on_bound} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

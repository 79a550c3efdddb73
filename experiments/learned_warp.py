"""Issue 23's learned MESE warp: the 7 warp logits (8 knot gaps by softmax, ends fixed) of
MESE-n tuned by gradient (optimistix BFGS through :class:`spectral_jax.solvers.Objective`)
on ``aces190`` under F (FL2+FL7+FL11), lights dense, then scored on held-out sets:
``cie2017`` and, when ``../shared/datasets`` has it, the Munsell matte atlas (UEF).

Usage: python experiments/learned_warp.py [N ...] [--bound B] [--starts S] [--steps K]

Prints, per n: the training mean, the held-out means with the linear and the learned warp
under F and NF (A+B+C), their ratio, evaluations, wall and compile seconds, and the warp.
"""

from __future__ import annotations

import argparse
import gzip
import pathlib
import tempfile
import time

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

import spectral_jax as sj  # noqa: E402
from spectral_jax.representations import representation  # noqa: E402
from spectral_jax.solvers import Objective, tune  # noqa: E402

F = ["FL2", "FL7", "FL11"]
NF = ["A", "B", "C"]
MUNSELL = (
    pathlib.Path(__file__).resolve().parents[2] / "shared/datasets/munsell_matte_uef_1nm.csv.gz"
)


def held_out_sets() -> dict[str, str]:
    sets = {"cie2017": "cie2017"}
    if MUNSELL.exists():
        path = pathlib.Path(tempfile.gettempdir()) / "munsell_matte_uef_1nm.csv"
        if not path.exists():
            path.write_bytes(gzip.decompress(MUNSELL.read_bytes()))
        sets["munsell"] = str(path)
    return sets


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("sizes", nargs="*", type=int, default=[4, 6])
    ap.add_argument("--bound", type=float, default=8.0, help="logit bounds ±B")
    ap.add_argument("--starts", type=int, default=4)
    ap.add_argument("--steps", type=int, default=200)
    args = ap.parse_args()
    sets = held_out_sets()
    for n in args.sizes:
        rep = representation("MESE", n)
        train = sj.Evaluator(rep, F, "aces190")
        objective = Objective(train, ["warp"], {"warp": (-args.bound, args.bound)})
        t0 = time.perf_counter()
        res = tune(objective, "optimistix-bfgs", starts=args.starts, max_steps=args.steps)
        total = time.perf_counter() - t0
        warp = np.asarray(res.params["warp"])
        print(
            f"MESE-{n}: train aces190/F {res.mean:.4f} (linear {float(train.mean({})):.4f}); "
            f"{res.evaluations} evaluations, wall {res.wall_s:.1f} s, compile "
            f"{res.compile_s:.1f} s, total {total:.1f} s, on bound {res.on_bound}"
        )
        print(f"  warp {np.round(warp, 4).tolist()}")
        for name, source in sets.items():
            for label, lights in (("F", F), ("NF", NF)):
                ev = sj.Evaluator(rep, lights, source)
                linear, learned = float(ev.mean({})), float(ev.mean({"warp": warp}))
                print(
                    f"  {name:8s} {label:2s}: linear {linear:.4f}  learned {learned:.4f}  "
                    f"ratio {linear / learned:.2f}"
                )


if __name__ == "__main__":
    main()

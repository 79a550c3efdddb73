"""Issue 9's knobs tuned directly through the library (no config): PS-N under F jointly
(FL2+FL7+FL11), builtin reflectances (342), optimistix BFGS.

Usage: python experiments/beyond_direct.py lanczos STARTS TAU_MAX
       python experiments/beyond_direct.py separate STARTS
       python experiments/beyond_direct.py learned STARTS N MAX_STEPS

Prints the mean ΔE00, objective evaluations, wall and compile seconds and the parameters.
(`configs/optimise_beyond.yaml` runs the same set with baselines, figures and tables.)
"""

from __future__ import annotations

import sys
import time

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

import spectral_jax as sj  # noqa: E402
from spectral_jax.representations import PointSampling  # noqa: E402
from spectral_jax.solvers import Objective, tune  # noqa: E402

F = ["FL2", "FL7", "FL11"]
MITCHELL = {"radius": (0.1, 10.5), "b": (-3, 3), "c": (-3, 3)}


def run(rep, free, bounds, starts, start=None, **kw):
    refl = np.asarray(sj.datasets.reflectances("builtin")[1])
    s = np.stack([np.asarray(sj.datasets.illuminant(n)) for n in F])
    ob = Objective(sj.Evaluator(rep, s, refl), free, bounds)
    t = time.time()
    r = tune(ob, "optimistix-bfgs", starts=starts, start=start, record_path=False, **kw)
    shown = {
        k: (np.round(v, 1).tolist() if k == "wavelengths" else round(v, 4))
        for k, v in r.params.items()
    }
    print(
        f"PS{rep.samples} {free}: mean {r.mean:.4f}, {r.evaluations} evaluations, wall "
        f"{r.wall_s:.1f} s, compile {r.compile_s:.1f} s, total {time.time() - t:.1f} s, "
        f"on bound {r.on_bound}: {shown}",
        flush=True,
    )
    return r


def main(argv):
    which = argv[1]
    if which == "lanczos":
        for n in (16, 8):
            run(
                PointSampling(n, "lanczos", weights="integrated"),
                ["radius", "tau"],
                {"radius": (0.1, 10.5), "tau": (0.05, float(argv[3]))},
                int(argv[2]),
            )
    elif which == "separate":
        rep = PointSampling.with_filters(16, "mitchell", "mitchell")
        names = [f"{side}.{p}" for side in ("illuminants", "reflectances") for p in MITCHELL]
        bounds = {n: MITCHELL[n.split(".")[1]] for n in names}
        shared = {"radius": 3.298, "b": -1.923, "c": -0.699}  # the shared optimum (0.6995)
        start = {n: shared[n.split(".")[1]] for n in names}
        run(rep, names, bounds, int(argv[2]), start=start)
    elif which == "learned":
        rep = PointSampling(int(argv[3]), "mitchell")
        bounds = {**MITCHELL, "wavelengths": (-4, 4)}
        run(rep, ["radius", "b", "c", "wavelengths"], bounds, int(argv[2]), max_steps=int(argv[4]))
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main(sys.argv)

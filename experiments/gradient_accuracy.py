"""float32 against float64 parameter gradients over a stability matrix; prints a table.

    python experiments/gradient_accuracy.py

d(mean ΔE00)/d(parameter) of PS16 under FL2 on ohta24, for every kernel at radii 0.53, 2.07
and 11.93 and shape parameters across their domains (the Gaussian's α down to 1e-6, Mitchell
near its vanishing weight sum b → 3, c = 1 at extent 3), each parameter's gradient in
float32 (float32 copies of the data) and float64. The gap is |g32 − g64| / max(|g64|, 1e-3)
(flat-in-radius kernels have g = 0 there); the table gives the largest gap per kernel and
parameter and where it is.
"""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)

import spectral_jax as sj  # noqa: E402
from spectral_jax.evaluation import resolve_illuminants, resolve_reflectances  # noqa: E402
from spectral_jax.filters import FILTER_KERNELS, extent_to_radius  # noqa: E402

#: off the lattice where a node sits exactly on a support's edge (PS16: r = 0.125 + 0.1875 m
#: and 0.1875 m, e.g. 0.5 and 2.0): there the sampled weights have a kink in r, and float32
#: rounding of x/r picks the other one-sided derivative (tent at r = 0.5: −13.8 against −16.9)
RADII = (0.53, 2.07, 11.93)
SHAPES = {
    "gaussian": [{"alpha": a} for a in (1e-6, 1e-5, 1e-3, 1.0, 50.0)],
    "lanczos": [{"tau": t} for t in (1e-3, 1.0, 3.0, 1e3)],
    "mitchell": [
        {"b": b, "c": c} for b, c in ((1 / 3, 1 / 3), (0.0, 0.5), (-3.0, 3.0), (3.0, -3.0))
    ],
}
MITCHELL_EDGE = [{"b": b, "c": 1.0} for b in (2.5, 2.9, 2.97, 2.99)]


def main() -> int:
    _, ill = resolve_illuminants(["FL2"])
    _, refl = resolve_reflectances("ohta24")
    ill, refl = np.asarray(ill, np.float64), np.asarray(refl, np.float64)
    grads = {}

    def grad_fn(kind, dtype):
        key = (kind, dtype)
        if key not in grads:
            i, r = jnp.asarray(ill, dtype), jnp.asarray(refl, dtype)

            def f(p):
                return jnp.mean(sj.evaluate("PS", 16, i, r, filter={"kind": kind, **p}))

            grads[key] = jax.jit(jax.grad(f))
        return grads[key]

    worst: dict[tuple[str, str], tuple[float, str]] = {}
    for kind in FILTER_KERNELS:
        cases = [{"radius": r, **s} for r, s in itertools.product(RADII, SHAPES.get(kind, [{}]))]
        if kind == "mitchell":
            cases += [{"radius": float(extent_to_radius(3, 16)), **s} for s in MITCHELL_EDGE]
        for p in cases:
            g = {}
            for dtype in (np.float32, np.float64):
                args = {k: jnp.asarray(v, dtype) for k, v in p.items()}
                try:
                    g[dtype] = {k: float(v) for k, v in grad_fn(kind, dtype)(args).items()}
                except Exception as e:  # noqa: BLE001 - a degenerate set: report, go on
                    g[dtype] = {k: float("nan") for k in p} | {"error": str(e)[:60]}
            for k in p:
                g32, g64 = g[np.float32][k], g[np.float64][k]
                gap = abs(g32 - g64) / max(abs(g64), 1e-3)
                where = ", ".join(f"{n}={v:g}" for n, v in p.items())
                if not worst.get((kind, k), (-1.0,))[0] >= gap:
                    worst[(kind, k)] = (gap, f"{where}: f32 {g32:.5g}, f64 {g64:.5g}")
    print("| kernel | parameter | largest relative gap | at |\n|---|---|---|---|")
    for (kind, k), (gap, where) in worst.items():
        print(f"| {kind} | {k} | {gap:.2e} | {where} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

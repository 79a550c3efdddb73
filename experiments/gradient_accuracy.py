"""float32 against float64 parameter gradients over a stability matrix; prints tables.

    python experiments/gradient_accuracy.py [--write]

d(mean ΔE00)/d(parameter) of PS16 under FL2 on ohta24, for every kernel at radii 0.53, 2.07
and 11.93 and shape parameters across their domains (the Gaussian's α down to 1e-6, Mitchell
near its vanishing weight sum b → 3, c = 1 at extent 3), each parameter's gradient in
float32 (float32 copies of the data) and float64. The gap is |g32 − g64| / max(|g64|, 1e-3)
(flat-in-radius kernels have g = 0 there); the first table gives the largest gap per kernel
and parameter and where it is, the second issue #26's item 6 point by point (the Gaussian at
r = 2 and small α, Mitchell at extent 3, c = 1 as b nears 3, where the weight sum vanishes).
``--write`` writes both to docs/gradient_accuracy.md.
"""

from __future__ import annotations

import argparse
import itertools
import platform
import warnings
from pathlib import Path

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
#: issue #26 item 6, point by point: (kind, fixed parameters, the parameter, its values)
ITEM6 = (
    ("gaussian", {"radius": 2.0}, "alpha", (1e-6, 1e-5, 1e-3)),
    ("mitchell", {"extent": 3, "c": 1.0}, "b", (2.5, 2.9, 2.95, 2.97, 2.98, 2.99, 2.999)),
)
#: the float32 gradient tolerance issue #26 asks for (relative to float64)
TOLERANCE = 1e-2
ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true", help="write docs/gradient_accuracy.md")
    args = ap.parse_args()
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

    def both(kind, p):
        """{parameter: (g32, g64)}; NaN where the set is undefined (NaN by the rule)."""
        g = {}
        for dtype in (np.float32, np.float64):
            args = {k: jnp.asarray(v, dtype) for k, v in p.items()}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", sj.filters.FilterDomainWarning)
                g[dtype] = {k: float(v) for k, v in grad_fn(kind, dtype)(args).items()}
        return {k: (g[np.float32][k], g[np.float64][k]) for k in p if k != "extent"}

    def gap(g32, g64):
        return abs(g32 - g64) / max(abs(g64), 1e-3)

    worst: dict[tuple[str, str], tuple[float, str]] = {}
    sets = undefined = 0
    for kind in FILTER_KERNELS:
        cases = [{"radius": r, **s} for r, s in itertools.product(RADII, SHAPES.get(kind, [{}]))]
        if kind == "mitchell":
            cases += [{"radius": float(extent_to_radius(3, 16)), **s} for s in MITCHELL_EDGE]
        for p in cases:
            sets += 1
            where = ", ".join(f"{n}={v:g}" for n, v in p.items())
            for k, (g32, g64) in both(kind, p).items():
                if not np.isfinite(g64):
                    undefined += 1
                    continue
                d = gap(g32, g64) if np.isfinite(g32) else float("inf")
                if d > worst.get((kind, k), (-1.0,))[0]:
                    worst[(kind, k)] = (d, f"{where}: f32 {g32:.5g}, f64 {g64:.5g}")
    lines = [
        "| kernel | parameter | largest relative gap | at |",
        "|---|---|---|---|",
        *(f"| {kind} | {k} | {d:.2e} | {w} |" for (kind, k), (d, w) in worst.items()),
    ]
    item6 = [
        "| kernel | fixed | parameter | value | float32 | float64 | relative gap | within 1e-2 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind, fixed, name, values in ITEM6:
        for v in values:
            g32, g64 = both(kind, {**fixed, name: v})[name]
            d = gap(g32, g64)
            shown = ", ".join(f"{n} = {x:g}" for n, x in fixed.items())
            item6.append(
                f"| {kind} | {shown} | {name} | {v:g} | {g32:.5g} | {g64:.5g} | {d:.2e} | "
                f"{'yes' if d <= TOLERANCE else '**no**'} |"
            )
    print("\n".join(lines))
    print()
    print("\n".join(item6))
    print(f"\n{sets} parameter sets; {undefined} gradients undefined in float64 (skipped)")
    if args.write:
        _write(lines, item6, sets, undefined)
    return 0


def _write(table: list[str], item6: list[str], sets: int, undefined: int) -> None:
    text = [
        "# float32 against float64 gradients",
        "",
        "Generated by `python experiments/gradient_accuracy.py --write` — do not edit; rerun it.",
        "d(mean ΔE00)/d(parameter) of PS16 under FL2 on ohta24, in float32 (float32 copies of",
        "the data) and float64, for every kernel at radii "
        + ", ".join(f"{r:g}" for r in RADII)
        + " and shape parameters across their",
        "domains (the stability matrix: the Gaussian's α down to 1e-6, Lanczos τ from 1e-3 to",
        "1e3, Mitchell b, c to ±3, and Mitchell at extent 3, c = 1 as b nears 3). The gap is",
        "|g32 − g64| / max(|g64|, 1e-3). "
        f"{sets} parameter sets"
        + (f"; {undefined} gradients undefined in float64 (skipped)" if undefined else "")
        + f". {platform.machine()}, jax {jax.__version__}.",
        "",
        "## Largest gap per kernel and parameter",
        "",
        *table,
        "",
        "## Issue #26 item 6, point by point",
        "",
        "The Gaussian at r = 2 and small α (was −0.492 in float32 against −1.830 at α = 1e-6:",
        "cancellation in e^(−αx²) − e^(−αr²), now the α-free form of docs/config.md), and",
        "Mitchell at extent 3, c = 1 as b nears 3, where the kernel's sum over each target",
        "sample's support vanishes (at b = 3 the set is undefined: NaN by the rule of",
        "docs/config.md). Documented float32 domain for these gradients: b ≤ 2.95 at c = 1,",
        "extent 3 (beyond it, compute gradients in float64, the CLI's default): the gap there",
        "depends on how XLA fuses the program (this table: `jax.jit(jax.grad(…))` of",
        "`sj.evaluate`), and grows without bound as b → 3.",
        "",
        *item6,
        "",
    ]
    (ROOT / "docs" / "gradient_accuracy.md").write_text("\n".join(text))


if __name__ == "__main__":
    raise SystemExit(main())

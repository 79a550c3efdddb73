"""The driver of ``make bench``: the sizes of each level, every section run in turn, the
outputs written (``report.md``, ``frontier.png``, ``bench.json``) under ``run``'s rules for
an output directory. :func:`run_bench` expects JAX configured already
(:func:`benchmarks.cli.main` does it as the command line does).
"""

from __future__ import annotations

import json
import resource
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from spectral_jax.datasets import reflectances
from spectral_jax.evaluation import resolve_illuminants
from spectral_jax.study import atomic_write_text, owned_directory

from .report import plot_frontier, report_markdown
from .sections import (
    GROUPS,
    compare_numpy,
    frontier,
    machine,
    scale,
    scaling,
    sharding_efficiency,
    stages_and_bound,
)

#: the sections, in run and report order: result key → what measures it (reflectances as
#: a JAX array, the F illuminants as numpy, the level's sizes)
SECTIONS: dict[str, Callable[[Any, np.ndarray, dict], Any]] = {
    "numpy_vs_jax": lambda refl, ill, sizes: compare_numpy(np.asarray(refl), ill, sizes),
    "stages": lambda refl, ill, sizes: stages_and_bound(refl, jnp.asarray(ill), sizes),
    "scaling": lambda refl, ill, sizes: scaling(np.asarray(refl), jnp.asarray(ill), sizes),
    "sharding": lambda refl, ill, sizes: sharding_efficiency(refl, jnp.asarray(ill), sizes),
    "frontier": lambda refl, ill, sizes: frontier(refl, sizes),
    "scale": lambda refl, ill, sizes: scale(jnp.asarray(ill), sizes),
}


def bench_sizes(quick: bool, smoke: bool = False) -> dict:
    """What each level measures (``smoke``: tiny, for tests/test_bench.py)."""
    if smoke:
        return {
            "set": "ohta24",
            "P": 16,
            "P_stage": 16,
            "P_scale": 16,
            "np_repeats": 1,
            "repeats": 1,
            "K": [24],
            "N": [16],
            "methods": [("RS", 8)],
            "grid": None,
            "stage_dtypes": ["f64"],
            "scale_K": 600,
            "scale_chunk": 342,  # the K = 342 check's program serves the texture too
            "scale_methods": ("PS",),
        }
    if quick:
        return {
            "set": "builtin",
            "P": 256,
            "P_stage": 256,  # whole blocks: Evaluator.batch pads to BLOCK = 256 sets
            "P_scale": 256,
            "np_repeats": 3,
            "repeats": 3,
            "K": [342, 3000],
            "N": [8, 16],
            "methods": [("PS", 8), ("PS", 16), ("RS", 16), ("RE", 16), ("CS", 7), ("LIN", 8)],
            "grid": {"radius": (1.5, 3.5, 0.5), "b": (-2.0, 1.0, 0.5), "c": (-1.0, 1.0, 0.5)},
            "stage_dtypes": ["f64", "f32"],
            "scale_K": 100_000,
            "scale_chunk": 1024,
        }
    return {
        "set": "builtin",
        "P": 1024,
        "P_stage": 256,
        "P_scale": 256,
        "np_repeats": 5,
        "repeats": 5,
        "K": [342, 1000, 3000, 10000],
        "N": [4, 8, 16, 32],
        "methods": [("PS", n) for n in (4, 8, 16, 32)]
        + [("RS", n) for n in (8, 16, 32)]
        + [("RE", n) for n in (8, 16, 32)]
        + [("CS", m) for m in (5, 7, 11, 15)]
        + [("LIN", n) for n in (3, 5, 8)],
        "grid": {"radius": (1.0, 4.0, 0.25), "b": (-3.0, 2.0, 0.25), "c": (-2.0, 2.0, 0.25)},
        "stage_dtypes": ["f64", "f32"],
        "scale_K": 1_000_000,
        "scale_chunk": 1024,
    }


#: What ``make bench`` writes; like ``run``'s outputs, listed in the directory's manifest,
#: and a foreign file at one of these names is never replaced.
BENCH_OUTPUTS = ("report.md", "bench.json", "frontier.png")


def run_bench(
    out_dir: str | Path,
    quick: bool = False,
    smoke: bool = False,
    force: bool = False,
    scale_k: int | None = None,
    sections: Iterable[str] | None = None,
) -> dict:
    """Run the ``sections`` (names of :data:`SECTIONS`; default all), write ``report.md``
    (those sections only), ``bench.json`` and, when the frontier ran, ``frontier.png``;
    return the results. JAX must already be configured (float64 enabled). ``out_dir``
    follows ``run``'s rules (:func:`spectral_jax.study.owned_directory`): checked, locked,
    a foreign file at an output name refused (RunDirError) before anything is measured;
    ``force`` first deletes this tool's earlier files there. ``scale_k`` replaces section
    7's texture size."""
    chosen = list(SECTIONS) if sections is None else list(sections)
    unknown = [s for s in chosen if s not in SECTIONS]
    if unknown or not chosen:
        raise ValueError(
            f"sections: unknown {unknown[0]!r}" if unknown else "sections: none chosen"
        )
    with owned_directory(out_dir, force, BENCH_OUTPUTS) as manifest:
        return _run_bench(manifest.out, quick, smoke, scale_k, chosen)


def _run_bench(out: Path, quick: bool, smoke: bool, scale_k: int | None, chosen: list[str]) -> dict:
    sizes = bench_sizes(quick, smoke)
    if scale_k is not None:  # section 7's texture size (``--scale-k``)
        sizes["scale_K"] = int(scale_k)
    t_start = time.perf_counter()
    _, refl = reflectances(sizes["set"])
    refl = jnp.asarray(refl)
    _, ill = resolve_illuminants(GROUPS["F"])
    ill = np.asarray(ill)
    res: dict[str, Any] = {
        "machine": machine(),
        "mode": "smoke" if smoke else "quick" if quick else "full",
        "sizes": {k: v for k, v in sizes.items() if k != "methods"},
    }
    timings = {}
    for name in (s for s in SECTIONS if s in chosen):
        t0 = time.perf_counter()
        res[name] = SECTIONS[name](refl, ill, sizes)
        timings[name] = time.perf_counter() - t0
    res["section_wall_s"] = timings
    res["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    res["wall_s"] = time.perf_counter() - t_start
    if "frontier" in res:
        plot_frontier(res["frontier"], out / "frontier.png")
    atomic_write_text(out / "bench.json", json.dumps(res, indent=1, default=str) + "\n")
    atomic_write_text(out / "report.md", report_markdown(res))
    return res

"""``python -m benchmarks [--quick] [--only SECTIONS] [--out runs/bench]`` (``make bench``).

JAX is set up as ``spectral-jax`` sets it up (:func:`spectral_jax.cli.setup_jax`: its XLA
flags and compilation cache), so the figures are those of the command line; float64 is
always on, since the benchmark measures float32 against float64 itself. An unusable
``--out`` or an unknown section is exit 2 with one line, before JAX starts; foreign files
at an output name are refused before anything is measured.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

#: ``--only`` names, in report order (benchmarks.bench.SECTIONS, listed here so that
#: ``--help`` and a bad name are answered without importing JAX)
SECTION_NAMES = ("numpy_vs_jax", "stages", "scaling", "sharding", "frontier", "scale")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description="measure speed and accuracy (report.md, frontier.png, bench.json)",
    )
    p.add_argument("--out", default="runs/bench", help="output directory (default runs/bench)")
    p.add_argument("--quick", action="store_true", help="fewer sizes and repeats")
    p.add_argument(
        "--only",
        default=None,
        metavar="SECTIONS",
        help="comma-separated sections to run (default all): " + ", ".join(SECTION_NAMES),
    )
    p.add_argument(
        "--force", action="store_true", help="delete this tool's earlier files in --out first"
    )
    p.add_argument(
        "--scale-k",
        type=int,
        default=None,
        metavar="K",
        help="spectra of section 7's synthetic texture (default 10⁶; --quick 10⁵)",
    )
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="do not use the persistent compilation cache (as spectral-jax --no-cache)",
    )
    return p


def _error(message: object) -> int:
    text = " ".join(str(message).split()) or "error"
    print(f"benchmarks: error: {text}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; 0 done, 2 bad arguments or output directory."""
    args = _parser().parse_args(argv)
    from spectral_jax.study import ConfigError, check_out_path

    sections = None
    if args.only is not None:
        sections = [s.strip() for s in args.only.split(",") if s.strip()]
        bad = [s for s in sections if s not in SECTION_NAMES] or ([] if sections else [""])
        if bad:
            return _error(f"--only: unknown section {bad[0]!r} (known: {', '.join(SECTION_NAMES)})")
    if args.scale_k is not None and args.scale_k < 1:
        return _error(f"--scale-k: expected a positive integer, got {args.scale_k}")
    try:  # an unusable --out is answered before JAX starts
        check_out_path(args.out)
    except ConfigError as e:
        return _error(e)
    from spectral_jax.cli import BackendUnavailable, setup_jax

    try:
        setup_jax(x64=True, cache=not args.no_cache)
    except BackendUnavailable as e:
        return _error(e)
    from benchmarks.bench import run_bench

    try:
        res = run_bench(
            args.out, args.quick, force=args.force, scale_k=args.scale_k, sections=sections
        )
    except (ConfigError, OSError) as e:  # foreign files, a busy directory: one line
        return _error(e)
    _summary(res, args.out)
    return 0


def _summary(res: dict, out: str) -> None:
    """The run's headline figures, one line each."""
    sc = res.get("scale")
    for name, r in (sc["methods"] if sc else {}).items():
        print(
            f"{name} at K={sc['K']:,} (chunks of {sc['chunk']:,}): "
            f"{r['s_per_pair_big_best_chunk'] * 1e9:.1f} ns per pair (best chunk), "
            f"{r['ratio_vs_K342']:.2f}× K=342; "
            f"peak RSS {r['peak_rss_after_mib']:.0f} MiB"
        )
    nj = res.get("numpy_vs_jax")
    if nj:
        print(
            f"evaluator vs numpy/colour-science (K={nj['K']}): "
            f"{nj['f64']['ratio_vs_numpy']:.1f}× float64, "
            f"{nj['f32']['ratio_vs_numpy']:.1f}× float32"
        )
    print(f"wall {res['wall_s']:.1f} s → {out}/report.md")

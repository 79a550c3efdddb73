"""Measure the wall times the README quotes, in one run, with the machine they ran on.

    python experiments/timings.py [--write] [--skip-thesis] [--rounds N] [--configs NAME ...]

Each figure is a fresh process (what a user waits for):

- ``quickstart cold``: ``spectral-jax run configs/quickstart.yaml --no-cache`` (every program
  compiled);
- ``quickstart warm``: the same with a persistent compilation cache that an identical run
  filled just before (``SPECTRAL_JAX_CACHE_DIR``);
- ``quickstart warm, figures in the run's own process``: the warm run through
  ``sj.study.run_study(..., figure_worker=False)`` (the CLI's figure worker process off),
  with the CLI's JAX set-up: what the worker earns, as a ratio of the same run;
- ``thesis_filters cold``: ``configs/thesis_filters.yaml --no-cache``;
- ``first tune``: ``import spectral_jax`` → one BFGS ``tune`` (6 starts, PS16 Mitchell, F,
  342 reflectances, float64), compile included, no persistent cache;
- ``--help`` and a config with a misspelt key (exit 2);
- ``plan``: ``spectral-jax plan data/scenes/colorchecker_fl11_led.xml --budget 1.0`` (and
  ``--statistic q97_5``) cold (an empty compilation cache, which the run fills) and warm
  (the same command again), with the CPU seconds (user + sys) beside the wall time;
- with ``--configs NAME ...``: each ``configs/NAME.yaml`` cold (``--no-cache``).

``--write`` stores the table in ``docs/timings.md`` (the README points there). The load
average before and after each run is printed: figures from a shared machine are inflated.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "spectral_jax.cli"]

NO_PAINTER = """
import sys, time
t0 = time.perf_counter()
from spectral_jax.cli import setup_jax
setup_jax()
from spectral_jax.study import run_study
run_study("configs/quickstart.yaml", sys.argv[1], progress=False, figure_worker=False)
print(f"{time.perf_counter() - t0:.2f}")
"""

FIRST_TUNE = """
import time
t0 = time.perf_counter()
import jax
jax.config.update("jax_enable_x64", True)
from spectral_jax.evaluation import Evaluator
from spectral_jax.representations import representation
from spectral_jax.solvers import Objective, tune
ev = Evaluator(representation("PS", 16, filter="mitchell"), ["FL2", "FL7", "FL11"], "builtin")
ob = Objective(ev, ("radius", "b", "c"), {"radius": (0.2, 3.0), "b": (-3, 3), "c": (-3, 3)})
t1 = time.perf_counter()
r = tune(ob, "optimistix-bfgs", starts=6)
t2 = time.perf_counter()
print(f"{t2 - t1:.2f} {r.compile_s:.2f} {r.wall_s:.2f} {r.mean:.4f} {t1 - t0:.2f}")
"""


def _load() -> str:
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def _timed(cmd: list[str], env: dict | None = None, expect: int = 0) -> tuple[float, str]:
    before = _load()
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if p.returncode != expect:
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    return wall, f"{before} → {_load()}", p.stdout


def _cpu_children() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _plan_rows(tmp: Path) -> list[tuple[str, float, str, str]]:
    rows = []
    scene = "data/scenes/colorchecker_fl11_led.xml"
    for label, extra in (("mean", ()), ("q97.5", ("--statistic", "q97_5"))):
        env = {**os.environ, "SPECTRAL_JAX_CACHE_DIR": str(tmp / f"plan-cache-{label}")}
        for state in ("cold", "warm"):
            cpu0 = _cpu_children()
            out = tmp / f"plan-{label}-{state}"
            cmd = [*CLI, "plan", scene, "--budget", "1.0", *extra, "--out", str(out)]
            wall, load, _ = _timed(cmd, env)
            cpu = _cpu_children() - cpu0
            what = f"`plan` example scene, budget {label} ≤ 1.0, {state}"
            rows.append((what, wall, f"{wall:.1f} s ({cpu:.1f} CPU-s)", load))
    return rows


def _run(config: str, out: Path, *extra: str, env=None):
    wall, load, _ = _timed([*CLI, "run", config, "--out", str(out), "--no-progress", *extra], env)
    return wall, load


def measure(
    skip_thesis: bool, configs: list[str] = (), skip_plan: bool = False
) -> list[tuple[str, float, str, str]]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        w, load = _run("configs/quickstart.yaml", tmp / "q-cold", "--no-cache")
        rows.append(("quickstart cold (`--no-cache`)", w, f"{w:.1f} s", load))
        env = {**os.environ, "SPECTRAL_JAX_CACHE_DIR": str(tmp / "cache")}
        _run("configs/quickstart.yaml", tmp / "q-fill", env=env)
        w, load = _run("configs/quickstart.yaml", tmp / "q-warm", env=env)
        rows.append(("quickstart warm (cache filled by an identical run)", w, f"{w:.1f} s", load))
        w_off, load, _ = _timed([sys.executable, "-c", NO_PAINTER, str(tmp / "q-off")], env)
        rows.append(
            (
                "quickstart warm, figures in the run's own process (no figure worker)",
                w_off,
                f"{w_off:.1f} s ({w_off / w:.2f}× the warm run with the worker)",
                load,
            )
        )
        if not skip_thesis:
            w, load = _run("configs/thesis_filters.yaml", tmp / "t-cold", "--no-cache")
            rows.append(("thesis_filters cold (`--no-cache`)", w, f"{w:.1f} s", load))
        for name in configs:  # further shipped configs, cold
            w, load = _run(f"configs/{name}.yaml", tmp / f"c-{name}", "--no-cache")
            rows.append((f"{name} cold (`--no-cache`)", w, f"{w:.1f} s", load))
        wall, load, out = _timed([sys.executable, "-c", FIRST_TUNE])
        tune_s, compile_s, solve_s, mean, setup_s = out.split()
        rows.append(
            (
                "first BFGS `tune` (6 starts, PS16 Mitchell, F), fresh process",
                float(tune_s),
                f"{tune_s} s (compile {compile_s} s, solve {solve_s} s; mean ΔE00 {mean}; "
                f"imports + Evaluator {setup_s} s)",
                load,
            )
        )
        if not skip_plan:
            rows += _plan_rows(tmp)
        wall, load, _ = _timed([*CLI, "--help"])
        rows.append(("`spectral-jax --help`", wall, f"{wall:.2f} s", load))
        bad = tmp / "bad.yaml"
        bad.write_text("name: x\nreflectances: builtin\nilluminants: [A]\nscenarioz: []\n")
        wall, load, _ = _timed([*CLI, "run", str(bad), "--out", str(tmp / "b")], expect=2)
        rows.append(("bad top-level key (exit 2)", wall, f"{wall:.2f} s", load))
        bad.write_text(
            "name: x\nreflectances: builtin\nilluminants: [A]\n"
            "scenarios:\n  - {name: a, method: PS, samples: 8, filtr: null}\n"
        )
        wall, load, _ = _timed([*CLI, "run", str(bad), "--out", str(tmp / "b")], expect=2)
        rows.append(("bad key inside a scenario (exit 2)", wall, f"{wall:.2f} s", load))
    return rows


def _row(same: tuple) -> str:
    """One table row from every round's (label, seconds, text, load) of one figure."""
    label = same[0][0]
    if len(same) == 1:
        return f"| {label} | {same[0][2]} | {same[0][3]} |"
    median = statistics.median(r[1] for r in same)
    texts = "; ".join(f"round {i + 1}: {r[2]}" for i, r in enumerate(same))
    loads = "; ".join(r[3] for r in same)
    return f"| {label} | median {median:.2f} s ({texts}) | {loads} |"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} CPU cores ({cpu}), Python {platform.python_version()}"


#: The mechanisms whose reason is a speed-up, and what measures each. The code's comments say
#: why a mechanism exists; the figures belong here, written by a command, not in the code.
MECHANISMS_INTRO = """\
## Mechanisms kept for speed, and what measures them

Each row is a mechanism whose comment in the code says only why it exists. The wall times
above are what `experiments/timings.py` measures; the per-program costs are what
`make bench` (`benchmarks/`) measures and writes to `runs/bench/report.md`. A row
without a command here has none in the repository yet: measure it before relying on it.

"""

#: (mechanism, where, what measures it)
_MECHANISM_ROWS = (
    (
        "figures laid out and saved by worker processes (`Painter`, `WORKERS`)",
        "`study/_painter.py`",
        'the "no figure worker" row above: its ratio to the quickstart warm run',
    ),
    (
        "programs compiled ahead in threads (`_evaluators_ahead`)",
        "`study/runner.py`",
        "quickstart cold above",
    ),
    (
        "throttled fsync of `results.partial.jsonl` (`SYNC_INTERVAL_S`)",
        "`study/runner.py`",
        "thesis_filters cold above",
    ),
    (
        "float32 sweeps from `AUTO_FLOAT32_POINTS` points, re-checked in float64",
        "`solvers/_grid.py`, `study/runner.py`",
        "`make bench` (float32 against float64 per parameter set, and the gap)",
    ),
    (
        "XLA level 0 for programs asked a few times (`ONCE_COMPILER_OPTIONS`, "
        "`SOLVER_COMPILER_OPTIONS`)",
        "`evaluation/_evaluate.py`, `solvers/_result.py`",
        "first BFGS `tune` above",
    ),
    (
        "the value-and-gradient program specialised on the filter kind, loop emitters "
        "(`VG_OPTIONS`)",
        "`solvers/_objective.py`",
        "first BFGS `tune` above (compile)",
    ),
    (
        "objective through a host callback, not compiled into the optimistix loop",
        "`solvers/_optimistix.py`",
        "first BFGS `tune` above; `inline=True` for the other way",
    ),
    (
        "512-bit vectors on CPU (`CLI_XLA_FLAGS`)",
        "`cli.py`",
        "`make bench` run with and without `XLA_FLAGS=--xla_cpu_prefer_vector_width=256`",
    ),
    (
        "the data snapshot `builtin.npz` instead of colour-science at start-up",
        "`datasets/_builtin.py`",
        "`--help` and the config-error rows above (no colour-science import)",
    ),
    (
        "`ml_dtypes<0.7` (its 0.7 extension imports slowly)",
        "`pyproject.toml`",
        '`python -X importtime -c "import ml_dtypes"`',
    ),
    (
        "scipy and jaxopt imported on first use",
        "`solvers/_scipy.py`, `solvers/_jaxopt.py`",
        '`python -X importtime -c "import scipy.optimize"`',
    ),
    (
        "XLA level 0 in the test suite",
        "`tests/conftest.py`",
        "`make test` with and without the flag",
    ),
    (
        "cube root and atan2 written out (`_cbrt_positive`, `_atan2`)",
        "`colorimetry/`",
        "`make bench` (per-stage time and the transcendental bound)",
    ),
)
MECHANISMS = "\n".join(
    [
        MECHANISMS_INTRO,
        "| mechanism | where | measured by |",
        "| --- | --- | --- |",
        *(f"| {m} | {w} | {c} |" for m, w, c in _MECHANISM_ROWS),
        "",
    ]
)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write docs/timings.md")
    ap.add_argument("--skip-thesis", action="store_true", help="leave out thesis_filters")
    ap.add_argument("--skip-plan", action="store_true", help="leave out the plan rows")
    ap.add_argument(
        "--configs",
        nargs="*",
        default=[],
        metavar="NAME",
        help="also run these shipped configs cold (configs/NAME.yaml), e.g. thesis_methods",
    )
    ap.add_argument(
        "--rounds", type=int, default=1, help="measure everything this many times (noisy VMs)"
    )
    args = ap.parse_args()
    for name in args.configs:
        if not (ROOT / "configs" / f"{name}.yaml").is_file():
            ap.error(f"--configs: no configs/{name}.yaml")
    rounds = [
        measure(args.skip_thesis, args.configs, args.skip_plan) for _ in range(max(1, args.rounds))
    ]
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    command = (
        "python experiments/timings.py --write"
        + (f" --rounds {len(rounds)}" if len(rounds) > 1 else "")
        + (f" --configs {' '.join(args.configs)}" if args.configs else "")
        + (" --skip-plan" if args.skip_plan else "")
    )
    lines = [
        "# Measured wall times",
        "",
        f"`{command}` on {machine()}, {stamp}; float64. Load average (1/5/15 min) before →",
        "after each run: above ~1 the machine was shared and the figure is inflated."
        + (
            f" Each figure was measured {len(rounds)} times, one round after the other: the"
            " median, then every round's figure and load."
            if len(rounds) > 1
            else ""
        ),
        "",
        "| what | wall time | load average |",
        "| --- | --- | --- |",
        *[_row(same) for same in zip(*rounds, strict=True)],
        "",
        MECHANISMS,
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        path = ROOT / "docs" / "timings.md"
        tmp = path.with_suffix(".md.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
        print(f"→ {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Test-wide JAX settings.

- XLA backend optimisation level 0 (see below): compile time, not run time, is what the
  suite spends.
- float64: reference comparisons run in float64 (SPEC: numerics); the library itself must
  work in float32 too (tests that check float32 ask for it explicitly).
- ``jax_numpy_rank_promotion="raise"``: an operation between arrays of different ranks is
  an error, not a silent broadcast, so library code states its broadcasting
  (``x[:, None]``, ``jnp.expand_dims``) and a shape bug cannot hide behind promotion.
"""

import os

# Tests compile far more than they compute: XLA's LLVM backend at optimisation level 0 cuts compile
# time, and so the suite's wall time (docs/timings.md). Semantics and HLO fusion are unchanged; only
# code generation is less optimised. The library's own defaults are untouched (set before JAX starts
# its backend).
os.environ["XLA_FLAGS"] = (
    os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0"
).strip()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")


# The files that take longest (compile-heavy: each builds many distinct programs), first:
# with two xdist workers and `--dist loadfile --no-loadscope-reorder` (Makefile), a long
# file started last would leave one worker idle while the other finishes it. Order only;
# every file still runs.
LONGEST_FIRST = (
    "test_solvers.py",
    "test_padded.py",
    "test_stability.py",
    "test_beyond.py",
    "test_evaluate.py",
    "test_study_run.py",
    "test_sigmoid.py",
    "test_run_confinement.py",
    "test_tune_free.py",
    "test_optimise_section.py",
    "test_filters.py",
    "test_render.py",
)


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: order kept

"""The output columns fixed by SPEC §6 (results.csv and optimise.csv), in order; each CSV
ends with columns of its own after SPEC's (results.csv: ``dtype``, what the row computed in:
``float32`` for a float32 sweep's rows, see ``sweep_dtype`` in docs/config.md)."""

from ..evaluation import STAT_NAMES

RESULT_COLUMNS = (
    "name",
    "method",
    "samples",
    "label",
    "illuminants",
    "filter",
    "params",
    "white",
    *STAT_NAMES,
    "wall_s",
    "dtype",
)
OPTIMISE_COLUMNS = (
    "method",
    "samples",
    "label",
    "illuminants",
    "filter",
    "solver",
    "params",
    "mean",
    "evaluations",
    "wall_s",
    "compile_s",
    "on_bound",
    # honest baselines (issue 9): PS-N unfiltered (uniform), the first start, the best start
    "unfiltered_mean",
    "start_mean",
    "best_start_mean",
    "worse_than_baseline",
)

"""The output columns fixed by SPEC §6 (results.csv and optimise.csv), in order."""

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

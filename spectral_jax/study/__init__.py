"""Studies: YAML configs of scenarios, batched runs that resume, and thesis-shaped reports.

``spectral-jax run CONFIG.yaml --out DIR`` is :func:`run_study`; the schema is in
docs/config.md. Modules: :mod:`.config` (reading and validation, jax-free: the pydantic models
of :mod:`._models`, :mod:`._optimise_schema` and :mod:`._render` → the frozen typed config of
:mod:`._schema`, and its hash),
:mod:`.scenarios` (expansion and grouping), :mod:`.runner` (evaluation, durability),
:mod:`.optimise` (the optimise section), :mod:`._render` (the ``render:`` section, on
:mod:`spectral_jax.render`), :mod:`.report` and :mod:`.figures` (what a person reads).
"""

from .._lazy import lazy_exports
from ._errors import ConfigError

#: public name → the submodule that defines it (imported on first use, PEP 562, so the
#: command line can read a config before importing JAX)
_NAMES = {
    "atomic_write_json": "_io",
    "atomic_write_text": "_io",
    "config_hash": "config",
    "load_config": "config",
    "validate_config": "config",
    "OptimiseSection": "_schema",
    "ScenarioEntry": "_schema",
    "FilterEntry": "_schema",
    "StudyConfig": "_schema",
    "OPTIMISE_COLUMNS": "runner",
    "RESULT_COLUMNS": "runner",
    "RunDirError": "runner",
    "owned_directory": "_outdir",
    "check_out_path": "_outdir",
    "atomic_write_with": "_io",
    "RunResult": "runner",
    "run_study": "runner",
    "run_summary": "report",
    "Scenario": "scenarios",
    "expand_scenarios": "scenarios",
    "FRONTIER_COLUMNS": "_frontier",
    "frontier_cheapest_text": "_frontier",
    "frontier_pivot_table": "_frontier",
    "pareto_front": "_frontier",
    "read_frontier": "_frontier",
    "plan_groups": "scenarios",
    "LEARNED_COLUMNS": "_learned",
    "learned_markdown": "_learned",
}


__getattr__, __dir__ = lazy_exports(__name__, _NAMES)


__all__ = [
    "FRONTIER_COLUMNS",
    "LEARNED_COLUMNS",
    "OPTIMISE_COLUMNS",
    "RESULT_COLUMNS",
    "ConfigError",
    "atomic_write_json",
    "atomic_write_text",
    "FilterEntry",
    "OptimiseSection",
    "ScenarioEntry",
    "StudyConfig",
    "RunDirError",
    "RunResult",
    "Scenario",
    "atomic_write_with",
    "check_out_path",
    "config_hash",
    "expand_scenarios",
    "frontier_cheapest_text",
    "frontier_pivot_table",
    "learned_markdown",
    "load_config",
    "owned_directory",
    "pareto_front",
    "plan_groups",
    "read_frontier",
    "run_study",
    "run_summary",
    "validate_config",
]

"""A quick look at a config's top-level keys before JAX is imported.

``spectral-jax run`` calls :func:`precheck_top_level` first, so a misspelt top-level key
is reported in a fraction of a second instead of after the ~2 s it takes to import JAX and
the validator. It only ever *rejects* what :func:`spectral_jax.study.config.validate_config`
rejects too (an unknown top-level key, with the same message); anything else, including a
file it cannot read or parse, is left to the full validation. The top-level key list
lives here (importing :mod:`.config` imports JAX); :mod:`.config` imports it.
"""

from __future__ import annotations

from pathlib import Path

from ._errors import ConfigError, check_keys

TOP_KEYS = (
    "name",
    "description",
    "reflectances",
    "illuminants",
    "white",
    "scenarios",
    "optimise",
    "render",
    "chunk",
    "batch_size",
    "limits",
)
#: Larger files are left to the full loader (which applies limits.config_bytes).
_MAX_BYTES = 1_000_000


def precheck_top_level(path: str | Path) -> None:
    """Raise :class:`ConfigError` (``"<path>: config: unknown key …"``) for an unknown
    top-level key of the YAML file at ``path``; do nothing in every other case."""
    path = Path(path)
    try:
        if path.stat().st_size > _MAX_BYTES:
            return
        import yaml

        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except Exception:  # noqa: BLE001 - anything odd is the full validator's to report
        return
    if not isinstance(raw, dict):
        return
    try:
        check_keys(raw, TOP_KEYS, "config")
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None

"""JAX's persistent compilation cache, on by default for the command line.

A compiled XLA program is stored on disk keyed by the program and the compiler/device, so
a second run of the same config (or any run that builds the same evaluator) loads it
instead of compiling again. Directory, in order of precedence:

1. ``SPECTRAL_JAX_CACHE_DIR`` (environment variable), if set and not empty;
2. ``$XDG_CACHE_HOME/spectral_jax/jax`` if ``XDG_CACHE_HOME`` is set;
3. ``~/.cache/spectral_jax/jax``.

``spectral-jax … --no-cache`` (or ``SPECTRAL_JAX_CACHE_DIR=off``) disables it, which
forces a cold compile. The cache is safe to delete at any time.
"""

from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = "SPECTRAL_JAX_CACHE_DIR"
#: Values of :data:`ENV_VAR` that switch the cache off.
OFF_VALUES = ("off", "none", "0", "false", "no")


def cache_dir() -> Path | None:
    """The cache directory to use (see the module doc), or None when switched off."""
    value = os.environ.get(ENV_VAR, "").strip()
    if value.lower() in OFF_VALUES:
        return None
    if value:
        return Path(value).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "spectral_jax" / "jax"


def enable_compilation_cache(directory: str | Path | None = None) -> Path | None:
    """Turn on JAX's persistent compilation cache in ``directory`` (default :func:`cache_dir`).

    Every program is cached, however quick its compile (``min_compile_time_secs = 0``,
    ``min_entry_size_bytes = 0``): a run compiles many small programs. Returns the
    directory, or None when the cache is switched off or the directory cannot be created
    (then runs compile as usual: the cache is an optimisation, never a requirement).
    """
    path = Path(directory).expanduser() if directory is not None else cache_dir()
    if path is None:
        return None
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    if not os.access(path, os.W_OK):
        return None
    import jax

    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path


def disable_compilation_cache() -> None:
    """Switch the persistent cache off for this process (``--no-cache``)."""
    import jax

    jax.config.update("jax_enable_compilation_cache", False)

"""Command line start-up: no JAX import for --help and top-level key errors; the persistent
compilation cache (directory from the environment, ``--no-cache`` forces a cold compile)."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from spectral_jax import _cache
from spectral_jax.study import _precheck


def test_precheck_rejects_what_the_validator_rejects(tmp_path):
    """Same message for an unknown top-level key; silent on what only the validator sees."""
    from spectral_jax.study import config

    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nscenaros: []\n")
    with pytest.raises(config.ConfigError) as quick:
        _precheck.precheck_top_level(bad)
    with pytest.raises(config.ConfigError) as full:
        config.load_config(bad)
    assert "scenaros" in str(quick.value) and str(quick.value) == str(full.value)
    good_keys = tmp_path / "deep.yaml"
    good_keys.write_text("name: x\nscenarios: [{method: XX}]\n")
    _precheck.precheck_top_level(good_keys)  # a deep error is the full validator's


def test_cache_dir_precedence(monkeypatch, tmp_path):
    monkeypatch.delenv(_cache.ENV_VAR, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _cache.cache_dir() == tmp_path / "xdg" / "spectral_jax" / "jax"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert _cache.cache_dir() == tmp_path / "home" / ".cache" / "spectral_jax" / "jax"
    monkeypatch.setenv(_cache.ENV_VAR, str(tmp_path / "mine"))
    assert _cache.cache_dir() == tmp_path / "mine"
    monkeypatch.setenv(_cache.ENV_VAR, "off")
    assert _cache.cache_dir() is None


def _python(code: str, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        timeout=120,
    )


def test_bad_top_level_key_is_reported_before_jax_is_imported(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("name: x\nscenarioz: []\n")
    code = f"""
        import sys
        import spectral_jax.cli as cli
        rc = cli.main(["run", {str(cfg)!r}, "--out", {str(tmp_path / "out")!r}])
        print(rc, "jax" in sys.modules)
    """
    p = _python(code, {})
    assert p.stdout.split() == ["2", "False"], p.stdout + p.stderr
    assert "unknown key 'scenarioz'; did you mean 'scenarios'?" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
    p = subprocess.run(
        [sys.executable, "-c", "import sys, spectral_jax.cli; print('jax' in sys.modules)"],
        capture_output=True,
        text=True,
    )
    assert p.stdout.strip() == "False"


@pytest.mark.parametrize("no_cache", [False, True])
def test_cli_cache_on_by_default_and_off_with_no_cache(tmp_path, no_cache):
    """A program compiled by a CLI-configured process lands in SPECTRAL_JAX_CACHE_DIR;
    with --no-cache nothing is written and the compile is cold."""
    cache = tmp_path / "cache"
    flag = ', "--no-cache"' if no_cache else ""
    code = f"""
        import json
        import spectral_jax.cli as cli
        args = cli._parser().parse_args(["choose", "--illuminants", "A", "--budget", "1"{flag}])
        cli._setup_jax(args)
        import jax, jax.numpy as jnp
        jax.jit(lambda x: jnp.sin(x) * 3.0 + 1.0)(jnp.arange(7.0)).block_until_ready()
        print(json.dumps([jax.config.jax_enable_compilation_cache, jax.config.jax_enable_x64]))
    """
    p = _python(code, {_cache.ENV_VAR: str(cache)})
    assert p.returncode == 0, p.stderr
    enabled, x64 = json.loads(p.stdout.strip().splitlines()[-1])
    assert x64 is True
    assert enabled is (not no_cache)
    files = [f for f in cache.rglob("*") if f.is_file()] if cache.exists() else []
    assert (len(files) > 0) is (not no_cache), files

"""Command line start-up: no JAX import for --help, config validation and config errors; the
persistent compilation cache (directory from the environment, ``--no-cache`` forces a cold
compile)."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from spectral_jax import _cache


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


def test_cli_xla_flags_added_unless_set():
    """The CLI's XLA flags join XLA_FLAGS; a flag the user set keeps the user's value."""
    from spectral_jax.cli import CLI_XLA_FLAGS, _add_xla_flags

    env = {}
    _add_xla_flags(env)
    assert env["XLA_FLAGS"].split() == [f"--{k}={v}" for k, v in CLI_XLA_FLAGS.items()]
    env = {"XLA_FLAGS": "--xla_cpu_prefer_vector_width=256 --xla_dump_to=/tmp/x"}
    _add_xla_flags(env)
    assert env["XLA_FLAGS"] == "--xla_cpu_prefer_vector_width=256 --xla_dump_to=/tmp/x"
    env = {"XLA_FLAGS": "--xla_backend_optimization_level=0"}
    _add_xla_flags(env)
    assert env["XLA_FLAGS"].split() == [
        "--xla_backend_optimization_level=0",
        "--xla_cpu_prefer_vector_width=512",
    ]
    # `plan` adds its own (XLA's lowest optimisation level) the same way
    from spectral_jax.cli import PLAN_XLA_FLAGS

    env = {}
    _add_xla_flags(env, PLAN_XLA_FLAGS)
    assert env["XLA_FLAGS"].split() == [
        "--xla_cpu_prefer_vector_width=512",
        "--xla_backend_optimization_level=0",
        "--xla_cpu_use_fusion_emitters=false",
    ]
    env = {"XLA_FLAGS": "--xla_backend_optimization_level=2"}
    _add_xla_flags(env, PLAN_XLA_FLAGS)
    assert "--xla_backend_optimization_level=0" not in env["XLA_FLAGS"]


def _python(code: str, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        timeout=120,
    )


CONFIGS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "configs")


def test_config_validation_and_bad_keys_do_not_import_jax(tmp_path):
    """Validating configs/quickstart.yaml (scenarios, filters, optimise) imports no JAX, and
    a misspelt key at the top, in a scenario's filter or in the optimise section is one line
    (exit 2, the key path, a did-you-mean) before JAX is imported and anything is written."""
    bad = {
        "top": ("name: x\nscenarioz: []\n", "config: unknown key 'scenarioz'; did you mean"),
        "filter": (
            "name: x\nilluminants: {F: [FL2]}\nscenarios:\n  - {name: a, method: PS, "
            "samples: 8, filter: {kind: tent, extnt: 3}}\n",
            "scenarios[0].filter: unknown key 'extnt'; did you mean 'extent'?",
        ),
        "optimise": (
            "name: x\nilluminants: {F: [FL2]}\noptimise:\n  filters: {mitchell: {tnue: [b]}}\n",
            "optimise.filters.mitchell: unknown key 'tnue'; did you mean 'tune'?",
        ),
    }
    for key, (text, _) in bad.items():
        (tmp_path / f"{key}.yaml").write_text(text)
    code = f"""
        import sys
        from spectral_jax.study.config import load_config
        import spectral_jax.cli as cli
        c = load_config({os.path.join(CONFIGS, "quickstart.yaml")!r})
        print(len(c.scenarios), c.optimise is not None, "jax" in sys.modules)
        for key in {sorted(bad)!r}:
            rc = cli.main(["run", {str(tmp_path)!r} + f"/{{key}}.yaml", "--out",
                           {str(tmp_path / "out")!r}])
            print(rc, "jax" in sys.modules)
    """
    p = _python(code, {})
    assert p.stdout.split() == ["4", "True", "False"] + ["2", "False"] * len(bad), p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == len(bad)
    for line, key in zip(lines, sorted(bad), strict=True):
        assert bad[key][1] in line and line.startswith("spectral-jax: error: ")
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

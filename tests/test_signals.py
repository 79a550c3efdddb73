"""SIGINT and SIGTERM end a CLI run within 2 s at any phase: one line, 130/143, the lock
released, run.json "interrupted" (when it was written). Real subprocesses, real signals.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from spectral_jax.study._outdir import LOCK_NAME

CONFIG = """\
name: signals
reflectances: ohta24
illuminants:
  F: [FL2, FL7]
scenarios:
  - name: f
    method: PS
    samples: 8
    filter:
      kind: [tent, mitchell, gaussian]
      radius: {grid: [0.1, 3.0, 0.1]}
"""
CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


def _run_and_signal(cmd, sig, when, timeout=120.0):
    """Start ``cmd``; when ``when()`` first holds (polled), send ``sig``; → (rc, seconds
    from the signal to the exit, stderr)."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    t_end = time.monotonic() + timeout
    while not when() and p.poll() is None and time.monotonic() < t_end:
        time.sleep(0.02)
    assert p.poll() is None, "ended before the signal"
    t0 = time.monotonic()
    p.send_signal(sig)
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        raise
    return p.returncode, time.monotonic() - t0, err.strip()


def _one_line(err: str, sig) -> bool:
    return (
        err.count("\n") == 0
        and "Traceback" not in err
        and err.startswith(f"spectral-jax: interrupted by {sig.name}")
    )


@pytest.fixture(scope="module")
def cfg(tmp_path_factory):
    p = tmp_path_factory.mktemp("sig") / "signals.yaml"
    p.write_text(CONFIG)
    return p


def _cmd(cfg: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "spectral_jax.cli", "run", str(cfg), "--out", str(out)]


@pytest.mark.parametrize(
    "sig", [signal.SIGTERM, pytest.param(signal.SIGINT, marks=pytest.mark.slow)]
)
def test_signal_while_evaluating(cfg, tmp_path, sig):
    out = tmp_path / "run"
    started = time.monotonic()
    rc, dt, err = _run_and_signal(
        [*_cmd(cfg, out), "--no-progress"],
        sig,
        lambda: (out / "run.json").exists() and time.monotonic() - started > 0.5,
    )
    assert rc == CODES[sig] and dt < 2.0 and _one_line(err, sig), (rc, dt, err)
    assert "rerun the same command to resume" in err
    assert json.loads((out / "run.json").read_text())["state"] == "interrupted"
    assert not (out / LOCK_NAME).exists()
    # and the interrupted directory resumes (its manifest hashes agree with its files)
    done = subprocess.run([*_cmd(cfg, out), "--no-progress"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "run.json").read_text())["state"] == "finished"


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_at_start_up(cfg, tmp_path, sig):
    """Before JAX is imported or the config read: the handler is installed first."""
    t0 = time.monotonic()
    rc, dt, err = _run_and_signal(
        _cmd(cfg, tmp_path / "run"), sig, lambda: time.monotonic() - t0 > 0.4
    )
    assert rc == CODES[sig] and dt < 2.0 and _one_line(err, sig), (rc, dt, err)
    assert not (tmp_path / "run" / LOCK_NAME).exists()


def test_signals_obeyed_from_the_modules_first_line_when_run_as_a_program():
    """Run as a program (the console script's name), importing the CLI module installs the
    early handler before anything else is imported (without it, a SIGTERM before the CLI's own
    handlers got the default action: rc -15, no message); imported in-process it leaves
    signals alone."""
    probe = (
        "import signal, sys; sys.argv[0] = {name!r}; import spectral_jax.cli; "
        "print(getattr(signal.getsignal(signal.SIGTERM), '__name__', 'default'))"
    )
    for name, expect in (("spectral-jax", "_early_signal"), ("python", "default")):
        out = subprocess.run(
            [sys.executable, "-c", probe.format(name=name)], capture_output=True, text=True
        )
        assert out.stdout.strip() == expect, out.stderr
    # the handler itself: one line and 128 + signum, from a process that imported nothing else
    p = subprocess.run(
        [
            sys.executable,
            "-c",
            "import os, signal, sys; sys.argv[0] = 'spectral-jax'; import spectral_jax.cli; "
            "os.kill(os.getpid(), signal.SIGTERM); signal.pause()",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 143 and _one_line(p.stderr.strip(), signal.SIGTERM), p.stderr
    # a command done: the interpreter's exit ignores signals (its finalisation resets
    # handlers to the default: a late SIGTERM was rc -15 with no message after a finished
    # run); in-process, main() leaves the caller's handlers as they were
    done = (
        "import signal, sys; sys.argv[0] = {name!r}; import spectral_jax.cli as c; "
        "c._dispatch = lambda a: 0; c.main(['run', 'x.yaml', '--out', 'y']); "
        "print(signal.getsignal(signal.SIGTERM) == signal.SIG_IGN)"
    )
    for name, expect in (("spectral-jax", "True"), ("python", "False")):
        out = subprocess.run(
            [sys.executable, "-c", done.format(name=name)], capture_output=True, text=True
        )
        assert out.stdout.strip() == expect, out.stderr


def test_watchdog_ends_a_main_thread_stuck_in_native_code(tmp_path):
    """One XLA call that does not return for a minute: the Python-level handler cannot run
    until it does, so the watchdog runs the registered cleanup and exits with 143."""
    marker = tmp_path / "cleaned"
    script = textwrap.dedent(
        f"""
        import pathlib, sys
        import jax, jax.numpy as jnp
        from spectral_jax import cli
        from spectral_jax.study._outdir import emergency_cleanup
        cli.SIGNALS.install()
        spin = jax.jit(lambda n: jax.lax.fori_loop(0, n, lambda i, x: jnp.sin(x) + 1.0, 0.0))
        spin(1).block_until_ready()
        with emergency_cleanup(lambda: pathlib.Path({str(marker)!r}).write_text("ok")):
            print("ready", flush=True)
            spin(2**31 - 1).block_until_ready()
        """
    )
    p = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.3)  # inside the long call
    t0 = time.monotonic()
    p.send_signal(signal.SIGTERM)
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        raise
    dt = time.monotonic() - t0
    assert p.returncode == 143 and dt < 2.0, (p.returncode, dt, err)
    assert _one_line(err.strip(), signal.SIGTERM), err
    assert marker.read_text() == "ok"


def test_signal_inside_a_weakref_callback_is_sent_again(tmp_path):
    """A signal whose KeyboardInterrupt is raised inside a weakref callback (the import
    system's module-lock one, in CI) is unraisable: CPython prints "Exception ignored" and
    drops it. The CLI's hook must swallow that print and have the watchdog send it again,
    so the main thread still unwinds and stderr keeps its one line."""
    script = tmp_path / "weakref_signal.py"
    script.write_text(
        textwrap.dedent(
            """
            import os, signal, sys, time, weakref
            from spectral_jax import cli
            from spectral_jax.study import _outdir

            _outdir._EMERGENCY.append(lambda: None)  # a run holds an output folder
            cli.SIGNALS.install()

            class Box:
                pass

            def callback(_ref):
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(1000):  # the handler runs here, inside the callback
                    pass

            box = Box()
            ref = weakref.ref(box, callback)
            try:
                del box
                t_end = time.monotonic() + 0.4
                while time.monotonic() < t_end:
                    time.sleep(0.005)
                print("not resent")
            except KeyboardInterrupt:
                print("unwound")
            sys.stdout.flush()
            os._exit(0)
            """
        )
    )
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    assert p.stdout.strip() == "unwound" and "Exception ignored" not in p.stderr, (
        p.stdout,
        p.stderr,
    )

"""Command line.

- ``spectral-jax run CONFIG.yaml --out DIR [--force] [--no-progress]``: run a study.
- ``spectral-jax choose --illuminants FL2,FL7 --reflectances SET_OR_CSV --budget 1.0``:
  the cheapest representation whose ΔE00 statistic stays within the budget for that scene.
- ``spectral-jax plan SCENE.xml --budget 1.0 --out DIR``: read a Mitsuba 3 scene, screen
  and tune its representation, write ``DIR/plan.json`` and ``DIR/report.md`` (SPEC §6).

``run`` and ``choose`` compute in float64 (``jax_enable_x64``) by default, so results
match SPEC §5 to three decimals; ``--no-x64`` computes in float32 (JAX's default, what the
Python API uses unless x64 is enabled), and run.json and report.md record which. The
benchmarks (``make bench``, ``benchmarks/`` outside the package) set JAX up through
:func:`setup_jax`. Exit status: 0 done, 2
invalid config or output directory, 128 + signum interrupted (130 SIGINT, 143 SIGTERM,
129 SIGHUP; rerun to resume).
"""

from __future__ import annotations

import os
import signal
import sys


def _early_signal(signum, frame) -> None:  # pragma: no cover - a separate process
    """Until :func:`main` installs :data:`SIGNALS`: nothing is held yet, so end at once with
    the one line and 128 + signum (was the default action: no message, rc −15)."""
    name = signal.Signals(signum).name
    os.write(2, f"\nspectral-jax: interrupted by {name}\n".encode())
    os._exit(128 + signum)


# Run as a program (``python -m spectral_jax.cli`` or the console script): obey a signal from
# the module's first line on. Imported in-process (tests, notebooks) it leaves signals alone.
_AS_PROGRAM = __name__ == "__main__" or (
    os.path.basename(sys.argv[0] if sys.argv else "") == "spectral-jax"
)
if _AS_PROGRAM:
    for _sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(_sig, _early_signal)

import argparse  # noqa: E402
import contextlib  # noqa: E402
from collections.abc import Sequence  # noqa: E402


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="spectral-jax",
        description="Evaluate spectral representations and resampling filters (ΔE00).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a study config (YAML; schema in docs/config.md)")
    run.add_argument("config", help="path to the YAML config")
    run.add_argument("--out", required=True, help="output directory (created; resumable)")
    run.add_argument(
        "--force", action="store_true", help="discard earlier results in --out and start over"
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _add_cache_flag(run)
    _add_x64_flag(run, "; run.json and report.md record which")
    run.add_argument(
        "--limit",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="raise a size cap (docs/config.md 'limits'), e.g. --limit scenarios=2000000",
    )
    ch = sub.add_parser(
        "choose", help="cheapest representation within a ΔE00 budget for a scene's spectra"
    )
    ch.add_argument("--illuminants", required=True, help="comma-separated, e.g. FL2,FL7,FL11")
    ch.add_argument("--reflectances", default="builtin", help="set name or CSV path")
    ch.add_argument("--budget", type=float, required=True, help="ΔE00 budget, e.g. 1.0")
    ch.add_argument("--statistic", default="mean", help="mean, median, q97_5, max, …")
    ch.add_argument(
        "--candidates",
        default=None,
        help="comma-separated, e.g. PS8,PS16,RS16,CS7,LIN8 (default: a wide built-in list)",
    )
    _add_cache_flag(ch)
    _add_x64_flag(ch, "")
    pl = sub.add_parser("plan", help="plan a Mitsuba 3 scene's representation within a ΔE00 budget")
    pl.add_argument("scene", nargs="?", help="Mitsuba 3 XML scene (mitsuba need not be installed)")
    pl.add_argument("--illuminants", default=None, help="add lights, e.g. FL2,FL11 (as choose)")
    pl.add_argument("--reflectances", default=None, help="add materials: set name or CSV")
    pl.add_argument("--budget", type=float, required=True, help="ΔE00 budget, e.g. 1.0")
    pl.add_argument("--statistic", default="mean", choices=("mean", "q97_5", "max"))
    pl.add_argument(
        "--lights",
        default="sampled",
        choices=("sampled", "dense"),
        help="lights through the representation (sampled) or kept tabulated (dense)",
    )
    pl.add_argument("--out", required=True, help="output directory (plan.json, report.md)")
    pl.add_argument(
        "--write-scene",
        default=None,
        metavar="OUT.xml",
        help="also write the scene with each spectrum replaced by what the plan stores",
    )
    pl.add_argument(
        "--render",
        action="store_true",
        help="confirm in Mitsuba 3 (render extra): rendered vs predicted ΔE00 per pair",
    )
    pl.add_argument(
        "--constrained",
        action="store_true",
        help="--write-scene the plan's constrained variant (emission >= 0, reflectances in "
        "[0, 1]; its ΔE00 cost is in the report)",
    )
    pl.add_argument(
        "--holdout",
        action="store_true",
        help="also fit the chosen candidate on half the materials and score it on the rest",
    )
    pl.add_argument(
        "--allow-negative",
        action="store_true",
        help="--write-scene even where the plan stores negative emission",
    )
    _add_cache_flag(pl)
    _add_x64_flag(pl, "")
    return p


def _add_cache_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="do not use the persistent compilation cache (forces a cold compile); the "
        "cache lives in $SPECTRAL_JAX_CACHE_DIR, else $XDG_CACHE_HOME/spectral_jax/jax, "
        "else ~/.cache/spectral_jax/jax",
    )


def _add_x64_flag(p: argparse.ArgumentParser, recorded: str) -> None:
    """``--x64/--no-x64``; ``recorded`` says where the command records the choice (only
    ``run`` writes files that do)."""
    p.add_argument(
        "--x64",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="compute in float64 (default); --no-x64 computes in float32 (faster; the "
        f"measured gap is in README 'float32 accuracy'){recorded}",
    )


#: XLA flags the CLI adds unless ``XLA_FLAGS`` already sets them. 512-bit vectors on CPU:
#: where AVX-512 exists the batched evaluator runs faster with them (docs/timings.md says
#: what measures it); on other CPUs LLVM keeps the widest vectors they have.
CLI_XLA_FLAGS = {"xla_cpu_prefer_vector_width": "512"}


def _add_xla_flags(environ=os.environ, more: dict | None = None) -> None:
    """Add :data:`CLI_XLA_FLAGS` (and ``more``) to ``XLA_FLAGS`` (read when JAX starts
    its backend)."""
    flags = environ.get("XLA_FLAGS", "")
    wanted = {**CLI_XLA_FLAGS, **(more or {})}
    extra = [f"--{k}={v}" for k, v in wanted.items() if f"--{k}=" not in flags]
    if extra:
        environ["XLA_FLAGS"] = " ".join([flags, *extra]).strip()


#: XLA flags ``plan`` adds as well (unless ``XLA_FLAGS`` sets them): its programs run a
#: few hundred times at most on one scene's spectra, so compiling them is what takes time,
#: and XLA's lowest optimisation level compiles them in a fraction of it. The solvers'
#: option (``solvers.VG_OPTIONS``) is a flag too: the planner stores a program only where
#: ``XLA_FLAGS`` holds the options it was compiled with (a loaded one is configured by
#: them alone).
PLAN_XLA_FLAGS = {"xla_backend_optimization_level": "0", "xla_cpu_use_fusion_emitters": "false"}


#: The pre-flight of a user's ``XLA_FLAGS``: XLA parses them when its first client starts
#: and aborts the process on a flag it does not know (exit 1, no Python exception); a CPU
#: client in a child process meets the same parse (one flag registry for every backend).
_XLA_FLAGS_PROBE = "import jaxlib._jax as j; j.get_tfrt_cpu_client(asynchronous=True)"


def _probe_xla_flags(environ=os.environ):
    """Start the pre-flight of ``XLA_FLAGS`` (None when unset): a child process, run while
    this one imports JAX; :func:`_xla_flags_error` reads its verdict."""
    import subprocess

    if not environ.get("XLA_FLAGS", "").strip():
        return None
    try:
        return subprocess.Popen(
            [sys.executable, "-c", _XLA_FLAGS_PROBE],
            env=dict(environ),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            errors="replace",
        )
    except OSError:
        return None


def _xla_flags_error(probe, flags: str) -> str | None:
    """The one-line reason XLA refused ``XLA_FLAGS`` (the user's ``flags``) in the
    pre-flight, else None (also when the probe itself could not run: then the flags are left
    to JAX itself)."""
    import re
    import subprocess

    if probe is None:
        return None
    try:
        _, err = probe.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        probe.kill()
        probe.communicate()
        return None
    if probe.returncode == 0:
        return None
    # XLA's own log lines ("F1218 15:40:38.730496  32547 parse_flags_from_env.cc:234] …"):
    # an E line names the bad value, the F line the abort
    logged = [m.group(1) for m in re.finditer(r"^[EF]\d{4} [^\]]*\] (.*)$", err, re.M)]
    if not logged:
        return None  # not XLA's abort (e.g. no jaxlib internals of that name): no verdict
    return f"XLA_FLAGS {flags[:200]!r} refused by XLA: {logged[0][:300]}"


def _setup_jax(args: argparse.Namespace) -> None:
    """Import JAX (only now: --help and config-key errors do not wait for it), run in
    float64 unless ``--no-x64`` and turn the
    persistent compilation cache on unless ``--no-cache``. Adds :data:`CLI_XLA_FLAGS`
    first (no effect if this process's JAX backend already started). A user's
    ``XLA_FLAGS`` is tried first in a child process (:func:`_probe_xla_flags`): flags XLA
    would abort on are exit 2 with one line naming ``XLA_FLAGS``, before any output
    directory is touched."""
    user_flags = os.environ.get("XLA_FLAGS", "").strip()
    _add_xla_flags(more=PLAN_XLA_FLAGS if getattr(args, "command", None) == "plan" else None)
    probe = _probe_xla_flags() if user_flags and "jax" not in sys.modules else None
    import jax

    from ._cache import disable_compilation_cache, enable_compilation_cache

    jax.config.update("jax_enable_x64", bool(getattr(args, "x64", True)))
    if getattr(args, "no_cache", False) or enable_compilation_cache() is None:
        disable_compilation_cache()
    refused = _xla_flags_error(probe, user_flags)
    if refused is not None:
        raise BackendUnavailable(refused)
    try:  # start the backend now, before any output directory is locked or written
        jax.devices()
    except RuntimeError as e:  # e.g. JAX_PLATFORMS=tpu on a machine without one
        first = (str(e).strip().splitlines() or ["unknown error"])[0]
        raise BackendUnavailable(f"JAX backend unavailable: {first}") from None


class BackendUnavailable(ValueError):
    """JAX cannot start the requested backend (one line, exit 2)."""


def setup_jax(x64: bool = True, cache: bool = True) -> None:
    """Set JAX up as the commands do, for a program on the package's public API (the
    benchmarks of ``make bench``): :data:`CLI_XLA_FLAGS` added, float64 unless ``x64`` is
    False, the persistent compilation cache unless ``cache`` is False. Call it before
    anything starts JAX's backend; BackendUnavailable (one line) where JAX cannot start
    or XLA refuses the user's ``XLA_FLAGS``."""
    _setup_jax(argparse.Namespace(command=None, x64=x64, no_cache=not cache))


def _parse_candidates(text: str) -> tuple[tuple[str, tuple[int, ...]], ...]:
    """``"PS8,PS16,CS7"`` → ``(("PS", (8,)), ("PS", (16,)), ("CS", (7,)))``."""
    out = []
    for item in (t.strip() for t in text.split(",")):
        method = item.rstrip("0123456789")
        size = item[len(method) :]
        if not method or not size:
            raise ValueError(f"--candidates: {item!r} is not METHOD+SIZE such as PS16")
        out.append((method.upper(), (int(size),)))
    return tuple(out)


def _parse_limits(items: Sequence[str]) -> dict[str, float]:
    """``["scenarios=1e6", …]`` → validated overrides (ValueError naming the bad item)."""
    from ._limits import validate_limits

    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or number is None:
            raise ValueError(f"--limit: expected KEY=NUMBER, got {item!r}")
        out[key.strip()] = number
    return validate_limits(out, "--limit")


def _error(message: object) -> int:
    if SIGNALS.signum is not None:  # an error caused by the interruption: main reports it
        return SIGNALS.code()
    text = " ".join(str(message).split()) or "error"
    print(f"spectral-jax: error: {text}", file=sys.stderr)
    return 2


def _choose(args: argparse.Namespace) -> int:
    try:
        _setup_jax(args)
    except BackendUnavailable as e:
        return _error(e)
    import numpy as np

    from .evaluation import (
        DEFAULT_CANDIDATES,
        cheapest_representation,
        resolve_illuminants,
        resolve_reflectances,
    )

    skipped: list[tuple[str, str]] = []
    try:
        _, ill = resolve_illuminants([s.strip() for s in args.illuminants.split(",") if s.strip()])
        _, refl = resolve_reflectances(args.reflectances)
        cands = _parse_candidates(args.candidates) if args.candidates else DEFAULT_CANDIDATES
        best, ranked = cheapest_representation(
            ill, refl, args.budget, args.statistic, cands, skipped=skipped
        )
    except (ValueError, OSError) as e:
        return _error(e)
    if not ranked:
        for label, why in skipped:
            print(f"spectral-jax: dropped candidate {label}: {why}", file=sys.stderr)
        return _error("no candidate could be evaluated on this scene (all dropped)")
    n_ill, n_refl = (len(np.atleast_2d(x)) for x in (ill, refl))
    print(_choose_text(ranked, best, skipped, n_ill, n_refl, args))
    return 0 if best is not None else 1


def _choose_text(ranked, best, skipped, n_ill: int, n_refl: int, args) -> str:
    """The ranking as a markdown table, with what its columns mean and what was dropped."""
    n_all = n_ill + n_refl
    lines = [
        f"Scene: {n_ill} illuminants × {n_refl} reflectances; ΔE00 statistics over the "
        f"{n_ill * n_refl} pairs.",
        f"stored values: values per spectrum, the mean over all {n_all} spectra of the scene "
        f"(illuminants and reflectances together, {n_ill} + {n_refl}; CS/RE store n + 2 per "
        "spike node, so spiky lamps cost more than n); the means over the illuminants alone "
        "and the reflectances alone are beside it (tables of a method under the illuminants, "
        "e.g. experiments/methods_table.py, show the former).",
        "ops/multiply: multiplications to multiply two stored spectra (PS/RS n; LIN-n n³, "
        "Peercy's tensor; CS/RE 2·81·n + 81, both reconstructed on the 81-sample 5 nm "
        "grid); it breaks ties in stored values.",
        "",
        "| representation | stored values (all spectra) | over illuminants | "
        "over reflectances | ops/multiply | mean | q97_5 | max |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in ranked:
        mark = " ←" if c is best else ""
        lines.append(
            f"| {c.label}{mark} | {c.cost:.1f} | {c.cost_illuminants:.1f} | "
            f"{c.cost_reflectances:.1f} | {c.rep.ops_multiply} | {c.stats['mean']:.3f} "
            f"| {c.stats['q97_5']:.3f} | {c.stats['max']:.3f} |"
        )
    if skipped:
        lines += ["", f"Dropped (not ranked), {len(skipped)}:"]
        lines += [f"- dropped {label}: {why}" for label, why in skipped]
    if best is None:
        lines += ["", f"no candidate meets {args.statistic} ≤ {args.budget}"]
    else:
        lines += [
            "",
            f"cheapest within {args.statistic} ≤ {args.budget}: {best.label} "
            f"({best.cost:.1f} values)",
        ]
    return "\n".join(lines)


def _plan(args: argparse.Namespace) -> int:
    if not args.budget > 0:
        return _error(f"--budget must be a positive ΔE00, got {args.budget!r}")
    if args.write_scene and not str(args.write_scene).lower().endswith(".xml"):
        return _error(f"--write-scene {args.write_scene}: expected a .xml path")
    if args.write_scene and not args.scene:
        return _error("--write-scene needs a SCENE.xml")
    try:
        _setup_jax(args)
    except BackendUnavailable as e:
        return _error(e)
    from .planner import plan, read_scene, scene_with, write_plan, write_scene

    try:  # the scene is read whole before anything is written
        scene = read_scene(args.scene) if args.scene else None
        ill = (
            [t.strip() for t in args.illuminants.split(",") if t.strip()]
            if args.illuminants
            else None
        )
        result = plan(
            scene,
            args.budget,
            args.statistic,
            args.lights,
            illuminants=ill,
            reflectances=args.reflectances,
            holdout=args.holdout,
        )
        if args.render and result["method"] is not None:
            from .planner import render_check

            result["render"] = render_check(scene_with(scene, ill, args.reflectances), result)
        paths = write_plan(result, args.out)
    except (ValueError, OSError, ImportError) as e:
        return _error(e)
    if args.write_scene and result["method"] is not None:
        try:  # the plan is written: a scene it cannot give is said, not an error
            full = scene_with(scene, ill, args.reflectances)
            given = result
            if args.constrained:
                from .planner import constrained_plan

                given = constrained_plan(result)
            write_scene(full, given, args.write_scene, args.allow_negative)
        except (ValueError, OSError) as e:
            print(f"spectral-jax: scene not written: {e}", file=sys.stderr)
    if result["method"] is None:
        print(f"no candidate meets {args.statistic} ≤ {args.budget:g} → {paths[1]}")
        return 1
    pr, st = result["predicted"], result["storage"]
    print(
        f"{result['label']} (lights {result['lights']}): predicted mean {pr['mean']:.3f}, "
        f"q97.5 {pr['q97_5']:.3f}, max {pr['max']:.3f}; {st['chosen']:.0f} stored values"
        + (
            f" vs {st['cheapest_plain_stored']:.0f} for {st['cheapest_plain']}"
            if st["cheapest_plain"]
            else ""
        )
        + f" → {paths[0]}"
    )
    h = result.get("holdout")
    if h and h["offered"]:
        print(
            f"held out ({len(h['scored_on'])} materials not fitted): mean "
            f"{h['held_out']['mean']:.3f}, q97.5 {h['held_out']['q97_5']:.3f}, max "
            f"{h['held_out']['max']:.3f}"
        )
    if "render" in result:
        r = result["render"]
        print(
            f"rendered (Mitsuba, {r['spp']} spp × {len(r['seeds'])} seeds): mean "
            f"{r['rendered']['mean']:.3f}, q97.5 {r['rendered']['q97_5']:.3f}, max "
            f"{r['rendered']['max']:.3f}; |rendered − predicted| mean {r['gap']['mean_abs']:.4f}, "
            f"max {r['gap']['max_abs']:.4f}"
        )
    return 0


def _run(args: argparse.Namespace) -> int:
    from .study import ConfigError
    from .study.config import load_config

    try:  # validation imports no JAX: a bad key anywhere is answered at once
        limits = _parse_limits(args.limit)
        config = load_config(args.config, limits)
    except (ConfigError, ValueError, OSError) as e:
        return _error(e)
    try:
        _setup_jax(args)
    except BackendUnavailable as e:
        return _error(e)
    from .study import run_study, run_summary

    SIGNALS.context = (
        f"; finished scenarios are in {args.out}/results.partial.jsonl — rerun the same "
        "command to resume"
    )
    try:
        result = run_study(
            config,
            args.out,
            force=args.force,
            progress=not args.no_progress,
            config_path=args.config,
            figure_worker=True,
        )
    except (ConfigError, ValueError, OSError) as e:  # one line naming the culprit
        return _error(e)
    print(run_summary(result))
    return 0


#: Seconds a signalled process has to end by itself (the main thread handles the signal's
#: KeyboardInterrupt: temp files removed, run.json "interrupted", lock released) before the
#: watchdog ends it: the main thread may be inside native code that does not return to
#: Python (a compile, one long XLA call, a render) or the exception may have been swallowed
#: (raised inside a garbage-collector callback). Half a second: the emergency cleanups
#: after it (run.json and the manifest written and fsynced, files hashed) and the exit
#: must fit in the CLI's signal promise (docs/config.md) as well.
GRACE_S = 0.5
_EXIT_CODES = {2: 130, 15: 143, 1: 129}  # SIGINT, SIGTERM, SIGHUP → 128 + signum


class _Signals:
    """SIGINT, SIGTERM and SIGHUP: the first raises KeyboardInterrupt in the main thread
    (later ones are ignored while it unwinds); a watchdog thread, woken by the signal
    through :func:`signal.set_wakeup_fd` even while the main thread is in native code, ends
    the process after :data:`GRACE_S` with the one-line message and 128 + signum, once the
    run's emergency cleanups (run.json marked interrupted, lock released) have run."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.raised = False  # KeyboardInterrupt raised in the main thread
        self.deferred = False  # the signal came during a garbage collection (see _handler)
        self.context = ""
        self.printed = False
        self._in_gc = False
        self._previous: dict = {}
        self._wakeup = None
        self._unraisablehook = None

    def install(self) -> None:
        import gc
        import signal
        import socket
        import threading

        self.signum, self.raised, self.deferred = None, False, False
        self.context, self.printed = "", False
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            try:
                self._previous[sig] = signal.signal(sig, self._handler)
            except (ValueError, OSError):  # not the main thread: leave signals alone
                return
        try:
            r, w = socket.socketpair()
            w.setblocking(False)
            self._wakeup = (r, w, signal.set_wakeup_fd(w.fileno(), warn_on_full_buffer=False))
        except (ValueError, OSError):
            return
        # first and last of the collector's callbacks: a collection in progress is known
        # before and after every other callback (JAX's among them) runs
        gc.callbacks.insert(0, self._gc_start)
        gc.callbacks.append(self._gc_stop)
        # the signal's exception raised where CPython cannot propagate it (a weakref
        # callback such as the import system's module-lock one, a __del__) reaches this
        # hook instead of the main thread: not printed, and the watchdog sends it again
        self._unraisablehook = sys.unraisablehook
        sys.unraisablehook = self._unraisable
        threading.Thread(
            target=self._watch,
            args=(r, threading.main_thread().ident),
            name="spectral-jax-signals",
            daemon=True,
        ).start()

    def _gc_start(self, phase, info) -> None:
        if phase == "start":
            self._in_gc = True

    def _gc_stop(self, phase, info) -> None:
        if phase == "stop":
            self._in_gc = False

    def restore(self) -> None:
        import gc
        import signal

        seen = self.signum is not None
        self.raised = True  # no resend from here on
        for sig, handler in self._previous.items():
            # after a signal the process is ending: a late one must not kill it mid-exit
            signal.signal(sig, signal.SIG_IGN if seen else handler)
        self._previous = {}
        for cb in (self._gc_start, self._gc_stop):
            with contextlib.suppress(ValueError):
                gc.callbacks.remove(cb)
        self._in_gc = False
        if self._unraisablehook is not None:
            sys.unraisablehook = self._unraisablehook
            self._unraisablehook = None
        if self._wakeup is not None:
            r, w, previous = self._wakeup
            signal.set_wakeup_fd(previous)
            with contextlib.suppress(OSError):
                w.send(b"\0")  # no signal has number 0: the watchdog just ends
            w.close()
            self._wakeup = None

    def _unraisable(self, unraisable) -> None:
        if self.signum is not None and isinstance(unraisable.exc_value, KeyboardInterrupt):
            self.raised = False
            self.deferred = True
            return
        (self._unraisablehook or sys.__unraisablehook__)(unraisable)

    def _handler(self, signum, frame):
        if self.raised:
            return  # the first signal is being handled; the watchdog bounds how long
        if self.signum is None:
            self.signum = signum
        outdir = sys.modules.get("spectral_jax.study._outdir")
        if outdir is None or not outdir._EMERGENCY:
            # no output directory held (start-up, validation, choose): nothing to clean up,
            # so end now (an interrupt raised inside an extension module's initialisation
            # can crash the interpreter later)
            self.raised = True
            self.report()
            _release_process_resources()
            os._exit(self.code())
        if self._in_gc or (frame is not None and frame.f_code is _GC_START_CODE):
            # an exception raised inside a collection (a gc callback, a __del__) is printed
            # as "Exception ignored" and lost: the watchdog sends the signal again after it
            self.deferred = True
            return
        self.raised = True
        raise KeyboardInterrupt(f"signal {signum}")

    def _watch(self, r, main_ident: int) -> None:
        import signal
        import time  # (imports before the signal: the main thread may hold import locks)

        while True:
            try:
                data = r.recv(64).strip(b"\0")
            except OSError:
                return
            if not data:
                r.close()
                return  # restored without a signal (in-process callers, tests)
            if self.signum is None:  # the main thread has not seen it yet (native code)
                self.signum = data[0]
            deadline = time.monotonic() + GRACE_S
            while time.monotonic() < deadline:
                time.sleep(0.02)
                if self.deferred and not self.raised and not self._in_gc:
                    self.deferred = False
                    with contextlib.suppress(Exception):
                        signal.pthread_kill(main_ident, self.signum)
            outdir = sys.modules.get("spectral_jax.study._outdir")  # none: nothing to clean
            if outdir is not None:
                outdir.run_emergency_cleanups()
            _release_process_resources()
            self.report()
            os._exit(self.code())

    def code(self) -> int:
        return _EXIT_CODES.get(self.signum or 2, 128 + (self.signum or 2))

    def report(self) -> None:
        if self.printed:
            return
        self.printed = True
        import signal

        try:
            name = signal.Signals(self.signum or 2).name
        except ValueError:
            name = f"signal {self.signum}"
        with contextlib.suppress(OSError):  # os.write: no lock a stuck thread may hold
            os.write(2, f"\nspectral-jax: interrupted by {name}{self.context}\n".encode())


_GC_START_CODE = _Signals._gc_start.__code__
SIGNALS = _Signals()


def _release_process_resources() -> None:
    """Before an emergency ``os._exit``: unlink the named semaphores of the figure workers'
    queues (multiprocessing's exit finalizers of priority ≥ 0, which neither block nor
    join), so its resource tracker has nothing to warn about after the one-line message."""
    util = sys.modules.get("multiprocessing.util")
    if util is not None:
        with contextlib.suppress(Exception):
            util._run_finalizers(0)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``spectral-jax`` console script. SIGINT, SIGTERM and SIGHUP end
    any command within :data:`GRACE_S` seconds with one line and 128 + signum (130, 143):
    after one, the process ends here (``os._exit``: CPython would otherwise turn the exit
    into a SIGINT death when the interrupt passed through code an extension module ran)."""
    SIGNALS.install()
    try:
        code = _dispatch(_parser().parse_args(argv))
    except BaseException:
        # the signal's KeyboardInterrupt, or what a library turned it into (an extension
        # module interrupted while it initialises raises ImportError)
        if SIGNALS.signum is None:
            raise
        code = SIGNALS.code()
    finally:
        SIGNALS.restore()
    if SIGNALS.signum is not None:
        SIGNALS.report()
        _release_process_resources()
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(SIGNALS.code())
    if _AS_PROGRAM:
        # the command is done and its outputs complete: what is left is the interpreter's
        # exit, whose finalisation resets handlers to the default (a SIGTERM there was rc
        # -15 with no message after a finished run); ignored instead, the exit status says
        # what happened
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, signal.SIG_IGN)
    return code


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "run":
        return _run(args)
    if args.command == "choose":
        return _choose(args)
    if args.command == "plan":
        return _plan(args)
    return 2  # pragma: no cover - argparse rejects unknown commands


if __name__ == "__main__":
    sys.exit(main())

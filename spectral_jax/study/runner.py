"""Run a study config: batched evaluation, durable partial results, resume, final files.

Flow of :func:`run_study`: validate the config → check ``DIR`` (a different config there
needs ``force``) → record ``run.json`` → expand scenarios and plan groups (one Evaluator per
reflectance set × illuminant label × representation × white) → evaluate each group's
distinct filter parameters in batches of ``batch_size`` (one ``Evaluator.batch`` call each,
padded to one shape so a group compiles once), appending each batch's rows to
``results.partial.jsonl`` (fsync'd at least once a second) → optional optimise section →
results.csv, results.json, delta_e.npz, figures and report.md, each written atomically.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import datetime
import functools
import os
import platform
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._limits import override_limits
from ..evaluation import (
    Evaluator,
    core_representation,
    resolve_illuminants,
    resolve_reflectances,
    summary_statistics_batch,
)
from ..filters import FilterParams, empty_support_message, stack_filters
from ..solvers import auto_sweep_dtype
from ._columns import OPTIMISE_COLUMNS, RESULT_COLUMNS
from ._errors import ConfigError
from ._io import (
    WRITE_DONE,
    WRITE_GUARD,
    append_jsonl,
    atomic_write_json,
    atomic_write_rows_json,
    atomic_write_text,
    atomic_write_with,
    csv_text,
    fsync_file,
    read_jsonl,
    repair_jsonl,
    write_csv,
)
from ._outdir import (
    Manifest,
    RunDirError,
    RunLock,
    check_out_path,
    emergency_cleanup,
    mark_failed_in_place,
    remove_stale_temps,
)
from ._painter import PAINTER, painting, wait_for_figures
from ._schema import StudyConfig, thaw
from .config import config_hash, load_config, validate_config
from .scenarios import Group, Scenario, expand_scenarios, plan_groups, row_label

PARTIAL = "results.partial.jsonl"
OPTIMISE_PARTIAL = "optimise.partial.json"
#: the ``learned:`` section's finished sizes (:func:`~._learned.run_learned` resumes from it)
LEARNED_PARTIAL = "learned.partial.json"
#: Groups with at most this many distinct parameter sets keep their per-pair ΔE (box plots);
#: bigger ones keep it only for the lowest-mean setting of each batch (so for the best).
PAIRS_LIMIT = 50
#: A sweep's appends to :data:`PARTIAL` are fsync'd at most this often (and at the end of
#: every group): an fsync per append would hold the main thread of a long sweep.
SYNC_INTERVAL_S = 1.0


#: Float32 sweeps, float64 answers (``sweep_dtype``): a sweep's sets within this much of its
#: lowest float32 mean (10× the largest float32–float64 gap of a mean seen in ``make bench``),
#: at most :data:`REEVALUATE_MAX` of them, are evaluated again in float64, so each sweep's
#: best row — what the report's tables and the headline rows show — is a float64 number.
REEVALUATE_MARGIN = 1e-3
REEVALUATE_MAX = 16


#: Files a run writes at fixed names (besides figures): a foreign file of one of these names
#: (not in the manifest) is never replaced, and ``--force`` deletes only listed files.
FIXED_OUTPUTS = (
    "run.json",
    PARTIAL,
    OPTIMISE_PARTIAL,
    LEARNED_PARTIAL,
    "results.csv",
    "results.json",
    "report.md",
    "optimise.csv",
    "delta_e.npz",
    "frontier.csv",
)


@dataclasses.dataclass
class RunResult:
    """What a run produced: rows in config order and how many were evaluated now."""

    out_dir: Path
    config: StudyConfig
    config_hash: str
    rows: list[dict]
    evaluated: int
    resumed: int
    optimise: dict | None = None


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def git_commit() -> str | None:
    """``git rev-parse HEAD`` of the checkout holding this package, or None."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() or None


def environment() -> dict[str, Any]:
    """Versions and device of this run (recorded in run.json and results.json)."""
    import jax

    from .. import __version__

    device = jax.devices()[0]
    return {
        "spectral_jax": __version__,
        "git_commit": git_commit(),
        "jax": jax.__version__,
        "device": str(device),
        "device_kind": f"{device.platform}:{device.device_kind}",
        "x64": bool(jax.config.jax_enable_x64),
        "python": platform.python_version(),
    }


#: What a resume must share with the run whose partial results it continues (run.json's
#: ``resume_key``): rows computed under another dtype, device or package version would be
#: mixed into one table that names only this run's.
RESUME_KEY = ("config_hash", "x64", "device_kind", "spectral_jax")


def resume_key(digest: str, env: Mapping[str, Any]) -> dict[str, Any]:
    """This run's :data:`RESUME_KEY` values."""
    return {"config_hash": digest, **{k: env[k] for k in RESUME_KEY[1:]}}


def _check_resume_key(out: Path, saved: Mapping, key: Mapping) -> None:
    """Refuse to resume partial results computed under a different :data:`RESUME_KEY`
    (run.json's ``resume_key``; older run.json files: their ``x64`` and ``spectral_jax``)."""
    recorded = saved.get("resume_key")
    if not isinstance(recorded, Mapping):
        recorded = {k: saved[k] for k in ("x64", "spectral_jax") if k in saved}
    differ = [k for k in RESUME_KEY if k in recorded and recorded[k] != key[k]]
    if differ:
        what = ", ".join(f"{k} {recorded[k]!r} (this run {key[k]!r})" for k in differ)
        hint = " (--x64/--no-x64 as before)" if "x64" in differ else ""
        raise RunDirError(
            f"{out}: its partial results were computed with {what}; resume with the same "
            f"settings{hint} or pass --force to start over"
        )


def _load(
    config: str | Path | Mapping | StudyConfig,
    base_dir: str | Path,
    limits: Mapping | None = None,
) -> tuple[StudyConfig, str | None]:
    if isinstance(config, StudyConfig):
        return config, None
    if isinstance(config, Mapping):
        return validate_config(config, base_dir, limits), None
    return load_config(config, limits), str(Path(config).resolve())


#: Files an earlier (manifest-less) version of the runner wrote, adopted as this tool's.
_LEGACY_GLOBS = ("figures/*.png", "optimise_*.png", "render*.csv", "render*.npz", "render*.png")


def _adopt_legacy(out: Path, manifest: Manifest) -> None:
    """A directory written before manifests existed (run.json with a config hash, no
    manifest): its fixed-name outputs and figures are this tool's (regular files only, none
    under a symbolic link or in a nested run's directory; hashed now)."""
    import json

    if os.path.lexists(manifest.path) or not (out / "run.json").is_file():
        return
    try:
        json.loads((out / "run.json").read_text(encoding="utf-8"))["config_hash"]
    except (OSError, ValueError, KeyError, TypeError):
        return
    found = [out / n for n in FIXED_OUTPUTS if os.path.lexists(out / n)]
    found += [p for g in _LEGACY_GLOBS for p in out.glob(g)]
    for p in found:
        manifest.adopt(p)
    manifest.save()


def _prepare_out_dir(
    out: Path, digest: str, force: bool, manifest: Manifest, key: Mapping | None = None
) -> dict[tuple[str, str], dict]:
    """With ``force`` delete this tool's earlier files (manifest), else check that the
    directory holds this config's results; refuse foreign files at the fixed output names."""
    partial, run_json = out / PARTIAL, out / "run.json"
    _adopt_legacy(out, manifest)
    foreign = [
        out / n for n in FIXED_OUTPUTS if os.path.lexists(out / n) and not manifest.owns(out / n)
    ]
    if foreign:
        raise RunDirError(
            f"{foreign[0]}: exists and was not written by spectral-jax (not in the "
            "manifest); move it away or choose another --out"
        )
    if force:  # remove what runs wrote here (listed in the manifest), nothing else
        manifest.remove_all()
        return {}
    hashes, saved = set(), {}
    if run_json.exists():
        import json

        try:
            saved = json.loads(run_json.read_text(encoding="utf-8"))
            hashes.add(saved["config_hash"])
        except (ValueError, KeyError, TypeError):
            raise RunDirError(f"{run_json}: unreadable; pass --force to start over") from None
    records = read_jsonl(partial)
    hashes |= {r.get("config_hash") for r in records}
    other = hashes - {digest}
    if other:
        raise RunDirError(
            f"{out} holds results of a different config (hash {sorted(other)[0][:12]}…, this "
            f"config {digest[:12]}…); pass --force to start over or choose another --out"
        )
    cached = (out / OPTIMISE_PARTIAL).exists() or (out / LEARNED_PARTIAL).exists()
    if key is not None and (records or cached):
        _check_resume_key(out, saved, key)
    repair_jsonl(partial)
    return {(r["name"], r["label"]): r for r in records}


def _evaluate_checked(
    g: Group, ev: Evaluator, batch: list[FilterParams | None], chunk: int, pad_to: int
):
    """ΔE of a batch's good parameter sets, and the sets whose filter weights are undefined
    (a kernel summing to zero at every dense node of some target sample, e.g. Mitchell b = 3,
    c = 1 at the thesis's extent 3) with their reason: flagged by the batched program itself
    (``Evaluator.batch_flagged``), skipped, never given a fallback."""
    de, flagged = _evaluate_batch(ev, batch, chunk, pad_to)
    if not flagged.any():
        return de, {}
    rep = ev.rep
    bad: dict[tuple, str] = {}
    for p in (p for p, f in zip(batch, flagged, strict=True) if f):
        try:  # host-side (an eager resampling matrix would compile many small programs)
            p.check("filter", rep.max_radius)
        except ValueError as e:  # a config error, not a degenerate kernel
            raise ConfigError(f"{g.scenarios[0].name}: {e}") from None
        bad[p] = empty_support_message(rep.filter, rep.samples, float(p.radius), p.shape_params())
    keep = ~flagged
    return (de[keep] if keep.any() else None), bad


def _row(s: Scenario, label: str, illuminants: list[str], stats: dict, wall: float) -> dict:
    return {
        "name": s.name,
        "method": s.method,
        "samples": s.samples,
        "label": label,
        "illuminants": "+".join(illuminants),
        "filter": s.filter or "",
        "params": s.params_dict(),
        "white": s.white,
        **stats,
        "wall_s": wall,
    }


def _evaluate_batch(ev: Evaluator, param_sets: list[FilterParams | None], chunk: int, pad_to: int):
    """(ΔE (P, I, K), flags (P,)) for P filter parameter sets in one
    ``Evaluator.batch_flagged`` call (padded to pad_to by repeating the last set)."""
    if param_sets[0] is None:  # unfiltered: one set, no parameters
        return np.asarray(ev.delta_e_once({}))[None], np.zeros(1, bool)
    pad = max(0, pad_to - len(param_sets))
    batch = stack_filters(param_sets + param_sets[-1:] * pad)
    out, flags = ev.batch_flagged(batch, chunk=chunk, reduce=None)
    return np.asarray(out)[: len(param_sets)], flags[: len(param_sets)]


class _Data:
    """Spectra loaded on first use, once per run (a resumed, finished run loads nothing)."""

    def __init__(self, config: StudyConfig):
        self.config = config

    @functools.cached_property
    def reflectances(self) -> dict[str, tuple[list[str], Any]]:
        return {r.name: resolve_reflectances(r.source) for r in self.config.reflectances}

    @functools.cached_property
    def illuminants(self) -> dict[str, Any]:
        return {k: resolve_illuminants(list(v))[1] for k, v in self.config.illuminants.items()}


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit="scenario",
        desc="scenarios × labels",
        file=sys.stderr,
        dynamic_ncols=True,
        disable=not enabled or not sys.stderr.isatty(),
    )


def _todo(g: Group, done: dict) -> list[FilterParams | None]:
    """The group's distinct parameter sets that some scenario still needs."""
    return [
        p for p, ss in g.unique_params.items() if any((s.name, g.row_label) not in done for s in ss)
    ]


def sweep_dtype_of(config: StudyConfig, groups: list[Group]) -> str | None:
    """``"float32"`` when this run's parameter sweeps (groups of more than one distinct
    parameter set) compute on float32 copies of the data, their best sets re-evaluated in
    float64 (:func:`_reevaluate_sweeps`); None when everything computes in the run's own
    dtype. ``sweep_dtype``: ``float32``, ``float64``, or ``auto``: the library's rule for the
    run's swept sets (:func:`~spectral_jax.solvers.auto_sweep_dtype`, as the grid's). A
    float32 run (``--no-x64``) has nothing to copy."""
    import jax

    if not jax.config.jax_enable_x64 or config.sweep_dtype == "float64":
        return None
    if config.sweep_dtype == "float32":
        return "float32"
    swept = sum(len(u) for u in (g.unique_params for g in groups) if len(u) > 1)
    return auto_sweep_dtype(swept)


def _swept32(g: Group, ctx: dict) -> bool:
    """True if ``g`` is a sweep computed in float32 (:func:`sweep_dtype_of`)."""
    return ctx.get("sweep_dtype") == "float32" and len(g.unique_params) > 1


def _row_dtype(g: Group, ctx: dict) -> str:
    import jax

    return "float64" if jax.config.jax_enable_x64 and not _swept32(g, ctx) else "float32"


def _group_evaluator(g: Group, ctx: dict, float32: bool = False) -> Evaluator:
    """The group's evaluator; on float32 copies of the data when ``float32``."""
    data = ctx["data"]
    illuminants, reflectances = data.illuminants[g.label], data.reflectances[g.set_name][1]
    if float32:
        illuminants = np.asarray(illuminants, np.float32)
        reflectances = np.asarray(reflectances, np.float32)
    try:
        return Evaluator(
            g.scenarios[0].representation(),
            illuminants,
            reflectances,
            g.scenarios[0].white,
            pad_samples=True,  # a scenario's parameters are a filter's, never wavelengths
        )
    except ValueError as e:  # data-dependent preparation, e.g. LIN-n with < n spectra
        raise ConfigError(f"{g.scenarios[0].name} ({g.row_label}): {e}") from None


def _warm_group(
    g: Group, ctx: dict, first: FilterParams | None, compile_program: bool
) -> Evaluator:
    """The group's evaluator, with its program compiled by evaluating its first parameter
    set when ``compile_program`` (any batch size runs the same program: Evaluator.batch)."""
    ev = _group_evaluator(g, ctx, _swept32(g, ctx))
    if compile_program:
        # an error here (e.g. a degenerate first set) is the group's own run's to report
        with contextlib.suppress(Exception):
            if first is not None:  # the batched program (one whatever the batch size)
                ev.batch_flagged(stack_filters([first]), chunk=ctx["config"].chunk, reduce=None)
            else:
                ev.delta_e_once({})
    return ev


def _program_key(g: Group, ctx: dict, first: FilterParams | None) -> tuple:
    """What decides a group's compiled program: representation (a sampled filter's kind is
    data; PS-N of a sample bucket runs as the bucket's), white, data shapes, and whether it
    has parameters."""
    core = core_representation(g.scenarios[0].representation(), pad_samples=True)
    n_ill = len(ctx["config"].illuminants[g.label])
    return (core, g.scenarios[0].white, n_ill, g.set_name, first is not None, _swept32(g, ctx))


def _warm_reevaluation(
    g: Group, ctx: dict, first: FilterParams | None, compile_program: bool
) -> Evaluator:
    """A float32 sweep's float64 evaluator for :func:`_reevaluate_sweeps`, its single-set
    program compiled when ``compile_program`` (one per representation and data shapes)."""
    ev = _group_evaluator(g, ctx)
    if compile_program:
        with contextlib.suppress(Exception):
            ev.delta_e_once(first or {})
    return ev


def _quietly(task) -> None:
    """Run a compile-ahead task; a failure is left to the stage that needs the program."""
    with contextlib.suppress(Exception):
        task()


def _optimise_compiles(ctx: dict) -> list:
    """The optimise section's compile-ahead tasks (none when it is absent or resumed)."""
    cfg = ctx["config"]
    if cfg.optimise is None or (ctx["out"] / OPTIMISE_PARTIAL).exists():
        return []
    from .optimise import compile_ahead

    groups = cfg.illuminant_groups()
    return [
        task
        for name in cfg.set_names
        for task in compile_ahead(cfg.optimise, ctx["data"].reflectances[name], groups, cfg.white)
    ]


@contextlib.contextmanager
def _evaluators_ahead(groups: list[Group], ctx: dict, done: dict):
    """Futures of each group's evaluator (None: nothing to do), prepared and compiled ahead
    in worker threads, one compilation per distinct program. XLA compiles without holding
    the GIL, so programs compile on other cores while the main thread evaluates one group
    (docs/timings.md says what measures the gain)."""
    from concurrent.futures import ThreadPoolExecutor

    pool = ThreadPoolExecutor(max(1, min(4, os.cpu_count() or 1)), "spectral-jax-compile")
    seen: set = set()
    futures, reevaluate = [], []
    try:
        for g in groups:
            todo = _todo(g, done)
            if not todo:
                futures.append(None)
                continue
            key = _program_key(g, ctx, todo[0])
            run = contextvars.copy_context().run  # the caller's settings in the worker
            futures.append(pool.submit(run, _warm_group, g, ctx, todo[0], key not in seen))
            seen.add(key)
        for g in groups:  # float64 re-evaluations of float32 sweeps: needed after them
            if not _swept32(g, ctx) or not (_todo(g, done) or _reevaluation_todo(g, done)):
                reevaluate.append(None)  # (a finished run resumed: nothing to compile)
                continue
            first = next(iter(g.unique_params))
            key = (*_program_key(g, ctx, first)[:4], "float64 single")
            run = contextvars.copy_context().run
            reevaluate.append(pool.submit(run, _warm_reevaluation, g, ctx, first, key not in seen))
            seen.add(key)
        for task in _optimise_compiles(ctx):  # after the sweeps': they are needed first
            pool.submit(contextvars.copy_context().run, _quietly, task)
        from .figures import import_pyplot, warm_filter_shapes

        if any(s.filter for g in groups for s in g.scenarios[:1]):  # the filters figure
            pool.submit(contextvars.copy_context().run, _quietly, warm_filter_shapes)
        pool.submit(_quietly, import_pyplot)  # while the sweeps run, not before the figures
        yield futures, reevaluate
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_group(g: Group, ctx: dict, done: dict, bar, ev: Evaluator | None = None) -> int:
    """Evaluate the not-yet-done parameter sets of one group (with ``ev``, its evaluator,
    when prepared ahead); return rows written."""
    uniq = g.unique_params
    todo = _todo(g, done)
    if not todo:
        return 0
    cfg, size = ctx["config"], ctx["config"].batch_size
    names = list(cfg.illuminants[g.label])
    ev = ev if ev is not None else _group_evaluator(g, ctx, _swept32(g, ctx))
    # every batch of a group has one shape whatever was resumed (min(size, distinct sets)),
    # so a resumed run evaluates with the same compiled program: equal to the last bit
    pad_to = min(size, len(uniq))
    dtype = _row_dtype(g, ctx)
    written = 0
    batches = [todo[start : start + size] for start in range(0, len(todo), size)]
    # the next batch evaluates in a helper thread while this one's records are written (XLA
    # runs without the GIL): host work and evaluation overlap, one batch in flight
    from concurrent.futures import ThreadPoolExecutor

    def evaluate(batch: list) -> tuple:  # (ΔE, flagged sets, seconds)
        t0 = time.perf_counter()
        de, bad = _evaluate_checked(g, ev, batch, cfg.chunk, pad_to)
        return de, bad, time.perf_counter() - t0

    with ThreadPoolExecutor(1, "spectral-jax-batch") as ahead:
        pending = ahead.submit(contextvars.copy_context().run, evaluate, batches[0])
        for i, batch in enumerate(batches):
            de, bad, elapsed = pending.result()
            if i + 1 < len(batches):
                pending = ahead.submit(contextvars.copy_context().run, evaluate, batches[i + 1])
            written += _write_batch(g, ctx, done, bar, batch, de, bad, elapsed, names, dtype)
    if ctx.get("unsynced"):
        _sync_partial(ctx)
    return written


def _append_partial(ctx: dict, records: list, finite: bool) -> None:
    """Append to :data:`PARTIAL`, fsync'd if :data:`SYNC_INTERVAL_S` has passed since the
    last fsync (else left to a later append or :func:`_sync_partial`)."""
    sync = time.monotonic() - ctx.get("synced_at", -SYNC_INTERVAL_S) >= SYNC_INTERVAL_S
    append_jsonl(ctx["out"] / PARTIAL, records, finite=finite, sync=sync)
    if sync:
        ctx["synced_at"] = time.monotonic()
    ctx["unsynced"] = not sync


def _sync_partial(ctx: dict) -> None:
    fsync_file(ctx["out"] / PARTIAL)
    ctx["unsynced"], ctx["synced_at"] = False, time.monotonic()


def _write_batch(g, ctx, done, bar, batch, de, bad, elapsed, names, dtype) -> int:
    """Records of one evaluated batch (``elapsed`` seconds) appended to the partial file;
    returns the rows written."""
    uniq = g.unique_params
    records = [
        {"config_hash": ctx["hash"], "name": s.name, "label": g.row_label, "skipped": why}
        for p, why in bad.items()
        for s in uniq[p]
        if (s.name, g.row_label) not in done
    ]
    batch = [p for p in batch if p not in bad]
    finite = False
    if batch:
        share = elapsed / len(batch)
        columns = summary_statistics_batch(de)  # one numpy pass per statistic, not per row
        best = int(np.argmin(columns["mean"]))
        keep_pairs = len(uniq) <= PAIRS_LIMIT
        # every number of these records is finite (config values are checked): numpy says
        # so for the computed ones, and the JSON writer need not scan them one by one
        finite = bool(np.isfinite(de).all() and np.isfinite(list(columns.values())).all())
        keys, values = list(columns), list(zip(*columns.values(), strict=True))
        for i, (p, d) in enumerate(zip(batch, de, strict=True)):
            stats = dict(zip(keys, values[i], strict=True))
            for s in uniq[p]:
                if (s.name, g.row_label) in done:
                    continue
                rec = {
                    "config_hash": ctx["hash"],
                    **_row(s, g.row_label, names, stats, share),
                    "dtype": dtype,
                }
                if keep_pairs or i == best:  # a sweep keeps its batch-best for box plots
                    rec["delta_e"] = np.asarray(d, dtype=float).ravel().tolist()
                records.append(rec)
    _append_partial(ctx, records, finite)  # fsync'd once a second and at the group's end
    done.update({(r["name"], r["label"]): r for r in records})
    bar.update(len(records))
    return len(records)


def _reevaluation_todo(g: Group, done: dict) -> list[FilterParams | None]:
    """The parameter sets of float32 sweep ``g`` to evaluate in float64: those within
    :data:`REEVALUATE_MARGIN` of its lowest float32 mean (at most :data:`REEVALUATE_MAX`,
    lowest first), then any whose float32 mean is below the lowest float64 mean so far (so
    the sweep's best row is always a float64 one, even where more than REEVALUATE_MAX sets
    tie within the float32–float64 gap), less those done. Chosen by the float32 means (kept
    as ``mean_f32``), so a resumed run picks the same sets. A set counts as done only when
    every scenario sharing it has its float64 row (an append torn between them leaves the
    rest float32); a NaN mean ranks nowhere (it would make the sort and the margin
    meaningless)."""
    label, sets, means, float64 = g.row_label, [], [], []
    for p, ss in g.unique_params.items():  # one look-up per set: a sweep has 10⁴ of them
        rec = done.get((ss[0].name, label))
        if rec is None or "skipped" in rec:
            continue
        mean = rec.get("mean_f32", rec["mean"])
        if mean == mean:
            sets.append(p)
            means.append(mean)
        if rec.get("dtype") == "float64":
            float64.append(rec["mean"])
    if not sets:
        return []
    means = np.asarray(means)
    order = np.argsort(means, kind="stable")  # by index: set tuples are slow to hash
    top = order[:REEVALUATE_MAX]
    chosen = top[means[top] <= means[order[0]] + REEVALUATE_MARGIN].tolist()
    if float64:
        taken = np.zeros(len(sets), bool)
        taken[chosen] = True
        chosen += order[(means[order] < min(float64)) & ~taken[order]].tolist()

    def float32_left(p) -> bool:
        rows = (done.get((s.name, label)) or {} for s in g.unique_params[p])
        return any(r.get("dtype") == "float32" for r in rows)

    return [sets[i] for i in chosen if float32_left(sets[i])]


def _reevaluate_sweeps(groups: list[Group], ctx: dict, done: dict, ahead: list) -> dict:
    """Float32 sweeps, float64 answers: evaluate each float32 sweep's best sets
    (:func:`_reevaluation_todo`, until it has none left) again in float64 and replace their
    rows (with their per-pair ΔE). Returns what run.json records: the sets evaluated again
    in this invocation, and over the whole run (resumed ones included) how many sets carry
    a float64 row with its float32 mean and the largest gap of a mean among them."""
    now = 0
    for g, future in zip(groups, ahead, strict=True):
        if future is None:
            continue
        failed: set = set()
        while todo := [p for p in _reevaluation_todo(g, done) if p not in failed]:
            now += _reevaluate(g, ctx, done, future.result(), todo, failed)
    again = [  # (group, set, row) of every float64 row re-evaluated from a float32 one
        (i, p, rec)
        for i, g in enumerate(groups)
        if _swept32(g, ctx)
        for p, ss in g.unique_params.items()
        for rec in (done.get((s.name, g.row_label)) or {} for s in ss)
        if "mean_f32" in rec
    ]
    return {
        "reevaluated_sets": len({(i, p) for i, p, _ in again}),
        "reevaluated_now": now,
        "max_mean_gap": max((abs(r["mean"] - r["mean_f32"]) for *_, r in again), default=None),
        "margin": REEVALUATE_MARGIN,
        "max_sets": REEVALUATE_MAX,
    }


def _reevaluate(g: Group, ctx: dict, done: dict, ev, todo: list, failed: set) -> int:
    """Evaluate ``todo`` of sweep ``g`` in float64 with ``ev`` and replace their rows;
    returns how many sets. A set that fails in float64 alone joins ``failed`` and keeps its
    float32 rows."""
    names, records, count = list(ctx["config"].illuminants[g.label]), [], 0
    for p in todo:
        t0 = time.perf_counter()
        try:
            de = np.asarray(ev.delta_e_once(p or {}), dtype=float)
        except (ValueError, RuntimeError):
            failed.add(p)
            continue
        wall = time.perf_counter() - t0
        stats = {k: v[0] for k, v in summary_statistics_batch(de[None]).items()}
        for s in g.unique_params[p]:
            rec = done[(s.name, g.row_label)]  # float64 already after a torn append
            records.append(
                {
                    "config_hash": ctx["hash"],
                    **_row(s, g.row_label, names, stats, wall),
                    "dtype": "float64",
                    "mean_f32": rec.get("mean_f32", rec["mean"]),
                    "delta_e": de.ravel().tolist(),
                }
            )
        count += 1
    append_jsonl(ctx["out"] / PARTIAL, records)
    done.update({(r["name"], r["label"]): r for r in records})
    return count


def _ordered_rows(scenarios: list[Scenario], config: StudyConfig, done: dict) -> list[dict]:
    """Final rows in config order: scenario, then reflectance set, then illuminant label."""
    sets = config.set_names
    rows = []
    for s in scenarios:
        for set_name in sets:
            for label in config.illuminants:
                rec = done[(s.name, row_label(set_name, label, len(sets)))]
                if "skipped" not in rec:  # rows of older runs: no dtype (float64 then)
                    rec = {"dtype": "float64", **rec}
                    rows.append({c: rec[c] for c in RESULT_COLUMNS})
    return rows


def _skipped(done: dict) -> list[dict]:
    return [r for r in done.values() if "skipped" in r]


def _skipped_markdown(skipped: list[dict]) -> str:
    if not skipped:
        return ""
    lines = [
        "",
        "## Skipped parameter sets",
        "",
        f"{len(skipped)} scenario row(s) have undefined filter weights (the kernel sums to "
        "zero over the dense nodes in some target sample's support) and are left out of the "
        "tables rather than given unfiltered numbers under a filter's label:",
        "",
    ]
    lines += [f"- `{r['name']}` ({r['label']})" for r in skipped[:20]]
    if len(skipped) > 20:
        lines.append(f"- … and {len(skipped) - 20} more (run.json: skipped)")
    lines.append(f"\nFirst reason: {skipped[0]['skipped']}")
    return "\n".join(lines) + "\n"


def _pairs(scenarios: list[Scenario], done: dict) -> dict[tuple[str, str], np.ndarray]:
    """Per-pair ΔE kept for small groups, keyed (name, label), in config order."""
    names = {s.name for s in scenarios}
    return {
        k: np.asarray(r["delta_e"]) for k, r in done.items() if "delta_e" in r and k[0] in names
    }


def _run_optimise(ctx: dict, progress: bool) -> dict | None:
    """Run the optimise section (cached in optimise.partial.json for a resumed run)."""
    cfg, out = ctx["config"], ctx["out"]
    if cfg.optimise is None:
        return None
    import json

    cache = out / OPTIMISE_PARTIAL
    if cache.exists():
        try:
            saved = json.loads(cache.read_text(encoding="utf-8"))
            if saved.get("config_hash") == ctx["hash"]:
                return saved
        except ValueError:
            pass
    from .optimise import run_optimise  # imported only when a config has the section

    rows, markdown, figures = [], [], []
    sets = cfg.set_names
    for name in sets:
        res = run_optimise(
            cfg.optimise,
            reflectances=ctx["data"].reflectances[name],
            groups=cfg.illuminant_groups(),
            white=cfg.white,
            out_dir=out,
            progress=progress,
            **({"tag": name} if len(sets) > 1 else {}),
        )
        for row in res.get("rows", []):
            rows.append({**row, "label": row_label(name, str(row.get("label", "")), len(sets))})
        markdown.append(str(res.get("markdown", "")))
        figures += [str(f) for f in res.get("figures", [])]
    result = {
        "config_hash": ctx["hash"],
        "rows": rows,
        "markdown": "\n\n".join(markdown),
        "figures": figures,
    }
    wait_for_figures()  # a resumed run skips this section: its figures must be on disk
    atomic_write_json(cache, result)
    return result


def _write_outputs(
    ctx: dict,
    scenarios: list[Scenario],
    rows: list[dict],
    pairs: dict,
    opt: dict | None,
    meta: dict,
):
    from ._analysis import segmentation_counts
    from .figures import write_figures
    from .report import render_report

    out = ctx["out"]
    # figures first: a painter (CLI runs) draws them while the files below are written
    figures = write_figures(rows, pairs, out / "figures")
    write_csv(out / "results.csv", rows, RESULT_COLUMNS)  # by a painter's worker if any
    atomic_write_rows_json(
        out / "results.json", {"metadata": meta, "columns": list(RESULT_COLUMNS)}, rows
    )
    if pairs:
        arrays = {f"{label}|{name}": v for (name, label), v in pairs.items()}
        atomic_write_with(out / "delta_e.npz", lambda fh: np.savez_compressed(fh, **arrays))
    if opt is not None:
        atomic_write_text(out / "optimise.csv", csv_text(opt["rows"], OPTIMISE_COLUMNS))
    seg = []
    if any(sc.method in ("CS", "RE") for sc in scenarios):
        seg = segmentation_counts(scenarios, ctx["data"].reflectances, ctx["data"].illuminants)
    report = render_report(ctx["config"], meta, rows, figures, opt, out, seg)
    from ._frontier import write_frontier

    report += write_frontier(ctx, scenarios, rows, opt, out)
    report += _skipped_markdown(ctx.get("skipped", []))
    if ctx.get("render") is not None:  # the render: section (spectral_jax.study._render)
        report += "\n" + ctx["render"]["markdown"] + "\n"
    if ctx.get("learned") is not None:  # the learned: section (spectral_jax.study._learned)
        report += "\n" + ctx["learned"]["markdown"]
    atomic_write_text(out / "report.md", report)


def run_study(
    config: str | Path | Mapping | StudyConfig,
    out_dir: str | Path,
    *,
    force: bool = False,
    progress: bool = True,
    base_dir: str | Path = ".",
    limits: Mapping[str, float] | None = None,
    config_path: str | Path | None = None,
    figure_worker: bool = False,
) -> RunResult:
    """Run a config: a YAML path, a parsed mapping (CSV paths relative to ``base_dir``) or
    a typed :class:`~._schema.StudyConfig` as :func:`~.config.validate_config` returns it.

    Order: validate the config (nothing is written before it passes) → check ``out_dir``
    → take its exclusive lock (a second run into it is refused at once) → delete temp files
    of killed runs → resume from ``out_dir/results.partial.jsonl`` when it holds this
    config's rows. Raises :class:`RunDirError` when ``out_dir`` is unusable, busy, holds
    another config's results (and not ``force``) or a foreign file at an output name.
    ``run.json``'s ``state`` is ``running``, then ``finished``, ``interrupted`` or
    ``failed``. ``limits`` raise the caps of :mod:`spectral_jax._limits`; ``config_path``
    is the YAML file a typed config was read from (recorded in run.json). ``figure_worker``
    (the CLI's default) lays out and saves the figures in a worker process
    (:mod:`._painter`) while the run writes its other files: the same files, sooner.
    """
    t_start = time.perf_counter()
    cfg, path = _load(config, base_dir, limits)
    if config_path is not None:
        path = str(Path(config_path).resolve())
    digest = config_hash(cfg)
    out = check_out_path(out_dir)
    meta: dict = {}
    manifest: Manifest | None = None

    def emergency() -> None:  # the CLI's signal watchdog, main thread stuck in native code
        if manifest is None:
            lock.release()
            return
        if meta.get("scenarios") is not None:  # this run wrote run.json: mark it
            stop = {"state": "interrupted", "stopped": _now(), "error": "signal"}
            manifest.claim(out / "run.json")  # ours (checked), so its new hash is recorded
            atomic_write_json(out / "run.json", {**meta, **stop, "config": cfg.to_dict()})
            manifest.written(out / "run.json")
        manifest.finish(state=False)
        lock.release()

    with RunLock(out) as lock, override_limits(dict(cfg.limits)), emergency_cleanup(emergency):
        remove_stale_temps(out)
        manifest = Manifest(out)
        manifest.state_files |= {PARTIAL, OPTIMISE_PARTIAL, LEARNED_PARTIAL}
        env = environment()
        done = _prepare_out_dir(out, digest, force, manifest, resume_key(digest, env))
        tokens = WRITE_GUARD.set(manifest.claim), WRITE_DONE.set(manifest.written)
        meta |= {
            "name": cfg.name,
            "config_path": path,
            "config_hash": digest,
            **env,
            "resume_key": resume_key(digest, env),
            "started": _now(),
            "state": "running",
            "pid": os.getpid(),
            "host": platform.node(),
            "finished": None,
        }
        failing = False
        try:
            with painting(figure_worker):
                return _run_locked(cfg, digest, out, done, meta, progress, t_start)
        except BaseException as e:
            failing = True
            state = "interrupted" if isinstance(e, KeyboardInterrupt | SystemExit) else "failed"
            meta |= {"state": state, "stopped": _now(), "error": str(e)[:500] or type(e).__name__}
            try:
                atomic_write_json(out / "run.json", {**meta, "config": cfg.to_dict()})
            except Exception:  # a full disk has no room for the new copy: patch it in place
                if state == "failed":
                    mark_failed_in_place(out / "run.json")
            raise
        finally:
            WRITE_DONE.reset(tokens[1])
            WRITE_GUARD.reset(tokens[0])
            if failing:  # best effort: the error in flight is the one to report
                with contextlib.suppress(Exception):
                    manifest.finish()
            else:
                manifest.finish()  # hashes of the files appended to or written by a worker


def _run_locked(cfg, digest, out, done, meta, progress, t_start) -> RunResult:
    resumed = len(done)
    scenarios = expand_scenarios(cfg)
    groups = plan_groups(scenarios, cfg)
    total = sum(len(g.scenarios) for g in groups)
    meta |= {"scenarios": len(scenarios), "rows": total, "groups": len(groups)}
    atomic_write_json(out / "run.json", {**meta, "config": cfg.to_dict()})
    ctx = {"config": cfg, "hash": digest, "out": out, "data": _Data(cfg)}
    skipped_before = len(_skipped(done))
    resumed -= skipped_before  # resumed result rows (skipped records are not rows)
    evaluated = 0
    ctx["sweep_dtype"] = sweep_dtype_of(cfg, groups)
    meta["sweep_dtype"] = ctx["sweep_dtype"] or ("float64" if meta["x64"] else "float32")
    with (
        _progress_bar(total, min(len(done), total), progress) as bar,
        _evaluators_ahead(groups, ctx, done) as (ahead, ahead64),
    ):
        for g, ev in zip(groups, ahead, strict=True):
            evaluated += _run_group(g, ctx, done, bar, None if ev is None else ev.result())
        bar.close()
        if (painter := PAINTER.get()) is not None:
            painter.start()  # ready for the figures (matplotlib imported meanwhile)
        if ctx["sweep_dtype"] is not None:
            meta["sweep_float32"] = _reevaluate_sweeps(groups, ctx, done, ahead64)
        opt = _run_optimise(ctx, progress)  # its programs compiled ahead by the same pool
    if cfg.render is not None:
        from ._render import run_render

        ctx["render"] = run_render(thaw(cfg.render), out, progress)
    if cfg.learned is not None:
        from ._learned import run_learned

        ctx["learned"] = run_learned(
            thaw(cfg.learned), out, progress, cache=out / LEARNED_PARTIAL, key=digest
        )
    rows = _ordered_rows(scenarios, cfg, done)
    ctx["skipped"] = _skipped(done)
    meta |= {
        "skipped_rows": len(ctx["skipped"]),
        "skipped": [f"{r['name']} ({r['label']})" for r in ctx["skipped"][:100]],
        "evaluated_rows": evaluated - (len(ctx["skipped"]) - skipped_before),
        "resumed_rows": resumed,
        "eval_wall_s": time.perf_counter() - t_start,  # up to the final files
    }
    _write_outputs(ctx, scenarios, rows, _pairs(scenarios, done), opt, meta)
    wait_for_figures()  # every figure on disk before the run calls itself finished
    meta |= {"state": "finished", "finished": _now(), "wall_s": time.perf_counter() - t_start}
    atomic_write_json(out / "run.json", {**meta, "config": cfg.to_dict()})
    evaluated = meta["evaluated_rows"]
    return RunResult(out, cfg, digest, rows, evaluated, resumed, opt)

"""A held-out protocol for every tunable knob of PS-N (issue 24): tune on a training set
of lights × materials, stop and choose on a validation set, score on test sets.

:func:`held_out` tunes, on the training data only, the knobs of :data:`HELD_OUT_KNOBS`:

- ``mitchell`` (radius, b, c) and ``lanczos`` (radius, τ): scipy L-BFGS-B from ``starts``
  starts (:func:`~._tune.tune`); the tuned Mitchell is the reference every other knob
  starts from, so it is always tuned;
- ``separate_mitchell``: Mitchell filters for lights and materials (6 parameters, started
  at the shared optimum);
- ``learned_wavelengths``: N − 2 wavelength logits and the Mitchell's 3 parameters
  (started at the shared optimum on the uniform grid);
- ``free``: the free-form N × 81 prefilter started at the tuned Mitchell's weights, tuned by
  :func:`~._free.tune_free` with early stopping on the validation data. Its smoothness
  weight is chosen from ``smoothness`` on the validation data by the one-standard-error
  rule: each candidate is stopped at its validation minimum; of the candidates whose
  validation mean is within one standard error (of the lowest candidate's mean over its
  light × material pairs) of the lowest, the largest smoothness — among candidates the
  validation cannot tell apart, the most regular. The chosen candidate is run again from
  the same start (deterministic: the same iterates) to ``late_factor`` × its stopping
  iteration (``late``: what stopping saves);
- ``separate_free``: free matrices for lights and materials, both started at the
  Mitchell's, at the chosen smoothness;
- ``free_learned_wavelengths``: the free-form prefilter at the learned wavelengths (held
  fixed), started at that knob's Mitchell weights there, at the chosen smoothness.

The test data choose nothing. Every knob is scored on every split: the mean ΔE00 over each
material set per light (:attr:`KnobScore.scores`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..evaluation import Evaluator
from ..filters import free_weights_from
from ..representations import HELD_OUT_KNOBS, PointSampling, check_knobs
from ._free import FreeTuneResult, free_filter_mapping, tune_free
from ._objective import Objective, default_bounds
from ._tune import tune

#: Box of the wavelength logits of the ``learned_wavelengths`` knob.
LOGIT_BOX = (-4.0, 4.0)


@dataclasses.dataclass(frozen=True)
class HeldOutSplit:
    """Lights × one or more named material sets (name → (K, 81) reflectances)."""

    lights: tuple[str, ...]
    materials: Mapping[str, Any]


@dataclasses.dataclass(frozen=True)
class KnobScore:
    """One knob tuned on the training data.

    ``knob`` is its :data:`HELD_OUT_KNOBS` name (``late`` for the free-form prefilter continued to
    ``late_factor`` × its stop), ``label`` a reader's name, ``parameters`` the number of
    tuned numbers, ``params`` the tuned values (kernel knobs; the free ones give
    ``smoothness``, ``stop`` and ``iterations``), ``filter`` and ``wavelengths`` the
    :func:`~spectral_jax.evaluation.evaluate` arguments that reproduce its numbers,
    ``scores`` split → material set → light → mean ΔE00 over the materials.
    """

    knob: str
    label: str
    parameters: int
    params: dict[str, Any]
    filter: dict[str, Any]
    wavelengths: np.ndarray | None
    scores: dict[str, dict[str, dict[str, float]]]
    on_bound: bool = False
    tuned_s: float = 0.0


@dataclasses.dataclass(frozen=True)
class FreeCandidate:
    """One smoothness candidate of the free-form prefilter, stopped on validation."""

    smoothness: float
    best_iteration: int
    iterations: int
    stopped: str
    train: float
    validation: float
    validation_se: float
    curve: list[dict[str, float]]
    wall_s: float
    weights: np.ndarray
    test: dict[str, dict[str, float]]  # test split → set → light (for the reader only)


@dataclasses.dataclass(frozen=True)
class HeldOutResult:
    """What :func:`held_out` returns: every knob's scores (:class:`KnobScore`, in
    :data:`HELD_OUT_KNOBS` order, with ``late`` after ``free``), the smoothness candidates, the
    choice (``chosen``: smoothness, stop, the late iteration, the one-SE threshold …), the
    long run's curve (train and validation against iterations), the start matrix (the
    tuned Mitchell's weights) and the chosen learned matrix."""

    samples: int
    knobs: list[KnobScore]
    candidates: list[FreeCandidate]
    chosen: dict[str, Any]
    long_curve: list[dict[str, float]]
    start_weights: np.ndarray | None
    weights: np.ndarray | None
    materials: dict[str, dict[str, int]]
    wall_s: float

    def knob(self, name: str) -> KnobScore:
        """The score of knob ``name`` (ValueError if it was not tuned)."""
        for k in self.knobs:
            if k.knob == name:
                return k
        raise ValueError(f"held_out: knob {name!r} was not tuned")


def _scores(
    rep, params, splits: Mapping[str, HeldOutSplit]
) -> dict[str, dict[str, dict[str, float]]]:
    out: dict[str, dict[str, dict[str, float]]] = {}
    for name, split in splits.items():
        out[name] = {}
        for set_name, refl in split.materials.items():
            ev = Evaluator(rep, list(split.lights), refl)
            d = np.asarray(ev.delta_e_once(params)).mean(axis=1)  # a few calls per shape
            out[name][set_name] = {lt: float(v) for lt, v in zip(split.lights, d, strict=True)}
    return out


def _only(split: HeldOutSplit, what: str) -> tuple[list[str], Any]:
    if len(split.materials) != 1:
        raise ValueError(f"held_out: the {what} split needs exactly one material set")
    return list(split.lights), next(iter(split.materials.values()))


def _plain(x: Any) -> Any:
    a = np.asarray(x, float)
    return float(a) if a.ndim == 0 else a.tolist()


def _kernel_filter(rep, params: Mapping[str, Any]) -> tuple[dict, np.ndarray | None]:
    """Evaluator params of a kernel-filtered PS → (evaluate's ``filter``, ``wavelengths``)."""
    wl = params.get("wavelengths")
    wl = None if wl is None else np.asarray(wl, float)
    if rep.separate is None:
        p = {k: float(v) for k, v in params.items() if k != "wavelengths"}
        return {"kind": rep.filter, **p}, wl
    out = {
        role: {"kind": kind, **{k: float(v) for k, v in params[role].items()}}
        for role, (kind, _) in zip(("illuminants", "reflectances"), rep.separate, strict=True)
    }
    return out, wl


def held_out(
    samples: int,
    train: HeldOutSplit,
    validation: HeldOutSplit,
    test: Mapping[str, HeldOutSplit],
    knobs: Sequence[str] = HELD_OUT_KNOBS,
    smoothness: Sequence[float] = (0.0,),
    rows: str | None = None,
    rows_weight: float = 1.0,
    bandwidth: float | None = None,
    max_steps: int = 1500,
    validate_every: int = 20,
    patience: int | None = 15,
    late_factor: float = 3.0,
    starts: int = 6,
    kernel_steps: int = 200,
    log=None,
) -> HeldOutResult:
    """Tune every knob of ``knobs`` for PS-``samples`` on ``train``, choose and stop on
    ``validation``, score on ``train``, ``validation`` and each split of ``test`` (name →
    :class:`HeldOutSplit`). ``rows``, ``rows_weight``, ``bandwidth``, ``max_steps``,
    ``validate_every`` and ``patience`` go to :func:`~._free.tune_free`; ``starts`` and
    ``kernel_steps`` to the kernel knobs' :func:`~._tune.tune`. ``log`` (a callable taking
    a line) hears progress. See the module docstring."""
    knobs = check_knobs(list(knobs), "held_out: knobs")
    n = int(samples)
    if not smoothness:
        raise ValueError("held_out: smoothness needs at least one candidate")
    if not np.isfinite(late_factor) or late_factor < 1:
        raise ValueError(f"held_out: late_factor must be ≥ 1, got {late_factor!r}")
    say = log or (lambda _line: None)
    t_all = time.perf_counter()
    splits = {"train": train, "validation": validation, **test}
    if len(splits) != 2 + len(test):
        raise ValueError("held_out: a test split may not be named 'train' or 'validation'")
    train_data = _only(train, "train")
    valid_data = _only(validation, "validation")
    out: list[KnobScore] = []

    def kernel(rep, free, label, key, n_starts, start=None, bounds=None):
        t0 = time.perf_counter()
        box = {name: default_bounds(rep, name) for name in free}
        box.update(bounds or {})
        objective = Objective(Evaluator(rep, *train_data), tuple(free), box)
        r = tune(
            objective,
            "scipy-lbfgsb",
            starts=n_starts,
            start=start,
            max_steps=int(kernel_steps),
            record_path=False,
        )
        params = objective.evaluator_params(r.theta)
        filt, wl = _kernel_filter(rep, params)
        out.append(
            KnobScore(
                knob=key,
                label=label,
                parameters=int(objective.dim),
                params={k: _plain(v) for k, v in r.params.items()},
                filter=filt,
                wavelengths=wl,
                scores=_scores(rep, params, splits),
                on_bound=bool(r.on_bound),
                tuned_s=time.perf_counter() - t0,
            )
        )
        say(f"PS{n} {label}: {out[-1].params}")
        return params

    mitchell = PointSampling(n, filter="mitchell")
    mp = kernel(mitchell, ("radius", "b", "c"), "Mitchell", "mitchell", starts)
    mp = {k: float(v) for k, v in mp.items()}
    if "lanczos" in knobs:
        kernel(PointSampling(n, filter="lanczos"), ("radius", "tau"), "Lanczos", "lanczos", starts)
    if "separate_mitchell" in knobs:
        sep = PointSampling.with_filters(n, "mitchell", "mitchell")
        names = [f"{side}.{p}" for side in ("illuminants", "reflectances") for p in mp]
        kernel(
            sep,
            names,
            "separate Mitchell (lights | materials)",
            "separate_mitchell",
            max(2, starts // 2),
            start={k: mp[k.split(".")[1]] for k in names},
        )
    wlp = None
    if "learned_wavelengths" in knobs:
        wlp = kernel(
            mitchell,
            ("radius", "b", "c", "wavelengths"),
            "learned wavelengths + Mitchell",
            "learned_wavelengths",
            max(2, starts // 2),
            start=mp,
            bounds={"wavelengths": LOGIT_BOX},
        )
    candidates: list[FreeCandidate] = []
    chosen: dict[str, Any] = {}
    long_curve: list[dict[str, float]] = []
    w0 = w = None
    if "free" in knobs:
        free_rep = PointSampling(n, filter="free")
        w0 = np.asarray(free_weights_from("mitchell", n, mp))
        train_ev = Evaluator(free_rep, *train_data)
        valid_ev = Evaluator(free_rep, *valid_data)
        options = {
            "rows": rows,
            "rows_weight": rows_weight,
            "bandwidth": bandwidth,
            "validate_every": validate_every,
        }
        tests = {k: v for k, v in splits.items() if k in test}
        runs: list[FreeTuneResult] = []
        for s in smoothness:
            t0 = time.perf_counter()
            r = tune_free(
                train_ev,
                {"weights": w0},
                valid_ev,
                smoothness=float(s),
                max_steps=max_steps,
                patience=patience,
                keep_checkpoints=True,
                **options,
            )
            d = np.asarray(valid_ev.delta_e(r.params))
            runs.append(r)
            candidates.append(
                FreeCandidate(
                    smoothness=float(s),
                    best_iteration=r.best_iteration,
                    iterations=r.iterations,
                    stopped=r.stopped,
                    train=r.train_mean,
                    validation=float(r.validation_mean),
                    validation_se=float(np.std(d) / np.sqrt(d.size)),
                    curve=r.curve,
                    wall_s=time.perf_counter() - t0,
                    weights=np.asarray(r.params["weights"]),
                    test=_scores(free_rep, r.params, tests),
                )
            )
            say(
                f"PS{n} free, smoothness {float(s):g}: stop at {r.best_iteration} of "
                f"{r.iterations} ({r.stopped}), validation {r.validation_mean:.4f}"
            )
        lowest = min(range(len(candidates)), key=lambda i: candidates[i].validation)
        best = candidates[lowest]
        threshold = best.validation + best.validation_se
        pick = max(
            (i for i, c in enumerate(candidates) if c.validation <= threshold),
            key=lambda i: candidates[i].smoothness,
        )
        c, long = candidates[pick], runs[pick]
        stop = c.best_iteration
        late_steps = max(int(np.ceil(late_factor * stop)), int(validate_every))
        rerun = False
        if long.iterations < late_steps and long.stopped != "converged":
            long = tune_free(
                train_ev,
                {"weights": w0},
                valid_ev,
                smoothness=c.smoothness,
                max_steps=late_steps,
                keep_checkpoints=True,
                **options,
            )
            rerun = True
            say(f"PS{n} free: rerun to {late_steps} iterations")
        late_it = max(it for it in long.checkpoints if it <= late_steps)
        same = bool(np.allclose(long.checkpoints[stop]["weights"], c.weights, rtol=0, atol=1e-9))
        w = c.weights
        chosen = {
            "smoothness": c.smoothness,
            "lowest_validation": best.smoothness,
            "threshold": float(threshold),
            "stop": int(stop),
            "late_iteration": int(late_it),
            "late_factor": float(late_factor),
            "rerun": rerun,
            "rerun_same_iterate": same,
        }
        long_curve = long.curve
        out.append(
            KnobScore(
                knob="free",
                label=f"free-form {n} × 81 (smoothness {c.smoothness:g}, stop {stop})",
                parameters=int(w.size),
                params={"smoothness": c.smoothness, "stop": int(stop), "iterations": c.iterations},
                filter=free_filter_mapping(free_rep, {"weights": w}),
                wavelengths=None,
                scores=_scores(free_rep, {"weights": w}, splits),
                tuned_s=float(sum(x.wall_s for x in candidates)),
            )
        )
        late_params = long.checkpoints[late_it]
        out.append(
            KnobScore(
                knob="late",
                label=f"free-form at {late_factor:g}× ({late_it} iterations)",
                parameters=int(w.size),
                params={"smoothness": c.smoothness, "stop": int(late_it)},
                filter=free_filter_mapping(free_rep, late_params),
                wavelengths=None,
                scores=_scores(free_rep, late_params, splits),
            )
        )
        ch_s = c.smoothness
        free_options = {**options, "smoothness": ch_s, "max_steps": max_steps}
        if "separate_free" in knobs:
            t0 = time.perf_counter()
            sep_free = PointSampling.with_filters(n, "free", "free")
            rs = tune_free(
                Evaluator(sep_free, *train_data),
                {"illuminants": {"weights": w0}, "reflectances": {"weights": w0}},
                Evaluator(sep_free, *valid_data),
                patience=patience,
                **free_options,
            )
            out.append(
                KnobScore(
                    knob="separate_free",
                    label=f"separate free-form (lights | materials; smoothness {ch_s:g}, "
                    f"stop {rs.best_iteration})",
                    parameters=2 * int(w.size),
                    params={
                        "smoothness": ch_s,
                        "stop": rs.best_iteration,
                        "iterations": rs.iterations,
                    },  # fmt: skip
                    filter=rs.filter,
                    wavelengths=None,
                    scores=_scores(sep_free, rs.params, splits),
                    tuned_s=time.perf_counter() - t0,
                )
            )
            say(f"PS{n} separate free: stop at {rs.best_iteration} of {rs.iterations}")
        if "free_learned_wavelengths" in knobs:
            t0 = time.perf_counter()
            wl = np.asarray(wlp["wavelengths"], float)
            kp = {k: float(v) for k, v in wlp.items() if k != "wavelengths"}
            w_wl = free_weights_from("mitchell", n, kp, wavelengths=wl)
            rw = tune_free(
                train_ev,
                {"weights": w_wl, "wavelengths": wl},
                valid_ev,
                patience=patience,
                **free_options,
            )
            out.append(
                KnobScore(
                    knob="free_learned_wavelengths",
                    label=f"free-form at the learned wavelengths (smoothness {ch_s:g}, "
                    f"stop {rw.best_iteration})",
                    parameters=int(w.size) + n - 2,
                    params={
                        "smoothness": ch_s,
                        "stop": rw.best_iteration,
                        "iterations": rw.iterations,
                    },  # fmt: skip
                    filter=rw.filter,
                    wavelengths=wl,
                    scores=_scores(free_rep, rw.params, splits),
                    tuned_s=time.perf_counter() - t0,
                )
            )
            say(f"PS{n} free at learned wavelengths: stop at {rw.best_iteration}")
    materials = {
        name: {s: int(np.shape(r)[0]) for s, r in split.materials.items()}
        for name, split in splits.items()
    }
    return HeldOutResult(
        samples=n,
        knobs=out,
        candidates=candidates,
        chosen=chosen,
        long_curve=long_curve,
        start_weights=w0,
        weights=w,
        materials=materials,
        wall_s=time.perf_counter() - t_all,
    )

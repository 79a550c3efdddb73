"""Plan a scene's spectral representation: screen, tune, and say what the renderer stores.

An application of the library's public API (no numerics of its own): the scene's lights
and materials (:func:`~._scene.read_scene`) are evaluated in the renderer's semantics (PS
``product="interpolants"``: Mitsuba 3 and pbrt-v4 integrate the linear interpolants at
traced wavelengths). Candidates are untuned — PS-N plain, RS, RE, CS, LIN (a basis fitted
to the scene, its basis counted in storage), MESE-n, SIGMOID-3 (the last two with dense
lights, all they offer) — and PS-N with a filter tuned for the scene
(:class:`~spectral_jax.solvers.Objective` with the registry's default bounds;
:data:`VARIANTS`). They are walked from the smallest storage up (untuned first at equal
storage) and the walk stops at the first that meets the budget, so nothing storing more
is evaluated or tuned; plain candidates go on until the cheapest plain one meeting the
budget is known (the storage saved is measured against it). Storage counts every stored
value of the scene: per light (81 when lights stay dense) and per material, plus LIN's
basis and learned wavelengths. Tuned and fitted candidates are scored on the spectra they
were fitted to (``in_sample``); :func:`holdout_check` scores them on materials they were
not fitted to. What compiles is what a plan waits for: each screened program runs once
(``Evaluator.delta_e_once``), and programs that hold a filter's domain check trace it into
a flag so that they reach the persistent compilation cache.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from collections.abc import Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..datasets import wavelengths as dense_wavelengths
from ..evaluation import (
    Evaluator,
    delta_e_from,
    resolve_illuminants,
    resolve_reflectances,
    summary_statistics,
)
from ..filters import collect_filter_violations
from ..representations import PointSampling, representation
from ..solvers import Objective, tune
from ._scene import Scene, SceneSpectrum, read_scene

#: Statistics a budget may bound.
PLAN_STATISTICS = ("mean", "q97_5", "max")
#: Untuned candidates screened first: (method, sizes).
SCREEN: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("PS", (4, 6, 8, 12, 16, 24, 32)),
    ("RS", (4, 6, 8, 12, 16, 24, 32)),
    ("RE", (8, 16)),
    ("CS", (5, 7, 9, 11)),
    ("LIN", (3, 4, 6, 8, 10)),
    ("MESE", (4, 6, 8, 12)),
    ("SIGMOID", (3,)),
)
#: Sizes of PS-N tried with a tuned filter, smallest first.
TUNE_SIZES = (4, 5, 6, 8, 10, 12, 14, 16, 20, 24, 32)
#: Tuned PS-N variants: name → (filter kind, weights, learned wavelengths). The first is
#: tuned at every size the walk reaches; the others only at a size where it came within
#: their :data:`VARIANT_FACTOR` × the budget (a screening rule, not a bound: a variant at
#: a size where the first is far off is not tuned; learned wavelengths gain most, so their
#: factor is the widest).
VARIANTS: dict[str, tuple[str, str, bool]] = {
    "mitchell": ("mitchell", "sampled", False),
    "mitchell+wavelengths": ("mitchell", "sampled", True),
    "lanczos": ("lanczos", "sampled", False),
    "mitchell/integrated": ("mitchell", "integrated", False),
}
VARIANT_FACTOR: dict[str, float] = {
    "mitchell+wavelengths": 3.0,
    "lanczos": 1.5,
    "mitchell/integrated": 1.5,
}
#: Box of learned wavelengths' logits (0: the uniform grid).
WAVELENGTH_LOGITS = (-4.0, 4.0)
#: Free parameters of each tuned kind.
FREE_OF = {"mitchell": ("radius", "b", "c"), "lanczos": ("radius", "tau")}
#: Methods that keep the lights dense whatever is asked.
DENSE_ONLY = ("MESE", "SIGMOID")
#: The objective's tail for each statistic (mean: none).
TAILS = {"mean": None, "q97_5": {"kind": "q97.5"}, "max": {"kind": "lse"}}
PLAIN = ("PS", "RS", "RE", "CS", "LIN")


@dataclasses.dataclass
class Trial:
    """One evaluated candidate: its label, the representation, params, ΔE (L, M), the
    storage (values over the whole scene) and whether its score is in-sample."""

    label: str
    method: str
    size: int
    rep: Any
    params: dict
    filter: dict | None
    delta_e: np.ndarray
    stored_total: float
    lights: str
    in_sample: bool
    tuned: bool = False
    note: str = ""

    @property
    def stats(self) -> dict:
        return summary_statistics(self.delta_e)


def _lights_of(method: str, lights: str) -> str:
    return "dense" if method in DENSE_ONLY else lights


def _parts(rep, lights_mode: str, light_arr, mat_arr) -> dict:
    """Stored values: mean per light, mean per material, and the shared basis (LIN)."""
    per_light = (
        81.0 if lights_mode == "dense" else float(np.mean(np.asarray(rep.stored_size(light_arr))))
    )
    return {
        "per_light": per_light,
        "per_material": float(np.mean(np.asarray(rep.stored_size(mat_arr)))),
        "basis": 81.0 * rep.n if rep.method == "LIN" else 0.0,
    }


def _storage(rep, lights_mode: str, light_arr, mat_arr) -> float:
    n_l = (
        81.0 * light_arr.shape[0]
        if lights_mode == "dense"
        else float(np.sum(np.asarray(rep.stored_size(light_arr))))
    )
    total = n_l + float(np.sum(np.asarray(rep.stored_size(mat_arr))))
    if rep.method == "LIN":
        total += 81.0 * rep.n  # the basis travels with the scene
    return total


def _options(method: str, lights: str) -> dict:
    opts: dict = {"lights": _lights_of(method, lights)}
    if method == "PS":
        opts["product"] = "interpolants"
    return opts


def _stored_sizes(rep, arr) -> np.ndarray:
    """Stored values per spectrum: ``n`` each (no program to compile) unless the method
    keeps spikes (its own count)."""
    if getattr(rep, "mask", None) is None:
        return np.full(arr.shape[0], float(rep.n))
    return np.asarray(rep.stored_size(arr), dtype=np.float64)


@dataclasses.dataclass
class Candidate:
    """A candidate before evaluation: what it is and what it would store."""

    label: str
    method: str
    size: int
    rep: Any
    lights: str
    stored_total: float
    tuned: bool
    variant: str | None = None


def _candidates(light_arr, mat_arr, lights: str, screen, tune_sizes, variants, skipped: list):
    out = []
    n_spectra = light_arr.shape[0] + mat_arr.shape[0]
    for method, sizes in screen:
        for n in sizes:
            if method == "LIN" and n > n_spectra:
                skipped.append((f"LIN{n}", f"needs {n} spectra to fit, the scene has {n_spectra}"))
                continue
            opts = _options(method, lights)
            rep = representation(method, n, **opts)
            total = _storage(rep, opts["lights"], light_arr, mat_arr)
            out.append(Candidate(rep.label, method, n, rep, opts["lights"], total, False))
    for n in tune_sizes:
        for name in variants:
            kind, weights, learned = VARIANTS[name]
            rep = representation(
                "PS", n, filter=kind, weights=weights, product="interpolants", lights=lights
            )
            # learned wavelengths travel with the scene: N positions
            total = _storage(rep, lights, light_arr, mat_arr) + (n if learned else 0)
            out.append(Candidate(f"PS{n}+{name}(tuned)", "PS", n, rep, lights, total, True, name))
    return out


def _evaluate(c: Candidate, light_arr, mat_arr) -> Trial:
    # each screened program runs once: compiled for a single call (less compile time)
    de = np.asarray(Evaluator(c.rep, light_arr, mat_arr).delta_e_once(), dtype=np.float64)
    return Trial(
        c.label,
        c.method,
        c.size,
        c.rep,
        {},
        None,
        de,
        c.stored_total,
        c.lights,
        in_sample=c.method in ("LIN",),
    )


def _flag(flags) -> Any:
    return jnp.any(jnp.stack([jnp.asarray(f) for f in flags])) if flags else jnp.asarray(False)


@functools.partial(jax.jit, static_argnums=(0, 1))
def _flagged_delta_e(rep, white: str, params, arrays):
    """ΔE00 and whether the filter is undefined at ``params``. The domain check is traced
    into a flag, not a runtime error: a program holding a runtime check is never written
    to the persistent compilation cache, so a rerun would compile it again."""
    with collect_filter_violations() as flags:
        d = delta_e_from(rep, white, params, arrays)
    return d, _flag(flags)


def _tuned_delta_e(ev, params: dict, label: str) -> np.ndarray:
    d, bad = _flagged_delta_e(ev.rep, ev.white, params, ev.arrays)
    if bool(bad):
        raise ValueError(f"{label}: the tuned filter is undefined at {params}")
    return np.asarray(d, dtype=np.float64)


def _tuned(c: Candidate, light_arr, mat_arr, statistic: str, steps: int, starts: int) -> Trial:
    kind, weights, learned = VARIANTS[c.variant]
    ev = Evaluator(c.rep, light_arr, mat_arr)
    free = (*FREE_OF[kind], *(("wavelengths",) if learned else ()))
    bounds = {"wavelengths": WAVELENGTH_LOGITS} if learned else None
    obj = Objective(ev, free, bounds=bounds, tail=TAILS[statistic])
    # scipy's L-BFGS-B runs on the objective's shared value-and-gradient program: no
    # solver loop of its own to compile
    res = tune(obj, "scipy-lbfgsb", starts=starts, max_steps=steps, record_path=False)
    params = obj.evaluator_params(res.theta)
    spec = dict(res.evaluated)
    spec.pop("wavelengths", None)
    filt = {"kind": kind, **spec}
    de = _tuned_delta_e(ev, params, c.label)
    note = "a tuned parameter ended on its bound" if res.on_bound else ""
    return Trial(
        c.label,
        "PS",
        c.size,
        c.rep,
        params,
        filt,
        de,
        c.stored_total,
        c.lights,
        in_sample=True,
        tuned=True,
        note=note,
    )


def _walk(cands, budget, statistic, run, skipped: list, first: str) -> tuple[list, Any, Any, list]:
    """Evaluate ``cands`` from the smallest storage up (untuned first at equal storage) and
    stop at the first that meets the budget; plain candidates go on until the cheapest
    plain one meeting it is known (the storage saved is measured against it). A tuned
    variant other than the first runs only where the first, at its size, came within
    its :data:`VARIANT_FACTOR` × the budget. Returns (evaluated trials, first fit, first plain
    fit, candidates not evaluated); ``skipped`` gets the variants screened out."""
    order = sorted(
        cands,
        key=lambda c: (c.stored_total, c.tuned, c.variant != first),
    )
    trials, passed = [], []
    lead: dict[int, Trial] = {}
    best = best_plain = None
    for c in order:
        needed = best is None or (best_plain is None and c.method in PLAIN and not c.tuned)
        if not needed:
            passed.append(c)
            continue
        if c.tuned and c.variant != first:
            ref = lead.get(c.size)
            value = None if ref is None else ref.stats[statistic]
            factor = VARIANT_FACTOR.get(c.variant, 1.0)
            if value is None or value > factor * budget:
                why = "was not tuned" if value is None else f"scored {value:.3f} >"
                skipped.append(
                    (
                        c.label,
                        f"PS{c.size}+{first}(tuned) {why} {factor:g} × the budget "
                        "(screening rule, not a bound)",
                    )
                )
                continue
        t = run(c)
        trials.append(t)
        if c.tuned and c.variant == first:
            lead[c.size] = t
        if t.stats[statistic] <= budget:
            if best is None:
                best = t
            if best_plain is None and t.method in PLAIN and not t.tuned:
                best_plain = t
    return trials, best, best_plain, passed


def _stored(trial: Trial, light_arr, mat_arr) -> tuple[tuple, tuple]:
    """(lights, materials) stored values and their 5 nm reconstructions."""
    rep = trial.rep
    p = trial.params or None
    dense = trial.lights == "dense"

    def encode(params, lights, mats):
        state = rep.bind(params, rep.prepare(lights, mats))
        mat_c = rep.encode_reflectances(mats, params, state)
        m_rec = rep.reconstruct(mat_c, state)
        if dense:
            return mat_c, m_rec, None, None
        light_c = rep.encode_illuminants(lights, params, state)
        rec = getattr(rep, "reconstruct_light", rep.reconstruct)
        return mat_c, m_rec, light_c, rec(light_c, state)

    # one compiled program instead of one per eager operation
    mat_c, m_rec, light_c, l_rec = jax.jit(encode)(p, jnp.asarray(light_arr), jnp.asarray(mat_arr))

    def rows(coeffs, recon):
        # one array per spectrum is what the method stores; a spiked method's pytree
        # (smooth part, spike nodes) reaches a renderer as its reconstruction
        leaves = jax.tree.leaves(coeffs)
        if len(leaves) == 1 and np.ndim(leaves[0]) == 2:
            return np.asarray(leaves[0], dtype=np.float64)
        return recon

    m_rec = np.asarray(m_rec, dtype=np.float64)
    mats = (rows(mat_c, m_rec), m_rec)
    if dense:
        lig = (np.asarray(light_arr, dtype=np.float64),) * 2
    else:
        l_rec = np.asarray(l_rec, dtype=np.float64)
        lig = (rows(light_c, l_rec), l_rec)
    return lig, mats


def _exact_weights(spectra: np.ndarray, values: np.ndarray) -> np.ndarray | None:
    """A (N, 81) matrix taking each dense spectrum (row of ``spectra``) to its row of
    ``values`` exactly (least-norm), or None where the spectra are too many or dependent."""
    w = values.T @ np.linalg.pinv(spectra.T)
    if np.max(np.abs(w @ spectra.T - values.T)) > 1e-9 * max(1.0, np.max(np.abs(values))):
        return None
    return w


def _stored_delta_e(chosen: Trial, light_arr, mat_arr, lights_st, mats_st) -> np.ndarray | None:
    """ΔE00 of a PS plan whose renderer is handed ``lights_st``/``mats_st`` (N samples each,
    at the plan's wavelengths) instead of the filter's own: the library's evaluator with a
    separate free filter per side whose weights give exactly those samples (the reference
    stays the scene's dense spectra). None where no such weights exist."""
    n = chosen.size
    w_l = None if chosen.lights == "dense" else _exact_weights(light_arr, lights_st)
    w_m = _exact_weights(mat_arr, mats_st)
    if w_m is None or (w_l is None and chosen.lights != "dense"):
        return None
    rep = dataclasses.replace(
        PointSampling.with_filters(n, None if w_l is None else "free", "free"),
        product="interpolants",
        lights=chosen.lights,
    )
    params = {"reflectances": {"weights": w_m}}
    if w_l is not None:
        params["illuminants"] = {"weights": w_l}
    wl = chosen.rep.sample_wavelengths(chosen.params or None)
    params["wavelengths"] = np.asarray(wl, dtype=np.float64)
    ev = Evaluator(rep, light_arr, mat_arr)
    return np.asarray(ev.delta_e_once(params), dtype=np.float64)


def constrained_variant(chosen: Trial, sc: Scene, light_arr, mat_arr, lig, mats) -> dict | None:
    """The plan's stored values made renderable everywhere: emission ≥ 0, reflectances in
    [0, 1] (clipped), with the ΔE00 this costs (evaluated, not estimated). None when the
    plan needs no change; ``{"offered": False, ...}`` where it cannot be evaluated."""
    l_st, m_st = lig[0], mats[0]
    light_ok = chosen.lights == "dense" or l_st.min() >= 0
    if light_ok and m_st.min() >= 0 and m_st.max() <= 1:
        return None
    if chosen.method != "PS":
        return {
            "offered": False,
            "reason": f"{chosen.method} stores coefficients or a reconstruction, not samples",
        }
    cl = l_st if chosen.lights == "dense" else np.maximum(l_st, 0.0)
    cm = np.clip(m_st, 0.0, 1.0)
    de = _stored_delta_e(chosen, light_arr, mat_arr, cl, cm)
    if de is None:
        return {"offered": False, "reason": "more spectra than 81 or dependent ones"}
    st, base = summary_statistics(de), chosen.stats
    return {
        "offered": True,
        "rule": "emission clipped at 0, reflectances clipped to [0, 1]",
        "predicted": {
            "mean": st["mean"],
            "q97_5": st["q97_5"],
            "max": st["max"],
            "pairs": _pairs(sc, de),
        },
        "cost": {k: st[k] - base[k] for k in ("mean", "q97_5", "max")},
        "stored": {
            "lights": {
                s.name: [float(x) for x in row] for s, row in zip(sc.lights, cl, strict=True)
            }
            if chosen.lights != "dense"
            else None,
            "materials": {
                s.name: [float(x) for x in row] for s, row in zip(sc.materials, cm, strict=True)
            },
        },
    }


def holdout_check(
    chosen: Trial, sc: Scene, light_arr, mat_arr, statistic: str, steps: int, starts: int
) -> dict:
    """What a new material may expect: the chosen candidate fitted (tuned, or its basis
    fitted) on every other material and scored on the rest, against its in-sample score
    on those same materials."""
    k = mat_arr.shape[0]
    fit_i, score_i = np.arange(0, k, 2), np.arange(1, k, 2)
    out: dict[str, Any] = {
        "split": "materials alternately: even positions fitted, odd positions scored",
        "fitted_on": [sc.materials[i].name for i in fit_i],
        "scored_on": [sc.materials[i].name for i in score_i],
    }
    if k < 2:
        return {**out, "offered": False, "reason": "the scene has one material"}
    if not chosen.in_sample:
        return {**out, "offered": False, "reason": f"{chosen.label} is not fitted to the scene"}
    fit_m, score_m = mat_arr[fit_i], mat_arr[score_i]
    if chosen.tuned:
        c = Candidate(
            chosen.label,
            "PS",
            chosen.size,
            chosen.rep,
            chosen.lights,
            chosen.stored_total,
            True,
            _variant_of(chosen.label),
        )
        half = _tuned(c, light_arr, fit_m, statistic, steps, starts)
        de = _tuned_delta_e(Evaluator(chosen.rep, light_arr, score_m), half.params, c.label)
        out["filter"] = half.filter
        if "wavelengths" in half.params:
            out["wavelengths"] = [float(x) for x in np.asarray(half.params["wavelengths"])]
    else:  # a fitted basis (LIN): fitted on the lights and the fitted materials
        ev = Evaluator(chosen.rep, light_arr, score_m)
        state = chosen.rep.prepare(jnp.asarray(light_arr), jnp.asarray(fit_m))
        ev = eqx.tree_at(lambda e: e.arrays.state, ev, state)
        de = np.asarray(ev.delta_e(), dtype=np.float64)
    held = summary_statistics(de)
    ins = summary_statistics(chosen.delta_e[:, score_i])
    return {
        **out,
        "offered": True,
        "held_out": {k2: held[k2] for k2 in ("mean", "q97_5", "max")},
        "in_sample_same_materials": {k2: ins[k2] for k2 in ("mean", "q97_5", "max")},
        "meets_budget_held_out": None,
    }


def _variant_of(label: str) -> str:
    return label.split("+", 1)[1].removesuffix("(tuned)")


def scene_with(scene: Scene | None, illuminants=None, reflectances=None) -> Scene:
    """``scene`` plus lights ``illuminants`` (names or an array, as ``choose`` takes them)
    and materials ``reflectances`` (a set name, a CSV path or an array); either alone makes
    a scene of its own with the other part from ``scene``."""
    lights = list(scene.lights) if scene is not None else []
    mats = list(scene.materials) if scene is not None else []
    if illuminants is not None:
        names, arr = resolve_illuminants(illuminants)
        lights += [
            SceneSpectrum(str(n), "light", f"--illuminants {n}", np.asarray(v, np.float64), "named")
            for n, v in zip(names, np.asarray(arr), strict=True)
        ]
    if reflectances is not None:
        names, arr = resolve_reflectances(reflectances)
        mats += [
            SceneSpectrum(
                str(n), "material", f"--reflectances {n}", np.asarray(v, np.float64), "set"
            )
            for n, v in zip(names, np.asarray(arr), strict=True)
        ]
    if not lights or not mats:
        raise ValueError("plan: need at least one light and one material (scene or options)")
    for group in (lights, mats):
        seen = set()
        for s in group:
            if s.name in seen:
                raise ValueError(f"{s.element}: name {s.name!r} is used twice")
            seen.add(s.name)
    path = scene.path if scene is not None else "(no scene file)"
    unused = scene.unused if scene is not None else ()
    trees = scene.trees if scene is not None else {}
    includes = scene.includes if scene is not None else {}
    return Scene(path, tuple(lights), tuple(mats), tuple(unused), trees, includes)


def plan(
    scene: str | os.PathLike | Scene | None,
    budget: float,
    statistic: str = "mean",
    lights: str = "sampled",
    screen: Sequence[tuple[str, Sequence[int]]] = SCREEN,
    tune_sizes: Sequence[int] = TUNE_SIZES,
    variants: Sequence[str] = tuple(VARIANTS),
    steps: int = 60,
    starts: int = 4,
    illuminants=None,
    reflectances=None,
    holdout: bool = False,
) -> dict:
    """The plan (SPEC §6 ``plan.json``) for ``scene`` (a Mitsuba 3 XML path, a read
    :class:`Scene` or None) under ``statistic`` of ΔE00 ≤ ``budget``; see the module
    docstring. ``illuminants``/``reflectances`` add lights and materials (:func:`scene_with`).
    ``holdout``: also fit the chosen candidate on half the materials and score it on the
    other half (:func:`holdout_check`). Raises ValueError for a bad scene or argument (one
    line naming it)."""
    if statistic not in PLAN_STATISTICS:
        raise ValueError(f"statistic {statistic!r}; valid: {', '.join(PLAN_STATISTICS)}")
    if isinstance(budget, bool) or not isinstance(budget, int | float) or not budget > 0:
        raise ValueError(f"budget must be a positive ΔE00, got {budget!r}")
    if lights not in ("sampled", "dense"):
        raise ValueError(f"lights {lights!r}; valid: sampled, dense")
    sc = scene if isinstance(scene, Scene) or scene is None else read_scene(scene)
    if sc is None or illuminants is not None or reflectances is not None:
        sc = scene_with(sc, illuminants, reflectances)
    light_arr, mat_arr = sc.light_array(), sc.material_array()
    skipped: list[tuple[str, str]] = []
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown or not variants:
        raise ValueError(f"variants {unknown or variants!r}; valid: {', '.join(VARIANTS)}")
    cands = _candidates(
        light_arr, mat_arr, lights, screen, sorted(tune_sizes), tuple(variants), skipped
    )

    def run(c: Candidate) -> Trial:
        if c.tuned:
            return _tuned(c, light_arr, mat_arr, statistic, steps, starts)
        return _evaluate(c, light_arr, mat_arr)

    trials, chosen, best_plain, passed = _walk(cands, budget, statistic, run, skipped, variants[0])
    tuned = [t for t in trials if t.tuned]
    trials = [t for t in trials if not t.tuned]
    not_evaluated = (
        {
            "reason": f"store at least the {chosen.stored_total:.0f} values of {chosen.label}, "
            "which meets the budget",
            "candidates": [c.label for c in passed],
        }
        if chosen is not None and passed
        else None
    )
    out = _plan_dict(
        sc, budget, statistic, lights, chosen, best_plain, trials, tuned, skipped, not_evaluated
    )
    if holdout and chosen is not None:
        h = holdout_check(chosen, sc, light_arr, mat_arr, statistic, steps, starts)
        if h["offered"]:
            h["meets_budget_held_out"] = bool(h["held_out"][statistic] <= budget)
        out["holdout"] = h
    return out


def _stored_form(t: Trial) -> str:
    """What ``stored`` holds: PS samples a renderer interpolates, a method's coefficients
    (it needs the method's decoder; ``reconstructed`` is the 5 nm table otherwise), or the
    reconstruction itself where the coefficients are not one array (CS/RE spikes)."""
    if t.method == "PS":
        return "samples"
    if t.method in ("CS", "RE"):
        return "reconstruction"
    return "coefficients"


def _pairs(sc: Scene, de: np.ndarray) -> list:
    return [
        [li.name, m.name, float(de[i, k])]
        for i, li in enumerate(sc.lights)
        for k, m in enumerate(sc.materials)
    ]


def _trial_row(t: Trial) -> dict:
    s = t.stats
    return {
        "label": t.label,
        "method": t.method,
        "size": t.size,
        "lights": t.lights,
        "stored_total": t.stored_total,
        "mean": s["mean"],
        "q97_5": s["q97_5"],
        "max": s["max"],
        "in_sample": t.in_sample,
        "tuned": t.tuned,
        **({"filter": t.filter} if t.filter else {}),
        **({"note": t.note} if t.note else {}),
    }


def _plan_dict(
    sc, budget, statistic, lights, chosen, best_plain, trials, tuned, skipped, not_evaluated
) -> dict:
    light_arr, mat_arr = sc.light_array(), sc.material_array()
    out: dict[str, Any] = {
        "scene": sc.path,
        "budget": {"statistic": statistic, "value": float(budget)},
        "lights_requested": lights,
        "unused": list(sc.unused),
        "candidates": [_trial_row(t) for t in [*trials, *tuned]],
        "skipped": [{"candidate": a, "reason": b} for a, b in skipped],
        "not_evaluated": not_evaluated,
        "grid_nm": [float(x) for x in dense_wavelengths()],
    }
    if chosen is None:
        out.update(
            method=None,
            size=None,
            lights=lights,
            product=None,
            wavelengths=None,
            filter=None,
            warp=None,
            stored=None,
            predicted=None,
            in_sample=None,
            negative_samples=None,
            constrained=None,
            storage=None,
        )
        return out
    rep = chosen.rep
    (l_st, l_rec), (m_st, m_rec) = _stored(chosen, light_arr, mat_arr)
    stats = chosen.stats
    wl = (
        [float(x) for x in np.asarray(rep.sample_wavelengths(chosen.params or None))]
        if chosen.method == "PS"
        else None
    )
    stored = {
        "lights": {
            s.name: {"stored": [float(x) for x in st], "reconstructed": [float(x) for x in rc]}
            for s, st, rc in zip(sc.lights, l_st, l_rec, strict=True)
        },
        "materials": {
            s.name: {"stored": [float(x) for x in st], "reconstructed": [float(x) for x in rc]}
            for s, st, rc in zip(sc.materials, m_st, m_rec, strict=True)
        },
    }
    # what a renderer is handed: PS samples, else the 5 nm reconstruction
    given = (l_st, m_st) if chosen.method == "PS" else (l_rec, m_rec)
    negative = []
    for role, names, st in (("light", sc.lights, given[0]), ("material", sc.materials, given[1])):
        for s, row in zip(names, st, strict=True):
            if row.min() < 0:
                negative.append({"role": role, "name": s.name, "min": float(row.min())})

    constrained = constrained_variant(
        chosen, sc, light_arr, mat_arr, (given[0], None), (given[1], None)
    )

    def parts(t):
        out = _parts(t.rep, t.lights, light_arr, mat_arr)
        if t.tuned and "wavelengths" in (t.params or {}):
            out["wavelengths"] = float(t.size)  # learned: stored once for the scene
        return out

    out.update(
        method=chosen.method,
        size=chosen.size,
        label=chosen.label,
        lights=chosen.lights,
        product="interpolants" if chosen.method == "PS" else None,
        wavelengths=wl,
        filter=chosen.filter,
        warp=None,
        stored=stored,
        stored_form=_stored_form(chosen),
        predicted={
            "mean": stats["mean"],
            "q97_5": stats["q97_5"],
            "max": stats["max"],
            "pairs": _pairs(sc, chosen.delta_e),
        },
        in_sample=chosen.in_sample,
        negative_samples=negative,
        constrained=constrained,
        storage={
            "chosen": chosen.stored_total,
            "chosen_parts": parts(chosen),
            "cheapest_plain_parts": None if best_plain is None else parts(best_plain),
            "cheapest_plain": None if best_plain is None else best_plain.label,
            "cheapest_plain_stored": None if best_plain is None else best_plain.stored_total,
            "saved": None if best_plain is None else best_plain.stored_total - chosen.stored_total,
        },
    )
    return out

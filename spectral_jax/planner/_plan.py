"""Plan a scene's spectral representation: screen, tune, and say what the renderer stores.

An application of the library's public API (no numerics of its own): the scene's lights
and materials (:func:`~._scene.read_scene`) are evaluated in the renderer's semantics (PS
``product="interpolants"``: Mitsuba 3 and pbrt-v4 integrate the linear interpolants at
traced wavelengths). Candidates are untuned — PS-N plain, RS, RE, CS, LIN (a basis fitted
to the scene, its basis counted in storage), MESE-n, SIGMOID-3 (the last two with dense
lights, all they offer) — and the tuned :data:`VARIANTS`: PS-N with a filter tuned for the
scene (:class:`~spectral_jax.solvers.Objective` with the registry's default bounds), with
learned wavelengths, with a learned (N, 81) prefilter
(:func:`~spectral_jax.solvers.tune_free`, from the tuned lead kernel), and MESE-n with a
learned warp. They are walked from the smallest storage up (untuned first at equal
storage) and the walk stops at the first that meets the budget, so nothing storing more
is evaluated or tuned; plain candidates go on until the cheapest plain one meeting the
budget is known (the storage saved is measured against it). Storage counts every stored
value of the scene: per light (81 when lights stay dense) and per material, plus LIN's
basis, learned wavelengths and a warp's phases (a learned prefilter is applied on import,
not stored). Tuned and fitted candidates are scored on the spectra they were fitted to
(``in_sample``); :func:`holdout_check` scores them on materials they were not fitted to.
What compiles is what a plan waits for: each program is kept as an executable
(:mod:`._programs`) that a rerun loads without tracing, and programs that hold a filter's
domain check trace it into a flag (a runtime check could not be stored).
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
from ..filters import FREE, collect_filter_violations, free_weights_from
from ..representations import PointSampling, representation
from ..solvers import VG_OPTIONS, Objective, tune, tune_free, value_and_grad_executable
from ._programs import stored_program
from ._scene import Scene, SceneSpectrum, read_scene

#: Statistics a budget may bound.
PLAN_STATISTICS = ("mean", "q97_5", "max")
#: Untuned candidates screened first: (method, sizes).
SCREEN: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("PS", (4, 6, 8, 12, 16, 24, 32)),
    ("RS", (4, 6, 8, 12, 16, 24, 32)),
    ("RE", (8, 16)),
    ("CS", (5, 7, 9, 11, 13, 15, 21)),
    ("LIN", (3, 4, 6, 8, 10)),
    ("MESE", (4, 6, 8, 12)),
    ("SIGMOID", (3,)),
)
#: Sizes of PS-N tried with a tuned filter, smallest first.
TUNE_SIZES = (4, 5, 6, 8, 10, 12, 14, 16, 20, 24, 32)


@dataclasses.dataclass(frozen=True)
class Variant:
    """A tuned candidate kind. ``method`` PS: ``filter`` is the kernel tuned (``"free"``:
    the learned (N, 81) prefilter, :func:`~spectral_jax.solvers.tune_free`, started from
    the lead's tuned kernel at its size), ``weights`` its weights, ``wavelengths`` learned
    positions too. ``method`` MESE: the warp is learned (``filter`` None). ``factor``: a
    variant other than the lead is tuned only where its gate — the lead (the first variant
    asked for) at this size for PS, the untuned MESE-n for the warp — came within
    ``factor`` × the budget (a screening rule, not a bound). ``starts``: solver starts
    (the learned prefilter has one: its start is the tuned kernel)."""

    method: str
    filter: str | None
    weights: str = "sampled"
    wavelengths: bool = False
    factor: float = 1.0
    starts: int = 4


#: Tuned variants by name; the first asked for is the lead (tuned at every size reached).
VARIANTS: dict[str, Variant] = {
    "mitchell": Variant("PS", "mitchell"),
    "mitchell+wavelengths": Variant("PS", "mitchell", wavelengths=True, factor=3.0),
    "lanczos": Variant("PS", "lanczos", factor=1.5),
    "mitchell/integrated": Variant("PS", "mitchell", "integrated", factor=1.5),
    "free": Variant("PS", "free", factor=3.0, starts=1),
    "warp": Variant("MESE", None, factor=3.0),
}
#: Each variant's screening factor (:attr:`Variant.factor`).
VARIANT_FACTOR: dict[str, float] = {k: v.factor for k, v in VARIANTS.items()}
#: L-BFGS steps of the learned prefilter (its start is already a tuned kernel).
FREE_STEPS = 100
#: Box of learned wavelengths' logits (0: the uniform grid).
WAVELENGTH_LOGITS = (-4.0, 4.0)
#: Free parameters of each tuned kind.
FREE_OF = {"mitchell": ("radius", "b", "c"), "lanczos": ("radius", "tau")}
#: MESE's learned warp: the objective's free name and the phases a plan stores.
WARP_FREE = ("warp",)
WARP_VALUES = 9
#: Box of the warp's logits (0: the linear warp), as the study's learned-warp entries.
WARP_LOGITS_BOX = (-8.0, 8.0)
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
    variant: str | None = None
    warp: list | None = None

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
    mese_sizes = ()
    for method, sizes in screen:
        for n in sizes:
            if method == "LIN" and n > n_spectra:
                skipped.append((f"LIN{n}", f"needs {n} spectra to fit, the scene has {n_spectra}"))
                continue
            opts = _options(method, lights)
            rep = representation(method, n, **opts)
            total = _storage(rep, opts["lights"], light_arr, mat_arr)
            out.append(Candidate(rep.label, method, n, rep, opts["lights"], total, False))
        if method == "MESE":
            mese_sizes = tuple(sizes)
    for name in variants:
        v = VARIANTS[name]
        if v.method == "MESE":
            for n in mese_sizes:
                rep = representation("MESE", n, lights="dense")
                # the warp's phases travel with the scene
                total = _storage(rep, "dense", light_arr, mat_arr) + WARP_VALUES
                label = f"MESE{n}+warp(tuned)"
                out.append(Candidate(label, "MESE", n, rep, "dense", total, True, name))
            continue
        for n in tune_sizes:
            rep = representation(
                "PS", n, filter=v.filter, weights=v.weights, product="interpolants", lights=lights
            )
            # learned wavelengths travel with the scene: N positions
            total = _storage(rep, lights, light_arr, mat_arr) + (n if v.wavelengths else 0)
            out.append(Candidate(f"PS{n}+{name}(tuned)", "PS", n, rep, lights, total, True, name))
    # the walk takes candidates of equal storage in this order: PS sizes before MESE
    return sorted(out, key=lambda c: (c.tuned, c.method != "PS", c.size))


def _evaluate(c: Candidate, light_arr, mat_arr) -> Trial:
    de = _delta_e(Evaluator(c.rep, light_arr, mat_arr), {}, c.label)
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


#: XLA options of the ΔE programs on CPU: each runs once or twice, so compiling it is what
#: counts (the evaluator's single-set programs make the same trade).
_ONCE_OPTIONS = {"xla_backend_optimization_level": 0}


def _delta_e(ev, params: dict, label: str) -> np.ndarray:
    """ΔE00 (I, K) of ``ev`` at ``params`` from a stored program (:mod:`._programs`)."""
    args = (params, ev.arrays)
    options = _ONCE_OPTIONS if jax.default_backend() == "cpu" else None
    exe = stored_program(
        "delta_e",
        (ev.rep, ev.white),
        lambda: _flagged_delta_e.lower(ev.rep, ev.white, *args).compile(options),
        args,
        options,
    )
    d, bad = exe(*args)
    if bool(bad):
        raise ValueError(f"{label}: the tuned filter is undefined at {params}")
    return np.asarray(d, dtype=np.float64)


class _StoredObjective(Objective):
    """:class:`~spectral_jax.solvers.Objective` whose shared value-and-gradient program
    comes from the plan's store (:mod:`._programs`): a warm plan neither traces nor lowers
    it. The solver, its counts and its results are the objective's own."""

    def _stored_vg(self, theta):
        # one executable per objective (theta's shape is fixed): looked up once, not per call
        exe = self.memo.get("stored_vg")
        if exe is None:
            exe = self.memo["stored_vg"] = stored_program(
                "value_and_grad",
                self.static,
                lambda: value_and_grad_executable(self.static, theta, self.data),
                (theta, self.data),
                VG_OPTIONS if jax.default_backend() == "cpu" else None,
            )
        return exe

    def value_and_grad(self, theta) -> tuple[float, np.ndarray]:
        self.counts["value"] += 1
        self.counts["gradient"] += 1
        theta = jnp.asarray(theta, float)
        (v, _), g = self._stored_vg(theta)(theta, self.data)
        return float(v), np.asarray(g)

    def mean(self, theta) -> float:
        theta = jnp.asarray(theta, float)
        (_, m), _ = self._stored_vg(theta)(theta, self.data)
        return float(m)

    def compile_value_and_grad(self) -> float:
        import time

        t0 = time.perf_counter()
        self._stored_vg(jnp.asarray(self.lower, float))
        return time.perf_counter() - t0


def _tuned(
    c: Candidate,
    light_arr,
    mat_arr,
    statistic: str,
    steps: int,
    starts: int | None,
    start_from: Trial | None = None,
) -> Trial:
    """Tune candidate ``c`` on these lights and materials. ``starts`` None: the variant's
    own (:attr:`Variant.starts`). A learned prefilter starts from ``start_from``'s kernel
    (the lead tuned at this size)."""
    v = VARIANTS[c.variant]
    ev = Evaluator(c.rep, light_arr, mat_arr)
    tail = TAILS[statistic]
    n_starts = v.starts if starts is None else int(starts)
    note, warp = "", None
    if v.filter == FREE:
        if start_from is None or start_from.filter is None:
            raise ValueError(f"{c.label}: a learned prefilter starts from a tuned kernel")
        kernel = {k: x for k, x in start_from.filter.items() if k not in ("kind", "weights")}
        w0 = free_weights_from(
            start_from.filter["kind"],
            c.size,
            kernel,
            weights=VARIANTS[start_from.variant].weights,
        )
        res = tune_free(ev, {"weights": w0}, tail=tail, max_steps=FREE_STEPS)
        params = {"weights": np.asarray(res.params["weights"], dtype=np.float64)}
        filt = {"kind": FREE, "weights": [[float(x) for x in row] for row in params["weights"]]}
        note = f"learned from {start_from.label}'s kernel ({res.iterations} L-BFGS steps)"
    else:
        if v.method == "MESE":
            free, bounds = WARP_FREE, {"warp": WARP_LOGITS_BOX}
        else:
            free = (*FREE_OF[v.filter], *(("wavelengths",) if v.wavelengths else ()))
            bounds = {"wavelengths": WAVELENGTH_LOGITS} if v.wavelengths else None
        obj = _StoredObjective(ev, free, bounds=bounds, tail=tail)
        # scipy's L-BFGS-B runs on the objective's shared value-and-gradient program: no
        # solver loop of its own to compile
        res = tune(obj, "scipy-lbfgsb", starts=n_starts, max_steps=steps, record_path=False)
        params = obj.evaluator_params(res.theta)
        if v.method == "MESE":
            filt, warp = None, [float(x) for x in np.asarray(params["warp"])]
        else:
            spec = dict(res.evaluated)
            spec.pop("wavelengths", None)
            filt = {"kind": v.filter, **spec}
        note = "a tuned parameter ended on its bound" if res.on_bound else ""
    de = _delta_e(ev, params, c.label)
    return Trial(
        c.label,
        c.method,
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
        variant=c.variant,
        warp=warp,
    )


def _walk(cands, budget, statistic, run, skipped: list, first: str) -> tuple[list, Any, Any, list]:
    """Evaluate ``cands`` from the smallest storage up (untuned first at equal storage) and
    stop at the first that meets the budget; plain candidates go on until the cheapest
    plain one meeting it is known (the storage saved is measured against it). A tuned
    variant other than the lead ``first`` runs only where its gate (:class:`Variant`)
    came within its factor × the budget. ``run(candidate, gate trial)`` evaluates one.
    Returns (evaluated trials, first fit, first plain fit, candidates not evaluated);
    ``skipped`` gets the variants screened out."""
    order = sorted(
        cands,
        key=lambda c: (c.stored_total, c.tuned, c.variant != first),
    )
    trials, passed = [], []
    lead: dict[int, Trial] = {}
    plain_mese: dict[int, Trial] = {}
    best = best_plain = None
    for c in order:
        needed = best is None or (best_plain is None and c.method in PLAIN and not c.tuned)
        if not needed:
            passed.append(c)
            continue
        gate = None
        if c.tuned and c.variant != first:
            v = VARIANTS[c.variant]
            if v.method == "MESE":
                gate, gate_label = plain_mese.get(c.size), f"MESE{c.size}"
            else:
                gate, gate_label = lead.get(c.size), f"PS{c.size}+{first}(tuned)"
            value = None if gate is None else gate.stats[statistic]
            if value is None or value > v.factor * budget:
                why = "was not evaluated" if value is None else f"scored {value:.3f} >"
                skipped.append(
                    (
                        c.label,
                        f"{gate_label} {why} {v.factor:g} × the budget "
                        "(screening rule, not a bound)",
                    )
                )
                continue
        t = run(c, gate)
        trials.append(t)
        if c.tuned and c.variant == first:
            lead[c.size] = t
        if c.method == "MESE" and not c.tuned:
            plain_mese[c.size] = t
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
    args = (p, jnp.asarray(light_arr), jnp.asarray(mat_arr))
    exe = stored_program(
        "encode", (rep, dense), lambda: jax.jit(encode).lower(*args).compile(), args
    )
    mat_c, m_rec, light_c, l_rec = exe(*args)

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
    return _delta_e(ev, params, "the constrained variant")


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
    chosen: Trial,
    sc: Scene,
    light_arr,
    mat_arr,
    statistic: str,
    steps: int,
    starts: int | None,
    lead: str = "mitchell",
) -> dict:
    """What a new material may expect: the chosen candidate fitted (tuned, or its basis
    fitted) on every other material and scored on the rest, against its in-sample score
    on those same materials. A learned prefilter starts from the ``lead`` variant tuned on
    the fitted materials too: nothing of the scored ones reaches it."""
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
            chosen.method,
            chosen.size,
            chosen.rep,
            chosen.lights,
            chosen.stored_total,
            True,
            chosen.variant,
        )
        gate = None
        if VARIANTS[chosen.variant].filter == FREE:
            g = VARIANTS[lead]
            rep = representation(
                "PS",
                chosen.size,
                filter=g.filter,
                weights=g.weights,
                product="interpolants",
                lights=chosen.lights,
            )
            lc = Candidate(
                f"PS{chosen.size}+{lead}(tuned)",
                "PS",
                chosen.size,
                rep,
                chosen.lights,
                chosen.stored_total,
                True,
                lead,
            )
            gate = _tuned(lc, light_arr, fit_m, statistic, steps, starts)
        half = _tuned(c, light_arr, fit_m, statistic, steps, starts, gate)
        de = _delta_e(Evaluator(chosen.rep, light_arr, score_m), half.params, c.label)
        out["filter"] = half.filter
        if half.warp is not None:
            out["warp"] = half.warp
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
    starts: int | None = None,
    illuminants=None,
    reflectances=None,
    holdout: bool = False,
) -> dict:
    """The plan (SPEC §6 ``plan.json``) for ``scene`` (a Mitsuba 3 XML path, a read
    :class:`Scene` or None) under ``statistic`` of ΔE00 ≤ ``budget``; see the module
    docstring. ``illuminants``/``reflectances`` add lights and materials (:func:`scene_with`).
    ``holdout``: also fit the chosen candidate on half the materials and score it on the
    other half (:func:`holdout_check`). ``variants``: the tuned kinds tried, the first the
    lead (a PS kernel); ``steps``/``starts``: the solver's iterations and starts per tune
    (``starts`` None: each variant's own, :attr:`Variant.starts`). Raises ValueError for a
    bad scene or argument (one line naming it)."""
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
    lead = VARIANTS[variants[0]]
    if lead.method != "PS" or lead.filter == FREE:
        leads = [k for k, v in VARIANTS.items() if v.method == "PS" and v.filter != FREE]
        raise ValueError(
            f"variants: the first ({variants[0]!r}) leads and must tune a PS kernel; "
            f"valid leads: {', '.join(leads)}"
        )
    if starts is not None and (isinstance(starts, bool) or int(starts) < 1):
        raise ValueError(f"starts must be None or ≥ 1, got {starts!r}")
    cands = _candidates(
        light_arr, mat_arr, lights, screen, sorted(tune_sizes), tuple(variants), skipped
    )

    def run(c: Candidate, gate: Trial | None) -> Trial:
        if c.tuned:
            return _tuned(c, light_arr, mat_arr, statistic, steps, starts, gate)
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
        h = holdout_check(chosen, sc, light_arr, mat_arr, statistic, steps, starts, variants[0])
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
        **({"warp": t.warp} if t.warp else {}),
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
        if t.warp is not None:
            out["warp"] = float(len(t.warp))  # MESE's learned phases, once for the scene
        return out

    out.update(
        method=chosen.method,
        size=chosen.size,
        label=chosen.label,
        lights=chosen.lights,
        product="interpolants" if chosen.method == "PS" else None,
        wavelengths=wl,
        filter=chosen.filter,
        warp=chosen.warp,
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

"""The measurements of ``make bench``, one function per report section (see the package
doc). Each returns a JSON-able dict; :mod:`benchmarks.bench` runs them and
:mod:`benchmarks.report` writes them out. Only spectral_jax's public names are used.
"""

from __future__ import annotations

import os
import platform
import re
import resource
import time
from collections.abc import Callable
from typing import Any

import colour
import jax
import jax.numpy as jnp
import numpy as np

from spectral_jax.colorimetry import ciede2000, xyz_to_lab
from spectral_jax.datasets import MixtureTexture, cmfs, reflectances
from spectral_jax.evaluation import (
    Evaluator,
    delta_e_chunked,
    delta_e_from,
    resolve_illuminants,
)
from spectral_jax.filters import MAX_RADIUS, kernel_offsets
from spectral_jax.representations import representation
from spectral_jax.representations.point import fold_xyz, reconstruction_xyz
from spectral_jax.solvers import Objective, grid_search

GROUPS = {"NF": ["A", "B", "C"], "F": ["FL2", "FL7", "FL11"]}
#: The reference scenario of sections 1–3.
REFERENCE = {"radius": 2.5, "b": -1.0, "c": 0.5}
TRANSCENDENTALS = (
    "atan2",
    "sine",
    "cosine",
    "exponential",
    "log",
    "sqrt",
    "rsqrt",
    "cbrt",
    "divide",
    "power",
)


def _best_time(fn: Callable[[], Any], repeats: int) -> float:
    """Best wall time of ``repeats`` calls (after the caller's warm-up)."""
    best = float("inf")
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        _block(fn())
        best = min(best, time.perf_counter() - t0)
    return best


def _block(x):
    return jax.block_until_ready(x)


def machine() -> dict:
    try:
        load = os.getloadavg()
    except OSError:
        load = (float("nan"),) * 3
    return {
        "device": str(jax.devices()[0]),
        "platform": jax.default_backend(),
        "local_devices": jax.local_device_count(),
        "cpu_count": os.cpu_count(),
        "loadavg_1_5_15": [round(v, 2) for v in load],
        "machine": platform.machine(),
        "python": platform.python_version(),
        "jax": jax.__version__,
    }


# ----------------------------------------------------------------------------------------
# 1. numpy / colour-science way
# ----------------------------------------------------------------------------------------


def _numpy_mitchell_matrix(n: int, radius: float, b: float, c: float) -> np.ndarray:
    """The (n, 81) PS-n Mitchell weights, in numpy (edge ``zero``, sampled weights)."""
    x, inside = kernel_offsets(n, float(MAX_RADIUS))
    t = np.abs(2.0 * x / radius)
    t2, t3 = t * t, t * t * t
    near = (12 - 9 * b - 6 * c) * t3 + (-18 + 12 * b + 6 * c) * t2 + (6 - 2 * b)
    far = (-b - 6 * c) * t3 + (6 * b + 30 * c) * t2 + (-12 * b - 48 * c) * t + (8 * b + 24 * c)
    k = np.where(t < 1, near, np.where(t < 2, far, 0.0)) / 6
    return k[:, inside] / k.sum(axis=1, keepdims=True)


class NumpyWay:
    """ΔE00 (I, K) of PS-n + Mitchell with numpy and colour-science, data prepared once."""

    def __init__(self, illuminants: np.ndarray, reflectances: np.ndarray, n: int = 16):
        self.n = n
        self.S = np.asarray(illuminants, float)
        self.R = np.asarray(reflectances, float)
        c = cmfs()
        self.k = 100.0 / (self.S @ c[:, 1])
        self.white = self.k[:, None] * (self.S @ c)  # (I, 3), Y = 100
        xyz = self.k[:, None, None] * ((self.S[:, None, :] * self.R[None]) @ c)
        self.xy = colour.XYZ_to_xy(self.white / 100.0)[:, None, :]
        self.lab_ref = colour.XYZ_to_Lab(xyz / 100.0, self.xy)
        self.recon = reconstruction_xyz(n)

    def __call__(self, radius: float, b: float, c: float) -> np.ndarray:
        w = _numpy_mitchell_matrix(self.n, radius, b, c)
        s, r = self.S @ w.T, self.R @ w.T
        xyz = self.k[:, None, None] * ((s[:, None, :] * r[None]) @ self.recon)
        lab = colour.XYZ_to_Lab(xyz / 100.0, self.xy)
        return colour.delta_E(self.lab_ref, lab, method="CIE 2000")


def _params(p: int, dtype, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    return {
        "radius": jnp.asarray(rng.uniform(1.5, 4.0, p), dtype),
        "b": jnp.asarray(rng.uniform(-2.0, 2.0, p), dtype),
        "c": jnp.asarray(rng.uniform(-1.5, 1.5, p), dtype),
    }


def compare_numpy(refl, ill, sizes: dict) -> dict:
    """Section 1 and 2: numpy way vs JAX f64/f32, and the f32–f64 gap."""
    rep = representation("PS", 16, filter="mitchell")
    ref = NumpyWay(ill, refl)
    ref(**REFERENCE)  # warm (imports, caches)
    t_np = _best_time(lambda: ref(**REFERENCE), sizes["np_repeats"])
    out: dict[str, Any] = {"K": int(refl.shape[0]), "I": int(ill.shape[0]), "numpy_s_per_set": t_np}
    p = sizes["P"]
    means, pairs = {}, {}
    for name, dtype in (("f64", jnp.float64), ("f32", jnp.float32)):
        ev = Evaluator(rep, jnp.asarray(ill, dtype), jnp.asarray(refl, dtype))
        params = _params(p, dtype)
        t0 = time.perf_counter()
        _block(ev.batch(params, chunk=64))
        first = time.perf_counter() - t0
        steady = _best_time(lambda ev=ev, params=params: ev.batch(params, chunk=64), 3)
        out[name] = {
            "first_call_s": first,
            "steady_s_per_set": steady / p,
            "ratio_vs_numpy": t_np / (steady / p),
            "compile_s_estimate": max(0.0, first - steady),
        }
        means[name] = np.asarray(ev.batch(params, chunk=64), np.float64)
        pairs[name] = np.asarray(ev.batch(params, chunk=64, reduce=None), np.float64)
        if name == "f64":
            de = pairs[name][0]
            first_set = {k: float(v[0]) for k, v in params.items()}
            out["max_abs_diff_vs_numpy"] = float(np.abs(de - ref(**first_set)).max())
    out["f32_f64"] = {
        "parameter_sets": p,
        "max_gap_mean": float(np.abs(means["f32"] - means["f64"]).max()),
        "max_gap_pair": float(np.abs(pairs["f32"] - pairs["f64"]).max()),
        "pairs_checked": int(pairs["f64"].size),
        "speedup_f32": out["f64"]["steady_s_per_set"] / out["f32"]["steady_s_per_set"],
    }
    return out


# ----------------------------------------------------------------------------------------
# 3. per-stage time and the transcendental bound
# ----------------------------------------------------------------------------------------


def _unit_costs(dtype, n: int = 1 << 14, terms: int = 16) -> dict[str, float]:
    """Seconds per element of each elementwise operation, measured here (XLA, jit).

    Compute-bound by design: a cache-resident array (``n`` elements) and ``terms``
    independent applications per element (``Σ_j op(x + j·10⁻³)``), minus the same sum
    without the operation — so memory traffic and the adds cancel instead of hiding the
    operation's own cost.
    """
    x = jnp.asarray(np.random.default_rng(0).uniform(0.1, 2.0, n), dtype)
    y = x[::-1]
    ops = {
        "atan2": jnp.arctan2,
        "sine": lambda a, b: jnp.sin(a),
        "cosine": lambda a, b: jnp.cos(a),
        "exponential": lambda a, b: jnp.exp(a),
        "log": lambda a, b: jnp.log(a),
        "sqrt": lambda a, b: jnp.sqrt(a),
        "rsqrt": lambda a, b: jax.lax.rsqrt(a),
        "cbrt": lambda a, b: jnp.cbrt(a),
        "divide": jnp.divide,
        "power": jnp.power,
        "none": lambda a, b: a,
    }

    def summed(op):
        def f(x, y):
            return sum(op(x + 1e-3 * j, y) for j in range(terms))

        return jax.jit(f)

    cost = {}
    for name, op in ops.items():
        g = summed(op)
        _block(g(x, y))
        cost[name] = _best_time(lambda g=g: g(x, y), 20) / (n * terms)
    base = cost.pop("none")
    return {k: max(v - base, 0.0) for k, v in cost.items()}


def hlo_transcendentals(compiled_text: str) -> dict[str, int]:
    """Elements computed per transcendental / division op in an optimised HLO module."""
    pat = re.compile(r"= (?:f64|f32)\[([\d,]*)\][^ ]* (" + "|".join(TRANSCENDENTALS) + r")\(")
    counts: dict[str, int] = {}
    for line in compiled_text.splitlines():
        m = pat.search(line)
        if m:
            dims = [int(d) for d in m.group(1).split(",") if d]
            counts[m.group(2)] = counts.get(m.group(2), 0) + int(np.prod(dims) if dims else 1)
    return counts


def _stages_one(refl, ill, sizes: dict, dtype) -> dict:
    rep = representation("PS", 16, filter="mitchell")
    ev = Evaluator(rep, jnp.asarray(ill, dtype), jnp.asarray(refl, dtype))
    p = sizes["P_stage"]
    params = _params(p, dtype)
    recon = jnp.asarray(reconstruction_xyz(16), dtype)

    def weights(q):
        return jax.vmap(lambda one: rep.sampling_matrix(one, dtype))(q)

    def xyz_of(w):  # the evaluator's folded form (PointSampling.folded_xyz), unscaled
        def one(a):
            ks = ev.k[:, None] * (ev.illuminants @ a.T)
            return jnp.moveaxis(fold_xyz(a, ks, recon, ev.reflectances), 0, -1)

        return jax.vmap(one)(w)

    def lab_of(xyz):
        return xyz_to_lab(xyz, ev.white_ref[None, :, None, :])

    def de_of(lab):
        return ciede2000(ev.lab_ref[None], lab)

    stage_names = ["filter weights", "encode + product + to-XYZ (R @ G)", "XYZ → Lab", "CIEDE2000"]
    x, times = params, {}
    for sname, f in zip(stage_names, (weights, xyz_of, lab_of, de_of), strict=True):
        f = jax.jit(f)
        y = _block(f(x))
        times[sname] = _best_time(lambda f=f, x=x: f(x), 3) / p
        x = y
    _block(ev.batch(params, chunk=64))
    full = _best_time(lambda: ev.batch(params, chunk=64), 3) / p
    one = {k: v[0] for k, v in params.items()}
    text = (
        jax.jit(lambda q, a: delta_e_from(rep, "reference", q, a))
        .lower(one, ev.arrays)
        .compile()
        .as_text()
    )
    counts = hlo_transcendentals(text)
    unit = _unit_costs(dtype)
    bound = sum(unit.get(op, 0.0) * n for op, n in counts.items())
    pairs = int(ill.shape[0] * refl.shape[0])
    return {
        "stages_s_per_set": times,
        "batch_s_per_set": full,
        "transcendentals_per_set": counts,
        "transcendentals_per_pair": {op: n / pairs for op, n in counts.items()},
        "unit_cost_ns": {op: v * 1e9 for op, v in unit.items()},
        "bound_s_per_set": bound,
        "fraction_of_bound": bound / full if full > 0 else float("nan"),
    }


def stages_and_bound(refl, ill, sizes: dict) -> dict:
    """Section 3: per-stage time of the batched pipeline and the transcendental bound."""
    out = {}
    for name in sizes["stage_dtypes"]:
        out[name] = _stages_one(
            refl, ill, sizes, jnp.dtype({"f64": "float64", "f32": "float32"}[name])
        )
    return out


# ----------------------------------------------------------------------------------------
# 4. scaling, memory; 5. sharding
# ----------------------------------------------------------------------------------------


def _mixed_spectra(refl: np.ndarray, k: int, seed: int = 0) -> np.ndarray:
    """``k`` spectra: the set itself, then random convex mixtures of pairs of its members."""
    if k <= refl.shape[0]:
        return refl[:k]
    rng = np.random.default_rng(seed)
    i, j = rng.integers(0, refl.shape[0], (2, k - refl.shape[0]))
    t = rng.uniform(0, 1, (k - refl.shape[0], 1))
    return np.concatenate([refl, t * refl[i] + (1 - t) * refl[j]])


def scaling(refl, ill, sizes: dict) -> dict:
    """Section 4: time per pair against K (PS16 Mitchell) and per set against N."""
    rep = representation("PS", 16, filter="mitchell")
    by_k = {}
    for k in sizes["K"]:
        spectra = _mixed_spectra(np.asarray(refl), k)
        ev = Evaluator(rep, jnp.asarray(ill), jnp.asarray(spectra))
        p = sizes["P_scale"]  # a whole block at every K (fewer sets would be padded to it)
        params = _params(p, jnp.float64)
        _block(ev.batch(params, chunk=min(64, p)))
        t = _best_time(lambda ev=ev, params=params, p=p: ev.batch(params, chunk=min(64, p)), 2)
        by_k[k] = t / p / (ill.shape[0] * k)
    by_n = {}
    for n in sizes["N"]:
        ev = Evaluator(representation("PS", n, filter="mitchell"), jnp.asarray(ill), refl)
        params = _params(sizes["P_scale"], jnp.float64)
        _block(ev.batch(params))
        by_n[n] = _best_time(lambda ev=ev, params=params: ev.batch(params), 2) / len(params["b"])
    base = by_k[min(by_k)]
    return {
        "s_per_pair_by_K": by_k,
        "relative_per_pair_by_K": {k: v / base for k, v in by_k.items()},
        "s_per_set_by_N": by_n,
    }


def sharding_efficiency(refl, ill, sizes: dict) -> dict:
    """Section 5: Evaluator.batch on one device vs all local devices."""
    n = jax.local_device_count()
    if n == 1:
        return {"local_devices": 1}
    ev = Evaluator(representation("PS", 16, filter="mitchell"), jnp.asarray(ill), refl)
    params = _params(sizes["P"], jnp.float64)
    times = {}
    for d in (1, n):
        _block(ev.batch(params, devices=d))
        times[d] = _best_time(lambda d=d: ev.batch(params, devices=d), 3)
    same = bool(
        np.array_equal(np.asarray(ev.batch(params, devices=1)), np.asarray(ev.batch(params)))
    )
    return {
        "local_devices": n,
        "s_one_device": times[1],
        "s_all_devices": times[n],
        "speedup": times[1] / times[n],
        "efficiency": times[1] / (n * times[n]),
        "equal_to_one_device": same,
    }


# ----------------------------------------------------------------------------------------
# 7. a very large material set (chunked over K)
# ----------------------------------------------------------------------------------------


def _rss_mib() -> float:
    """Resident set size now (MiB; Linux /proc), NaN where unavailable."""
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            pages = int(fh.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return float("nan")


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class _TimedSource:
    """A sliceable source that adds the time spent making each slice to ``seconds``: the
    texture's own cost, taken off the evaluation's in the same run."""

    def __init__(self, source):
        self.source, self.seconds = source, 0.0

    def __len__(self) -> int:
        return len(self.source)

    def __getitem__(self, index):
        t0 = time.perf_counter()
        out = self.source[index]
        self.seconds += time.perf_counter() - t0
        return out


#: The scale section's representations: PS16 Mitchell (lights sampled) and MESE-8.
SCALE_METHODS = (("PS", 16, {"filter": "mitchell"}, REFERENCE), ("MESE", 8, {}, {}))


def scale(ill, sizes: dict) -> dict:
    """Section 7: K spectra of a synthetic hyperspectral texture (smooth mixtures of the
    built-in reflectances, made chunk by chunk) through ``delta_e_chunked``: per-pair cost
    against the same representation's ``Evaluator.delta_e`` at K = 342 (builtin), the
    texture's own making timed apart, peak and current RSS."""
    k_big, chunk = sizes["scale_K"], sizes["scale_chunk"]
    width = 1000 if k_big >= 1000 else k_big
    texture = MixtureTexture(-(-k_big // width), width, seed=0)
    n_ill = int(np.asarray(ill).shape[0])
    _, base = reflectances("builtin")
    out: dict[str, Any] = {
        "K": len(texture),
        "chunk": chunk,
        "dense_set_mib": len(texture) * 81 * 8 / 2**20,
        "methods": {},
    }
    for method, n, opts, params in SCALE_METHODS:
        if method not in sizes.get("scale_methods", ("PS", "MESE")):
            continue
        rep = representation(method, n, **opts)
        ev = Evaluator(rep, ill, base)
        _block(ev.delta_e(params))  # compiles
        small = []
        for _ in range(4 * sizes["repeats"]):
            t0 = time.perf_counter()
            _block(ev.delta_e(params))
            small.append(time.perf_counter() - t0)
        small_pair = min(small) / (n_ill * base.shape[0])
        small_median = float(np.median(small)) / (n_ill * base.shape[0])
        one = delta_e_chunked(rep, ill, base, params, chunk=chunk)  # compiles (342 padded)
        t_small = _best_time(
            lambda r=rep, p=params: delta_e_chunked(r, ill, base, p, chunk=chunk), 2
        )
        delta_e_chunked(rep, ill, texture[0:chunk], params, chunk=chunk)  # compiles
        rss0, peak0 = _rss_mib(), _peak_rss_mib()
        source, chunks = _TimedSource(texture), []
        t0 = time.perf_counter()
        de = delta_e_chunked(rep, ill, source, params, chunk=chunk, timings=chunks)
        big = time.perf_counter() - t0
        pairs = de.size
        out["texture_s"] = source.seconds
        big_pair = max(big - source.seconds, 0.0) / pairs
        full = [s / (n_ill * c) for s, c in chunks if c == chunk] or [big_pair]  # full ones
        chunk_pair, chunk_median = min(full), float(np.median(full))
        out["methods"][rep.label] = {
            "s_per_pair_K342_evaluator": small_pair,
            "s_per_pair_K342_chunked": t_small / (n_ill * base.shape[0]),
            "s_per_pair_big_with_texture": big / pairs,
            "s_per_pair_big": big_pair,
            "s_per_pair_big_best_chunk": chunk_pair,
            "s_per_pair_big_median_chunk": chunk_median,
            "s_per_pair_K342_evaluator_median": small_median,
            "ratio_vs_K342": chunk_pair / small_pair,
            "ratio_vs_K342_median": chunk_median / small_median,
            "ratio_vs_K342_whole": big_pair / small_pair,
            "wall_big_s": big,
            "mean": float(de.mean()),
            "q97_5": float(np.quantile(de, 0.975)),
            "chunked_equals_evaluator_K342": float(
                np.abs(one - np.asarray(ev.delta_e(params))).max()
            ),
            "rss_before_mib": rss0,
            "rss_after_mib": _rss_mib(),
            "peak_rss_before_mib": peak0,
            "peak_rss_after_mib": _peak_rss_mib(),
        }
        del de
    return out


# ----------------------------------------------------------------------------------------
# 6. frontier
# ----------------------------------------------------------------------------------------


def _tuned_mitchell(n: int, ill, refl, grid: dict) -> tuple[dict, float | None]:
    """Mitchell (radius, b, c) for PS-n by a float32 grid sweep + float64 refinement."""
    ev = Evaluator(representation("PS", n, filter="mitchell"), ill, refl)
    bounds = {k: (min(v[0], v[1]) - 1e-9, max(v[0], v[1]) + 1e-9) for k, v in grid.items()}
    obj = Objective(ev, ("radius", "b", "c"), bounds)
    r = grid_search(obj, grid=grid, sweep_dtype="float32")
    return dict(r.params), r.sweep_gap


def frontier(refl, sizes: dict) -> list[dict]:
    """Section 6: every method and size, NF and F: mean, q97.5 and time per pair."""
    rows = []
    for group, names in GROUPS.items():
        _, ill = resolve_illuminants(names)
        ill = jnp.asarray(ill)
        pairs = ill.shape[0] * refl.shape[0]
        for method, n in sizes["methods"]:
            variants = [(None, {})]
            if method == "PS" and sizes["grid"] is not None:
                params, gap = _tuned_mitchell(n, ill, refl, sizes["grid"])
                variants.append(("mitchell", {**params, "_gap": gap}))
            for kind, params in variants:
                rep = representation(method, n, **({"filter": kind} if kind else {}))
                ev = Evaluator(rep, ill, refl)
                p = {k: v for k, v in params.items() if not k.startswith("_")}
                d = np.asarray(_block(ev.delta_e(p)))
                t = _best_time(lambda ev=ev, p=p: ev.delta_e(p), sizes["repeats"]) / pairs
                label = rep.label + (" Mitchell (tuned)" if kind else "")
                rows.append(
                    {
                        "group": group,
                        "method": label,
                        "stored": n,
                        "mean": float(d.mean()),
                        "q97_5": float(np.quantile(d, 0.975)),
                        "s_per_pair": t,
                        "params": {k: round(float(v), 4) for k, v in p.items()},
                        "f32_sweep_gap": params.get("_gap"),
                    }
                )
    return rows

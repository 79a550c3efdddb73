"""PS-N as data (filters._resample.padded_geometry, Evaluator(pad_samples=True)): PS4…PS16
run one compiled program and give PS-N's own weights and ΔE to rounding."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spectral_jax.evaluation import Evaluator, resolve_illuminants
from spectral_jax.evaluation._evaluate import _delta_e_batch
from spectral_jax.filters import INDEXED, filter_defaults, min_radius
from spectral_jax.filters._kernels import KINDS, indexed_params
from spectral_jax.filters._resample import (
    SAMPLE_BUCKETS,
    collect_filter_violations,
    padded_geometry,
    resampling_matrix,
    sample_bucket,
)
from spectral_jax.representations import representation
from spectral_jax.representations.point import PaddedPointSampling


@functools.partial(jax.jit, static_argnames=("n", "edge"))
def _own(n, edge, radius, index, shape):
    return resampling_matrix(INDEXED, n, radius, edge, kind_index=index, shape=shape)


@functools.partial(jax.jit, static_argnames=("hi", "edge"))
def _padded(hi, edge, radius, index, shape, geometry):
    with collect_filter_violations() as flags:
        w = resampling_matrix(
            INDEXED, hi, radius, edge, kind_index=index, shape=shape, geometry=geometry
        )
    return w, flags[0]


def _indexed(kind, radius, **shape):
    p = indexed_params(kind, {"radius": radius, **filter_defaults(kind), **shape})
    return p["radius"], p["kind_index"], p["shape"]


@pytest.mark.parametrize("edge", ["zero", "renormalize"])
@pytest.mark.parametrize("n", [4, 8, 13, 16, 40])
def test_padded_weights_are_the_own_weights_and_zero_beyond(n, edge):
    lo, hi = sample_bucket(n)
    geometry = padded_geometry(n, 12.0)
    worst = 0.0
    for kind in KINDS:
        for radius in (max(1.3 * min_radius(n), 0.05), 1.0, 4.2, 12.0):
            args = _indexed(kind, radius)
            own = np.asarray(_own(n, edge, *args))
            pad, flag = _padded(hi, edge, *args, geometry)
            pad = np.asarray(pad)
            assert pad.shape == (hi, 81) and not pad[n:].any() and not bool(flag)
            worst = max(worst, float(np.abs(pad[:n] - own).max() / np.abs(own).max()))
    # the kernel sums run in another order: rounding, amplified where negative lobes cancel
    # (Lanczos, Mitchell near the smallest radius)
    assert worst < 1e-13, worst


def test_buckets_share_shapes_and_cover_what_they_say():
    for lo, hi in SAMPLE_BUCKETS:
        shapes = {
            tuple((k, v.shape) for k, v in padded_geometry(n, 12.0).items())
            for n in range(lo, hi + 1)
        }
        assert len(shapes) == 1  # one program for the whole bucket
    assert sample_bucket(3) is None and sample_bucket(65) is None
    with pytest.raises(ValueError, match="PS3 is in no sample bucket"):
        padded_geometry(3, 12.0)


def test_padded_flags_what_the_own_weights_flag():
    # Mitchell b = 3, c = 1 at the thesis's extent 3 (PS4: r = 0.05625) is zero at every
    # dense node (the rows thesis_filters skips)
    n, hi = 4, 16
    args = _indexed("mitchell", 0.05625, b=3.0, c=1.0)
    radius = float(args[0])
    with pytest.raises(ValueError, match="on PS4"):  # concrete: names the real PS-N
        resampling_matrix(
            INDEXED,
            hi,
            args[0],
            kind_index=args[1],
            shape=args[2],
            geometry=padded_geometry(n, 12.0),
        )
    with pytest.raises(ValueError):
        resampling_matrix("mitchell", n, radius, b=3.0, c=1.0)
    _, flag = _padded(hi, "zero", *args, padded_geometry(n, 12.0))
    assert bool(flag)
    # a box narrower than PS8's node spacing reaches no dense node for some target
    args = _indexed("box", 0.5 * min_radius(8))
    _, flag = _padded(16, "zero", *args, padded_geometry(8, 12.0))
    assert bool(flag)


@pytest.fixture(scope="module")
def data():
    _, ill = resolve_illuminants(["FL2", "A"])
    from spectral_jax.datasets import reflectances

    return ill, reflectances("builtin")[1][:40]


def test_padded_evaluator_equals_own_and_compiles_once(data):
    ill, refl = data
    rng = np.random.default_rng(3)
    params = {
        "radius": rng.uniform(0.5, 3.0, 4),
        "b": rng.uniform(-2, 2, 4),
        "c": rng.uniform(-1, 1, 4),
    }
    before = _delta_e_batch._cache_size()
    for n in (4, 8, 16):
        rep = representation("PS", n, filter="mitchell")
        own, pad = Evaluator(rep, ill, refl), Evaluator(rep, ill, refl, pad_samples=True)
        assert pad.padded and isinstance(pad.core_rep, PaddedPointSampling) and not own.padded
        d_pad, flags = pad.batch_flagged(params, chunk=4, reduce=None)
        assert not flags.any()
        if n == 8:  # its weights are checked above; one own program fewer to compile
            continue
        for i in (0, 3):
            one = {k: float(v[i]) for k, v in params.items()}
            np.testing.assert_allclose(d_pad[i], own.delta_e(one), rtol=0, atol=1e-11)
        np.testing.assert_allclose(pad.delta_e_once(one), own.delta_e(one), rtol=0, atol=1e-11)
    # one batched program for the padded PS4, PS8 and PS16
    assert _delta_e_batch._cache_size() - before == 1


@pytest.mark.slow  # two gradient programs; only sweeps (no gradients) pad in the library
def test_padded_gradient_equals_own(data):
    ill, refl = data
    rep = representation("PS", 16, filter="mitchell")
    own, pad = Evaluator(rep, ill, refl), Evaluator(rep, ill, refl, pad_samples=True)
    one = {"radius": 2.2, "b": 0.4, "c": -0.3}

    def mean_of(ev):
        return jax.grad(lambda r: jnp.mean(ev.delta_e({**one, "radius": r})))

    grads = [mean_of(ev)(one["radius"]) for ev in (pad, own)]  # through the padding
    assert np.isfinite(grads[0]) and np.allclose(grads[0], grads[1], rtol=1e-9, atol=0)


def test_padded_evaluator_refuses_wavelengths_and_keeps_what_it_cannot_pad(data):
    ill, refl = data
    rep = representation("PS", 8, filter="hann")
    with pytest.raises(ValueError, match="pad_samples=True takes no 'wavelengths'"):
        Evaluator(rep, ill, refl, pad_samples=True).delta_e(
            {"radius": 1.0, "wavelengths": np.linspace(400, 760, 8)}
        )
    for rep in (
        representation("PS", 3, filter="hann"),  # no bucket
        representation("PS", 8, filter="hann", product="interpolants"),
        representation("RS", 8),
    ):
        assert not Evaluator(rep, ill, refl, pad_samples=True).padded


def test_unfiltered_ps_shares_one_program_across_n(data):
    """Unfiltered PS-N (linear interpolation) pads too: PS4, PS8 and PS16 run one
    single-set program, each equal to its own evaluation."""
    from spectral_jax._compiled import _EXECUTABLES

    ill, refl = data
    before = len(_EXECUTABLES)
    for n in (4, 8, 16):
        rep = representation("PS", n)
        own, pad = Evaluator(rep, ill, refl), Evaluator(rep, ill, refl, pad_samples=True)
        assert pad.padded and pad.core_rep.filter is None
        np.testing.assert_allclose(pad.delta_e_once({}), own.delta_e({}), rtol=0, atol=1e-11)
    assert len(_EXECUTABLES) - before == 1

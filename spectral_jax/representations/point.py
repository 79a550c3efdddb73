"""PS-N point sampling, optionally through a resampling filter (SPEC §3, §4).

Encode: dense → N samples at ``linspace(380, 780, N)`` (or at traced, non-uniform positions
``params["wavelengths"]``) by linear interpolation or through a filter (``kind`` static;
radius and shape parameters traced; weights ``sampled`` or ``integrated``). Lights and
materials may go through separate filters (``separate``). Multiply: elementwise. To XYZ:
linear reconstruction onto the dense grid and a plain sum (a 3×N matrix).
``product="interpolants"`` instead integrates lin(S)·lin(R)·lin(x̄ȳz̄) exactly (a bilinear
form with an N×N×3 tensor): what Mitsuba 3 and pbrt-v4 compute at traced wavelengths.

Parameters (the ``params`` pytree):

- one shared filter: ``{"radius": r, <shape parameters>}``;
- separate filters (``separate=((kind_S, weights_S), (kind_R, weights_R))``, a kind may be
  None): ``{"illuminants": {...}, "reflectances": {...}}`` (an unfiltered side takes ``{}``);
- either may add ``"wavelengths"``: (N,) strictly increasing positions in [380, 780] nm;
- a free-form filter (kind ``"free"``, SPEC §4) takes ``{"weights": W}``, W (N, 81) traced.

Renderer bridge: :meth:`PointSampling.sample_wavelengths` gives the N positions and
:meth:`PointSampling.encode_illuminants` / :meth:`encode_reflectances` the sampled values a
spectral renderer (Mitsuba, pbrt) should be fed.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from .._grid import WAVELENGTHS
from ..colorimetry import (
    bilinear_xyz,
    hat_functions,
    hat_matrix,
    interpolant_tensor,
    interpolant_tensor_at,
    reconstruction_xyz_at,
    sample_wavelengths,
)
from ..datasets import cmfs
from ..filters import (
    FREE,
    INDEXED,
    check_free_weights,
    filter_defaults,
    free_matrix,
    linear_sampling_at,
    linear_sampling_matrix,
    padded_geometry,
    resampling_matrix,
    sample_bucket,
)
from ._base import Representation
from ._options import PRODUCT_MODES, ROLES, PointSamplingOptions  # noqa: F401 - re-exported


@functools.cache
def reconstruction_xyz(n: int) -> np.ndarray:
    """(N, 3): Σ_λ lin_N(λ)·cmf(λ) per sample — reconstruction then sum."""
    m = hat_matrix(sample_wavelengths(n), WAVELENGTHS).T @ cmfs()
    m.setflags(write=False)
    return m


@functools.cache
def _reconstruction_hat(n: int) -> np.ndarray:
    """(81, N): linear interpolation of the PS-N samples onto the dense grid."""
    m = hat_matrix(sample_wavelengths(n), WAVELENGTHS)
    m.setflags(write=False)
    return m


def mixed_interpolant_tensor(nodes) -> jax.Array:
    """``T[j, n, :] = ∫ h₅_j(λ)·φ_n(λ)·lin₅(x̄ȳz̄)(λ) dλ`` over 380–780 nm, (81, N, 3): the
    exact integral of a dense light (hats h₅ of the 5 nm nodes) times a PS reflectance (hats
    φ of ``nodes``, zero outside [nodes[0], nodes[-1]]) times the CMFs — lights dense with
    ``product="interpolants"``. The integrand is a cubic between consecutive breakpoints of
    both node sets, so 3-point Gauss–Legendre is exact; traceable in ``nodes``."""
    nodes = jnp.asarray(nodes)
    dtype = jnp.result_type(nodes, jnp.float32)
    nodes = nodes.astype(dtype)
    grid = jnp.asarray(WAVELENGTHS, dtype)
    breaks = jnp.sort(jnp.concatenate([grid, nodes]))
    gx, gw = (jnp.asarray(v, dtype)[None, :] for v in np.polynomial.legendre.leggauss(3))
    a, b = breaks[:-1, None], breaks[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * gx).ravel()
    w = ((b - a) / 2 * gw).ravel()
    h5 = hat_functions(grid, x)
    phi = hat_functions(nodes, x)
    cmf = h5 @ jnp.asarray(cmfs(), dtype)
    return jnp.einsum("q,qj,qn,qc->jnc", w, h5, phi, cmf)


def fold_xyz(a, ks, recon, reflectances):
    """Σ_n (R A^T)[k, n]·ks[i, n]·M[n, c] as R @ G: (3, I, K) from the reflectances'
    sampling matrix ``a`` (N, 81), ``ks`` (I, N), ``recon`` M (N, 3) and R (K, 81)."""
    g = jnp.einsum("nl,in,nc->cil", a, ks, recon)
    return jnp.einsum("kl,cil->cik", reflectances, g)


@dataclasses.dataclass(frozen=True)
class PointSampling(PointSamplingOptions, Representation):
    """PS-N. ``filter=None`` is plain linear interpolation (not a small-radius filter).

    ``weights``: ``"sampled"`` (thesis) or ``"integrated"`` (SPEC §4) for the shared filter.
    ``separate``: None (one filter, ``filter``/``weights``, for lights and materials) or
    ``((kind, weights), (kind, weights))`` for (illuminants, reflectances); then ``filter``
    must be None. Build it with :meth:`with_filters`.
    """

    @classmethod
    def with_filters(cls, samples: int, illuminants=None, reflectances=None, **options):
        """PS-N with separate filters: each side a kind, ``(kind, weights)`` or None."""

        def norm(f):
            return (f, "sampled") if f is None or isinstance(f, str) else tuple(f)

        return cls(samples, separate=(norm(illuminants), norm(reflectances)), **options)

    def with_kind_as_data(self) -> PointSampling:
        """This representation with a shared, sampled-weights filter's kind made data
        (:data:`~spectral_jax.filters.INDEXED`), so every kind runs one compiled program;
        itself when there is no such filter."""
        if self.separate is not None or self.filter in (None, INDEXED, FREE):
            return self
        if self.weights != "sampled":
            return self
        return dataclasses.replace(self, filter=INDEXED)

    def with_samples_as_data(self) -> PointSampling:
        """:meth:`with_kind_as_data`, and N made data too: PS-N of a sample bucket
        (:data:`~spectral_jax.filters._resample.SAMPLE_BUCKETS`, e.g. 4…16) as the bucket's
        largest size with rows beyond N zero (:class:`PaddedPointSampling`; its arrays from
        :meth:`padded_state`), so PS4, PS8 and PS16 run one compiled program (unfiltered
        PS-N too: their linear interpolation, one program of their own). Itself when the
        kind cannot be data, ``product`` is ``interpolants`` or N is in no bucket."""
        core = self.with_kind_as_data()
        bucket = sample_bucket(self.samples)
        unfiltered = self.filter is None and self.separate is None
        if not (core.filter == INDEXED or unfiltered) or self.product != "samples" or not bucket:
            return self
        if self.lights == "dense":
            return self
        return PaddedPointSampling(
            bucket[1], core.filter, self.edge, self.product, self.max_radius, self.weights
        )

    def padded_state(self, dtype) -> dict:
        """The data of :meth:`with_samples_as_data`'s representation for this PS-N: its
        filter geometry (:func:`~spectral_jax.filters._resample.padded_geometry`) and its
        to-XYZ matrix, both zero beyond N (NumPy, floats in ``dtype``)."""
        geometry = dict(padded_geometry(self.samples, float(self.max_radius)))
        bucket = geometry["row"].size
        recon = np.zeros((bucket, 3))
        recon[: self.samples] = reconstruction_xyz(self.samples)
        for k in ("x", "rows", "fallback"):
            geometry[k] = geometry[k].astype(dtype)
        return {"geometry": geometry, "recon": recon.astype(dtype)}

    def filter_of(self, role: str) -> tuple[str | None, str]:
        """(kind, weights) applied to ``role`` (``"illuminants"`` or ``"reflectances"``)."""
        if self.separate is None:
            return self.filter, self.weights
        return self.separate[ROLES.index(role)]

    @property
    def filtered(self) -> bool:
        """True if any spectrum goes through a filter."""
        return any(self.filter_of(r)[0] is not None for r in ROLES)

    def filter_params(self, params: dict | None, role: str) -> dict:
        """The filter parameters of ``role`` within ``params`` (without wavelengths)."""
        params = dict(params or {})
        params.pop("wavelengths", None)
        if self.separate is None:
            return params
        return dict(params.get(role) or {})

    def checked_params(self, params: dict | None) -> dict:
        """``params`` with each free filter's weights checked (one-line ValueError: last
        axes (N, 81), leading axes being a batch's sets; finite when concrete) and, given
        as nested lists (JSON), made one array: one pytree leaf, one compiled program."""
        out = dict(params or {})
        for role in ROLES:
            if self.filter_of(role)[0] != FREE:
                continue
            where = "filter" if self.separate is None else f"filter.{role}"
            side = dict(out if self.separate is None else out.get(role) or {})
            if side.get("weights") is None:
                raise ValueError(f"{where}: the free filter needs 'weights' (N, 81)")
            side["weights"] = check_free_weights(side["weights"], self.samples, where)
            if self.separate is None:
                out = side
            else:
                out[role] = side
        return out

    def sample_wavelengths(self, params: dict | None = None):
        """The N sample positions (nm): ``params["wavelengths"]`` if given, else
        ``linspace(380, 780, N)``. What a renderer samples at."""
        w = (params or {}).get("wavelengths")
        if w is None:
            return jnp.asarray(sample_wavelengths(self.samples))
        return jnp.asarray(w)

    def sampling_matrix(
        self, params: dict | None = None, dtype=jnp.float32, role="reflectances", state=None
    ):
        """The (N, 81) dense → samples matrix of ``role`` for these parameters (``state``:
        the prepared arrays; a plain PS-N needs none)."""
        kind, weights = self.filter_of(role)
        wavelengths = (params or {}).get("wavelengths")
        if kind is None:
            if wavelengths is None:
                return jnp.asarray(linear_sampling_matrix(self.samples), dtype)
            return linear_sampling_at(wavelengths, dtype)
        if kind == FREE:
            return free_matrix(self.filter_params(params, role)["weights"], self.samples, dtype)
        defaults = {} if kind == INDEXED else filter_defaults(kind)
        p = {**defaults, **self.filter_params(params, role)}
        radius = p.pop("radius")
        return resampling_matrix(
            kind,
            self.samples,
            radius,
            self.edge,
            self.max_radius,
            dtype=dtype,
            weights=weights,
            wavelengths=wavelengths,
            **p,
        )

    def encode(self, spectra, params=None, state=None, role: str = "reflectances"):
        """Dense spectra (..., 81) → N samples, through the filter of ``role``."""
        spectra = jnp.asarray(spectra)
        leaves = jax.tree.leaves(params or {})
        dtype = jnp.result_type(spectra, *leaves, jnp.float32)
        return spectra @ self.sampling_matrix(params, dtype, role, state).T

    def encode_illuminants(self, spectra, params=None, state=None):
        return self.encode(spectra, params, state, role="illuminants")

    def encode_reflectances(self, spectra, params=None, state=None):
        return self.encode(spectra, params, state, role="reflectances")

    def bind(self, params, state=None):
        """Parameter-dependent to-XYZ arrays for non-uniform wavelengths (else ``state``)."""
        w = (params or {}).get("wavelengths")
        if w is None:
            return state
        w = jnp.asarray(w)
        if self.lights == "dense":
            if self.product == "interpolants":
                return {"mixed": mixed_interpolant_tensor(w)}
            dtype = jnp.result_type(w, jnp.float32)
            return {"hat": hat_functions(w.astype(dtype), jnp.asarray(WAVELENGTHS, dtype))}
        if self.product == "interpolants":
            return {"tensor": interpolant_tensor_at(w)}
        return {"recon": reconstruction_xyz_at(w)}

    def reconstruction_matrix(self, state=None, dtype=jnp.float32):
        """(N, 3): the to-XYZ matrix of the samples (``state["recon"]`` when bound)."""
        if isinstance(state, dict) and "recon" in state:
            return state["recon"].astype(dtype)
        return jnp.asarray(reconstruction_xyz(self.samples), dtype)

    def to_xyz(self, coeffs, state=None):
        return coeffs @ self.reconstruction_matrix(state, coeffs.dtype)

    def folded_xyz(self, ks, reflectances, params=None, state=None):
        """``product_xyz(ks, encode_reflectances(R))`` for every (light, reflectance) pair,
        components first (3, I, K), as one product of the dense reflectances (K, 81) with
        G (3, I, 81), G[c, i, λ] = Σ_n A[n, λ]·ks[i, n]·M[n, c] (A: the reflectances'
        sampling matrix, M: the to-XYZ matrix). Exact by linearity; for PS16, K = 342 and
        3 lights it takes 0.26 M multiply-adds per parameter set instead of 0.49 M (encode
        the reflectances, then multiply and sum), and a vmapped chunk of sets is one GEMM.
        None for ``product="interpolants"`` (its bilinear tensor takes the general path)."""
        if self.product != "samples":
            return None
        dtype = jnp.result_type(ks, reflectances)
        a = self.sampling_matrix(params, dtype, "reflectances", state)
        return fold_xyz(a, ks, self.reconstruction_matrix(state, dtype), reflectances)

    def reconstruct(self, coeffs, state=None):
        """Linear interpolation of the samples onto the dense grid (..., 81) (zero outside
        [λ_1, λ_N] for learned positions with free ends)."""
        if isinstance(state, dict) and "hat" in state:
            hat = state["hat"].astype(coeffs.dtype)
        else:
            hat = jnp.asarray(_reconstruction_hat(self.samples), coeffs.dtype)
        return coeffs @ hat.T

    def dense_light_xyz(self, lights, coeffs, state=None):
        """Lights dense: Σ S·R̂·x̄ȳz̄ on the 5 nm grid, or with ``product="interpolants"``
        the exact integral of lin₅(S)·lin(R̂)·lin₅(x̄ȳz̄) (:func:`mixed_interpolant_tensor`)."""
        if self.product != "interpolants":
            return super().dense_light_xyz(lights, coeffs, state)
        if isinstance(state, dict) and "mixed" in state:
            tensor = state["mixed"]
        else:
            tensor = mixed_interpolant_tensor(sample_wavelengths(self.samples))
        dtype = jnp.result_type(lights, coeffs, jnp.float32)
        return jnp.einsum("il,kn,lnc->ikc", lights, coeffs, tensor.astype(dtype))

    def product_xyz(self, a, b, state=None):
        if self.product == "interpolants":
            if isinstance(state, dict) and "tensor" in state:
                return bilinear_xyz(a, b, state["tensor"])
            return bilinear_xyz(a, b, interpolant_tensor(self.samples))
        return self.to_xyz(jnp.multiply(*jnp.broadcast_arrays(a, b)), state)

    @property
    def ops_to_xyz(self) -> int:
        return 3 * self.samples


@dataclasses.dataclass(frozen=True)
class PaddedPointSampling(PointSampling):
    """PS-N of a sample bucket run as PS-``samples`` (the bucket's largest N) with N as
    data: :meth:`PointSampling.with_samples_as_data`'s compiled form. Its ``state`` is
    :meth:`PointSampling.padded_state` of the real PS-N (rows beyond N are zero weights and
    zero to-XYZ rows, so the colours are PS-N's to rounding); the filter's kind is data
    (:data:`~spectral_jax.filters.INDEXED`), or there is none. Not a configurable method:
    evaluators build it (``Evaluator(..., pad_samples=True)``); ``params`` take no
    ``wavelengths``."""

    def sampling_matrix(self, params=None, dtype=jnp.float32, role="reflectances", state=None):
        if state is None or (params or {}).get("wavelengths") is not None:
            raise ValueError("a padded PS takes its geometry as state and no wavelengths")
        if self.filter is None:  # linear interpolation, zero beyond N
            return jnp.asarray(state["geometry"]["fallback"], dtype)
        p = self.filter_params(params, role)
        radius = p.pop("radius")
        return resampling_matrix(
            INDEXED,
            self.samples,
            radius,
            self.edge,
            self.max_radius,
            dtype=dtype,
            geometry=state["geometry"],
            **p,
        )

    def bind(self, params, state=None):
        return state

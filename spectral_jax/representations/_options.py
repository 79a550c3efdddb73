"""The representations' method names and options (SPEC §3), declared once, without JAX.

Each method's options are the fields of one frozen dataclass here (its defaults, its
choices, its checks in ``__post_init__``); the representation itself (:mod:`.point`,
:mod:`.riemann`, …) inherits them and adds the computation. So a config can be checked
against the options of every method (:func:`check_options`) without importing JAX, and the
representation accepts exactly what the check accepted.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import math
from typing import Any, ClassVar

from .._grid import WAVELENGTHS
from .._limits import check_limit
from ..filters import EDGE_MODES, FREE, INDEXED, MAX_RADIUS, WEIGHT_MODES, filter_defaults

#: PS colour of a product: the samples' product reconstructed, or the interpolants' exact
#: integral (SPEC §3).
PRODUCT_MODES = ("samples", "interpolants")
#: How the lights reach the colour (SPEC §3): through the method like the reflectances
#: (``sampled``, the thesis) or kept on the dense 5 nm grid (``dense``: only the reflectance
#: goes through the method, the colour is the dense sum with its reconstruction).
LIGHTS_MODES = ("sampled", "dense")
#: CS smooth series (SPEC §3, :mod:`.composite`).
BASES = ("cosine", "fourier")
#: LIN basis fitted to the scene (illuminants and reflectances) or the reflectances alone.
FITS = ("scene", "reflectances")
#: Separate PS filters: (illuminants, reflectances).
ROLES = ("illuminants", "reflectances")
#: Spike segmentation defaults (Deville et al. 1994; :mod:`._segmentation`).
MAX_SPIKE_WIDTH = 3
MIN_HEIGHT = 0.05
MIN_ENERGY = 0.01
MIN_ABS = 0.01


def check_lights(lights: str, method: str) -> None:
    """``lights`` is one of :data:`LIGHTS_MODES`."""
    if lights not in LIGHTS_MODES:
        raise ValueError(f"{method}: unknown lights {lights!r}; valid: {', '.join(LIGHTS_MODES)}")


def check_riemann_bins(n: int) -> None:
    """RS-N and RE-N need N ≥ 1 bins."""
    if n < 1:
        raise ValueError(f"Riemann summation needs at least 1 bin, got {n}")


def check_series(m: int, basis: str) -> None:
    """CS-m: a known basis and 1 ≤ m ≤ 81 coefficients."""
    if basis not in BASES:
        raise ValueError(f"unknown basis {basis!r}; valid: {', '.join(BASES)}")
    if not 1 <= m <= WAVELENGTHS.size:
        raise ValueError(f"CS needs 1…{WAVELENGTHS.size} coefficients, got {m}")


def check_filter(kind, weights, where: str) -> None:
    """A PS filter kind (or None, :data:`~spectral_jax.filters.INDEXED` or
    :data:`~spectral_jax.filters.FREE`) and its weights."""
    if kind == INDEXED:
        if weights != "sampled":
            raise ValueError(f"{where}: the kind as data (filters.INDEXED) has sampled weights")
    elif kind == FREE:
        if weights != "sampled":
            raise ValueError(f"{where}: the free filter's weights are its matrix (no {weights!r})")
    elif kind is not None:
        filter_defaults(kind)  # validates the kind
    if weights not in WEIGHT_MODES:
        raise ValueError(f"{where}: unknown weights {weights!r}; valid: {', '.join(WEIGHT_MODES)}")


@dataclasses.dataclass(frozen=True)
class PointSamplingOptions:
    """PS-N options: ``filter`` (None: linear interpolation), ``edge``, ``product``,
    ``max_radius``, ``weights`` and ``separate`` (see :class:`~.point.PointSampling`)."""

    samples: int = 16
    filter: str | None = None
    edge: str = "zero"
    product: str = "samples"
    max_radius: float = MAX_RADIUS
    weights: str = "sampled"
    separate: tuple | None = None
    lights: str = "sampled"
    method: ClassVar[str] = "PS"
    linear: ClassVar[bool] = True

    def __post_init__(self):
        check_samples(self.samples, "PS")
        if self.samples < 2:
            raise ValueError(f"point sampling needs at least 2 samples, got {self.samples}")
        check_lights(self.lights, "PS")
        check_filter(self.filter, self.weights, "PS")
        if self.separate is not None:
            if self.filter is not None:
                raise ValueError("PS: give either filter or separate filters, not both")
            if len(self.separate) != 2 or any(len(f) != 2 for f in self.separate):
                raise ValueError(
                    "PS: separate must be ((kind, weights), (kind, weights)) for "
                    f"(illuminants, reflectances), got {self.separate!r}"
                )
            for role, (kind, weights) in zip(ROLES, self.separate, strict=True):
                check_filter(kind, weights, f"PS separate {role}")
        if not 0 < float(self.max_radius) < float("inf"):
            raise ValueError(f"max_radius must be a positive finite number, got {self.max_radius}")
        if self.edge not in EDGE_MODES:
            raise ValueError(f"unknown edge mode {self.edge!r}; valid: {', '.join(EDGE_MODES)}")
        if self.product not in PRODUCT_MODES:
            raise ValueError(f"unknown product {self.product!r}; valid: {', '.join(PRODUCT_MODES)}")


@dataclasses.dataclass(frozen=True)
class RiemannSumOptions:
    """RS-N options: the number of bins."""

    samples: int = 16
    lights: str = "sampled"
    method: ClassVar[str] = "RS"
    linear: ClassVar[bool] = True

    def __post_init__(self):
        check_samples(self.samples, self.method)
        check_riemann_bins(self.samples)
        check_lights(self.lights, "RS")


@dataclasses.dataclass(frozen=True)
class SpikeOptions:
    """The spike segmentation of CS and RE (:func:`~._segmentation.spike_mask`)."""

    threshold: float = 0.3
    spikes: bool = True
    max_width: int = MAX_SPIKE_WIDTH
    min_height: float = MIN_HEIGHT
    min_energy: float = MIN_ENERGY
    min_abs: float = MIN_ABS


@dataclasses.dataclass(frozen=True)
class CompositeOptions(SpikeOptions):
    """CS-m options: m, the series ``basis`` and Sun's 30 % segmentation threshold."""

    samples: int = 7
    basis: str = "cosine"
    threshold: float = 0.3
    lights: str = "sampled"
    method: ClassVar[str] = "CS"

    def __post_init__(self):
        check_samples(self.samples, "CS")
        check_series(self.samples, self.basis)
        check_lights(self.lights, "CS")


@dataclasses.dataclass(frozen=True)
class EnhancedRiemannOptions(SpikeOptions):
    """RE-N options: N bins and the thesis's 20 % segmentation threshold."""

    samples: int = 16
    threshold: float = 0.2
    lights: str = "sampled"
    method: ClassVar[str] = "RE"

    def __post_init__(self):
        check_samples(self.samples, self.method)
        check_riemann_bins(self.samples)
        check_lights(self.lights, "RE")


@dataclasses.dataclass(frozen=True)
class LinearBasisOptions:
    """LIN-n options: n basis functions and what they are fitted to."""

    samples: int = 8
    fit: str = "scene"
    lights: str = "sampled"
    method: ClassVar[str] = "LIN"
    linear: ClassVar[bool] = True

    def __post_init__(self):
        check_samples(self.samples, "LIN")
        check_lights(self.lights, "LIN")
        if self.fit not in FITS:
            raise ValueError(f"unknown fit {self.fit!r}; valid: {', '.join(FITS)}")
        if not 1 <= self.samples <= 81:
            raise ValueError(f"LIN needs 1…81 components, got {self.samples}")


def check_dense_only(lights: str, method: str) -> None:
    """MESE and SIGMOID represent reflectances only: their lights stay dense."""
    check_lights(lights, method)
    if lights != "dense":
        raise ValueError(
            f"{method}: lights {lights!r} is not offered (it represents reflectances only; "
            "lights stay dense: lights='dense')"
        )


@dataclasses.dataclass(frozen=True)
class MeseOptions:
    """MESE-n options: n stored moments (1…81); ``lights``: ``dense`` (default) or
    ``sampled`` (lights as n moments too, unbounded MESE); the warp is a parameter."""

    samples: int = 6
    lights: str = "dense"
    method: ClassVar[str] = "MESE"

    def __post_init__(self):
        check_samples(self.samples, "MESE")
        if not 1 <= self.samples <= WAVELENGTHS.size:
            raise ValueError(f"MESE needs 1…{WAVELENGTHS.size} moments, got {self.samples}")
        check_lights(self.lights, "MESE")


#: SIGMOID: the white the fit matches CIELAB under, and the fit's fixed effort.
SIGMOID_FIT_ILLUMINANTS = ("D65",)


@dataclasses.dataclass(frozen=True)
class SigmoidOptions:
    """SIGMOID-3 options: the fit's illuminant (CIELAB matched under it), starts and
    iterations of the vmapped Levenberg–Marquardt fit."""

    samples: int = 3
    lights: str = "dense"
    fit_illuminant: str = "D65"
    starts: int = 4
    iterations: int = 60
    method: ClassVar[str] = "SIGMOID"

    def __post_init__(self):
        check_samples(self.samples, "SIGMOID")
        if self.samples != 3:
            raise ValueError(f"SIGMOID has 3 coefficients, got samples={self.samples}")
        check_dense_only(self.lights, "SIGMOID")
        if self.fit_illuminant not in SIGMOID_FIT_ILLUMINANTS:
            raise ValueError(
                f"SIGMOID: unknown fit_illuminant {self.fit_illuminant!r}; valid: "
                f"{', '.join(SIGMOID_FIT_ILLUMINANTS)}"
            )
        if not (1 <= int(self.starts) <= 64 and 1 <= int(self.iterations) <= 1000):
            raise ValueError(
                f"SIGMOID: starts must be 1…64 and iterations 1…1000, got {self.starts}, "
                f"{self.iterations}"
            )


#: method name → its options (the order of ``REPRESENTATION_METHODS``).
METHOD_OPTIONS: dict[str, type] = {
    c.method: c
    for c in (
        PointSamplingOptions,
        RiemannSumOptions,
        CompositeOptions,
        EnhancedRiemannOptions,
        LinearBasisOptions,
        MeseOptions,
        SigmoidOptions,
    )
}


def check_samples(samples: Any, method: str) -> None:
    """``samples`` is an integer (an integral float is accepted) within the ``samples`` cap
    of :mod:`spectral_jax._limits` (4,096 by default): checked before anything is sized by
    it, in the config schema, the render section, ``choose`` and the Python API alike."""
    ok = isinstance(samples, int | float) and not isinstance(samples, bool)
    if not ok:
        with contextlib.suppress(TypeError, ValueError):  # numpy integers
            ok = int(samples) == samples and not isinstance(samples, bool | complex)
    if not ok or not math.isfinite(samples) or int(samples) != samples:
        raise ValueError(f"method {method}: samples must be an integer, got {samples!r}")
    check_limit("samples", int(samples), f"method {method}: samples")


def method_key(method: str, samples: Any) -> str:
    """The method name of ``method`` (case-insensitive) after checking it and ``samples``
    (ValueError with a did-you-mean)."""
    key = str(method).upper()
    if key not in METHOD_OPTIONS:
        close = difflib.get_close_matches(key, METHOD_OPTIONS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown method {method!r}{hint}; valid: {', '.join(METHOD_OPTIONS)}")
    check_samples(samples, key)
    return key


def check_options(method: str, samples: int, **options: Any) -> Any:
    """The options object of ``method`` (ValueError as :func:`~.representation` raises it):
    checks a representation's arguments without building it (and without JAX)."""
    key = method_key(method, samples)
    try:
        return METHOD_OPTIONS[key](samples=int(samples), **options)
    except TypeError as e:
        raise ValueError(f"method {key}: {e}") from None


#: The knobs of PS-N that :func:`spectral_jax.solvers.held_out` tunes under a held-out
#: protocol, in the order it tunes (and reports) them; jax-free so a config can name them.
HELD_OUT_KNOBS = (
    "mitchell",
    "lanczos",
    "separate_mitchell",
    "learned_wavelengths",
    "free",
    "separate_free",
    "free_learned_wavelengths",
)
#: knob → the knobs it needs tuned first (its start or its smoothness).
KNOB_NEEDS = {
    "separate_free": ("free",),
    "free_learned_wavelengths": ("free", "learned_wavelengths"),
}


def check_knobs(knobs: Any, at: str = "knobs") -> tuple[str, ...]:
    """``knobs`` (names of :data:`HELD_OUT_KNOBS`) in that order, ``mitchell`` (the
    reference every other knob starts from) added; else a ValueError whose message starts
    with ``at`` and the bad element (``knobs[1]: knob 'separate_free' needs knob 'free'``)."""
    if isinstance(knobs, str) or not isinstance(knobs, list | tuple) or not knobs:
        raise ValueError(f"{at}: expected a non-empty list of knob names, got {knobs!r}")
    for i, k in enumerate(knobs):
        if k not in HELD_OUT_KNOBS:
            close = difflib.get_close_matches(str(k), HELD_OUT_KNOBS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"{at}[{i}]: unknown knob {k!r}{hint} (valid: {', '.join(HELD_OUT_KNOBS)})"
            )
    for i, k in enumerate(knobs):
        for need in KNOB_NEEDS.get(k, ()):
            if need not in knobs:
                raise ValueError(f"{at}[{i}]: knob {k!r} needs knob {need!r} in the list")
    return tuple(k for k in HELD_OUT_KNOBS if k in knobs or k == "mitchell")

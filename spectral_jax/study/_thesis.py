"""Published numbers of the thesis this study reproduces (transcribed data, no code paths).

Source: Thomas Kment, "Spectral data representation techniques for realistic image
synthesis", Diplomarbeit, Fakultät für Informatik, Technische Universität Wien, 2011
(:data:`CITATION`). The thesis measured every method on the NCS atlas (1,927 colours, not
public; :data:`DATA`) under CIE A, B, C (NF) and F2, F7, F11 (F), CIEDE2000 with the
reference white of the dense illuminant. The figures below are transcribed from the
project's shared copy of its tables (``shared/thesis_tables.md``, copied to
``docs/thesis_tables.md`` with every table verbatim; tests compare every value with that
file). A cell that is not legible there is ``None`` (never guessed); a grid-point key
(``extent``, ``alpha``, ``tau``, ``b``, ``c``) is absent where the cell prints none.

Conventions
-----------
- Tables 6.1 (NF) and 6.2 (F): ``(method, samples) → {"mean", "std", "median", "q2_5",
  "q25", "q75", "q97_5"}`` (σ = ``std``); CS counts Fourier coefficients (Sun's periodic
  series, our ``basis: fourier``).
- Tables A.1 (NF) and A.2 (F), the best grid setting per filter: ``(samples, kind) →
  {"mean", "std", ["extent", shape parameters]}``; ``kind`` is a filter name of
  :data:`spectral_jax.filters.FILTER_KERNELS` or ``"none"`` (unfiltered PS). ``extent`` is
  the thesis's odd extent e in dense 5 nm samples: radius ``2.5 · e / Δ_N`` (SPEC §4).
- Table 7.1: PS16 under F, the unfiltered mean and the three best filters' means with
  their printed change in percent.
"""

from __future__ import annotations

import functools

CITATION = (
    'Thomas Kment, "Spectral data representation techniques for realistic image synthesis", '
    "Diplomarbeit, TU Wien, 2011"
)
#: Short form used in report headings.
SHORT_CITATION = "Kment 2011, TU Wien"
#: The thesis's reflectance data.
DATA = "NCS, 1,927 colours"
#: Illuminants of the thesis's two classes (colour-science keys).
CLASS_ILLUMINANTS: dict[str, tuple[str, ...]] = {"NF": ("A", "B", "C"), "F": ("FL2", "FL7", "FL11")}
#: Column order of Tables 6.1/6.2 (our results-row names).
METHOD_STATS = ("mean", "std", "median", "q2_5", "q25", "q75", "q97_5")
#: The thesis's extent grid (odd dense-sample counts).
EXTENTS = tuple(range(3, 22, 2))


def _stats(table: dict) -> dict[tuple[str, int], dict[str, float]]:
    return {k: dict(zip(METHOD_STATS, v, strict=True)) for k, v in table.items()}


# Table 6.1 — methods, non-fluorescent (NF): mean, σ, median, Q2.5, Q25, Q75, Q97.5.
THESIS_TABLE_6_1 = _stats(
    {
        ("PS", 32): (0.149, 0.100, 0.123, 0.023, 0.067, 0.218, 0.379),
        ("RE", 32): (0.159, 0.090, 0.143, 0.038, 0.083, 0.222, 0.355),
        ("RS", 32): (0.194, 0.114, 0.172, 0.045, 0.094, 0.276, 0.438),
        ("CS", 15): (0.395, 0.478, 0.315, 0.118, 0.241, 0.372, 1.258),
        ("PS", 16): (0.605, 0.396, 0.510, 0.103, 0.286, 0.875, 1.499),
        ("RE", 16): (0.631, 0.362, 0.584, 0.078, 0.340, 0.882, 1.373),
        ("RS", 16): (0.756, 0.463, 0.663, 0.137, 0.380, 1.084, 1.759),
        ("CS", 11): (0.866, 0.918, 0.625, 0.138, 0.390, 1.012, 3.216),
        ("CS", 7): (1.262, 1.151, 0.836, 0.252, 0.574, 1.544, 4.658),
        ("PS", 8): (2.295, 1.465, 1.994, 0.403, 1.047, 3.347, 5.565),
        ("RS", 8): (2.622, 1.435, 2.425, 0.540, 1.487, 3.600, 5.677),
        ("RE", 8): (2.799, 1.679, 2.527, 0.335, 1.480, 3.925, 6.359),
        ("CS", 5): (5.605, 3.336, 5.122, 0.972, 3.089, 7.416, 12.643),
    }
)

# Table 6.2 — methods, fluorescent (F).
THESIS_TABLE_6_2 = _stats(
    {
        ("CS", 15): (0.316, 0.222, 0.293, 0.099, 0.199, 0.358, 0.816),
        ("RE", 32): (0.474, 0.379, 0.341, 0.064, 0.191, 0.667, 1.484),
        ("CS", 11): (0.719, 0.491, 0.637, 0.134, 0.394, 0.915, 1.997),
        ("RE", 16): (1.160, 0.612, 1.056, 0.249, 0.709, 1.512, 2.579),
        ("CS", 7): (1.205, 1.060, 0.789, 0.209, 0.433, 1.629, 3.778),
        ("RS", 32): (1.642, 0.885, 1.536, 0.281, 0.918, 2.289, 3.529),
        ("RS", 16): (2.026, 1.033, 1.880, 0.436, 1.249, 2.682, 4.350),
        ("PS", 32): (2.649, 1.311, 2.501, 0.723, 1.546, 3.642, 5.341),
        ("CS", 5): (4.608, 3.296, 3.745, 0.629, 2.002, 6.538, 12.697),
        ("RS", 8): (4.976, 2.497, 4.679, 1.337, 2.998, 6.483, 10.596),
        ("RE", 8): (5.179, 3.095, 4.506, 1.013, 2.921, 6.836, 12.858),
        ("PS", 8): (10.669, 4.677, 9.973, 3.877, 7.113, 13.556, 22.262),
        ("PS", 16): (11.198, 5.281, 10.451, 3.792, 6.776, 14.843, 22.683),
    }
)

# Table A.1 — best setting per filter, point sampling, NF. The PS8 cells of Welch, Gaussian
# and Mitchell show σ and parameters only (means not legible); the PS8/PS16 "none" row is
# Table 6.1's.
THESIS_TABLE_A_1: dict[tuple[int, str], dict] = {
    (4, "none"): {"mean": 11.656, "std": 7.117},
    (8, "none"): {"mean": 2.295, "std": 1.465},
    (16, "none"): {"mean": 0.605, "std": 0.396},
    (4, "box"): {"mean": 9.891, "std": 5.321},
    (8, "box"): {"mean": None, "std": None},
    (16, "box"): {"mean": None, "std": None},
    (4, "tent"): {"mean": 10.032, "std": 5.456},
    (8, "tent"): {"mean": None, "std": None},
    (16, "tent"): {"mean": None, "std": None},
    (4, "welch"): {"mean": None, "std": None},
    (8, "welch"): {"mean": None, "std": 1.436, "extent": 3},
    (16, "welch"): {"mean": 0.675, "std": 0.406, "extent": 3},
    (4, "gaussian"): {"mean": None, "std": None},
    (8, "gaussian"): {"mean": None, "std": 1.445, "extent": 3, "alpha": 0.900},
    (16, "gaussian"): {"mean": 0.623, "std": 0.399, "extent": 3, "alpha": 1.150},
    (4, "mitchell"): {"mean": None, "std": None},
    (8, "mitchell"): {"mean": None, "std": 0.931, "extent": 13, "b": -0.200, "c": 2.000},
    (16, "mitchell"): {"mean": 0.362, "std": 0.198, "extent": 11, "b": 1.000, "c": 2.000},
    (4, "lanczos"): {"mean": 9.949, "std": 5.382, "extent": 21, "tau": 0.050},
    (8, "lanczos"): {"mean": 1.954, "std": 1.207, "extent": 17, "tau": 2.700},
    (16, "lanczos"): {"mean": 0.415, "std": 0.267, "extent": 17, "tau": 2.650},
    (4, "hann"): {"mean": 10.047, "std": 5.557, "extent": 21},
    (8, "hann"): {"mean": 2.296, "std": 1.432, "extent": 3},
    (16, "hann"): {"mean": 0.620, "std": 0.388, "extent": 3},
    (4, "hamming"): {"mean": 10.038, "std": 5.467, "extent": 21},
    (8, "hamming"): {"mean": 2.311, "std": 1.442, "extent": 3},
    (16, "hamming"): {"mean": 0.659, "std": 0.411, "extent": 3},
}

# Table A.2 — best setting per filter, point sampling, fluorescent (F).
THESIS_TABLE_A_2: dict[tuple[int, str], dict] = {
    (4, "none"): {"mean": 17.783, "std": 6.335},
    (8, "none"): {"mean": 10.669, "std": 4.677},
    (16, "none"): {"mean": 11.198, "std": 5.281},
    (4, "box"): {"mean": 12.533, "std": 5.378, "extent": 15},
    (8, "box"): {"mean": 6.282, "std": 3.174, "extent": 9},
    (16, "box"): {"mean": 2.424, "std": 1.207, "extent": 5},
    (4, "tent"): {"mean": 13.112, "std": 5.182, "extent": 21},
    (8, "tent"): {"mean": 5.838, "std": 3.188, "extent": 11},
    (16, "tent"): {"mean": 2.598, "std": 2.160, "extent": 7},
    (4, "welch"): {"mean": 12.839, "std": 5.143, "extent": 21},
    (8, "welch"): {"mean": 6.006, "std": 3.448, "extent": 9},
    (16, "welch"): {"mean": 2.542, "std": 1.456, "extent": 7},
    (4, "gaussian"): {"mean": 12.864, "std": 5.150, "extent": 21, "alpha": 0.050},
    (8, "gaussian"): {"mean": 5.960, "std": 3.326, "extent": 15, "alpha": 1.300},
    (16, "gaussian"): {"mean": 2.543, "std": 1.509, "extent": 7, "alpha": 0.050},
    (4, "mitchell"): {"mean": 12.681, "std": 5.215, "extent": 21, "b": 2.000, "c": -1.000},
    (8, "mitchell"): {"mean": 4.885, "std": 2.286, "extent": 11, "b": 1.000, "c": -2.400},
    (16, "mitchell"): {"mean": 1.644, "std": 0.793, "extent": 19, "b": -0.400, "c": 1.000},
    (4, "lanczos"): {"mean": 13.010, "std": 5.189, "extent": 21, "tau": 0.050},
    (8, "lanczos"): {"mean": 5.837, "std": 3.338, "extent": 21, "tau": 1.800},
    (16, "lanczos"): {"mean": 1.804, "std": 1.113, "extent": 21, "tau": 2.500},
    (4, "hann"): {"mean": 13.327, "std": 5.269, "extent": 21},
    (8, "hann"): {"mean": 5.992, "std": 3.259, "extent": 13},
    (16, "hann"): {"mean": 2.599, "std": 1.575, "extent": 9},
    (4, "hamming"): {"mean": 13.206, "std": 5.186, "extent": 21},
    (8, "hamming"): {"mean": 6.003, "std": 3.346, "extent": 11},
    (16, "hamming"): {"mean": 2.636, "std": 2.117, "extent": 7},
}

# Table 7.1 — PS16, fluorescent: improvement by the best filters (change in percent as printed).
THESIS_TABLE_7_1 = {
    "samples": 16,
    "class": "F",
    "none": 11.198,
    "filters": {
        "mitchell": {"mean": 1.644, "change_pct": -85.32},
        "lanczos": {"mean": 1.804, "change_pct": -83.89},
        "tent": {"mean": 2.598, "change_pct": -76.80},
    },
}

# Figure A.1 — a ColorChecker rendered with point sampling, without and with the ideal
# sampling-rate conversion and a low-pass filter.
THESIS_FIGURE_A_1 = {"without": 8.189, "with": 2.251, "change_pct": -74.18}

#: The thesis's five conclusions (paraphrased in shared/thesis_tables.md), in order.
THESIS_CONCLUSIONS = (
    "Under NF almost every method is good enough (most means < 1.0); PS is the method of "
    "choice when no fluorescent data is involved.",
    "Under F, composite methods (Sun's CS, enhanced Riemann RE) are best; without a "
    "separation, Riemann sums beat point sampling, which degrades sharply.",
    "Filtering during sampling-rate conversion always helps PS under F; under NF only "
    "Mitchell and Lanczos help at 16 samples, others slightly worsen it.",
    "Mitchell is best, Lanczos second, tent the best one-parameter filter; few samples want "
    "very wide filters.",
    "Optimal filter parameters depend on the data — the question the thesis leaves open "
    '("which filter setup suits one given spectrum") is the one a solver can answer.',
)


def methods_table(klass: str) -> dict[tuple[str, int], dict[str, float]]:
    """Table 6.1 (``"NF"``) or 6.2 (``"F"``)."""
    return {"NF": THESIS_TABLE_6_1, "F": THESIS_TABLE_6_2}[klass]


def filters_table(klass: str) -> dict[tuple[int, str], dict]:
    """Table A.1 (``"NF"``) or A.2 (``"F"``)."""
    return {"NF": THESIS_TABLE_A_1, "F": THESIS_TABLE_A_2}[klass]


def illuminant_class(illuminants) -> str | None:
    """``"NF"``/``"F"`` if ``illuminants`` (names, or one string joined by ``+``) are exactly
    the thesis's set of that class, else None (no thesis counterpart)."""
    if isinstance(illuminants, str):
        return _class_of_joined(illuminants)
    return _class_of(frozenset(illuminants))


@functools.lru_cache(maxsize=256)
def _class_of_joined(joined: str) -> str | None:  # a results row's column: asked per row
    return _class_of(frozenset(joined.split("+")))


def _class_of(names: frozenset) -> str | None:
    for klass, members in CLASS_ILLUMINANTS.items():
        if names == set(members):
            return klass
    return None


def _minus(text: str) -> str:
    return text.replace("-", "−")


#: How Tables A.1/A.2 print each grid-point key: symbol and decimals.
_POINT_FORMAT = {
    "extent": ("e", 0),
    "alpha": ("α", 2),
    "tau": ("τ", 2),
    "b": ("b", 1),
    "c": ("c", 1),
}


def number_text(value: float | None, digits: int = 3) -> str:
    """A thesis number as printed (3 decimals, Unicode minus); ``—`` for an illegible one."""
    return "—" if value is None else _minus(f"{value:.{digits}f}")


def cell_text(cell: dict | None) -> str:
    """A Table A.1/A.2 cell as the thesis prints it: ``2.424 (1.207) e=5``, ``— (1.436) e=3``,
    ``9.891 (5.321)`` or ``—`` (nothing legible)."""
    if not cell or (cell.get("mean") is None and cell.get("std") is None):
        return "—"
    text = f"{number_text(cell.get('mean'))} ({number_text(cell.get('std'))})"
    for key, (symbol, digits) in _POINT_FORMAT.items():
        if key in cell:
            text += f" {symbol}={number_text(cell[key], digits)}"
    return text

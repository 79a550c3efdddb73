"""Let a scene model only what it requires: the cheapest representation within a ΔE budget.

Each candidate is evaluated on the scene's own spectra (illuminants × reflectances); its
cost is the stored values per spectrum (mean over the scene's spectra, spikes included),
ties broken by the operations per multiply. The answer is the cheapest candidate whose
chosen statistic (mean, q97_5, max, …) of ΔE00 is within the budget.
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp

from ..representations import Representation, representation
from ._evaluate import Evaluator
from ._stats import STAT_NAMES, summary_statistics

#: Default candidates: (method, sizes).
DEFAULT_CANDIDATES: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("PS", (4, 6, 8, 12, 16, 24, 32, 48, 64)),
    ("RS", (4, 6, 8, 12, 16, 24, 32, 48, 64)),
    ("RE", (8, 16, 32)),
    ("CS", (5, 7, 9, 11, 15, 21)),
    ("LIN", (3, 4, 5, 6, 8, 10, 12)),
)


@dataclasses.dataclass(frozen=True)
class Candidate:
    rep: Representation
    cost: float
    stats: dict

    @property
    def label(self) -> str:
        return self.rep.label


def rank_representations(
    illuminants,
    reflectances,
    candidates=DEFAULT_CANDIDATES,
    white="reference",
    skipped: list[tuple[str, str]] | None = None,
):
    """Evaluate every candidate on the scene; list of :class:`Candidate` sorted by cost.

    A candidate that cannot be built for this scene (LIN-n with fewer than n spectra to fit)
    is left out; pass a list as ``skipped`` to receive ``(label, reason)`` for each."""
    illuminants = jnp.atleast_2d(jnp.asarray(illuminants))
    reflectances = jnp.atleast_2d(jnp.asarray(reflectances))
    scene = jnp.concatenate([illuminants, reflectances])
    out = []
    for method, sizes in candidates:
        for n in sizes:
            rep = representation(method, n) if not isinstance(method, Representation) else method
            if method == "LIN" and n > scene.shape[0]:
                if skipped is not None:
                    skipped.append(
                        (
                            f"LIN{n}",
                            f"needs at least {n} spectra to fit, the scene has "
                            f"{scene.shape[0]} (illuminants + reflectances)",
                        )
                    )
                continue
            de = Evaluator(rep, illuminants, reflectances, white).delta_e()
            cost = float(jnp.mean(rep.stored_size(scene)))
            out.append(Candidate(rep, cost, summary_statistics(de)))
    return sorted(out, key=lambda c: (c.cost, c.rep.ops_multiply))


def cheapest_representation(
    illuminants,
    reflectances,
    budget: float,
    statistic: str = "mean",
    candidates=DEFAULT_CANDIDATES,
    white: str = "reference",
    skipped: list[tuple[str, str]] | None = None,
) -> tuple[Candidate | None, list[Candidate]]:
    """(cheapest candidate with ``stats[statistic] <= budget`` or None, all ranked);
    ``skipped`` as in :func:`rank_representations`."""
    if statistic not in STAT_NAMES or statistic == "n":
        raise ValueError(f"unknown statistic {statistic!r}; valid: {', '.join(STAT_NAMES[1:])}")
    if not budget > 0:
        raise ValueError(f"budget must be a positive ΔE00, got {budget!r}")
    ranked = rank_representations(illuminants, reflectances, candidates, white, skipped)
    fits = [c for c in ranked if c.stats[statistic] <= budget]
    return (fits[0] if fits else None), ranked

"""Let a scene model only what it requires: the cheapest representation within a ΔE budget.

Each candidate is evaluated on the scene's own spectra (illuminants × reflectances); its
cost is the stored values per spectrum, the mean over all the scene's spectra (illuminants
and reflectances together, spike nodes included: CS/RE store n + 2 per spike node, so a
spiky lamp costs more than n), ties broken by the operations per multiply. The means over
the illuminants alone and over the reflectances alone are kept beside it (tables that list
a method under the illuminants, e.g. ``experiments/methods_table.py``, print the former).
The answer is the cheapest candidate whose chosen statistic (mean, q97_5, max, …) of ΔE00
is within the budget.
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
    """One ranked representation: ``cost`` is the mean stored values per spectrum over all
    the scene's spectra, ``cost_illuminants``/``cost_reflectances`` the means over each
    part, ``stats`` the ΔE00 summary statistics over the scene's pairs."""

    rep: Representation
    cost: float
    stats: dict
    cost_illuminants: float = float("nan")
    cost_reflectances: float = float("nan")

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
    or that is listed twice is left out (once); pass a list as ``skipped`` to receive
    ``(label, reason)`` for each left-out candidate, so a caller can say what it dropped."""
    illuminants = jnp.atleast_2d(jnp.asarray(illuminants))
    reflectances = jnp.atleast_2d(jnp.asarray(reflectances))
    scene = jnp.concatenate([illuminants, reflectances])
    out, seen = [], set()
    for method, sizes in candidates:
        for n in sizes:
            rep = representation(method, n) if not isinstance(method, Representation) else method
            if rep.label in seen:
                if skipped is not None:
                    skipped.append((rep.label, "listed twice; ranked once"))
                continue
            seen.add(rep.label)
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
            out.append(
                Candidate(
                    rep,
                    float(jnp.mean(rep.stored_size(scene))),
                    summary_statistics(de),
                    float(jnp.mean(rep.stored_size(illuminants))),
                    float(jnp.mean(rep.stored_size(reflectances))),
                )
            )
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

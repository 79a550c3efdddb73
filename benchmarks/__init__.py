"""Benchmarks of spectral_jax (``make bench``, or ``python -m benchmarks --out DIR``): speed
and accuracy measured in one run, written as a report. An application outside the package,
on its public names only (tests/test_layering.py checks it).

Sections (each measured here, on this machine, in this run):

1. **numpy/colour-science way vs the JAX evaluator** (PS16 + Mitchell under F, K = 342):
   the same computation written with numpy matrices and ``colour.XYZ_to_Lab`` /
   ``colour.delta_E(..., "CIE 2000")``, data loaded once and vectorised over reflectances,
   one parameter set at a time, against ``Evaluator.batch`` in float64 and float32; the
   ratio of steady-state times, the compile time (first call) and the largest ΔE
   difference between the two ways.
2. **float32 vs float64**: speed, and the largest |ΔE| gap (per pair and of the mean) over
   random parameter sets.
3. **Per-stage time** (filter weights; encode + product + to-XYZ, folded into one product
   R @ G; XYZ → Lab; CIEDE2000) and the **transcendental-count bound**: the elementwise
   transcendental and division operations of the compiled program counted from its
   optimised HLO, times their unit cost measured here, against the measured time per
   parameter set.
4. **K and N scaling** (342 → 10,000 spectra; PS4 … PS32), **peak memory** (max RSS).
5. **Sharding**: the batched evaluator on 1 device vs all local devices (efficiency).
6. **Speed/accuracy frontier**: every method and size (PS also with its Mitchell filter
   tuned by a float32 grid sweep whose best points are re-evaluated in float64) as mean and
   q97.5 ΔE00 and the measured time per (illuminant, reflectance) pair, NF and F; a table
   and a Pareto plot (``frontier.png``).
7. **A large material set**: K spectra of a synthetic hyperspectral texture (10⁶ in full
   mode) evaluated chunk by chunk over K (``evaluation.delta_e_chunked``) for PS16 Mitchell
   and MESE-8: the per-pair cost against K = 342, and the resident memory (peak RSS).

Writes ``report.md``, ``frontier.png`` and ``bench.json`` to ``--out``. ``--quick`` uses
fewer sizes and repetitions; ``--only`` runs some sections (the report then has only
those). Modules: :mod:`.sections` (the measurements), :mod:`.report` (report.md and the
plot), :mod:`.bench` (sizes and the driver), :mod:`.cli` (the command).
"""

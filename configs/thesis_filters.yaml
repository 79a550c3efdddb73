# Tables A.1/A.2 and 7.1 of the thesis (Kment 2011): PS-4/8/16 through each of the eight
# resampling filters, every odd extent 3…21 (dense 5 nm samples the window covers; radius
# r = 2.5·e/Δ_N target spacings, SPEC §4: PS16 e = 3 → 0.28, e = 21 → 1.97), shape
# parameters on the thesis's grids, plus unfiltered PS at the same N for Tables A.1/A.2's
# "none" row and Table 7.1. The report prints the thesis's Tables A.1/A.2/7.1 beside ours.
# Per N and label: box/tent/welch/hann/hamming 10 each, gaussian 10 × 100 alpha,
# lanczos 10 × 100 tau, mitchell 10 × 31 b × 31 c = 9,610 → 11,660 filtered scenarios;
# × 3 N = 34,980 (+3 unfiltered) scenarios, × 2 labels = 69,966 rows (each 3 × 342 pairs);
# 6 are skipped (Mitchell b = 3, c = 1 at extent 3: the kernel is 0 at every dense node).
# The sweeps run in float32 (sweep_dtype auto), their best sets again in float64; PS4, PS8
# and PS16 share one compiled program (sample buckets, README "Compilation"). Wall times of
# the whole run (54 groups, compilation and ~110 MB of output included): docs/timings.md
# (experiments/timings.py); evaluator throughput: `make bench`. See docs/config.md.
# Run:  spectral-jax run configs/thesis_filters.yaml --out runs/thesis_filters
name: thesis_filters
description: >-
  Filter study of the thesis (Tables A.1/A.2, Table 7.1, Figures 4.3, 6.3, 6.4): point
  sampling at 4, 8 and 16 samples through box, tent, Welch, Gaussian, Mitchell, Lanczos,
  Hann and Hamming filters, extents 3 to 21, against unfiltered point sampling.
reflectances: builtin
illuminants:
  NF: [A, B, C]
  F: [FL2, FL7, FL11]
white: reference
batch_size: 256
chunk: 64
scenarios:
  - name: unfiltered
    method: PS
    samples: [4, 8, 16]
  - name: filtered
    method: PS
    samples: [4, 8, 16]
    product: samples
    edge: zero
    filter:
      kind: [box, tent, welch, gaussian, mitchell, lanczos, hann, hamming]
      extent: {grid: [3, 21, 2]}       # thesis extent e → r = 2.5·e/Δ_N per N
      alpha: {grid: [0.05, 5, 0.05]}   # gaussian only
      tau: {grid: [0.05, 5, 0.05]}     # lanczos only
      b: {grid: [-3, 3, 0.2]}          # mitchell only
      c: {grid: [-3, 3, 0.2]}          # mitchell only

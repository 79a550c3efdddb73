# What `make demo` runs (its wall time: docs/timings.md): the study's
# key result in small.
# Unfiltered point sampling is fine under smooth (NF) light and poor under fluorescent (F)
# light; a good resampling filter (e.g. Mitchell, b = -1, c = 0.5, radius 2.5 at PS16) recovers
# most of it, close to Riemann sums (RS), enhanced Riemann sums (RE) and Sun's composite
# model (CS) at the same storage.
name: quickstart
description: >-
  Quick look at the study: PS8/PS16 unfiltered against a few resampling filters over small
  parameter grids, and RS/RE/CS at 16 values, under non-fluorescent (A, B, C) and
  fluorescent (FL2, FL7, FL11) illuminants, on the 342 built-in reflectances.
reflectances: builtin
illuminants:
  NF: [A, B, C]
  F: [FL2, FL7, FL11]
white: reference
# Extents e are the thesis's (dense 5 nm samples): radius r = 2.5·e/Δ_N (PS16: e = 11 → 1.03).
scenarios:
  - name: unfiltered
    method: PS
    samples: [8, 16]
  - name: other methods
    method: [RS, RE]
    samples: 16
  - name: composite
    method: CS
    samples: 16
    basis: [cosine, fourier]
  - name: filtered
    method: PS
    samples: [8, 16]
    filter:
      - kind: [tent, hann]
        extent: {grid: [3, 11, 2]}
      - kind: gaussian
        extent: {grid: [3, 11, 2]}
        alpha: {grid: [0.25, 3, 0.25]}
      - kind: lanczos
        extent: {grid: [3, 11, 2]}
        tau: {grid: [0.5, 4, 0.5]}
      - kind: mitchell
        extent: {grid: [3, 11, 2]}
        b: {grid: [-2, 1, 0.25]}
        c: {grid: [0, 1, 0.25]}
# Gradient tuning (optimistix BFGS; L-BFGS-B from scipy, driven on the objective's compiled
# value-and-gradient) against the thesis-resolution grid search, PS16 Mitchell and Lanczos,
# per illuminant class: the solver beats the best grid point with a few percent of its
# evaluations. (jaxopt-lbfgsb is the same algorithm compiled whole: slow to compile on CPU,
# so the quick look leaves it to optimise_per_illuminant.yaml.)
optimise:
  samples: 16
  filters:
    mitchell:
      tune: [radius, b, c]
      start: {radius: 2.5, b: 0.33, c: 0.33}
    lanczos:
      tune: [radius, tau]
  per: [label]
  solvers: [optimistix-bfgs, scipy-lbfgsb, grid]
  starts: 6

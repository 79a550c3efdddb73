# Held-out scoring of the issue-9 knobs: tune on the rawtoaces 190 spectra (aces190), score
# the tuned settings on the CIE 2017 colour samples (99) and the Munsell matte atlas (UEF,
# 1269 chips, research use only: read from ../shared when present, never shipped — remove
# that line if you do not have it). PS8 and PS16 under F jointly, optimistix BFGS, 6 starts.
# Run: spectral-jax run configs/optimise_beyond_generalise.yaml --out runs/optimise_beyond_generalise
name: optimise_beyond_generalise
reflectances: builtin
illuminants:
  F: [FL2, FL7, FL11]
white: reference
scenarios: []
optimise:
  samples: [8, 16]
  filters:
    mitchell:
      tune: [radius, b, c]
      start: {radius: 2.5, b: 0.33, c: 0.33}
    lanczos_integrated:
      kind: lanczos
      weights: integrated
      tune: [radius, tau]
      bounds: {tau: [0.05, 20]}
    separate_mitchell:
      illuminants: {kind: mitchell, start: {radius: 2.5, b: 0.33, c: 0.33}}
      reflectances: {kind: mitchell, start: {radius: 2.5, b: 0.33, c: 0.33}}
    learned_mitchell:
      kind: mitchell
      wavelengths: learned          # N − 2 inner positions; the first start is uniform
      start: {radius: 2.5, b: 0.33, c: 0.33}
  per: [label]
  solvers: [optimistix-bfgs]
  starts: 6
  max_steps: 250
  heatmap: false
  generalise:
    train: aces190
    test: [cie2017, ../../shared/datasets/munsell_matte_uef_1nm.csv.gz]

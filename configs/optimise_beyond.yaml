# Beyond the thesis's three knobs (issue 9), PS8 and PS16 under F (FL2+FL7+FL11) jointly,
# builtin reflectances (342), optimistix BFGS with 6 starts (24 for lanczos_integrated):
#   mitchell            the thesis's shared Mitchell filter at uniform wavelengths (baseline)
#   lanczos_integrated  Lanczos with integrated weights: continuous in r, no screening
#   separate_mitchell   one Mitchell filter for the lights, another for the materials
#   learned_mitchell    Mitchell + the N sample wavelengths learned (ends fixed at 380/780)
#   meyer_mitchell      Mitchell at Meyer's (1988) Gauss-quadrature wavelengths (x̄+ȳ+z̄)
# Every table shows the unfiltered mean and the start means beside the tuned one. Radius
# bounds of the beyond entries: [0.5, 10.5] (see _beyond.BEYOND_RADIUS_MIN). Lanczos with
# sampled weights is in configs/optimise_per_illuminant.yaml (docs/results.md); the report's
# radius sweep shows sampled beside integrated weights at the tuned τ.
# Run: spectral-jax run configs/optimise_beyond.yaml --out runs/optimise_beyond
# Held-out scoring of the same knobs: configs/optimise_beyond_generalise.yaml.
name: optimise_beyond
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
      starts: 24                    # several basins in (r, τ): 6 starts miss the best one
    separate_mitchell:
      illuminants: {kind: mitchell, start: {radius: 2.5, b: 0.33, c: 0.33}}
      reflectances: {kind: mitchell, start: {radius: 2.5, b: 0.33, c: 0.33}}
    learned_mitchell:
      kind: mitchell
      wavelengths: learned          # N − 2 inner positions; the first start is uniform
      start: {radius: 2.5, b: 0.33, c: 0.33}
    meyer_mitchell:
      kind: mitchell
      wavelengths: meyer-cmf_sum
      start: {radius: 2.5, b: 0.33, c: 0.33}
  per: [label]
  solvers: [optimistix-bfgs]
  starts: 6
  max_steps: 250
  heatmap: false

# The storage frontier (issue 23): every method and size with lights sampled (the thesis's
# setting) and lights dense (the illuminant on the 5 nm grid, only the reflectance
# represented; SPEC §3), against the methods renderers use for compact reflectances: the
# bounded maximum-entropy spectral estimate (MESE-n, Peters et al. 2019) and the RGB sigmoid
# (SIGMOID-3, Jakob & Hanika 2019), both reflectance-only (their lights stay dense).
# Tuned representations join through the `optimise:` section, tuned on these 342
# reflectances (in-sample; held-out scores: configs/optimise_beyond_generalise.yaml and
# experiments/learned_warp.py): PS-N with its Mitchell filter tuned, PS-N with the filter
# and the N − 2 inner wavelengths learned (lights sampled, the thesis's setting), MESE-n
# with its warp learned (`tune: [warp]`; lights dense), PS-N with a learned prefilter
# (`kind: free`, L-BFGS from the tuned Mitchell's weights; lights sampled). One BFGS start each (the given
# start: the thesis's Mitchell start at uniform wavelengths, the linear warp) and at most
# 100 steps keep the run affordable on two CPU cores; so does leaving out PS's
# `product: interpolants` (in an earlier run of this config, with lights dense, within 0.04
# mean ΔE00 of `samples` at every N).
# The report's "Storage frontier" section (frontier.csv, figures/frontier.png) puts every
# row and tuned entry on one table; the README's table is
#   python experiments/frontier_table.py runs/frontier --write README.md
# Run: spectral-jax run configs/frontier.yaml --out runs/frontier
name: frontier
description: >-
  Stored values against mean ΔE00 for PS, RS, RE, CS, LIN with lights sampled and dense,
  MESE-4/6/8/16 and SIGMOID-3 with lights dense, under non-fluorescent (A, B, C) and
  fluorescent (FL2, FL7, FL11) illuminants, on the 342 built-in reflectances.
reflectances: builtin
illuminants:
  NF: [A, B, C]
  F: [FL2, FL7, FL11]
white: reference
scenarios:
  - name: point sampling
    method: PS
    samples: [4, 6, 8, 16]
    lights: [sampled, dense]
  - name: bins and bases
    method: [RS, RE, LIN]
    samples: [4, 6, 8, 16]
    lights: [sampled, dense]
  - name: composite
    method: CS
    samples: [5, 7, 9, 15]
    lights: [sampled, dense]
  - name: moments
    method: MESE
    samples: [4, 6, 8, 16]
  - name: sigmoid
    method: SIGMOID
    samples: 3
optimise:
  samples: [4, 6, 8, 16]
  filters:
    mitchell:
      tune: [radius, b, c]
      start: {radius: 2.5, b: 0.33, c: 0.33}
    learned_mitchell:
      kind: mitchell
      wavelengths: learned          # N − 2 inner positions; the start is uniform
      start: {radius: 2.5, b: 0.33, c: 0.33}
    learned_warp:
      tune: [warp]                  # MESE-n, the 7 gap logits of the 9-knot warp
    learned_prefilter:              # PS-N's whole N × 81 matrix (issue 24), from the tuned
      kind: free                    # Mitchell's weights; stored values stay N (the matrix
      from: mitchell                # is the renderer's import step); in-sample, no
      smoothness: 1.0               # validation set: held-out scores and early stopping
      max_steps: 200                # are configs/learned_prefilter.yaml's
  per: [label]
  solvers: [optimistix-bfgs]
  starts: 1
  max_steps: 100
  heatmap: false

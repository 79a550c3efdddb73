# The storage frontier (issue 23): every method and size with lights sampled (the thesis's
# setting) and lights dense (the illuminant on the 5 nm grid, only the reflectance
# represented; SPEC §3), against the methods renderers use for compact reflectances: the
# bounded maximum-entropy spectral estimate (MESE-n, Peters et al. 2019) and the RGB sigmoid
# (SIGMOID-3, Jakob & Hanika 2019), both reflectance-only (their lights stay dense).
# A skeleton: the learned MESE warp, tuned PS filters and learned PS wavelengths join it
# through an `optimise:` section once their tuning entries exist.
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
  - name: point sampling interpolants
    method: PS
    samples: [4, 6, 8, 16]
    product: interpolants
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

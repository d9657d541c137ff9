# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: pacejka89_paper
description: >
  The paper's tire lateral force: Pacejka '89 (Bakker–Nyborg–Pacejka) with the coefficients of
  the paper's Table 3, written out here so that a tire swap is a one-file change. Camber γ = 0.
parameters:
  # Table 3 [P]
  a0: 1.3
  a1: 2.117302
  a2: 1107.127089
  a3: 1815.614546
  a4: 9.049286
  a5: 0.0
  a6: 0.379372
  a7: -4.060309
  a8: 0.0
  a9: 0.0
  a10: 0.0
  a11: 0.0
  a12: 0.0
  a13: 0.0
inputs:
  - {name: alpha, to: formula.alpha, unit: rad, doc: "slip angle"}
  - {name: fz, to: formula.fz, unit: N, doc: "vertical load"}
outputs:
  - {name: fy, from: formula.fy, unit: N, doc: "lateral force along the wheel's axis, opposing the slip"}
blocks:
  formula:
    type: pacejka89
    params: {a0: a0, a1: a1, a2: a2, a3: a3, a4: a4, a5: a5, a6: a6, a7: a7, a8: a8, a9: a9, a10: a10, a11: a11, a12: a12, a13: a13}

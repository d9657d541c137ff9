# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: fuzzy_mr_paper
description: >
  The paper's fuzzy controller of one MR damper (§5, Tables 1–2): three inputs scaled and
  saturated to [−1, 1] — X1 = K_rv (ż_anchor − ż_wheel), X2 = K_v ż_anchor, X3 = K_a z̈_anchor —
  three triangular MFs each, 27 Sugeno rules with singletons I1…I5, product AND, weighted
  average; the current command is K_i·u (the damper clips it to [0, i_max]).
parameters:
  k_rv: 2.0              # 1/(m/s): X1 gain, 1/0.5 [P; sign A]
  k_v: 2.0               # 1/(m/s): X2 gain, 1/0.5 [P]
  k_a: "1/7"             # 1/(m/s²): X3 gain [P]
  k_i: 1.8               # A: output gain [P]
inputs:
  - {name: anchor_vz, to: [relative.in1, fis.in2], unit: m/s, doc: "anchor (chassis) vertical velocity"}
  - {name: wheel_vz, to: relative.in2, unit: m/s, doc: "wheel vertical velocity"}
  - {name: anchor_az, to: fis.in3, unit: m/s^2, doc: "anchor vertical acceleration"}
outputs:
  - {name: current, from: current.out, unit: A, doc: "coil current command"}
blocks:
  relative: {type: sum, params: {signs: "+-"}, doc: "chassis minus wheel vertical velocity"}
  fis:
    type: fuzzy_sugeno
    params:
      # MFs: MATLAB's evenly spaced three-MF grid on [−1, 1] [A]
      inputs:
        - {name: X1, gain: k_rv, range: [-1, 1], mfs: {N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [tri, 0, 1, 2]}}
        - {name: X2, gain: k_v, range: [-1, 1], mfs: {N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [tri, 0, 1, 2]}}
        - {name: X3, gain: k_a, range: [-1, 1], mfs: {N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [tri, 0, 1, 2]}}
      outputs: {I1: 0, I2: 0.25, I3: 0.5, I4: 0.75, I5: 1}   # [P]
      # Table 2 as RULE[X1][X2][X3] (MODEL.md §6: the reading that makes it a skyhook law) [P]
      rules:
        - [[I5, I4, I3], [I1, I1, I1], [I1, I1, I2]]
        - [[I4, I1, I1], [I1, I1, I1], [I1, I1, I4]]
        - [[I2, I1, I1], [I1, I1, I1], [I3, I4, I5]]
  current: {type: gain, params: {k: k_i}}
connections:
  - relative.out -> fis.in1
  - fis.out -> current.in

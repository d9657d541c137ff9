# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: spring_eq11
description: >
  The paper's polynomial suspension spring (Eq. 11, kN from m) at one corner, with its
  compression measured from the static position: x = x_static + (z_wheel − z_anchor), both
  heights measured from static equilibrium. x_static solves F(x_static) = static_load exactly
  (polyroot), so the model starts in equilibrium. Shared by every suspension variant.
parameters:
  static_load: 4483.0   # N, sprung load the corner carries at rest [derived in dlc.yaml from mass and CG]
  # Eq. 11 coefficients, highest power first, F in kN, x in m [P]
  c6: 36e5
  c5: -9e5
  c4: -60207.3
  c3: 46138
  c2: -5171.9
  c1: 219.3
  c0: 0.6695
  # static compression, m: the root in [0, 0.15] m (unique there for loads above 3.89 kN) [S: computed]
  x_static: "polyroot(static_load / 1000, 0, 0.15, c6, c5, c4, c3, c2, c1, c0)"
inputs:
  - {name: anchor_z, to: compression.in2, unit: m, doc: "anchor height from static"}
  - {name: wheel_z, to: compression.in1, unit: m, doc: "wheel height from static"}
outputs:
  - {name: x, from: compression.out, unit: m, doc: "spring compression, positive = compressed"}
  - {name: f, from: spring.f, unit: N, doc: "spring force on the chassis, up"}
blocks:
  static: {type: constant, params: {value: x_static}}
  compression: {type: sum, params: {signs: "+-+"}}
  spring: {type: spring_poly, params: {coeffs: [c6, c5, c4, c3, c2, c1, c0], unit_scale: 1000}}
connections:
  - static.out -> compression.in3
  - compression.out -> spring.x

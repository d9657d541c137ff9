# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: passive_suspension
description: >
  Passive corner suspension: the paper's polynomial spring and a linear damper (c = 3200 N·s/m).
  Exposes the same ports as mr_fuzzy.yaml (the anchor acceleration feeds nothing here, and the
  coil current is zero) so that the two swap as variants.
parameters:
  static_load: 4483.0   # N, corner load at rest [derived in dlc.yaml]
  c: 3200.0             # damping coefficient, N·s/m [P]
inputs:
  - {name: anchor_z, to: spring.anchor_z, unit: m, doc: "anchor height from static"}
  - {name: wheel_z, to: spring.wheel_z, unit: m, doc: "wheel height from static"}
  - {name: anchor_vz, to: rate.in2, unit: m/s, doc: "anchor vertical velocity"}
  - {name: wheel_vz, to: rate.in1, unit: m/s, doc: "wheel vertical velocity"}
  - {name: anchor_az, to: [], unit: m/s^2, doc: "anchor vertical acceleration (unused by the passive damper)"}
outputs:
  - {name: f, from: total.out, unit: N, doc: "spring + damper force on the chassis, up"}
  - {name: x, from: spring.x, unit: m, doc: "compression"}
  - {name: current, from: no_current.out, unit: A, doc: "coil current (none)"}
blocks:
  spring: {use: spring_eq11.yaml, params: {static_load: static_load}}
  rate: {type: sum, params: {signs: "+-"}, doc: "compression rate, wheel minus anchor velocity"}
  damper: {type: damper_linear, params: {c: c}}
  total: {type: sum, params: {signs: "++"}}
  no_current: {type: constant, params: {value: 0.0}}
connections:
  - rate.out -> damper.v
  - spring.f -> total.in1
  - damper.f -> total.in2

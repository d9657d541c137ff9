# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: mr_fuzzy_suspension
description: >
  Semi-active corner suspension: the paper's polynomial spring and a magnetorheological damper
  (Kwok's tanh model, Eqs. 12–15) whose coil current comes from the paper's fuzzy controller
  (blocks/controller/fuzzy_mr_paper.yaml). The controller's acceleration input is the anchor's
  vertical acceleration at the previous major step (a `memory` block): the current one would
  close an algebraic loop through current → force → acceleration.
parameters:
  static_load: 4483.0   # N, corner load at rest [derived in dlc.yaml]
  i_max: 1.0            # A, largest coil current [P: the paper's safety limit]
inputs:
  - {name: anchor_z, to: spring.anchor_z, unit: m, doc: "anchor height from static"}
  - {name: wheel_z, to: spring.wheel_z, unit: m, doc: "wheel height from static"}
  - {name: anchor_vz, to: [rate.in2, controller.anchor_vz], unit: m/s, doc: "anchor vertical velocity"}
  - {name: wheel_vz, to: [rate.in1, controller.wheel_vz], unit: m/s, doc: "wheel vertical velocity"}
  - {name: anchor_az, to: az_previous.in, unit: m/s^2, doc: "anchor vertical acceleration"}
outputs:
  - {name: f, from: total.out, unit: N, doc: "spring + damper force on the chassis, up"}
  - {name: x, from: spring.x, unit: m, doc: "compression"}
  - {name: current, from: damper.i, unit: A, doc: "coil current applied (clipped to [0, i_max])"}
blocks:
  spring: {use: spring_eq11.yaml, params: {static_load: static_load}}
  rate: {type: sum, params: {signs: "+-"}, doc: "compression rate, wheel minus anchor velocity"}
  az_previous: {type: memory, doc: "anchor acceleration at the previous major step"}
  controller: {use: ../controller/fuzzy_mr_paper.yaml}
  damper: {type: damper_mr_tanh, params: {i_max: i_max}}
  total: {type: sum, params: {signs: "++"}}
connections:
  - az_previous.out -> controller.anchor_az
  - rate.out -> damper.v
  - spring.x -> damper.x
  - controller.current -> damper.current
  - spring.f -> total.in1
  - damper.f -> total.in2

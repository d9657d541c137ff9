# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: passive_suspension
description: Linear spring and viscous damper between body and wheel.
parameters:
  ks: 30000.0   # spring, N/m
  cs: 3200.0    # damper, N·s/m
inputs:
  - {name: deflection, to: spring.in, unit: m, doc: body minus wheel displacement}
  - {name: rate, to: damper.in, unit: m/s, doc: body minus wheel velocity}
  - {name: body_velocity, to: [], unit: m/s, doc: unused by the passive suspension}
outputs:
  - {name: force, from: total.out, unit: N, doc: "force on the body, downward positive for compression"}
blocks:
  spring: {type: gain, params: {k: ks}}
  damper: {type: gain, params: {k: cs}}
  total:  {type: sum, params: {signs: "++"}}
connections:
  - spring.out -> total.in1
  - damper.out -> total.in2

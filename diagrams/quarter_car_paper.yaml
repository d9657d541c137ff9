# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: quarter_car_paper
description: >
  One front corner of the paper's vehicle as a quarter car: the corner's share of the chassis
  on the Eq. 11 spring and the passive damper, the 60 kg wheel, the trilinear tire. Dropped from
  the unloaded spring (and the tire just touching the ground), it settles to the static
  equilibrium of MODEL.md: compression 0.0847 m, tire deflection (4483 N + 60 kg · g)/200 kN/m.
  tests/engine.rs checks the values it settles to.
solver: {method: rk4, dt: 0.001, t_end: 20.0}
parameters:
  corner_load: "1715 * 9.81 * 1.885 / (2 * 3.537)"   # N, front corner load at rest (4483 N) [P, S: statics]
  g: 9.81                                            # m/s² [S]
  sprung_mass: "corner_load / g"                     # kg carried by this corner
  wheel_mass: 60.0                                   # kg [P]
  c: 3200.0                                          # N·s/m [P]
blocks:
  body_v: {type: integrator, doc: "sprung-mass velocity, m/s"}
  body_z: {type: integrator, doc: "sprung-mass height from its unloaded position, m"}
  body_acc: {type: expr, params: {inputs: [f_susp], expr: "f_susp / sprung_mass - g"}}
  compression: {type: sum, params: {signs: "+-"}, doc: "wheel minus body height = spring compression, m"}
  rate: {type: sum, params: {signs: "+-"}}
  spring: {type: spring_poly}
  damper: {type: damper_linear, params: {c: c}}
  f_susp: {type: sum, params: {signs: "++"}}
  wheel: {type: wheel_vertical, params: {mass: wheel_mass, g: g}}
  tire_deflection: {type: gain, params: {k: -1.0}, doc: "the ground is at the wheel's starting height"}
  tire: {type: tire_vertical}
connections:
  - body_acc.out -> body_v.in
  - body_v.out -> body_z.in
  - wheel.z -> compression.in1
  - body_z.out -> compression.in2
  - wheel.vz -> rate.in1
  - body_v.out -> rate.in2
  - compression.out -> spring.x
  - rate.out -> damper.v
  - spring.f -> f_susp.in1
  - damper.f -> f_susp.in2
  - f_susp.out -> body_acc.f_susp
  - f_susp.out -> wheel.f_susp
  - wheel.z -> tire_deflection.in
  - tire_deflection.out -> tire.deflection
  - tire.fz -> wheel.f_tire
log: [body_z.out, wheel.z, compression.out, tire_deflection.out, spring.f, tire.fz]

# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: quarter_car_corner
description: >
  The paper's front corner as a quarter car driven by the road height under its tire: the
  corner's share of the chassis on the Eq. 11 spring and the passive damper, the 60 kg wheel,
  the trilinear tire (diagrams/quarter_car_paper.yaml with a road input). It starts at rest in
  its static equilibrium over a level road (to the 0.1 mm of the static compression; the body
  settles 2 µm). examples/fmi/README.md exports it as an FMU.
solver: {method: rk4, dt: 0.001, t_end: 5.0}
parameters:
  corner_load: {value: "1715 * 9.81 * 1.885 / (2 * 3.537)", unit: N, doc: "front corner load at rest (4483 N) [P, S: statics]"}
  g: {value: 9.81, unit: m/s2, doc: "[S]"}
  sprung_mass: {value: "corner_load / g", unit: kg, doc: carried by this corner}
  wheel_mass: {value: 60.0, unit: kg, doc: "[P]"}
  c: {value: 3200.0, unit: N.s/m, doc: "passive damping [P]"}
  compression0: {value: 0.0847, unit: m, doc: "static spring compression (MODEL.md) [S]"}
  tire_deflection0: {value: "(corner_load + wheel_mass * g) / 200000", unit: m, doc: "static tire deflection [S]"}
inputs:
  - {name: road, to: tire_deflection.in1, unit: m, default: 0.0, doc: road height under the tire}
outputs:
  - {name: body_z, from: body_z.out, unit: m, doc: sprung-mass height from its static position}
  - {name: wheel_z, from: wheel.z, unit: m, doc: wheel height from its static position}
  - {name: body_acc, from: body_acc.out, unit: m/s2, doc: sprung-mass acceleration}
  - {name: tire_force, from: tire.fz, unit: N, doc: vertical tire force}
blocks:
  body_v: {type: integrator, doc: "sprung-mass velocity, m/s"}
  body_z: {type: integrator, doc: "sprung-mass height from its static position, m"}
  body_acc: {type: expr, params: {inputs: [f_susp], expr: "f_susp / sprung_mass - g"}}
  compression: {type: sum, params: {signs: "+-+"}, doc: "wheel minus body height plus the static compression, m"}
  static: {type: constant, params: {value: compression0}}
  rate: {type: sum, params: {signs: "+-"}}
  spring: {type: spring_poly}
  damper: {type: damper_linear, params: {c: c}}
  f_susp: {type: sum, params: {signs: "++"}}
  wheel: {type: wheel_vertical, params: {mass: wheel_mass, g: g}}
  tire_deflection: {type: sum, params: {signs: "+-+"}, doc: "road minus wheel height plus the static deflection, m"}
  tire_static: {type: constant, params: {value: tire_deflection0}}
  tire: {type: tire_vertical}
connections:
  - body_acc.out -> body_v.in
  - body_v.out -> body_z.in
  - wheel.z -> compression.in1
  - body_z.out -> compression.in2
  - static.out -> compression.in3
  - wheel.vz -> rate.in1
  - body_v.out -> rate.in2
  - compression.out -> spring.x
  - rate.out -> damper.v
  - spring.f -> f_susp.in1
  - damper.f -> f_susp.in2
  - f_susp.out -> body_acc.f_susp
  - f_susp.out -> wheel.f_susp
  - wheel.z -> tire_deflection.in2
  - tire_static.out -> tire_deflection.in3
  - tire_deflection.out -> tire.deflection
  - tire.fz -> wheel.f_tire
log: [body_z.out, wheel.z, compression.out, tire_deflection.out, tire.fz, road.out]

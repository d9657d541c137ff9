# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: quarter_car_variants
description: >
  The quarter car with its suspension as a swappable subsystem from blocks/quarter_car/:
  `--variant suspension=skyhook` replaces the passive damper by an on-off skyhook controller.
solver: {method: rk4, dt: 0.001, t_end: 5.0}
parameters:
  ms: 430.0
  mu: 60.0
  kt: 200000.0
variants:
  suspension: {default: passive, blocks: [susp], doc: the suspension law}
blocks:
  road: {type: step, params: {time: 0.5, after: 0.05}}
  susp:
    variant: passive
    params: {ks: 30000.0}
    choices:
      passive: {use: blocks/quarter_car/passive.yaml, params: {cs: 3200.0}}
      skyhook: {use: blocks/quarter_car/skyhook.yaml}
  zs: {type: integrator}
  vs: {type: integrator}
  zu: {type: integrator}
  vu: {type: integrator}
  deflection: {type: sum, params: {signs: "+-"}}
  rate: {type: sum, params: {signs: "+-"}}
  tire_defl: {type: sum, params: {signs: "+-"}}
  tire: {type: gain, params: {k: kt}}
  f_wheel: {type: sum, params: {signs: "+-"}}
  acc_s: {type: gain, params: {k: "-1/ms"}}
  acc_u: {type: gain, params: {k: "1/mu"}}
connections:
  - zs.out -> deflection.in1
  - zu.out -> deflection.in2
  - vs.out -> rate.in1
  - vu.out -> rate.in2
  - deflection.out -> susp.deflection
  - rate.out -> susp.rate
  - vs.out -> susp.body_velocity
  - zu.out -> tire_defl.in1
  - road.out -> tire_defl.in2
  - tire_defl.out -> tire.in
  - susp.force -> f_wheel.in1
  - tire.out -> f_wheel.in2
  - susp.force -> acc_s.in
  - f_wheel.out -> acc_u.in
  - acc_s.out -> vs.in
  - vs.out -> zs.in
  - acc_u.out -> vu.in
  - vu.out -> zu.in
log: [zs.out, zu.out, susp.force]
metrics:
  body_peak_m: {signal: zs.out, reduce: max_abs}
  body_rms_m: {signal: zs.out, reduce: rms}

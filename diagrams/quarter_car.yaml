# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: quarter_car
description: >
  Linear quarter car (two masses, displacements from static equilibrium) over a 0.05 m road step
  at t = 0.5 s. tests/engine.rs checks it against a hand-written RK4 and the exact solution.
solver: {method: rk4, dt: 0.01, t_end: 20.0}
parameters:
  ms: 430.0      # sprung mass, kg
  mu: 60.0       # unsprung mass, kg
  ks: 30000.0    # suspension spring, N/m
  cs: 3200.0     # suspension damper, N·s/m
  kt: 200000.0   # tire vertical stiffness, N/m
  step_height: 0.05   # road step, m
  step_time: 0.5      # s
blocks:
  road:      {type: step, params: {time: step_time, before: 0.0, after: step_height}}
  zs:        {type: integrator, doc: "sprung-mass displacement, m"}
  vs:        {type: integrator, doc: "sprung-mass velocity, m/s"}
  zu:        {type: integrator, doc: "wheel displacement, m"}
  vu:        {type: integrator, doc: "wheel velocity, m/s"}
  deflection: {type: sum, params: {signs: "+-"}}
  rate:      {type: sum, params: {signs: "+-"}}
  spring:    {type: gain, params: {k: ks}}
  damper:    {type: gain, params: {k: cs}}
  f_susp:    {type: sum, params: {signs: "++"}}
  tire_defl: {type: sum, params: {signs: "+-"}}
  tire:      {type: gain, params: {k: kt}}
  f_wheel:   {type: sum, params: {signs: "+-"}}
  acc_s:     {type: gain, params: {k: "-1/ms"}}
  acc_u:     {type: gain, params: {k: "1/mu"}}
connections:
  - zs.out -> deflection.in1
  - zu.out -> deflection.in2
  - vs.out -> rate.in1
  - vu.out -> rate.in2
  - deflection.out -> spring.in
  - rate.out -> damper.in
  - spring.out -> f_susp.in1
  - damper.out -> f_susp.in2
  - zu.out -> tire_defl.in1
  - road.out -> tire_defl.in2
  - tire_defl.out -> tire.in
  - f_susp.out -> f_wheel.in1
  - tire.out -> f_wheel.in2
  - f_susp.out -> acc_s.in
  - f_wheel.out -> acc_u.in
  - acc_s.out -> vs.in
  - vs.out -> zs.in
  - acc_u.out -> vu.in
  - vu.out -> zu.in
log: [zs.out, vs.out, zu.out, vu.out, road.out, f_susp.out]

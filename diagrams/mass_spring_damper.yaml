# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: mass_spring_damper
description: >
  1-DOF oscillator m x'' + c x' + k x = F(t), driven by a unit force step at t = 1 s.
  The closed-form response is checked in tests/engine.rs.
solver: {method: rk4, dt: 0.01, t_end: 10.0}
parameters:
  m: 1.0      # mass, kg
  k: 4.0      # stiffness, N/m
  c: 0.4      # damping, N·s/m
blocks:
  force: {type: step, params: {time: 1.0, before: 0.0, after: 1.0}}
  sum:   {type: sum, params: {signs: "+--"}}
  inv_m: {type: gain, params: {k: "1/m"}}
  v:     {type: integrator, params: {x0: 0.0}}
  x:     {type: integrator, params: {x0: 0.0}}
  kx:    {type: gain, params: {k: k}}
  cv:    {type: gain, params: {k: c}}
connections:
  - force.out -> sum.in1
  - kx.out -> sum.in2
  - cv.out -> sum.in3
  - sum.out -> inv_m.in
  - inv_m.out -> v.in
  - v.out -> x.in
  - x.out -> kx.in
  - v.out -> cv.in
log: [x.out, v.out]
metrics:
  x_peak: {signal: x.out, reduce: max_abs}
plots:
  position: {ylabel: "x (m)", series: [{y: x.out}]}

# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: bouncing_ball
description: >-
  A ball dropped from 10 m with restitution 0.8 (g = 9.81 m/s²): the velocity integrator is
  reset to −0.8 × its state when the position falls through zero, each impact located as an
  event (the closed form is in tests/events.rs).
solver: {method: rk45, t_end: 10, rtol: 1e-10, atol: 1e-12}
parameters:
  g: 9.81      # m/s², standard gravity
  restitution: 0.8  # coefficient of restitution (assumed)
  h0: 10.0     # m, drop height
blocks:
  gravity: {type: constant, params: {value: "-g"}}
  v: {type: integrator, params: {x0: 0.0, reset: falling}}
  x: {type: integrator, params: {x0: h0}}
  rebound: {type: gain, params: {k: "-restitution"}}
connections:
  - gravity.out -> v.in
  - v.out -> x.in
  - x.out -> v.reset
  - v.state -> rebound.in
  - rebound.out -> v.x0
log: [x.out, v.out]
metrics:
  height_final: {signal: x.out, reduce: final}

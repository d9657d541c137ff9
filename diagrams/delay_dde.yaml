# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: delay_dde
description: >-
  The delay differential equation x'(t) = −x(t − 1) with x = 1 for t ≤ 0, from an integrator and
  a `transport_delay`: by the method of steps x = 1 − t on [0, 1] and 1 − t + (t − 1)²/2 on
  [1, 2], so x(1) = 0 and x(2) = −0.5, which RK4 reproduces to rounding, and to 2e-8 where the
  history's cubic straddles its kink at t = 1 (tests/control.rs).
solver: {method: rk4, dt: 0.01, t_end: 2}
blocks:
  x: {type: integrator, params: {x0: 1.0}}
  past: {type: transport_delay, params: {delay: 1.0, initial: 1.0}}
  minus: {type: gain, params: {k: -1}}
connections:
  - x.out -> past.in
  - past.out -> minus.in
  - minus.out -> x.in

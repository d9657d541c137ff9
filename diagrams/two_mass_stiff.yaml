# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: two_mass_stiff
description: >-
  Two masses on springs, one joint very stiff: a slow 0.71 rad/s mode next to a fast 1414 rad/s
  one. RK4 at dt = 0.01 s blows up (h·ω = 14 lies outside its stability region); the stiff
  method steps over the fast mode (tests/solvers.rs).
solver: {method: stiff, t_end: 10, rtol: 1e-6, atol: 1e-9}
parameters:
  m: 1.0          # kg, each mass (assumed)
  k_soft: 1.0     # N/m, ground spring (assumed): the slow mode
  k_stiff: 1.0e6  # N/m, joint between the masses (assumed): ω ≈ √(2·k_stiff/m) ≈ 1414 rad/s
  c_stiff: 10.0   # N·s/m, joint damping (assumed)
blocks:
  v1: {type: integrator}
  x1: {type: integrator, params: {x0: 1.0}}
  v2: {type: integrator}
  x2: {type: integrator, params: {x0: 1.0}}
  stretch: {type: sum, params: {signs: "+-"}}
  rate: {type: sum, params: {signs: "+-"}}
  joint: {type: gain, params: {k: k_stiff}}
  joint_damping: {type: gain, params: {k: c_stiff}}
  joint_force: {type: sum, params: {signs: "++"}}
  ground: {type: gain, params: {k: k_soft}}
  f1: {type: sum, params: {signs: "--"}}
  a1: {type: gain, params: {k: "1/m"}}
  a2: {type: gain, params: {k: "1/m"}}
connections:
  - x1.out -> stretch.in1
  - x2.out -> stretch.in2
  - v1.out -> rate.in1
  - v2.out -> rate.in2
  - stretch.out -> joint.in
  - rate.out -> joint_damping.in
  - joint.out -> joint_force.in1
  - joint_damping.out -> joint_force.in2
  - x1.out -> ground.in
  - ground.out -> f1.in1
  - joint_force.out -> f1.in2
  - f1.out -> a1.in
  - joint_force.out -> a2.in
  - a1.out -> v1.in
  - v1.out -> x1.in
  - a2.out -> v2.in
  - v2.out -> x2.in
log: [x1.out, x2.out]

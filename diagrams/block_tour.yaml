# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: block_tour
description: >-
  The control library in one model: a cart with viscous friction, pushed through a
  gear with backlash by a rate-limited force that follows a repeating profile, quantized like a
  DAC; a 2-D table derates the force with speed and temperature, a multiport switch picks the
  profile, a sampled integrator, filter and state-space observer run at 10 ms, a hit crossing
  counts passes through the origin, and a variable delay replays the position. tests/control.rs
  runs it under rk45, radau5 and rk4. The rate limiter, the
  backlash and the quantizer act from major step to major step (Simulink's rules), so the
  trajectories depend on the steps taken (x at 6 s differs by 4 mm between rk45 and radau5).
  With Coulomb friction the cart would stick at rest and the sign model chatter: the run
  stops as Zeno, correctly.
solver: {method: rk45, t_end: 6, rtol: 1e-8, atol: 1e-10, max_step: 0.01}
parameters:
  m: 2.0          # kg, cart mass (assumed)
  c_viscous: 0.5  # N·s/m, viscous friction (assumed)
blocks:
  profile_a: {type: repeating_table, params: {time: [0, 1, 2, 3], values: [0, 6, -6, 0]}}
  profile_b: {type: triangle, params: {amplitude: 4, frequency: 0.5}}
  choice: {type: constant, params: {value: 1}}
  pick: {type: multiport_switch, params: {inputs: 2}}
  dac: {type: quantizer, params: {interval: 0.25}}
  slew: {type: rate_limiter, params: {rising: 20, falling: -20}}
  temperature: {type: constant, params: {value: 40}}
  derate:
    type: lookup_2d
    params: {row: [0, 2], col: [20, 80], table: [[1.0, 0.8], [0.9, 0.6]]}
  force: {type: product, params: {inputs: 2}}
  gear: {type: backlash, params: {width: 0.02}}
  spring: {type: gain, params: {k: 100}}
  stretch: {type: sum, params: {signs: "+-"}}
  friction: {type: gain, params: {k: c_viscous}}
  net: {type: sum, params: {signs: "+-"}}
  accel: {type: gain, params: {k: "1/m"}}
  v: {type: integrator}
  x: {type: integrator}
  speed: {type: abs}
  drive_pos: {type: integrator}
  passes: {type: hit_crossing, params: {offset: 0}}
  count: {type: discrete_integrator, params: {sample_time: 0.01, gain: 100}}
  smooth: {type: discrete_tf, params: {num: [0.1], den: [1, -0.9], sample_time: 0.01}}
  observer:
    type: discrete_ss
    params: {A: [[1, 0.01], [0, 1]], B: [[0], [0.01]], C: [[1, 0]], sample_time: 0.01}
  replay_delay: {type: constant, params: {value: 0.25}}
  replay: {type: variable_delay, params: {max_delay: 0.5}}
connections:
  - profile_a.out -> pick.in1
  - profile_b.out -> pick.in2
  - choice.out -> pick.control
  - pick.out -> dac.in
  - dac.out -> slew.in
  - slew.out -> force.in1
  - speed.out -> derate.in1
  - temperature.out -> derate.in2
  - derate.out -> force.in2
  - force.out -> drive_pos.in
  - drive_pos.out -> gear.in
  - gear.out -> stretch.in1
  - x.out -> stretch.in2
  - stretch.out -> spring.in
  - v.out -> friction.in
  - spring.out -> net.in1
  - friction.out -> net.in2
  - net.out -> accel.in
  - accel.out -> v.in
  - v.out -> x.in
  - v.out -> speed.in
  - x.out -> passes.in
  - passes.out -> count.in
  - x.out -> smooth.in
  - accel.out -> observer.in
  - x.out -> replay.in
  - replay_delay.out -> replay.delay

# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: dc_motor_pi_sampled
description: >-
  The DC motor of dc_motor_pi.yaml under the same PI controller sampled every 10 ms
  (`pid_discrete`, backward Euler, clamping anti-windup); its output is held between samples
  (tests/control.rs compares it with the continuous loop).
solver: {method: rk4, dt: 0.001, t_end: 4}
parameters:
  J: 0.01      # kg·m², rotor inertia [CTMS DC Motor Speed]
  b: 0.1       # N·m·s, viscous friction [CTMS]
  K: 0.01      # N·m/A = V·s/rad, torque and back-emf constant [CTMS]
  R: 1.0       # Ω, armature resistance [CTMS]
  L: 0.5       # H, armature inductance [CTMS]
  speed: 1.0   # rad/s, setpoint step at t = 0.1 s (assumed)
  v_max: 12.0  # V, supply limit (assumed)
blocks:
  setpoint: {type: step, params: {time: 0.1, after: speed}}
  ctl:
    type: pid_discrete
    params: {kp: 100, ki: 200, u_min: "-v_max", u_max: v_max, anti_windup: clamping, method: backward_euler, sample_time: 0.01}
  # x = [ω, i]: ω' = (K i − b ω)/J, i' = (V − R i − K ω)/L
  motor:
    type: state_space
    params:
      A: [["-b/J", "K/J"], ["-K/L", "-R/L"]]
      B: [[0], ["1/L"]]
      C: [[1, 0]]
connections:
  - setpoint.out -> ctl.r
  - motor.out -> ctl.y
  - ctl.u -> motor.in

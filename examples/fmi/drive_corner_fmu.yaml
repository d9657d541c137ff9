# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: drive_corner_fmu
description: >
  The quarter-car corner, exported as an FMU (examples/fmi/README.md writes
  out/fmi/quarter_car_corner.fmu), imported back and driven over a 5 cm road step at t = 1 s.
  drive_corner.yaml is the same with the corner as a subsystem: tests/fmi.rs checks that both
  give the same signals.
solver: {method: rk4, dt: 0.001, t_end: 3.0}
parameters:
  step_height: 0.05   # m [A]
blocks:
  road: {type: step, params: {time: 1.0, before: 0.0, after: step_height}}
  corner: {type: fmu, params: {file: ../../out/fmi/quarter_car_corner.fmu, sample_time: 0.001}}
connections:
  - road.out -> corner.road
log: [road.out, corner.body_z, corner.wheel_z, corner.body_acc, corner.tire_force]

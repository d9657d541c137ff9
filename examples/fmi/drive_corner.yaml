# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: drive_corner
description: >
  The quarter-car corner as a subsystem, driven over a 5 cm road step at t = 1 s: the reference
  for drive_corner_fmu.yaml, which runs the same corner as an imported FMU.
solver: {method: rk4, dt: 0.001, t_end: 3.0}
parameters:
  step_height: 0.05   # m [A]
blocks:
  road: {type: step, params: {time: 1.0, before: 0.0, after: step_height}}
  corner: {use: quarter_car_corner.yaml}
connections:
  - road.out -> corner.road
log: [road.out, corner.body_z, corner.wheel_z, corner.body_acc, corner.tire_force]

# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: preview_driver
description: >
  A closed-loop driver on the ISO 3888-1 reference path: pure pursuit with a preview time, a
  neuromuscular lag and a steer-rate limit (driver_preview; sources in docs/model.md).
parameters:
  entry_x: 0.0            # m, inertial x of the track entry [A]
  offset: 3.5             # m, lane 3 centre from lane 1's [A]
  exit_centre: 0.19       # m, lane 5 centre from lane 1's, 0.1 · vehicle width [S]
  wheelbase: 3.537        # m [P]
  rear_axle: 1.885        # m, CG to rear axle [P]
  preview_time: 1.0       # s [A]
inputs:
  - {name: position, to: driver.position, unit: m, doc: "CG position, inertial"}
  - {name: yaw, to: driver.yaw, unit: rad, doc: "yaw angle"}
  - {name: speed, to: driver.speed, unit: m/s, doc: "forward speed"}
outputs:
  - {name: delta, from: driver.delta, unit: rad, doc: "road-wheel steer angle"}
blocks:
  driver:
    type: driver_preview
    params: {course: iso3888_1, entry_x: entry_x, offset: offset, exit_centre: exit_centre, wheelbase: wheelbase, rear_axle: rear_axle, preview_time: preview_time}

# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: preview_driver
description: >
  A closed-loop driver on the reference path of an ISO 3888 course: pure pursuit with a preview
  time, a neuromuscular lag and a steer-rate limit (driver_preview; sources in docs/model.md).
  The course is ISO 3888-1; `--set driver.driver.course=iso3888_2` (with the track's
  `--set track.course=iso3888_2`) drives ISO 3888-2.
parameters:
  entry_x: 0.0            # m, inertial x of the track entry [A]
  offset: 3.5             # m, lane 3 centre from lane 1's [A]
  vehicle_width: 1.9      # m, overall width b, which sets the lanes [A]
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
    params: {course: iso3888_1, entry_x: entry_x, offset: offset, vehicle_width: vehicle_width, wheelbase: wheelbase, rear_axle: rear_axle, preview_time: preview_time}

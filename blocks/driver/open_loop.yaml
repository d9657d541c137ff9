# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: open_loop_driver
description: >
  The paper's open-loop double-lane-change steering (steer_lane_change), with the inputs of the
  closed-loop driver (preview.yaml) so that the two swap as variants; it reads none of them.
parameters:
  t0: 6.0                 # s [P]
  amplitude: 0.0874409955249159   # rad [A]
  period: 1.543           # s [A]
  dwell: 1.668            # s [A]
  amplitude2: 0.0874409955249159  # rad [A]
  period2: 1.543          # s [A]
inputs:
  - {name: position, to: [], unit: m, doc: "CG position, inertial (unused: open loop)"}
  - {name: yaw, to: [], unit: rad, doc: "yaw angle (unused)"}
  - {name: speed, to: [], unit: m/s, doc: "forward speed (unused)"}
outputs:
  - {name: delta, from: steer.delta, unit: rad, doc: "road-wheel steer angle"}
blocks:
  steer:
    type: steer_lane_change
    params: {t0: t0, amplitude: amplitude, period: period, dwell: dwell, amplitude2: amplitude2, period2: period2}

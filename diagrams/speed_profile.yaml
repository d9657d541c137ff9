# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: speed_profile
description: >-
  A speed set-point and a road grade read from `data/speed_profile.csv` (`from_csv`) and
  integrated into distance and climb: under rk45 every row is a breakpoint, so the integrals of
  the piecewise-linear columns are exact (tests/control.rs).
solver: {method: rk45, t_end: 12}
blocks:
  profile: {type: from_csv, params: {file: data/speed_profile.csv, columns: [speed, grade]}}
  split: {type: demux, params: {widths: [1, 1]}}
  distance: {type: integrator}
  climb_rate: {type: product, params: {inputs: 2}}
  climb: {type: integrator}
connections:
  - profile.out -> split.in
  - split.out1 -> distance.in
  - split.out1 -> climb_rate.in1
  - split.out2 -> climb_rate.in2
  - climb_rate.out -> climb.in

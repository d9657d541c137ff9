# expect: 5:6 a parameter written as a map takes `value`, `unit` and `doc`, not `units`
blocksim: 1
name: parameter_map_key
parameters:
  c: {value: 3200.0, units: N.s/m}
blocks:
  damper: {type: gain, params: {k: c}}
  src: {type: constant}
connections:
  - src.out -> damper.in

# expect: 5:49 input `u` has width 3 but 2 default values: give one value, or 3
blocksim: 1
name: input_width_mismatch
inputs:
  - {name: u, to: g.in, default: [1, 2], width: 3}
blocks:
  g: {type: gain, params: {k: 2}}

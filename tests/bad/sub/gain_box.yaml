blocksim: 1
name: gain_box
parameters:
  k: 2.0
inputs:
  - {name: u, to: g.in}
outputs:
  - {name: y, from: g.out}
blocks:
  g: {type: gain, params: {k: k}}

blocksim: 1
name: two_inputs
inputs:
  - {name: u, to: s.in1}
  - {name: w, to: s.in2}
outputs:
  - {name: y, from: s.out}
blocks:
  s: {type: sum, params: {signs: "++"}}

# expect: 8:5 width mismatch: `v.out` has width 3, but `x.in` takes width 2
blocksim: 1
name: width_mismatch
blocks:
  v: {type: constant, params: {value: [1, 2, 3]}}
  x: {type: integrator, params: {x0: [0, 0]}}
connections:
  - v.out -> x.in

# expect: 6:36 `x` must be strictly increasing
blocksim: 1
name: unsorted_table
blocks:
  a: {type: constant}
  l: {type: lookup_1d, params: {x: [0, 2, 1], y: [0, 1, 2]}}
connections: [a.out -> l.in]

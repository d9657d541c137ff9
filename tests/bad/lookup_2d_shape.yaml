# expect: 7:66 `table` is 1×2, but `row` has 2 and `col` 2 breakpoints: it must be 2×2
blocksim: 1
name: lookup_2d_shape
blocks:
  a: {type: constant}
  b: {type: constant}
  l: {type: lookup_2d, params: {row: [0, 1], col: [0, 1], table: [[1, 2]]}}
connections: [a.out -> l.in1, b.out -> l.in2]

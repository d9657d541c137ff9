# expect: 6:39 row 1 of `A` has 1 elements
blocksim: 1
name: ragged_matrix
blocks:
  u: {type: constant}
  ss: {type: state_space, params: {A: [[0, 1], [-4]], B: [[0], [1]], C: [[1, 0]]}}
connections: [u.out -> ss.in]

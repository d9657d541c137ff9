# expect: 6:62 `B` is 3×1, but `A` is 2×2
blocksim: 1
name: state_space_dimensions
blocks:
  u: {type: constant}
  ss: {type: state_space, params: {A: [[0, 1], [-4, -1]], B: [[0], [1], [2]], C: [[1, 0]]}}
connections: [u.out -> ss.in]

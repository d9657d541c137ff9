# expect: 6:31 must be matrix (list of rows), found a map
blocksim: 1
name: map_for_number
blocks:
  a: {type: constant}
  g: {type: gain, params: {k: {value: 2}}}
connections: [a.out -> g.in]

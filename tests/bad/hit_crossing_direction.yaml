# expect: 5:47 `direction` must be one of rising, falling, either
blocksim: 1
name: hit_crossing_direction
blocks:
  h: {type: hit_crossing, params: {direction: up}}
  u: {type: constant}
connections: [u.out -> h.in]

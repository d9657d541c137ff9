# expect: 5:56 `offset` must
blocksim: 1
name: coulomb_offset_negative
blocks:
  f: {type: coulomb_viscous_friction, params: {offset: -1}}
  u: {type: constant}
connections: [u.out -> f.in]

# expect: 5:39 `width` must
blocksim: 1
name: backlash_width_negative
blocks:
  b: {type: backlash, params: {width: -1}}
  u: {type: constant}
connections: [u.out -> b.in]

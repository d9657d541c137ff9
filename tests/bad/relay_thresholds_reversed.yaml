# expect: 6:41 `off` (2) must not exceed `on` (1)
blocksim: 1
name: relay_thresholds_reversed
blocks:
  u: {type: constant}
  r: {type: relay, params: {on: 1, off: 2}}
connections: [u.out -> r.in]

# expect: 6:32 `fn` must be one of
blocksim: 1
name: bad_choice
blocks:
  a: {type: constant}
  f: {type: trig, params: {fn: sinn}}
connections: [a.out -> f.in]

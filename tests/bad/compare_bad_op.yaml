# expect: 6:35 `op` must be one of lt, le, eq, ne, ge, gt, found `gte`
blocksim: 1
name: compare_bad_op
blocks:
  u: {type: constant}
  c: {type: compare, params: {op: gte, constant: 1}}
connections: [u.out -> c.in1]

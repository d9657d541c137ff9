# expect: 5:45 `falling` is a rate of fall: it must be ≤ 0
blocksim: 1
name: rate_limiter_falling_positive
blocks:
  r: {type: rate_limiter, params: {falling: 2}}
  u: {type: constant}
connections: [u.out -> r.in]

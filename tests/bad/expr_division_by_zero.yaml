# expect: 6:6 evaluates to inf
blocksim: 1
name: expr_division_by_zero
parameters:
  zero: 0.0
  k: "1/zero"
blocks:
  a: {type: constant}

# expect: 6:47 `c ? a : b` (C's conditional) is not part of the expressions; write `if(c, a, b)`
blocksim: 1
name: expr_ternary
blocks:
  a: {type: constant}
  f: {type: expr, params: {inputs: [u], expr: "u > 0 ? 1 : 0"}}
connections: [a.out -> f.u]

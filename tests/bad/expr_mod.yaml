# expect: 6:47 unknown function `mod`; the remainder is the operator `%`
blocksim: 1
name: expr_mod
blocks:
  a: {type: constant}
  f: {type: expr, params: {inputs: [u], expr: "mod(u, 2)"}}
connections: [a.out -> f.u]

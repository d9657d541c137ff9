# expect: 7:36 `inputs` names `e`, but `e` is a built-in constant of the expressions
blocksim: 1
name: expr_input_is_a_constant
blocks:
  a: {type: constant}
  b: {type: constant}
  f: {type: expr, params: {inputs: [u, e], expr: "u * e"}}
connections: [a.out -> f.u, b.out -> f.e]

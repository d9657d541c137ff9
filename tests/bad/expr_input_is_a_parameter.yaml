# expect: 9:36 `inputs` names `u`, but `u` is also a diagram parameter, whose value would replace the input in the formula
blocksim: 1
name: expr_input_is_a_parameter
parameters:
  u: 3.0
blocks:
  a: {type: constant}
  # the formula's `u` would silently become 3.0
  f: {type: expr, params: {inputs: [u], expr: "2*u + 1"}}
connections: [a.out -> f.u]

# expect: 5:7 parameter `pi` would shadow the built-in constant `pi` in every expression
blocksim: 1
name: parameter_shadows_a_constant
parameters:
  pi: 3.0
blocks:
  a: {type: constant}
  g: {type: gain, params: {k: "2*pi"}}
connections: [a.out -> g.in]

# expect: 5:6 parameters depend on each other in a cycle: a → b → a
blocksim: 1
name: param_cycle
parameters:
  a: "b + 1"
  b: "2 * a"
blocks:
  x: {type: constant}

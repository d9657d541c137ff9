# expect: 4:18 unknown solver method `rk5`
blocksim: 1
name: bad_solver_method
solver: {method: rk5}
blocks:
  a: {type: constant}

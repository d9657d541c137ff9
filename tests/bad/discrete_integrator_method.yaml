# expect: 6:51 `method` must be one of forward_euler, backward_euler, trapezoidal, found `euler`
blocksim: 1
name: discrete_integrator_method
blocks:
  u: {type: constant}
  i: {type: discrete_integrator, params: {method: euler, sample_time: 0.1}}
connections: [u.out -> i.in]

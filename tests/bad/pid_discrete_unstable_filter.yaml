# expect: 6:46 N·Ts = 10 ≥ 2: the forward-Euler derivative filter is unstable
blocksim: 1
name: pid_discrete_unstable_filter
blocks:
  e: {type: constant}
  c: {type: pid_discrete, params: {kd: 1, n: 100, sample_time: 0.1, inputs: e}}
connections: [e.out -> c.e]

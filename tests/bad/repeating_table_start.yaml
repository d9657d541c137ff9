# expect: 5:45 `time` must start at 0
blocksim: 1
name: repeating_table_start
blocks:
  s: {type: repeating_table, params: {time: [1, 2], values: [0, 1]}}
  x: {type: integrator}
connections: [s.out -> x.in]

# expect: sub/cycle_b.yaml:4:16 subsystem include cycle: cycle_a.yaml → cycle_b.yaml → cycle_a.yaml
blocksim: 1
name: include_cycle
blocks:
  s: {use: sub/cycle_a.yaml}

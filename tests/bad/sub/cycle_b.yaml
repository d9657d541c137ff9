blocksim: 1
name: cycle_b
blocks:
  inner: {use: cycle_a.yaml}

# expect: 7:9 unknown signal `b.out`
blocksim: 1
name: metric_unknown_signal
blocks:
  a: {type: constant}
metrics:
  peak: {signal: b.out, reduce: max}

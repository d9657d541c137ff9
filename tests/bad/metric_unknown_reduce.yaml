# expect: 7:9 unknown reduction `maximum`
blocksim: 1
name: metric_unknown_reduce
blocks:
  a: {type: constant}
metrics:
  peak: {signal: a.out, reduce: maximum}

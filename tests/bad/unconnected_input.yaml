# expect: 6:6 input `s.in2` is not connected
blocksim: 1
name: unconnected_input
blocks:
  a: {type: constant}
  s: {type: sum, params: {signs: "++"}}
connections:
  - a.out -> s.in1

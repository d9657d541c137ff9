# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: signal_generators
description: >-
  The test signals side by side, each integrated: the integral of a square wave is a triangle,
  exact under rk45 because the steps land on every switch (tests/events.rs); a chirp from 0.5
  to 5 Hz and Gaussian noise sampled every 20 ms for a look at their plots.
solver: {method: rk45, t_end: 4, rtol: 1e-8, atol: 1e-10}
blocks:
  square: {type: square, params: {frequency: 1}}
  sawtooth: {type: sawtooth, params: {frequency: 0.5}}
  triangle: {type: triangle, params: {frequency: 0.5}}
  chirp: {type: chirp, params: {f0: 0.5, f1: 5, t1: 4}}
  noise: {type: noise, params: {std: 0.1, sample_time: 0.02, seed: 1}}
  x_square: {type: integrator}
  x_sawtooth: {type: integrator}
  x_triangle: {type: integrator}
connections:
  - square.out -> x_square.in
  - sawtooth.out -> x_sawtooth.in
  - triangle.out -> x_triangle.in

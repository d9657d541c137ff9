# yaml-language-server: $schema=../../docs/blocksim.schema.json
blocksim: 1
name: skyhook_suspension
description: >
  Linear spring with an on-off skyhook damper (Karnopp 1974): the damper pushes with
  c_sky · v_body when the body velocity and the relative velocity have the same sign, else it
  gives its minimum c_min · rate.
parameters:
  ks: 30000.0     # spring, N/m
  c_sky: 6000.0   # skyhook gain, N·s/m
  c_min: 300.0    # minimum damping, N·s/m
inputs:
  - {name: deflection, to: spring.in, unit: m, doc: body minus wheel displacement}
  - {name: rate, to: [min_force.in, same_sign.in1], unit: m/s, doc: body minus wheel velocity}
  - {name: body_velocity, to: [sky_force.in, same_sign.in2], unit: m/s, doc: absolute body velocity}
outputs:
  - {name: force, from: total.out, unit: N, doc: "force on the body, downward positive for compression"}
blocks:
  spring:    {type: gain, params: {k: ks}}
  sky_force: {type: gain, params: {k: c_sky}}
  min_force: {type: gain, params: {k: c_min}}
  same_sign: {type: product}
  damper:    {type: switch, params: {criterion: gt, threshold: 0.0}}
  total:     {type: sum, params: {signs: "++"}}
connections:
  - sky_force.out -> damper.in1
  - same_sign.out -> damper.in2
  - min_force.out -> damper.in3
  - spring.out -> total.in1
  - damper.out -> total.in2

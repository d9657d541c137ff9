# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: thermostat
description: >-
  A room heated by an on/off heater under a relay with ±0.5 K hysteresis around 20 °C: the
  switching instants are located as events, and each heating and cooling phase lasts
  τ·ln(10.5/9.5) and τ·ln(15.5/14.5) (tests/events.rs). `compare` and `logic` flag the
  comfort band for the log.
solver: {method: rk45, t_end: 3000, rtol: 1e-10, atol: 1e-10}
parameters:
  tau: 1000.0     # s, thermal time constant of the room (assumed)
  t_out: 5.0      # °C, outside temperature (assumed)
  t_hot: 30.0     # °C, the room's limit with the heater always on (assumed)
  setpoint: 20.0  # °C
  band: 0.5       # K, half the hysteresis (assumed)
blocks:
  room: {type: integrator, params: {x0: 15.0}}
  target: {type: constant, params: {value: setpoint}}
  error: {type: sum, params: {signs: "+-"}}
  heater: {type: relay, params: {on: band, off: "-band"}}
  # T' = (t_out − T)/tau + heater·(t_hot − t_out)/tau
  outside: {type: constant, params: {value: t_out}}
  loss: {type: sum, params: {signs: "+-"}}
  cooling: {type: gain, params: {k: "1/tau"}}
  heating: {type: gain, params: {k: "(t_hot - t_out)/tau"}}
  rate: {type: sum, params: {signs: "++"}}
  warm: {type: compare, params: {op: ge, constant: "setpoint - band"}}
  cool: {type: compare, params: {op: le, constant: "setpoint + band"}}
  comfortable: {type: logic, params: {op: and}}
connections:
  - target.out -> error.in1
  - room.out -> error.in2
  - error.out -> heater.in
  - outside.out -> loss.in1
  - room.out -> loss.in2
  - loss.out -> cooling.in
  - heater.out -> heating.in
  - cooling.out -> rate.in1
  - heating.out -> rate.in2
  - rate.out -> room.in
  - room.out -> warm.in1
  - room.out -> cool.in1
  - warm.out -> comfortable.in1
  - cool.out -> comfortable.in2

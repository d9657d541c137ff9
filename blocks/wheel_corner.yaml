# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: wheel_corner
description: >
  One corner below the suspension: the wheel's vertical motion, the trilinear tire's vertical
  force, the slip angle and the Pacejka lateral force, turned into the vehicle (yaw) frame by
  the steer angle (paper Eq. 23: F_x = −sin δ F_yw, F_y = cos δ F_yw). Heights are measured
  from static equilibrium, where the tire is deflected by d0 = (static_load + mass·g)/kp.
parameters:
  mass: 60.0            # kg, unsprung mass [P: 60 front, 75 rear]
  static_load: 4483.0   # N, sprung load the corner carries at rest [derived in dlc.yaml]
  kp: 200000.0          # N/m, tire stiffness up to d_break [A, parameter file matching Table 3]
  ka: 3.0e7             # N/m, tire stiffness beyond d_break [A, same file]
  d_break: 0.1          # m [A]
  g: 9.81               # m/s² [S]
  d0: "(static_load + mass * g) / kp"   # m, static tire deflection [S: computed]
inputs:
  - {name: f_susp, to: wheel.f_susp, unit: N, doc: "total suspension force on the chassis at this corner, up"}
  - {name: contact_velocity, to: slip.contact_velocity, unit: m/s, doc: "(u_x, u_y) of the contact point in the yaw frame"}
  - {name: delta, to: [slip.delta, to_vehicle.delta], unit: rad, doc: "road-wheel steer angle"}
outputs:
  - {name: z, from: wheel.z, unit: m, doc: "wheel height from static"}
  - {name: vz, from: wheel.vz, unit: m/s, doc: "wheel vertical velocity"}
  - {name: deflection, from: deflection.out, unit: m, doc: "tire deflection (≤ 0: lifted off)"}
  - {name: fz, from: tire.fz, unit: N, doc: "tire vertical force"}
  - {name: contact, from: tire.contact, unit: "1", doc: "1 in contact, 0 lifted off"}
  - {name: alpha, from: slip.alpha, unit: rad, doc: "slip angle"}
  - {name: f_vehicle, from: to_vehicle.out, unit: N, doc: "(F_x, F_y) of the tire in the yaw frame"}
blocks:
  wheel: {type: wheel_vertical, params: {mass: mass, g: g}}
  static_deflection: {type: constant, params: {value: d0}}
  deflection: {type: sum, params: {signs: "+-"}}
  tire: {type: tire_vertical, params: {kp: kp, ka: ka, d_break: d_break}}
  slip: {type: slip_angle}
  lateral: {use: tire/pacejka89_paper.yaml}
  to_vehicle:
    type: expr
    params: {inputs: [fy, delta], expr: ["-sin(delta) * fy", "cos(delta) * fy"]}
connections:
  - static_deflection.out -> deflection.in1
  - wheel.z -> deflection.in2
  - deflection.out -> tire.deflection
  - tire.fz -> wheel.f_tire
  - tire.fz -> lateral.fz
  - slip.alpha -> lateral.alpha
  - lateral.fy -> to_vehicle.fy

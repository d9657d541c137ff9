# yaml-language-server: $schema=../docs/blocksim.schema.json
blocksim: 1
name: dlc
description: >
  The seed paper's 10-DOF 4x4 vehicle (6-DOF chassis, four vertical wheels) with Pacejka '89
  tires, the polynomial spring of Eq. 11, anti-roll bars and passive or MR-fuzzy dampers, in the
  ISO 3888-1 double lane change. Swap the suspension of all four corners with
  `--variant suspension=mr`; change the speed with `--set speed_kmh=60` (the steering follows
  one geometric rule at every speed, see docs/model.md §5). Every number's source is in
  docs/model.md: [P] paper, [S] cited source, [A] assumption.

solver: {method: rk4, dt: 0.01, t_end: t_end}    # [P: RK4, h = 0.01 s]

parameters:
  speed_kmh: 40.0                  # initial speed, km/h [P: 40 and 60]
  v0: "speed_kmh / 3.6"            # m/s
  # vehicle [P]
  mass: 1715.0                     # sprung mass, kg
  ix: 638.0                        # kg·m²
  iy: 3865.0                       # kg·m²
  iz: 4035.0                       # kg·m²
  a1: 1.652                        # CG to front axle, m
  a2: 1.885                        # CG to rear axle, m
  b1: 0.7                          # CG to left wheels, m
  b2: 0.7                          # CG to right wheels, m
  h: 0.6                           # CG height, m
  g: 9.81                          # m/s² [S]
  wheel_mass_front: 60.0           # kg
  wheel_mass_rear: 75.0            # kg
  k_arb: 20000.0                   # anti-roll bar rate per axle, N/m [A]
  steering_ratio: 18.0             # handwheel / road-wheel angle [A]
  wheelbase: "a1 + a2"             # m
  track_width: "b1 + b2"           # m
  load_front: "mass * g * a2 / (2 * wheelbase)"   # N per front corner at rest (4483 N)
  load_rear: "mass * g * a1 / (2 * wheelbase)"    # N per rear corner at rest (3929 N)
  # ISO 3888-1 course [S, A]
  vehicle_width: 1.9               # overall width b, m [A]
  lane_offset: 3.5                 # lane 3 centre from lane 1 centre, m [S/A]
  exit_offset: "lane_offset - 0.1 * vehicle_width"   # lane 5 centre below lane 3's: (w5 − w1)/2 = 0.1 b
  # steering rule [A] (docs/model.md §5): each lane change covers lane_change_length metres and
  # is centred on a free section of the course (2: 15–45 m, 4: 70–95 m from the entry); its
  # amplitude is what a neutral-steer bicycle model needs for the lateral offset. The same rule
  # at every speed; at 40 km/h it gives MODEL.md's fitted timing (start 12.9 m after the entry,
  # lobe 1.543 s, dwell 1.64 s) and 4.83° instead of 5.01°.
  t0: 6.0                          # s, start of steering [P]
  lane_change_length: 34.29        # m per lane change (two lobes) [A: MODEL.md's 40 km/h fit, 2 · 11.11 m/s · 1.543 s]
  steer_start_after_entry: "30 - lane_change_length / 2"   # m: lane change 1 centred on section 2
  dwell_length: "(82.5 - 30) - lane_change_length"         # m: lane change 2 centred on section 4
  period: "lane_change_length / (2 * v0)"        # s, one lobe
  dwell: "dwell_length / v0"                     # s
  steer_gain: 1.0                  # factor on both amplitudes, for sensitivity sweeps (1 = the rule)
  steer_1: "steer_gain * 8 * lane_offset * wheelbase / lane_change_length^2"   # rad, first lane change
  steer_2: "steer_gain * 8 * exit_offset * wheelbase / lane_change_length^2"   # rad, second lane change
  preview_time: 1.0                # s, look-ahead of the closed-loop driver (--variant driver=preview) [A]
  t_steer_end: "t0 + 4 * period + dwell"         # s, last steering input
  entry_x: "v0 * t0 - steer_start_after_entry"   # m, inertial x of the track entry
  t_track_end: "(entry_x + 125 + a2 + 0.9) / v0" # s, the rear of the car leaves the exit lane
  t_end: "max(t_steer_end, t_track_end) + 4"     # s

variants:
  suspension:
    default: passive
    blocks: [susp_fl, susp_fr, susp_rl, susp_rr]
    doc: passive dampers or MR dampers under the paper's fuzzy control, at all four corners

blocks:
  driver:                          # --variant driver=open_loop|preview
    variant: open_loop
    doc: the paper's open-loop steering, or the closed-loop preview driver on the ISO 3888-1 lane centres
    choices:
      open_loop:
        use: blocks/driver/open_loop.yaml
        params: {t0: t0, amplitude: steer_1, period: period, dwell: dwell, amplitude2: steer_2, period2: period}
      preview:
        use: blocks/driver/preview.yaml
        params: {entry_x: entry_x, offset: lane_offset, vehicle_width: vehicle_width, wheelbase: wheelbase, rear_axle: a2, preview_time: preview_time}
  handwheel: {type: gain, params: {k: steering_ratio}, doc: "handwheel angle (ang_vol), rad"}
  ackermann: {type: ackermann, params: {track: track_width, wheelbase: wheelbase}}
  rear_steer: {type: constant, params: {value: 0.0}, doc: "the rear wheels are not steered"}

  chassis:
    type: chassis_6dof
    params: {mass: mass, ix: ix, iy: iy, iz: iz, a1: a1, a2: a2, b1: b1, b2: b2, h: h, g: g, speed: v0}
  contact_v: {type: demux, params: {widths: [2, 2, 2, 2]}}

  susp_fl: &suspension
    variant: passive
    params: {static_load: load_front}
    choices:
      passive: {use: blocks/suspension/passive.yaml}
      mr: {use: blocks/suspension/mr_fuzzy.yaml}
  susp_fr: *suspension
  susp_rl: {<<: *suspension, params: {static_load: load_rear}}
  susp_rr: {<<: *suspension, params: {static_load: load_rear}}

  arb_front: {type: anti_roll_bar, params: {k: k_arb}}
  arb_rear: {type: anti_roll_bar, params: {k: k_arb}}
  f_fl: {type: sum, params: {signs: "++"}, doc: "suspension + anti-roll bar force, FL"}
  f_fr: {type: sum, params: {signs: "++"}, doc: "suspension + anti-roll bar force, FR"}
  f_rl: {type: sum, params: {signs: "++"}, doc: "suspension + anti-roll bar force, RL"}
  f_rr: {type: sum, params: {signs: "++"}, doc: "suspension + anti-roll bar force, RR"}

  corner_fl: {use: blocks/wheel_corner.yaml, params: {mass: wheel_mass_front, static_load: load_front, g: g}}
  corner_fr: {use: blocks/wheel_corner.yaml, params: {mass: wheel_mass_front, static_load: load_front, g: g}}
  corner_rl: {use: blocks/wheel_corner.yaml, params: {mass: wheel_mass_rear, static_load: load_rear, g: g}}
  corner_rr: {use: blocks/wheel_corner.yaml, params: {mass: wheel_mass_rear, static_load: load_rear, g: g}}

  f_susp: {type: mux, params: {widths: [1, 1, 1, 1]}}
  f_tire: {type: mux, params: {widths: [2, 2, 2, 2]}}
  mr_current: {type: max, params: {inputs: 4}, doc: "largest coil current of the four dampers, A"}
  track:
    type: iso3888_track
    params: {entry_x: entry_x, vehicle_width: vehicle_width, offset: lane_offset, a1: a1, a2: a2}

connections:
  - chassis.position -> driver.position
  - chassis.euler[2] -> driver.yaw
  - chassis.speed -> driver.speed
  - driver.delta -> ackermann.delta
  - driver.delta -> handwheel.in
  - chassis.contact_velocity -> contact_v.in
  - f_susp.out -> chassis.f_susp
  - f_tire.out -> chassis.f_tire
  - chassis.position -> track.position
  - chassis.euler -> track.euler
  # front left (corner 1)
  - chassis.anchor_z[0] -> susp_fl.anchor_z
  - chassis.anchor_vz[0] -> susp_fl.anchor_vz
  - chassis.anchor_az[0] -> susp_fl.anchor_az
  - corner_fl.z -> susp_fl.wheel_z
  - corner_fl.vz -> susp_fl.wheel_vz
  - susp_fl.x -> arb_front.x_left
  - susp_fl.f -> f_fl.in1
  - arb_front.f_left -> f_fl.in2
  - f_fl.out -> corner_fl.f_susp
  - f_fl.out -> f_susp.in1
  - contact_v.out1 -> corner_fl.contact_velocity
  - ackermann.delta_left -> corner_fl.delta
  - corner_fl.f_vehicle -> f_tire.in1
  - susp_fl.current -> mr_current.in1
  # front right (corner 2)
  - chassis.anchor_z[1] -> susp_fr.anchor_z
  - chassis.anchor_vz[1] -> susp_fr.anchor_vz
  - chassis.anchor_az[1] -> susp_fr.anchor_az
  - corner_fr.z -> susp_fr.wheel_z
  - corner_fr.vz -> susp_fr.wheel_vz
  - susp_fr.x -> arb_front.x_right
  - susp_fr.f -> f_fr.in1
  - arb_front.f_right -> f_fr.in2
  - f_fr.out -> corner_fr.f_susp
  - f_fr.out -> f_susp.in2
  - contact_v.out2 -> corner_fr.contact_velocity
  - ackermann.delta_right -> corner_fr.delta
  - corner_fr.f_vehicle -> f_tire.in2
  - susp_fr.current -> mr_current.in2
  # rear left (corner 3)
  - chassis.anchor_z[2] -> susp_rl.anchor_z
  - chassis.anchor_vz[2] -> susp_rl.anchor_vz
  - chassis.anchor_az[2] -> susp_rl.anchor_az
  - corner_rl.z -> susp_rl.wheel_z
  - corner_rl.vz -> susp_rl.wheel_vz
  - susp_rl.x -> arb_rear.x_left
  - susp_rl.f -> f_rl.in1
  - arb_rear.f_left -> f_rl.in2
  - f_rl.out -> corner_rl.f_susp
  - f_rl.out -> f_susp.in3
  - contact_v.out3 -> corner_rl.contact_velocity
  - rear_steer.out -> corner_rl.delta
  - corner_rl.f_vehicle -> f_tire.in3
  - susp_rl.current -> mr_current.in3
  # rear right (corner 4, the paper's "right rear tire")
  - chassis.anchor_z[3] -> susp_rr.anchor_z
  - chassis.anchor_vz[3] -> susp_rr.anchor_vz
  - chassis.anchor_az[3] -> susp_rr.anchor_az
  - corner_rr.z -> susp_rr.wheel_z
  - corner_rr.vz -> susp_rr.wheel_vz
  - susp_rr.x -> arb_rear.x_right
  - susp_rr.f -> f_rr.in1
  - arb_rear.f_right -> f_rr.in2
  - f_rr.out -> corner_rr.f_susp
  - f_rr.out -> f_susp.in4
  - contact_v.out4 -> corner_rr.contact_velocity
  - rear_steer.out -> corner_rr.delta
  - corner_rr.f_vehicle -> f_tire.in4
  - susp_rr.current -> mr_current.in4

metrics:
  roll_peak_deg: {signal: "chassis.euler[0]", reduce: max_abs, scale: "180/pi"}
  roll_rms_deg: {signal: "chassis.euler[0]", reduce: rms, scale: "180/pi"}
  roll_settle_s: {signal: "chassis.euler[0]", reduce: settle_time, threshold: "rad(0.2)", from: t_steer_end}
  pitch_peak_deg: {signal: "chassis.euler[1]", reduce: max_abs, scale: "180/pi"}
  lateral_accel_peak_g: {signal: chassis.lateral_accel, reduce: max_abs, scale: "1/g"}
  yaw_rate_peak_deg_s: {signal: "chassis.omega[2]", reduce: max_abs, scale: "180/pi"}
  speed_final_kmh: {signal: chassis.speed, reduce: final, scale: 3.6}
  tire_deflection_min_m:
    fl: {signal: corner_fl.deflection, reduce: min}
    fr: {signal: corner_fr.deflection, reduce: min}
    rl: {signal: corner_rl.deflection, reduce: min}
    rr: {signal: corner_rr.deflection, reduce: min}
  contact_loss_s:
    fl: {signal: corner_fl.contact, reduce: time_below, threshold: 0.5}
    fr: {signal: corner_fr.contact, reduce: time_below, threshold: 0.5}
    rl: {signal: corner_rl.contact, reduce: time_below, threshold: 0.5}
    rr: {signal: corner_rr.contact, reduce: time_below, threshold: 0.5}
  mr_current_peak_a: {signal: mr_current.out, reduce: max}
  track: {report: track}

plots:
  trajectory:
    title: "Trajectory of the CG and the tire contact points, with the ISO 3888-1 cones"
    xlabel: "x (m)"
    ylabel: "y (m)"
    cones: track
    series:
      - {x: "chassis.position[0]", y: "chassis.position[1]", label: CG}
      - {x: "chassis.contact_position[0]", y: "chassis.contact_position[1]", label: FL}
      - {x: "chassis.contact_position[2]", y: "chassis.contact_position[3]", label: FR}
      - {x: "chassis.contact_position[4]", y: "chassis.contact_position[5]", label: RL}
      - {x: "chassis.contact_position[6]", y: "chassis.contact_position[7]", label: RR}
  roll:
    title: "Roll angle"
    ylabel: "roll angle (deg)"
    series: [{y: "chassis.euler[0]", scale: "180/pi", label: roll}]
  rr_tire_deflection:
    title: "Right-rear tire deflection (0 = lift-off)"
    ylabel: "deflection (m)"
    series: [{y: corner_rr.deflection, label: RR}]
  mr_current:
    title: "Damper coil current"
    ylabel: "current (A)"
    series:
      - {y: susp_fl.current, label: FL}
      - {y: susp_fr.current, label: FR}
      - {y: susp_rl.current, label: RL}
      - {y: susp_rr.current, label: RR}
  steering:
    title: "Road-wheel steer angle (average)"
    ylabel: "steer angle (deg)"
    series: [{y: driver.delta, scale: "180/pi", label: delta}]

//! The control blocks on closed loops: the PID controller's anti-windup on a DC motor with a
//! limited voltage (`diagrams/dc_motor_pi.yaml`), against a hand-written RK4 of the same
//! equations.

mod common;

use blocksim::diagram::Overrides;

/// The motor and controller constants of `diagrams/dc_motor_pi.yaml`.
const J: f64 = 0.01;
const B: f64 = 0.1;
const K: f64 = 0.01;
const R: f64 = 1.0;
const L: f64 = 0.5;
const KP: f64 = 100.0;
const KI: f64 = 200.0;
const V_MAX: f64 = 12.0;
const DT: f64 = 0.001;

/// The closed loop integrated by hand with RK4 at the diagram's step: states ω, i, I (the
/// PID's integral; its derivative filter stays zero with kd = 0); the setpoint's piece is the
/// one at the step's start. Returns ω at every step.
fn by_hand(clamping: bool, steps: usize) -> Vec<f64> {
    let f = |r: f64, x: [f64; 3]| -> [f64; 3] {
        let (w, i, integral) = (x[0], x[1], x[2]);
        let e = r - w;
        let v = KP * e + integral;
        let u = v.clamp(-V_MAX, V_MAX);
        let saturated = (v > V_MAX)
            .then_some(true)
            .or((v < -V_MAX).then_some(false));
        let winds = matches!(saturated, Some(up) if (KI * e > 0.0) == up && KI * e != 0.0);
        let di = if clamping && winds { 0.0 } else { KI * e };
        [(K * i - B * w) / J, (u - R * i - K * w) / L, di]
    };
    let mut x = [0.0; 3];
    let mut out = vec![x[0]];
    for n in 0..steps {
        let r = if n as f64 * DT >= 0.1 - 1e-12 {
            1.0
        } else {
            0.0
        };
        let add =
            |a: [f64; 3], k: [f64; 3], h: f64| [a[0] + h * k[0], a[1] + h * k[1], a[2] + h * k[2]];
        let k1 = f(r, x);
        let k2 = f(r, add(x, k1, DT / 2.0));
        let k3 = f(r, add(x, k2, DT / 2.0));
        let k4 = f(r, add(x, k3, DT));
        for j in 0..3 {
            x[j] += DT / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        out.push(x[0]);
    }
    out
}

fn speed(anti_windup: &str) -> Vec<f64> {
    let overrides = Overrides {
        sets: vec![("ctl.anti_windup".into(), anti_windup.into())],
        ..Overrides::default()
    };
    let (_, _, out) = common::run(&common::path("diagrams/dc_motor_pi.yaml"), &overrides);
    common::series(&out, "motor.out")
}

#[test]
fn clamping_anti_windup_removes_the_overshoot_that_windup_causes() {
    let (clamped, wound) = (speed("clamping"), speed("none"));
    for (run, clamping) in [(&clamped, true), (&wound, false)] {
        let reference = by_hand(clamping, run.len() - 1);
        let worst = run
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-12,
            "clamping {clamping}: {worst:e} from the hand-written RK4"
        );
    }
    let peak = |w: &[f64]| w.iter().copied().fold(f64::MIN, f64::max);
    // the voltage saturates for the first 0.3 s either way; wound up, the integral carries the
    // speed 19 % past the setpoint
    assert!(peak(&wound) > 1.15, "{}", peak(&wound));
    assert!(peak(&clamped) < 1.01, "{}", peak(&clamped));
}

#[test]
fn the_pi_sampled_every_10_ms_follows_the_continuous_loop() {
    let continuous = speed("clamping");
    let (_, _, out) = common::run(
        &common::path("diagrams/dc_motor_pi_sampled.yaml"),
        &Overrides::default(),
    );
    let sampled = common::series(&out, "motor.out");
    let voltage = common::series(&out, "ctl.u");
    // held between samples: the voltage changes only on the 10 ms grid
    for (k, pair) in voltage.windows(2).enumerate() {
        if (k + 1) % 10 != 0 {
            assert_eq!(
                pair[0], pair[1],
                "the voltage moved between samples at step {k}"
            );
        }
    }
    let worst = sampled
        .iter()
        .zip(&continuous)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.02, "{worst}");
    assert!((sampled.last().unwrap() - continuous.last().unwrap()).abs() < 1e-3);
}

#[test]
fn a_transport_delay_solves_the_classic_delay_equation_by_the_method_of_steps() {
    let (_, _, out) = common::run(
        &common::path("diagrams/delay_dde.yaml"),
        &Overrides::default(),
    );
    assert_eq!(out.status, blocksim::sim::Status::Ok);
    let x = common::series(&out, "x.out");
    for (t, xi) in out.log.t.iter().zip(&x) {
        let exact = if *t <= 1.0 {
            1.0 - t
        } else {
            1.0 - t + (t - 1.0).powi(2) / 2.0
        };
        // exact to rounding, but for the cubic that reads the history across its kink at
        // t = 1 (x'' jumps there) in the last steps: a 2e-8 error at t = 2
        assert!((xi - exact).abs() < 1e-7, "x({t}) = {xi}, exact {exact}");
        if *t < 1.95 {
            assert!((xi - exact).abs() < 1e-12, "x({t}) = {xi}, exact {exact}");
        }
    }
    assert!((x.last().unwrap() + 0.5).abs() < 1e-7);
}

#[test]
fn the_block_tour_runs_under_every_method() {
    let path = common::path("diagrams/block_tour.yaml");
    let text = std::fs::read_to_string(&path).unwrap();
    let fixed = text.replace(
        "solver: {method: rk45, t_end: 6, rtol: 1e-8, atol: 1e-10, max_step: 0.01}",
        "solver: {method: rk4, dt: 0.001, t_end: 6}",
    );
    let (_dir, rk4_file) = common::temp_diagram("tour.yaml", &fixed);
    let radau = Overrides {
        method: Some("radau5".into()),
        ..Overrides::default()
    };
    let mut positions = Vec::new();
    for (file, overrides) in [
        (path.clone(), Overrides::default()),
        (path.clone(), radau),
        (rk4_file.clone(), Overrides::default()),
    ] {
        let (_, _, out) = common::run(&file, &overrides);
        assert_eq!(out.status, blocksim::sim::Status::Ok, "{}", file.display());
        assert!(out.x.iter().all(|v| v.is_finite()));
        positions.push(*common::series(&out, "x.out").last().unwrap());
    }
    // the major-step rules make the trajectories step-dependent, within a centimetre here
    for p in &positions {
        assert!((p - positions[0]).abs() < 0.01, "{positions:?}");
    }
}

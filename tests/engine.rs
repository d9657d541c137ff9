//! The engine against analytic solutions, hand-written integrators and its own invariants.

mod common;

#[path = "../examples/fused/quarter_car.rs"]
mod quarter_car;

use blocksim::diagram::Overrides;
use blocksim::pipeline::Checked;
use common::{path, run, series, temp_diagram};
use nalgebra::{Matrix4, Vector4};
use quarter_car::{CS, KS, KT, MS, MU};

/// Closed-form response of m x'' + c x' + k x = H(t − 1) with m = 1, k = 4, c = 0.4.
fn msd_exact(t: f64) -> f64 {
    let (m, k, c) = (1.0_f64, 4.0_f64, 0.4_f64);
    let tau = t - 1.0;
    if tau < 0.0 {
        return 0.0;
    }
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    (1.0 - (-zeta * wn * tau).exp() * ((wd * tau).cos() + zeta * wn / wd * (wd * tau).sin())) / k
}

fn msd_max_error(overrides: &Overrides) -> f64 {
    let (_, _, out) = run(&path("diagrams/mass_spring_damper.yaml"), overrides);
    let x = series(&out, "x.out");
    out.log
        .t
        .iter()
        .zip(&x)
        .map(|(t, x)| (x - msd_exact(*t)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn mass_spring_damper_matches_its_closed_form() {
    let err = msd_max_error(&Overrides::default());
    assert!(err < 1e-6, "max error {err:e}");
}

#[test]
fn rk4_and_euler_converge_at_their_orders_through_the_engine() {
    let with = |dt: f64, method: &str| Overrides {
        dt: Some(dt),
        method: Some(method.to_string()),
        ..Overrides::default()
    };
    let rk4 = msd_max_error(&with(0.02, "rk4")) / msd_max_error(&with(0.01, "rk4"));
    assert!(
        (rk4 - 16.0).abs() < 1.6,
        "RK4: halving h divided the error by {rk4}"
    );
    let euler = msd_max_error(&with(0.002, "euler")) / msd_max_error(&with(0.001, "euler"));
    assert!(
        (euler - 2.0).abs() < 0.2,
        "Euler: halving h divided the error by {euler}"
    );
}

fn hand_rk4(steps: usize, h: f64) -> Vec<[f64; 4]> {
    let mut x = [0.0; 4];
    let mut out = vec![x];
    for n in 0..steps {
        quarter_car::step(n as u64, h, &mut x);
        out.push(x);
    }
    out
}

/// The exact response: zero until the step, then x(τ) = A⁻¹ (e^{Aτ} − I) B·0.05.
fn quarter_car_exact(t: f64) -> Vector4<f64> {
    if t < 0.5 {
        return Vector4::zeros();
    }
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        -KS / MS, -CS / MS, KS / MS, CS / MS,
        0.0, 0.0, 0.0, 1.0,
        KS / MU, CS / MU, -(KS + KT) / MU, -CS / MU,
    );
    let b = Vector4::new(0.0, 0.0, 0.0, KT / MU) * 0.05;
    let e = (a * (t - 0.5)).exp();
    a.try_inverse().expect("A is invertible") * (e - Matrix4::identity()) * b
}

fn quarter_car_errors(dt: f64) -> (f64, f64) {
    let overrides = Overrides {
        dt: Some(dt),
        ..Overrides::default()
    };
    let (_, info, out) = run(&path("diagrams/quarter_car.yaml"), &overrides);
    let names = ["zs.out", "vs.out", "zu.out", "vu.out"];
    let engine: Vec<Vec<f64>> = names.iter().map(|n| series(&out, n)).collect();
    let steps = info.solver.steps() as usize;
    assert_eq!(out.log.len(), steps + 1);
    let hand = hand_rk4(steps, info.solver.dt);
    let mut worst_hand = 0.0_f64;
    let mut worst_exact = 0.0_f64;
    for (k, t) in out.log.t.iter().enumerate() {
        let exact = quarter_car_exact(*t);
        for i in 0..4 {
            worst_hand = worst_hand.max((engine[i][k] - hand[k][i]).abs());
        }
        for i in [0, 2] {
            worst_exact = worst_exact.max((engine[i][k] - exact[i]).abs());
        }
    }
    (worst_hand, worst_exact)
}

#[test]
fn quarter_car_equals_a_hand_written_rk4_and_the_exact_solution() {
    // At the diagram's h = 0.01 s the wheel-hop mode (57.7 rad/s, ωh = 0.58) costs RK4
    // about 5e-5 m against the exact solution; at h = 0.005 s the error is below 1e-5 m.
    let (hand, exact) = quarter_car_errors(0.01);
    assert!(hand < 1e-12, "engine vs hand RK4 at h = 0.01: {hand:e}");
    assert!(exact < 1e-4, "engine vs exact at h = 0.01: {exact:e} m");
    let (hand, exact) = quarter_car_errors(0.005);
    assert!(hand < 1e-12, "engine vs hand RK4 at h = 0.005: {hand:e}");
    assert!(exact < 1e-5, "engine vs exact at h = 0.005: {exact:e} m");
}

#[test]
fn state_space_and_transfer_fn_match_each_other_and_the_step_response() {
    let yaml = r#"
blocksim: 1
name: second_order
solver: {dt: 0.01, t_end: 8.0}
blocks:
  u:  {type: step, params: {time: 0.0, after: 1.0}}
  tf: {type: transfer_fn, params: {num: [4.0], den: [1.0, 0.8, 4.0]}}
  ss: {type: state_space, params: {A: [[0, 1], [-4, -0.8]], B: [[0], [1]], C: [[4, 0]], D: [[0]]}}
connections: [u.out -> tf.in, u.out -> ss.in]
"#;
    let (_dir, file) = temp_diagram("second_order.yaml", yaml);
    let (_, _, out) = run(&file, &Overrides::default());
    let (tf, ss) = (series(&out, "tf.out"), series(&out, "ss.out"));
    let (w, zeta) = (2.0_f64, 0.2_f64);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    for (k, &t) in out.log.t.iter().enumerate() {
        let exact = 1.0 - (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
        assert!(
            (tf[k] - exact).abs() < 1e-6,
            "tf at t = {t}: {} vs {exact}",
            tf[k]
        );
        assert!((ss[k] - tf[k]).abs() < 1e-10, "ss vs tf at t = {t}");
    }
}

const LOOP: &str = r#"
blocksim: 1
name: loop
solver: {dt: 0.1, t_end: 1.0}
blocks:
  src: {type: constant, params: {value: 1.0}}
  add: {type: sum, params: {signs: "++"}}
  half: {type: gain, params: {k: 0.5}}
  back: {type: gain, params: {k: 1.0}}
connections:
  - src.out -> add.in1
  - add.out -> half.in
  - half.out -> back.in
  - back.out -> add.in2
"#;

#[test]
fn an_algebraic_loop_is_refused_with_every_block_named() {
    let (_dir, file) = temp_diagram("loop.yaml", LOOP);
    let err = Checked::load(&file, &Overrides::default()).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("algebraic loop"), "{text}");
    for block in ["`add`", "`half`", "`back`"] {
        assert!(text.contains(block), "{block} missing in: {text}");
    }
    assert!(!text.contains("`src`"), "src is not on the loop: {text}");
}

#[test]
fn the_same_loop_broken_by_a_memory_block_runs() {
    let yaml = LOOP
        .replace(
            "  back: {type: gain, params: {k: 1.0}}",
            "  back: {type: memory}",
        )
        .replace(
            "solver: {dt: 0.1, t_end: 1.0}",
            "solver: {dt: 0.1, t_end: 3.0}",
        );
    let (_dir, file) = temp_diagram("loop_memory.yaml", &yaml);
    let (_, _, out) = run(&file, &Overrides::default());
    // add(n) = 1 + 0.5·add(n−1), add(0) = 1: a geometric approach to 2
    let add = series(&out, "add.out");
    let mut expected = 1.0;
    for value in &add {
        assert!((value - expected).abs() < 1e-12, "{value} vs {expected}");
        expected = 1.0 + 0.5 * expected;
    }
}

#[test]
fn a_variant_swap_changes_only_the_blocks_under_its_slot() {
    let file = path("diagrams/quarter_car_variants.yaml");
    let flatten = |choice: &str| {
        let o = Overrides {
            variants: vec![("suspension".into(), choice.into())],
            ..Overrides::default()
        };
        let checked = Checked::load(&file, &o).unwrap();
        checked
            .flat
            .blocks
            .iter()
            .map(|b| (b.path.clone(), b.block_type.name, format!("{:?}", b.params)))
            .collect::<Vec<_>>()
    };
    let passive = flatten("passive");
    let skyhook = flatten("skyhook");
    fn outside(v: &[(String, &'static str, String)]) -> Vec<(String, &'static str, String)> {
        v.iter()
            .filter(|b| !b.0.starts_with("susp."))
            .cloned()
            .collect()
    }
    assert_eq!(outside(&passive), outside(&skyhook));
    assert_ne!(passive, skyhook);
    assert!(skyhook.iter().any(|b| b.0 == "susp.sky_force"));
    assert!(
        passive
            .iter()
            .any(|b| b.0 == "susp.damper" && b.1 == "gain")
    );
    // the variant's shared parameter reaches both choices
    for v in [&passive, &skyhook] {
        let spring = v.iter().find(|b| b.0 == "susp.spring").unwrap();
        assert!(spring.2.contains("30000"), "{spring:?}");
    }
}

#[test]
fn subsystem_outputs_are_signals_by_their_boundary_name() {
    let (model, _) = blocksim::pipeline::build(
        &path("diagrams/quarter_car_variants.yaml"),
        &Overrides::default(),
    )
    .unwrap();
    let cols = model.columns("susp.force").unwrap();
    assert_eq!(cols.len(), 1);
    assert_eq!(
        model.column_at(cols[0].index).unwrap().name,
        "susp.total.out"
    );
}

#[test]
fn parameters_and_sets_reach_blocks_through_expressions() {
    let file = path("diagrams/mass_spring_damper.yaml");
    let o = common::sets(&[("m", "2"), ("cv.k", "k/10")]);
    let checked = Checked::load(&file, &o).unwrap();
    let gain = |name: &str| {
        let b = checked.flat.blocks.iter().find(|b| b.path == name).unwrap();
        b.params.matrix("k").unwrap()[0][0]
    };
    assert_eq!(gain("inv_m"), 0.5);
    assert_eq!(gain("cv"), 0.4);
    assert_eq!(checked.flat.info.parameters["m"], 2.0);
}

#[test]
fn the_papers_quarter_car_settles_to_the_static_equilibrium_of_model_md() {
    let (_, info, out) = run(
        &path("diagrams/quarter_car_paper.yaml"),
        &Overrides::default(),
    );
    let last = |name: &str| *series(&out, name).last().unwrap();
    let load = info.parameters["corner_load"];
    // the compression where Eq. 11 carries the corner load (MODEL.md: 0.0847 m for 4483 N)
    let coeffs = [36e5, -9e5, -60207.3, 46138.0, -5171.9, 219.3, 0.6695];
    let x_static = blocksim::expr::polyroot(load / 1000.0, 0.0, 0.15, &coeffs);
    assert!((x_static - 0.0847).abs() < 5e-5, "{x_static}");
    assert!(
        (last("compression.out") - x_static).abs() < 1e-6,
        "compression {}",
        last("compression.out")
    );
    assert!(
        (last("spring.f") - load).abs() < 1e-3,
        "spring force {}",
        last("spring.f")
    );
    let d0 = (load + 60.0 * 9.81) / 200_000.0;
    assert!(
        (last("tire_deflection.out") - d0).abs() < 1e-6,
        "tire deflection {}",
        last("tire_deflection.out")
    );
    assert!((last("tire.fz") - (load + 60.0 * 9.81)).abs() < 1e-3);
}

/// A non-finite output is reported at the block that produced it, even when a block further
/// down the schedule then faults on it and the step's first stage has no outputs to compute:
/// `big` overflows to inf at t = 0.5 s, `steer` (Ackermann) then refuses the infinite angle,
/// and the integrator `x` would see a NaN derivative.
#[test]
fn the_first_bad_value_is_reported_where_it_appears() {
    let yaml = r#"
blocksim: 1
name: overflow
solver: {dt: 0.1, t_end: 1.0}
blocks:
  jump: {type: step, params: {time: 0.5, before: 0.01, after: 1e308}}
  big: {type: gain, params: {k: 10.0}}
  steer: {type: ackermann}
  x: {type: integrator}
  diff: {type: sum, params: {signs: "+-"}}
connections:
  - jump.out -> big.in
  - big.out -> steer.delta
  - big.out -> diff.in1
  - big.out -> diff.in2
  - diff.out -> x.in
"#;
    let (_dir, file) = temp_diagram("overflow.yaml", yaml);
    let (_, _, out) = run(&file, &Overrides::default());
    let failure = out.failure.expect("the run fails");
    assert_eq!(failure.block, "big", "{failure}");
    assert_eq!(failure.signal.as_deref(), Some("big.out"), "{failure}");
    assert!((failure.t - 0.5).abs() < 1e-12, "{failure}");
    assert!(failure.message.contains("inf"), "{failure}");
}

#[test]
fn rk45_meets_its_tolerance_and_lands_on_the_step() {
    let (_, _, out) = run(
        &path("diagrams/mass_spring_damper.yaml"),
        &Overrides {
            method: Some("rk45".into()),
            rtol: Some(1e-9),
            atol: Some(1e-12),
            ..Overrides::default()
        },
    );
    let x = series(&out, "x.out");
    let err = out
        .log
        .t
        .iter()
        .zip(&x)
        .map(|(t, x)| (x - msd_exact(*t)).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-8, "max error {err:e}");
    assert!(
        out.log.t.contains(&1.0),
        "a step ends on the force's breakpoint"
    );
    assert_eq!(*out.log.t.last().unwrap(), 10.0, "the run ends on t_end");
    let s = out.stats;
    assert!(s.steps_accepted > 10 && s.steps_accepted < 2000, "{s:?}");
    assert_eq!(s.steps_accepted, out.steps);
    assert!(
        s.h_min > 0.0 && s.h_max <= 10.0 && s.h_min <= s.h_max,
        "{s:?}"
    );
}

//! The variable-step methods on published reference problems (Hairer–Nørsett–Wanner I and II),
//! against reference solutions computed once with scipy at rtol 1e-12…1e-13 and stored in
//! `tests/reference/solvers.json` (`bench/solvers/reference.py`): the error at the end and the
//! evaluations it took. `cargo test --release --test solvers -- --nocapture` prints the table
//! that BENCHMARKS.md quotes.

mod common;

use blocksim::fault::ModelFault;
use blocksim::solver::{Method, Solver, System, Tolerances, new_solver};
use common::problems::{Arenstorf, Robertson, VanDerPol, solve};
use serde_json::Value;

fn reference() -> Value {
    let text = std::fs::read_to_string(common::path("tests/reference/solvers.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A reference problem's initial state, end time and final state.
fn problem(name: &str) -> (Vec<f64>, f64, Vec<f64>) {
    let r = reference();
    let p = &r["problems"][name];
    (
        numbers(&p["y0"]),
        numbers(&p["t_span"])[1],
        numbers(&p["final"]["y"]),
    )
}

/// The largest error relative to `atol + rtol·|reference|` (1 = exactly at tolerance).
fn scaled_error(y: &[f64], reference: &[f64], rtol: f64, atol: f64) -> f64 {
    y.iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs() / (atol + rtol * b.abs()))
        .fold(0.0, f64::max)
}

fn report(name: &str, method: Method, rtol: f64, err: f64, s: &dyn Solver) {
    let st = s.stats();
    println!(
        "{name:10} {:8} rtol {rtol:7.0e}: scaled error {err:9.3e}, {:6} steps ({:4} rejected), {:6} rhs, {:4} jacobians, {:5} LU",
        method.name(),
        st.steps_accepted,
        st.steps_rejected,
        st.rhs_evaluations,
        st.jacobian_evaluations,
        st.factorizations
    );
}

#[test]
fn rk45_closes_the_arenstorf_orbit() {
    let (y0, t_end, final_y) = problem("arenstorf");
    for rtol in [1e-6, 1e-8, 1e-10] {
        let (y, s) = solve(&mut Arenstorf, Method::Rk45, &y0, t_end, rtol, rtol);
        let err = y
            .iter()
            .zip(&final_y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        report("arenstorf", Method::Rk45, rtol, err, s.as_ref());
        // the orbit is sensitive: the global error is ~10⁴ times the local tolerance, as with
        // scipy's RK45 (bench/solvers/scipy_results.json)
        assert!(err < 1e5 * rtol, "rtol {rtol}: error {err:e}");
    }
}

#[test]
fn tr_bdf2_solves_van_der_pol_mu_1000_over_3000_s() {
    let (y0, t_end, final_y) = problem("vanderpol");
    // the global error of this second-order method after three relaxation jumps is up to
    // ~100× the local tolerance (scipy's BDF: ~10–30×, docs/solvers.md)
    for rtol in [1e-3, 1e-5] {
        let atol = 1e-3 * rtol;
        let (y, s) = solve(&mut VanDerPol, Method::TrBdf2, &y0, t_end, rtol, atol);
        let err = scaled_error(&y, &final_y, rtol, atol);
        report("vanderpol", Method::TrBdf2, rtol, err, s.as_ref());
        assert!(err < 300.0, "rtol {rtol}: {y:?} vs {final_y:?}");
        assert!(
            s.stats().jacobian_evaluations < s.stats().steps_accepted,
            "Jacobians are reused"
        );
    }
}

#[test]
fn tr_bdf2_solves_robertson_over_4e10_s() {
    let (y0, t_end, final_y) = problem("robertson");
    for rtol in [1e-3, 1e-5] {
        let atol = 1e-12 * rtol;
        let (y, s) = solve(&mut Robertson, Method::TrBdf2, &y0, t_end, rtol, atol);
        let err = scaled_error(&y, &final_y, rtol, atol);
        report("robertson", Method::TrBdf2, rtol, err, s.as_ref());
        let mass = (y.iter().sum::<f64>() - 1.0).abs();
        assert!(mass < 1e-9, "mass is conserved: defect {mass:e}");
        assert!(err < 30.0, "rtol {rtol}: {y:?} vs {final_y:?}");
    }
}

#[test]
fn tr_bdf2_is_second_order_and_l_stable() {
    // y' = −λ(y − cos t) − sin t, y(0) = 1: the solution is cos t for every λ; with λ = 1e6 and
    // a fixed step of 0.1 an A-stable but not L-stable method (the trapezoidal rule) rings.
    struct Prothero(f64);
    impl System for Prothero {
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ModelFault> {
            dy[0] = -self.0 * (y[0] - t.cos()) - t.sin();
            Ok(())
        }
    }
    let fixed = |lambda: f64, h: f64| {
        let tol = Tolerances {
            rtol: 1e30,
            atol: 1e30,
            initial_step: Some(h),
            max_step: h,
        };
        let mut s = new_solver(Method::TrBdf2, 1, tol, None);
        let mut y = [1.0];
        let n = (2.0 / h).round() as usize;
        for k in 0..n {
            s.step(&mut Prothero(lambda), k as f64 * h, h, &mut y)
                .unwrap();
        }
        (y[0] - 2.0f64.cos()).abs()
    };
    let ratio = fixed(1.0, 0.02) / fixed(1.0, 0.01);
    assert!(
        (ratio - 4.0).abs() < 0.4,
        "halving h divided the error by {ratio}"
    );
    let stiff = fixed(1e6, 0.1);
    assert!(stiff < 1e-6, "stiff error {stiff:e}");
}

#[test]
fn a_finite_time_blow_up_stops_with_step_size_underflow_naming_the_state() {
    // ẋ = x², x(0) = 1: x = 1/(1 − t) leaves every bound at t = 1
    let text = "blocksim: 1\nname: blowup\nsolver: {method: rk45, t_end: 2}\nblocks:\n  x: {type: integrator, params: {x0: 1.0}}\n  sq: {type: product, params: {inputs: 2}}\nconnections:\n  - x.out -> sq.in1\n  - x.out -> sq.in2\n  - sq.out -> x.in\n";
    let (_dir, file) = common::temp_diagram("blowup.yaml", text);
    let (_, _, out) = common::run(&file, &Default::default());
    assert_eq!(out.status, blocksim::sim::Status::Failed);
    let f = out.failure.unwrap();
    assert_eq!(f.block, "x");
    assert!(f.message.contains("step size underflow"), "{}", f.message);
    assert_eq!(f.signal.as_deref(), Some("x state 0"));
    assert!((f.t - 1.0).abs() < 1e-4, "at {}", f.t);
    assert!(out.log.len() > 10, "the rows so far are kept");
}

#[test]
fn the_stiff_method_steps_over_a_1414_rad_s_mode_that_breaks_rk4() {
    let path = common::path("diagrams/two_mass_stiff.yaml");
    // the slow mode of two unit masses, ground spring 1 N/m, joint 1e6 N/m
    let (k1, k2) = (1.0_f64, 1e6_f64);
    let a = k1 + 2.0 * k2;
    let slow = ((a - (a * a - 4.0 * k1 * k2).sqrt()) / 2.0).sqrt();
    let exact = (slow * 10.0).cos();
    let final_x1 = |out: &blocksim::sim::Outcome| *common::series(out, "x1.out").last().unwrap();
    let (_, _, stiff) = common::run(&path, &Default::default());
    assert!(
        (final_x1(&stiff) - exact).abs() < 2e-4,
        "{}",
        final_x1(&stiff)
    );
    let explicit = blocksim::diagram::Overrides {
        method: Some("rk45".into()),
        ..Default::default()
    };
    let (_, _, rk45) = common::run(&path, &explicit);
    assert!((final_x1(&rk45) - exact).abs() < 1e-5);
    assert!(
        3 * stiff.stats.steps_accepted < rk45.stats.steps_accepted,
        "stiff {} steps, rk45 {} (held to h·ω < 3.3 by stability)",
        stiff.stats.steps_accepted,
        rk45.stats.steps_accepted
    );
    let (_dir, fixed) = common::temp_diagram(
        "tm.yaml",
        &std::fs::read_to_string(&path).unwrap().replace(
            "solver: {method: stiff, t_end: 10, rtol: 1e-6, atol: 1e-9}",
            "solver: {method: rk4, dt: 0.01, t_end: 10}",
        ),
    );
    let (_, _, rk4) = common::run(&fixed, &Default::default());
    assert_eq!(
        rk4.status,
        blocksim::sim::Status::Failed,
        "h·ω = 14 is outside RK4's region"
    );
}

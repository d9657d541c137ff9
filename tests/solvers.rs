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

fn report(name: &str, method: Method, rtol: f64, err: f64, y: &[f64], s: &dyn Solver) {
    let st = s.stats();
    println!(
        "{name:10} {:8} rtol {rtol:7.0e}: scaled error {err:9.3e}, relative {:9.3e}, {:6} steps ({:4} rejected), {:6} rhs, {:4} jacobians, {:5} LU",
        method.name(),
        relative_error(y, name),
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
        report("arenstorf", Method::Rk45, rtol, err, &y, s.as_ref());
        // the orbit is sensitive: the global error is ~10⁴ times the local tolerance, as with
        // scipy's RK45 (bench/solvers/scipy_results.json)
        assert!(err < 1e5 * rtol, "rtol {rtol}: error {err:e}");
    }
}

/// The stiff methods and the bound on their scaled global error on the stiff problems: a
/// second-order method's error after Van der Pol's three relaxation jumps is up to ~100× the
/// local tolerance (scipy's BDF: ~10–30×, docs/solvers.md); Radau IIA's stays near it. A
/// second-order method at rtol 1e-7 takes tens of thousands of steps: Radau IIA's range.
const STIFF: [(Method, f64, &[f64]); 2] = [
    (Method::TrBdf2, 300.0, &[1e-3, 1e-5]),
    (Method::Radau5, 10.0, &[1e-3, 1e-5, 1e-7]),
];

#[test]
fn the_stiff_methods_solve_van_der_pol_mu_1000_over_3000_s() {
    let (y0, t_end, final_y) = problem("vanderpol");
    for (method, bound, rtols) in STIFF {
        for &rtol in rtols {
            let atol = 1e-3 * rtol;
            let (y, s) = solve(&mut VanDerPol, method, &y0, t_end, rtol, atol);
            let err = scaled_error(&y, &final_y, rtol, atol);
            report("vanderpol", method, rtol, err, &y, s.as_ref());
            assert!(err < bound, "{method:?} rtol {rtol}: {y:?} vs {final_y:?}");
            assert!(
                s.stats().jacobian_evaluations < s.stats().steps_accepted,
                "Jacobians are reused"
            );
        }
    }
}

#[test]
fn the_stiff_methods_solve_robertson_over_4e10_s() {
    let (y0, t_end, final_y) = problem("robertson");
    for (method, bound, rtols) in STIFF {
        for &rtol in rtols {
            let atol = 1e-12 * rtol;
            let (y, s) = solve(&mut Robertson, method, &y0, t_end, rtol, atol);
            let err = scaled_error(&y, &final_y, rtol, atol);
            report("robertson", method, rtol, err, &y, s.as_ref());
            let mass = (y.iter().sum::<f64>() - 1.0).abs();
            assert!(mass < 1e-9, "mass is conserved: defect {mass:e}");
            assert!(
                err < bound / 10.0,
                "{method:?} rtol {rtol}: {y:?} vs {final_y:?}"
            );
        }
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
    // ẋ = x², x(0) = 1: x = 1/(1 − t) leaves every bound at t = 1; `quiet` (ẏ = 1) comes first
    // in the state vector, so naming the right state is not an accident of order
    for method in ["rk45", "tr_bdf2", "radau5"] {
        let text = format!(
            "blocksim: 1\nname: blowup\nsolver: {{method: {method}, t_end: 2}}\nblocks:\n  one: {{type: constant}}\n  quiet: {{type: integrator}}\n  x: {{type: integrator, params: {{x0: 1.0}}}}\n  sq: {{type: product, params: {{inputs: 2}}}}\nconnections:\n  - one.out -> quiet.in\n  - x.out -> sq.in1\n  - x.out -> sq.in2\n  - sq.out -> x.in\n"
        );
        let (_dir, file) = common::temp_diagram("blowup.yaml", &text);
        let (_, _, out) = common::run(&file, &Default::default());
        assert_eq!(out.status, blocksim::sim::Status::Failed, "{method}");
        let f = out.failure.unwrap();
        assert_eq!(f.block, "x", "{method}: {}", f.message);
        assert!(
            f.message.contains("step size underflow"),
            "{method}: {}",
            f.message
        );
        assert_eq!(f.signal.as_deref(), Some("x state 0"), "{method}");
        // the implicit methods' iterations leave the exact solution's branch shortly before
        // the singularity (tr_bdf2 at 0.9975 s): the step still underflows there, named
        let near = if method == "rk45" { 1e-4 } else { 5e-3 };
        assert!((f.t - 1.0).abs() < near, "{method}: at {}", f.t);
        assert!(out.log.len() > 10, "{method}: the rows so far are kept");
    }
}

#[test]
fn a_singular_iteration_matrix_stops_the_run_naming_the_state() {
    // ẋ = k·x with k = 2¹⁰ and a first step h = γ/k, γ the real eigenvalue of Radau IIA's A⁻¹:
    // the differenced Jacobian is exactly k (a power of two, from x = 0), so γ/h·I − J is exactly
    // zero
    let k = 1024.0;
    let gamma = 3.0 + 3f64.powf(2.0 / 3.0) - 3f64.powf(1.0 / 3.0);
    let h = gamma / k;
    let text = format!(
        "blocksim: 1\nname: singular\nsolver: {{method: radau5, t_end: 1, initial_step: {h}}}\nblocks:\n  x: {{type: integrator, params: {{x0: 0.0}}}}\n  k: {{type: gain, params: {{k: {k}}}}}\nconnections:\n  - x.out -> k.in\n  - k.out -> x.in\n"
    );
    let (_dir, file) = common::temp_diagram("singular.yaml", &text);
    let (_, _, out) = common::run(&file, &Default::default());
    assert_eq!(out.status, blocksim::sim::Status::Failed);
    let f = out.failure.unwrap();
    assert_eq!(f.block, "x");
    assert!(
        f.message.contains("singular iteration matrix"),
        "{}",
        f.message
    );
    assert_eq!(f.signal.as_deref(), Some("x state 0"));
    assert_eq!(f.t, 0.0);
    assert!(!out.log.is_empty(), "the initial row is kept");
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

/// The largest relative error over the components that are not zero within the reference's own
/// error (the measure `err_rel` of `bench/solvers/scipy_side_by_side.py`).
fn relative_error(y: &[f64], name: &str) -> f64 {
    let r = reference();
    let last = &r["problems"][name]["final"];
    let exact = if last["y_exact"].is_null() {
        numbers(&last["y"])
    } else {
        numbers(&last["y_exact"])
    };
    let est = numbers(&last["err_est"]);
    (0..y.len())
        .filter(|&i| exact[i].abs() > 10.0 * est[i])
        .map(|i| (y[i] - exact[i]).abs() / exact[i].abs())
        .fold(0.0, f64::max)
}

/// `(relative error, evaluations)` over a sweep of rtol, most accurate last.
type WorkPrecision = Vec<(f64, f64)>;

/// The evaluations the work-precision line `line` needs for the error `err` (log-log
/// interpolation between its neighbours; `None` outside its range).
fn work_at(line: &WorkPrecision, err: f64) -> Option<f64> {
    line.windows(2).find_map(|w| {
        let ((e0, c0), (e1, c1)) = (w[0], w[1]);
        let (lo, hi) = (e0.min(e1), e0.max(e1));
        (lo <= err && err <= hi).then(|| {
            if e0 == e1 {
                return c0.max(c1);
            }
            let s = (err.ln() - e0.ln()) / (e1.ln() - e0.ln());
            (c0.ln() + s * (c1.ln() - c0.ln())).exp()
        })
    })
}

/// scipy's runs of `name`'s `method`s as `(relative error, evaluations)`: its `nfev` plus `n`
/// per Jacobian, what differencing the Jacobian (as blocksim does) would have cost.
fn scipy_runs(name: &str, methods: &[&str]) -> Vec<(String, f64, f64, f64)> {
    let text = std::fs::read_to_string(common::path("bench/solvers/scipy_results.json")).unwrap();
    let all: Value = serde_json::from_str(&text).unwrap();
    let n = numbers(&reference()["problems"][name]["y0"]).len() as f64;
    all["problems"][name]["runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| methods.contains(&r["method"].as_str().unwrap()) && r["success"] == true)
        .map(|r| {
            let f = |k: &str| r[k].as_f64().unwrap();
            let cost = f("nfev") + n * f("njev");
            (
                r["method"].as_str().unwrap().to_string(),
                f("rtol"),
                f("err_rel"),
                cost,
            )
        })
        .collect()
}

#[test]
fn at_matched_accuracy_the_stiff_method_needs_at_most_twice_the_best_scipy_evaluations() {
    // rtol over 1e-2 … 1e-10 (atol as scipy's sweep), against every scipy stiff run whose
    // accuracy the sweep covers (scipy_side_by_side.py: rtol 1e-3 … 1e-8)
    let cases: [(&str, &mut dyn System, f64); 2] = [
        ("vanderpol", &mut VanDerPol, 1e-3),
        ("robertson", &mut Robertson, 1e-12),
    ];
    for (name, system, atol_factor) in cases {
        let (y0, t_end, _) = problem(name);
        let mut line: WorkPrecision = Vec::new();
        for k in 2..=10 {
            let rtol = 10f64.powi(-k);
            let (y, s) = solve(system, Method::Radau5, &y0, t_end, rtol, atol_factor * rtol);
            line.push((relative_error(&y, name), s.stats().rhs_evaluations as f64));
        }
        println!("{name} radau5 (relative error, evaluations): {line:?}");
        let mut compared = 0;
        for (method, rtol, err, cost) in scipy_runs(name, &["Radau", "BDF", "LSODA"]) {
            let Some(ours) = work_at(&line, err) else {
                println!("{name} {method} rtol {rtol:e}: error {err:.2e} outside the sweep");
                continue;
            };
            println!(
                "{name} {method:5} rtol {rtol:5.0e}: error {err:.2e}: scipy {cost:6.0}, radau5 {ours:6.0} ({:.2}×)",
                ours / cost
            );
            assert!(
                ours <= 2.0 * cost,
                "{name}: at scipy {method}'s error {err:e} (rtol {rtol}) radau5 needs {ours:.0} evaluations, scipy {cost}"
            );
            compared += 1;
        }
        assert!(
            compared >= 12,
            "{name}: only {compared} scipy runs compared"
        );
    }
}

#[test]
fn the_stiff_methods_perturbed_evaluations_never_reach_the_log() {
    // ẋ = −1000·(x − cos t): every step differences a Jacobian at perturbed states; the logged
    // `g = 3·x` must be the exact image of the logged state on every row
    for method in ["tr_bdf2", "radau5"] {
        let text = format!(
            "blocksim: 1\nname: perturbed\nsolver: {{method: {method}, t_end: 2}}\nblocks:\n  c: {{type: sine, params: {{frequency: 0.15915494309189535, phase: 1.5707963267948966}}}}\n  x: {{type: integrator}}\n  e: {{type: sum, params: {{signs: '+-'}}}}\n  k: {{type: gain, params: {{k: 1000}}}}\n  g: {{type: gain, params: {{k: 3}}}}\nconnections:\n  - c.out -> e.in1\n  - x.out -> e.in2\n  - e.out -> k.in\n  - k.out -> x.in\n  - x.out -> g.in\n"
        );
        let (_dir, file) = common::temp_diagram("perturbed.yaml", &text);
        let (_, _, out) = common::run(&file, &Default::default());
        assert_eq!(out.status, blocksim::sim::Status::Ok, "{method}");
        assert!(out.stats.jacobian_evaluations > 0, "{method}");
        let x = common::series(&out, "x.out");
        let g = common::series(&out, "g.out");
        assert!(x.len() > 10);
        for (xi, gi) in x.iter().zip(&g) {
            assert_eq!(*gi, 3.0 * xi, "{method}");
        }
    }
}

//! The variable-step methods on the reference problems, timed: rk45 on the Arenstorf orbit
//! (rtol = atol = 1e-8), and tr_bdf2 and radau5 on Van der Pol μ = 1000 over 0–3000 s and
//! Robertson over 0–4e10 s (rtol 1e-5, 1e-7). scipy's solve_ivp on the same problems, side by side:
//! `bench/solvers/scipy_side_by_side.py`. Figures in BENCHMARKS.md.
//!
//! `cargo bench --bench solvers`

#[path = "../tests/common/problems.rs"]
mod problems;

use std::hint::black_box;

use blocksim::solver::{Method, System};
use criterion::{Criterion, criterion_group, criterion_main};
use problems::{Arenstorf, Robertson, VanDerPol, solve};

const ARENSTORF_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_4];
const ARENSTORF_T: f64 = 17.065_216_560_157_963;

/// A stiff reference problem: name, system, initial state, end time, atol / rtol.
type StiffProblem = (
    &'static str,
    fn() -> Box<dyn System>,
    &'static [f64],
    f64,
    f64,
);

fn reference_problems(c: &mut Criterion) {
    let mut group = c.benchmark_group("solvers");
    group.bench_function("arenstorf_rk45_1e-8", |b| {
        b.iter(|| {
            solve(
                &mut Arenstorf,
                Method::Rk45,
                &ARENSTORF_Y0,
                black_box(ARENSTORF_T),
                1e-8,
                1e-8,
            )
        })
    });
    // (name, system, initial state, end, atol / rtol) as in tests/solvers.rs
    let stiff: [StiffProblem; 2] = [
        (
            "vanderpol",
            || Box::new(VanDerPol),
            &[2.0, 0.0],
            3000.0,
            1e-3,
        ),
        (
            "robertson",
            || Box::new(Robertson),
            &[1.0, 0.0, 0.0],
            4e10,
            1e-12,
        ),
    ];
    for (name, system, y0, t_end, atol_factor) in stiff {
        for (method, rtol) in [
            (Method::TrBdf2, 1e-5),
            (Method::Radau5, 1e-5),
            (Method::Radau5, 1e-7),
        ] {
            let id = format!("{name}_{}_{rtol:e}", method.name());
            group.bench_function(id, |b| {
                let mut system = system();
                b.iter(|| {
                    solve(
                        system.as_mut(),
                        method,
                        y0,
                        black_box(t_end),
                        rtol,
                        atol_factor * rtol,
                    )
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, reference_problems);
criterion_main!(benches);

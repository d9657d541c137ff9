//! The variable-step methods on the reference problems, timed: rk45 on the Arenstorf orbit
//! (rtol = atol = 1e-8) and tr_bdf2 on Van der Pol μ = 1000 over 0–3000 s and Robertson over
//! 0–4e10 s (rtol 1e-5). scipy's solve_ivp on the same problems, side by side:
//! `bench/solvers/scipy_side_by_side.py`. Figures in BENCHMARKS.md.
//!
//! `cargo bench --bench solvers`

#[path = "../tests/common/problems.rs"]
mod problems;

use std::hint::black_box;

use blocksim::solver::Method;
use criterion::{Criterion, criterion_group, criterion_main};
use problems::{Arenstorf, Robertson, VanDerPol, solve};

const ARENSTORF_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_4];
const ARENSTORF_T: f64 = 17.065_216_560_157_963;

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
    group.bench_function("vanderpol_tr_bdf2_1e-5", |b| {
        b.iter(|| {
            solve(
                &mut VanDerPol,
                Method::TrBdf2,
                &[2.0, 0.0],
                black_box(3000.0),
                1e-5,
                1e-8,
            )
        })
    });
    group.bench_function("robertson_tr_bdf2_1e-5", |b| {
        b.iter(|| {
            solve(
                &mut Robertson,
                Method::TrBdf2,
                &[1.0, 0.0, 0.0],
                black_box(4e10),
                1e-5,
                1e-17,
            )
        })
    });
    group.finish();
}

criterion_group!(benches, reference_problems);
criterion_main!(benches);

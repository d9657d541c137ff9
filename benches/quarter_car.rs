//! The linear quarter car (`diagrams/quarter_car.yaml`, 15 primitive blocks) through the engine
//! against the same ODE written by hand (`examples/fused/quarter_car.rs`), 2000 RK4 steps.
//!
//! `cargo bench --bench quarter_car`; the figures are in BENCHMARKS.md.

#[path = "../examples/fused/quarter_car.rs"]
mod quarter_car;

use std::hint::black_box;
use std::path::Path;

use blocksim::diagram::Overrides;
use blocksim::pipeline::build;
use blocksim::sim::{Recording, simulate};
use criterion::{Criterion, criterion_group, criterion_main};

fn engine_vs_hand(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("diagrams/quarter_car.yaml");
    let (model, info) = build(&path, &Overrides::default()).expect("quarter_car.yaml builds");
    let accelerated = Overrides {
        accelerate: true,
        ..Overrides::default()
    };
    let (fast, fast_info) = build(&path, &accelerated).expect("quarter_car.yaml builds");
    let (steps, h) = (info.solver.steps(), info.solver.dt);
    let mut group = c.benchmark_group("quarter_car");
    group.bench_function("engine", |b| {
        b.iter(|| simulate(&model, &info.solver, Recording::default(), None))
    });
    group.bench_function("accelerated", |b| {
        b.iter(|| simulate(&fast, &fast_info.solver, Recording::default(), None))
    });
    group.bench_function("hand_rk4", |b| {
        b.iter(|| {
            let mut x = [0.0; 4];
            for n in 0..steps {
                quarter_car::step(n, h, &mut x);
            }
            black_box(x)
        })
    });
    group.finish();
}

criterion_group!(benches, engine_vs_hand);
criterion_main!(benches);

//! How the engine's cost grows with the diagram: an integrator behind a chain of N gains
//! (x' = −x through N blocks), N = 10 … 10 000, 100 RK4 steps. Throughput is in block
//! evaluations (steps × blocks), so criterion's time per element is the time per step per block,
//! which should not grow with N.
//!
//! `cargo bench --bench scaling`; the figures are in BENCHMARKS.md.

use std::fmt::Write;

use blocksim::diagram::Overrides;
use blocksim::pipeline::build;
use blocksim::sim::{Recording, simulate};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

/// The chain diagram: `x` integrates the output of `g_n`, `g_1` reads `x`; all gains are 1
/// except the last, −1.
fn chain(n: usize) -> String {
    let mut yaml = format!(
        "blocksim: 1\nname: chain_{n}\nsolver: {{method: rk4, dt: 0.01, t_end: 1.0}}\n\
         blocks:\n  x: {{type: integrator, params: {{x0: 1.0}}}}\n"
    );
    for i in 1..=n {
        let k = if i == n { -1.0 } else { 1.0 };
        writeln!(yaml, "  g{i}: {{type: gain, params: {{k: {k}}}}}").unwrap();
    }
    yaml.push_str("connections:\n  - x.out -> g1.in\n");
    for i in 1..n {
        writeln!(yaml, "  - g{i}.out -> g{}.in", i + 1).unwrap();
    }
    writeln!(yaml, "  - g{n}.out -> x.in").unwrap();
    yaml
}

fn per_block(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut group = c.benchmark_group("chain_of_gains");
    group.sample_size(20);
    for n in [10, 100, 1_000, 10_000] {
        let file = dir.path().join(format!("chain_{n}.yaml"));
        std::fs::write(&file, chain(n)).expect("write the chain");
        for accelerate in [false, true] {
            let overrides = Overrides {
                accelerate,
                ..Overrides::default()
            };
            let (model, info) = build(&file, &overrides).expect("the chain builds");
            let steps = info.solver.steps();
            group.throughput(Throughput::Elements(steps * (n as u64 + 1)));
            let mode = if accelerate {
                "accelerated"
            } else {
                "interpreted"
            };
            group.bench_with_input(BenchmarkId::new(mode, n), &n, |b, _| {
                b.iter(|| simulate(&model, &info.solver, Recording::default(), None))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, per_block);
criterion_main!(benches);

//! The paper's lane change at 40 km/h through the engine and through the hand-written fused
//! model (`examples/fused/dlc.rs`), passive and MR: their ratio is the engine's overhead. Also
//! the engine with every signal logged against none (the cost of logging).
//!
//! `cargo bench --bench lane_change`; the figures are in BENCHMARKS.md.

mod common;

use blocksim::sim::simulate;
use common::dlc::{FusedDlc, Suspension};
use common::{fused_run, lane_change, recording};
use criterion::{Criterion, criterion_group, criterion_main};

fn engine_vs_fused(c: &mut Criterion) {
    let mut group = c.benchmark_group("lane_change_40kmh");
    group.sample_size(30);
    for (name, suspension) in [("passive", Suspension::Passive), ("mr", Suspension::Mr)] {
        let (model, info) = lane_change(name, 40.0, false);
        let none = recording(&model, &info, false);
        group.bench_function(format!("engine_{name}"), |b| {
            b.iter(|| simulate(&model, &info.solver, none.clone(), None))
        });
        let (fast, fast_info) = lane_change(name, 40.0, true);
        let fast_none = recording(&fast, &fast_info, false);
        group.bench_function(format!("accelerated_{name}"), |b| {
            b.iter(|| simulate(&fast, &fast_info.solver, fast_none.clone(), None))
        });
        let fused = FusedDlc::new(40.0, suspension);
        group.bench_function(format!("fused_{name}"), |b| b.iter(|| fused_run(&fused)));
    }
    group.finish();
}

fn logging(c: &mut Criterion) {
    let mut group = c.benchmark_group("lane_change_logging");
    group.sample_size(30);
    let (model, info) = lane_change("mr", 40.0, false);
    for (name, all) in [("none", false), ("all", true)] {
        let recording = recording(&model, &info, all);
        group.bench_function(format!("mr_log_{name}"), |b| {
            b.iter(|| simulate(&model, &info.solver, recording.clone(), None))
        });
    }
    group.finish();
}

criterion_group!(benches, engine_vs_fused, logging);
criterion_main!(benches);

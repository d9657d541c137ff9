//! The paper's lane change at 40 km/h through the engine and through the hand-written fused
//! model (`examples/fused/dlc.rs`), passive and MR: their ratio is the engine's overhead. Also
//! the engine with every signal logged against none (the cost of logging).
//!
//! `cargo bench --bench lane_change`; the figures are in BENCHMARKS.md.

#[path = "../examples/fused/dlc.rs"]
mod dlc;

use std::hint::black_box;
use std::path::Path;

use blocksim::diagram::{DiagramInfo, Overrides};
use blocksim::metrics::MetricSet;
use blocksim::model::Model;
use blocksim::pipeline::build;
use blocksim::sim::{Recording, simulate};
use criterion::{Criterion, criterion_group, criterion_main};
use dlc::{FusedDlc, Suspension};

/// The lane change with `suspension` at the diagram's default speed, interpreted or
/// accelerated.
fn lane_change(suspension: &str, accelerate: bool) -> (Model, DiagramInfo) {
    let overrides = Overrides {
        variants: vec![("suspension".into(), suspension.into())],
        accelerate,
        ..Overrides::default()
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("diagrams/dlc.yaml");
    build(&path, &overrides).expect("dlc.yaml builds")
}

/// What `blocksim run --log none` records (the metrics' probes), or with `all` every signal.
fn recording(model: &Model, info: &DiagramInfo, all: bool) -> Recording {
    let probes = MetricSet::new(info, model).expect("metrics").probes;
    Recording {
        log: if all { model.all_columns() } else { Vec::new() },
        log_every: 1,
        probes,
        max_rows: None,
    }
}

fn engine_vs_fused(c: &mut Criterion) {
    let mut group = c.benchmark_group("lane_change_40kmh");
    group.sample_size(30);
    for (name, suspension) in [("passive", Suspension::Passive), ("mr", Suspension::Mr)] {
        let (model, info) = lane_change(name, false);
        let none = recording(&model, &info, false);
        group.bench_function(format!("engine_{name}"), |b| {
            b.iter(|| simulate(&model, &info.solver, none.clone(), None))
        });
        let (fast, fast_info) = lane_change(name, true);
        assert!(matches!(fast_info.acceleration, Some(Ok(_))), "accelerated");
        let fast_none = recording(&fast, &fast_info, false);
        group.bench_function(format!("accelerated_{name}"), |b| {
            b.iter(|| simulate(&fast, &fast_info.solver, fast_none.clone(), None))
        });
        let fused = FusedDlc::new(40.0, suspension);
        let steps = FusedDlc::steps(fused.t_end());
        group.bench_function(format!("fused_{name}"), |b| {
            b.iter(|| {
                let mut state = fused.initial_state();
                for n in 0..steps {
                    fused.step(n, &mut state);
                }
                black_box(state)
            })
        });
    }
    group.finish();
}

fn logging(c: &mut Criterion) {
    let mut group = c.benchmark_group("lane_change_logging");
    group.sample_size(30);
    let (model, info) = lane_change("mr", false);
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

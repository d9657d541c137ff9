//! What the lane-change benchmarks share: the diagram built as asked, what `blocksim run --log
//! none` records, and the hand-fused model's run.

#[path = "../../examples/fused/dlc.rs"]
pub mod dlc;

use std::hint::black_box;
use std::path::Path;

use blocksim::diagram::{DiagramInfo, Overrides};
use blocksim::metrics::MetricSet;
use blocksim::model::Model;
use blocksim::pipeline::build;
use blocksim::sim::Recording;
use dlc::FusedDlc;

/// The lane change with `suspension` at `speed_kmh` (km/h), interpreted or accelerated.
pub fn lane_change(suspension: &str, speed_kmh: f64, accelerate: bool) -> (Model, DiagramInfo) {
    let overrides = Overrides {
        variants: vec![("suspension".into(), suspension.into())],
        sets: vec![("speed_kmh".into(), speed_kmh.to_string())],
        accelerate,
        ..Overrides::default()
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("diagrams/dlc.yaml");
    let built = build(&path, &overrides).expect("dlc.yaml builds");
    if accelerate {
        assert!(matches!(built.1.acceleration, Some(Ok(_))), "accelerated");
    }
    built
}

/// What `blocksim run --log none` records (the metrics' probes), or with `all` every signal.
pub fn recording(model: &Model, info: &DiagramInfo, all: bool) -> Recording {
    let probes = MetricSet::new(info, model).expect("metrics").probes;
    Recording {
        log: if all { model.all_columns() } else { Vec::new() },
        log_every: 1,
        probes,
        max_rows: None,
    }
}

/// The fused model's whole lane change.
pub fn fused_run(fused: &FusedDlc) {
    let steps = FusedDlc::steps(fused.t_end());
    let mut state = fused.initial_state();
    for n in 0..steps {
        fused.step(n, &mut state);
    }
    black_box(state);
}

//! The hand-written lane change (`examples/fused/dlc.rs`) and the engine running
//! `diagrams/dlc.yaml` agree on every state at every step of the whole run: the fused model is a
//! faithful yardstick for the engine's speed, and the engine computes what the equations say.

mod common;

#[path = "../examples/fused/dlc.rs"]
#[allow(dead_code)]
mod dlc;

use blocksim::diagram::Overrides;
use blocksim::pipeline::build;
use blocksim::sim::{Recording, Run};
use dlc::{FusedDlc, N_STATES, Suspension};

/// Largest difference allowed on any state (m, m/s, rad, rad/s) and on the controllers' memory.
const TOLERANCE: f64 = 1e-9;

/// Runs the engine and the fused model side by side; returns the largest state difference seen
/// and the number of steps.
fn compare(speed_kmh: f64, suspension: Suspension) -> (f64, u64) {
    let choice = match suspension {
        Suspension::Passive => "passive",
        Suspension::Mr => "mr",
    };
    let overrides = Overrides {
        sets: vec![("speed_kmh".into(), speed_kmh.to_string())],
        variants: vec![("suspension".into(), choice.into())],
        ..Overrides::default()
    };
    let (model, info) = build(&common::path("diagrams/dlc.yaml"), &overrides).unwrap();
    // The engine's state vector, block by block, mapped to the fused model's layout.
    let range = |path: &str| {
        let b = model.blocks.iter().find(|b| b.path == path).unwrap();
        (b.x.clone(), b.xd.clone())
    };
    let mut states = vec![range("chassis").0];
    let mut memories = Vec::new();
    for corner in ["fl", "fr", "rl", "rr"] {
        states.push(range(&format!("corner_{corner}.wheel")).0);
        if suspension == Suspension::Mr {
            memories.push(range(&format!("susp_{corner}.az_previous")).1);
        }
    }
    let engine_order: Vec<usize> = states.into_iter().flatten().collect();
    assert_eq!(engine_order.len(), N_STATES);

    let fused = FusedDlc::new(speed_kmh, suspension);
    let steps = FusedDlc::steps(fused.t_end());
    assert_eq!(steps, info.solver.steps(), "the same run length");
    let mut state = fused.initial_state();
    let mut run = Run::new(&model, &info.solver, Recording::default());
    let mut worst: f64 = 0.0;
    for n in 0..steps {
        fused.step(n, &mut state);
        run.advance(1, None);
        let x = run.state();
        for (i, &e) in engine_order.iter().enumerate() {
            let d = (x[e] - state.x[i]).abs();
            assert!(
                d <= TOLERANCE,
                "{speed_kmh} km/h {choice}, step {n}: state {i} differs by {d:e}"
            );
            worst = worst.max(d);
        }
        for (i, m) in memories.iter().enumerate() {
            let d = (run.discrete_state()[m.start] - state.memory[i]).abs();
            assert!(d <= TOLERANCE, "step {n}: memory {i} differs by {d:e}");
            worst = worst.max(d);
        }
    }
    assert!(run.finished(), "the engine ran to the end");
    (worst, steps)
}

#[test]
fn the_fused_mr_model_matches_the_engine_at_40_kmh() {
    let (worst, steps) = compare(40.0, Suspension::Mr);
    eprintln!("MR 40 km/h: largest difference {worst:e} over {steps} steps");
}

#[test]
fn the_fused_mr_model_matches_the_engine_at_60_kmh() {
    let (worst, steps) = compare(60.0, Suspension::Mr);
    eprintln!("MR 60 km/h: largest difference {worst:e} over {steps} steps");
}

#[test]
fn the_fused_passive_model_matches_the_engine_at_40_and_60_kmh() {
    for speed in [40.0, 60.0] {
        let (worst, steps) = compare(speed, Suspension::Passive);
        eprintln!("passive {speed} km/h: largest difference {worst:e} over {steps} steps");
    }
}

//! The paper's lane change hand-written as one ODE function (see `examples/fused/dlc.rs`), run
//! without the engine and timed: the yardstick for `blocksim run diagrams/dlc.yaml`.
//!
//! ```text
//! cargo run --release --example fused_dlc -- [--speed-kmh 40[,50,…]] [--t-end S] [--suspension mr|passive]
//! ```
//!
//! Prints, for each speed in turn (several run in one process, as a sweep's cases do),
//! `wall_s: <seconds>` for the simulation loop alone (comparable with `wall_s` in the engine's
//! `summary.json` under `--log none`), the number of steps and the final state.

#[path = "fused/dlc.rs"]
mod dlc;

use std::time::Instant;

use clap::{Parser, ValueEnum};
use dlc::{FusedDlc, Suspension};

/// Command-line options.
#[derive(Parser)]
#[command(about = "The lane change as one hand-written ODE function, timed")]
struct Args {
    /// Initial speed (km/h), as the diagram's `speed_kmh`; several, comma-separated, run one
    /// after another.
    #[arg(long, value_delimiter = ',', default_value = "40")]
    speed_kmh: Vec<f64>,
    /// End time (s); default: the diagram's `t_end` at this speed.
    #[arg(long)]
    t_end: Option<f64>,
    /// Suspension at all four corners, as `--variant suspension=...`.
    #[arg(long, value_enum, default_value_t = Choice::Mr)]
    suspension: Choice,
}

/// The `--suspension` choices.
#[derive(Clone, Copy, ValueEnum)]
enum Choice {
    Passive,
    Mr,
}

fn main() {
    let args = Args::parse();
    let suspension = match args.suspension {
        Choice::Passive => Suspension::Passive,
        Choice::Mr => Suspension::Mr,
    };
    for &speed_kmh in &args.speed_kmh {
        let model = FusedDlc::new(speed_kmh, suspension);
        let steps = FusedDlc::steps(args.t_end.unwrap_or(model.t_end()));
        let started = Instant::now();
        let mut state = model.initial_state();
        for n in 0..steps {
            model.step(n, &mut state);
        }
        let wall_s = started.elapsed().as_secs_f64();
        println!("wall_s: {wall_s}");
        println!("steps: {steps}");
        println!("x: {:?}", state.x);
    }
}

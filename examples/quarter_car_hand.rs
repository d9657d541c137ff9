//! The quarter car of `diagrams/quarter_car.yaml` as a hand-written RK4 loop
//! (`examples/fused/quarter_car.rs`), timed: the yardstick for `blocksim run
//! diagrams/quarter_car.yaml --log none`.
//!
//! ```text
//! cargo run --release --example quarter_car_hand
//! ```
//!
//! Prints `wall_s: <seconds>` for the loop alone and the final state.

#[path = "fused/quarter_car.rs"]
mod quarter_car;

use std::time::Instant;

/// The diagram's step (s) and end time (s).
const DT: f64 = 0.01;
const T_END: f64 = 20.0;

/// The simulation loop, kept out of `main` so that a profiler can count it alone.
#[inline(never)]
fn simulate(steps: u64) -> [f64; 4] {
    let mut x = [0.0; 4];
    for n in 0..steps {
        quarter_car::step(n, DT, &mut x);
    }
    x
}

fn main() {
    let steps = (T_END / DT).round() as u64;
    let started = Instant::now();
    let x = simulate(steps);
    println!("wall_s: {}", started.elapsed().as_secs_f64());
    println!("steps: {steps}");
    println!("x: {x:?}");
}

//! The accelerated lane change against the hand-fused model and the interpreter, timed side
//! by side: one run of each in turn, many rounds, in one process. On a shared machine a burst of another job's
//! work slows whichever run it meets; the least time of each, and the median of the rounds'
//! ratios, see through it where two benchmarks run one after the other do not.
//!
//! `cargo bench --bench side_by_side [-- ROUNDS]` (default 60); the figures are in
//! BENCHMARKS.md.

mod common;

use std::time::Instant;

use blocksim::sim::simulate;
use common::dlc::{FusedDlc, Suspension};
use common::{fused_run, lane_change, recording};

/// The seconds `f` takes, once.
fn seconds(f: impl FnOnce()) -> f64 {
    let started = Instant::now();
    f();
    started.elapsed().as_secs_f64()
}

/// The median of `v` (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    // `cargo bench` passes `--bench`; the first number is the rounds
    let rounds = std::env::args()
        .skip(1)
        .find_map(|a| a.parse::<usize>().ok())
        .unwrap_or(60)
        .max(1);
    println!(
        "{rounds} rounds; times in ms: least and median; accelerated / fused: least over least, median of the rounds' ratios"
    );
    println!("| lane change | interpreted | accelerated | fused | accelerated / fused |");
    println!("|---|---|---|---|---|");
    for (name, suspension) in [("passive", Suspension::Passive), ("mr", Suspension::Mr)] {
        for speed in [40.0, 60.0] {
            let (slow, slow_info) = lane_change(name, speed, false);
            let slow_none = recording(&slow, &slow_info, false);
            let (model, info) = lane_change(name, speed, true);
            let none = recording(&model, &info, false);
            let fused = FusedDlc::new(speed, suspension);
            let [mut interpreted, mut fast, mut hand, mut ratios] = [(); 4].map(|()| Vec::new());
            for _ in 0..rounds {
                interpreted.push(seconds(|| {
                    std::hint::black_box(simulate(
                        &slow,
                        &slow_info.solver,
                        slow_none.clone(),
                        None,
                    ));
                }));
                let a = seconds(|| {
                    std::hint::black_box(simulate(&model, &info.solver, none.clone(), None));
                });
                let f = seconds(|| fused_run(&fused));
                fast.push(a);
                hand.push(f);
                ratios.push(a / f);
            }
            let least = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
            let (least_a, least_f) = (least(&fast), least(&hand));
            let ms = |v: &mut Vec<f64>| format!("{:.3} / {:.3}", least(v) * 1e3, median(v) * 1e3);
            println!(
                "| {name}, {speed} km/h | {} | {} | {} | **{:.3}** / {:.3} |",
                ms(&mut interpreted),
                ms(&mut fast),
                ms(&mut hand),
                least_a / least_f,
                median(&mut ratios)
            );
        }
    }
}

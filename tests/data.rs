//! Signals from data files: `from_csv` on `diagrams/speed_profile.yaml`, whose integrals are
//! known in closed form.

mod common;

use blocksim::sim::Status;

fn run(sets: &[(&str, &str)]) -> blocksim::sim::Outcome {
    common::run(
        &common::path("diagrams/speed_profile.yaml"),
        &common::sets(sets),
    )
    .2
}

#[test]
fn the_integrals_of_the_csv_columns_are_exact() {
    // speed: 0 → 10 over 2 s, 10 until 5 s, → 4 at 8 s, 4 after; grade: 0 → 0.02 over 2–5 s,
    // 0.02 until 8 s, → 0 at 10 s
    let out = run(&[]);
    assert_eq!(out.status, Status::Ok);
    let (distance, climb) = (out.x[0], out.x[1]);
    assert!((distance - 77.0).abs() < 1e-9, "{distance}");
    assert!((climb - 0.8).abs() < 1e-9, "{climb}");
    // held from row to row
    let held = run(&[("profile.interpolation", "zoh")]);
    assert!((held.x[0] - 76.0).abs() < 1e-9, "{}", held.x[0]);
}

#[test]
fn past_the_data_with_extrapolation_error_the_run_stops_naming_the_file() {
    let out = run(&[("profile.extrapolation", "error")]);
    assert_eq!(out.status, Status::Failed);
    let f = out.failure.unwrap();
    assert!(
        f.message
            .contains("outside the data of `speed_profile.csv`"),
        "{}",
        f.message
    );
    // the first stage past the last row, within the step that starts on it
    assert!(f.t > 10.0 && f.t < 10.3, "{}", f.t);
}

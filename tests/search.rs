//! `blocksim search`: a boundary found by scan and bisection, checked on a diagram whose
//! boundary is known exactly and on the lane change against a fine sweep.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn blocksim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(common::root())
        .args(args)
        .output()
        .unwrap()
}

/// `blocksim search DIAGRAM --param k --range 0,10 --until UNTIL EXTRA… --out OUT`.
fn search_k(diagram: &Path, until: &str, extra: &[&str], out: &Path) -> Output {
    let mut args = vec![
        "search",
        diagram.to_str().unwrap(),
        "--param",
        "k",
        "--range",
        "0,10",
        "--until",
        until,
    ];
    args.extend_from_slice(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    blocksim(&args)
}

/// The rows of search.csv by column name.
fn rows(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    common::csv_rows(&dir.join("search.csv"))
}

/// A ramp of slope `k` from `offset` for 1 s: its peak is `k + offset`, so `peak <= 3.7` holds
/// exactly for k ≤ 3.7 − offset.
const RAMP: &str = "blocksim: 1\nname: ramp\nsolver: {method: rk4, dt: 0.1, t_end: 1}\nparameters:\n  k: 1.0\n  offset: 0.0\nblocks:\n  r: {type: ramp, params: {slope: k, initial: offset}}\nmetrics:\n  peak: {signal: r.out, reduce: max}\n";

#[test]
fn the_search_finds_a_known_boundary_to_the_tolerance() {
    let (tmp, diagram) = common::temp_diagram("ramp.yaml", RAMP);
    let out = tmp.path().join("search");
    let result = search_k(
        &diagram,
        "peak <= 3.7",
        &["--tol", "0.01", "--set", "offset=0,1"],
        &out,
    );
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let rows = rows(&out);
    assert_eq!(
        rows.len(),
        2,
        "one search per combination of the other lists"
    );
    for (row, boundary) in rows.iter().zip([3.7, 2.7]) {
        let critical: f64 = row["k_critical"].parse().unwrap();
        let failing: f64 = row["k_failing"].parse().unwrap();
        assert!(critical <= boundary && boundary < failing, "{row:?}");
        assert!(failing - critical <= 0.01, "{row:?}");
        assert_eq!(row["monotone"], "true");
    }
    for file in ["search.md", "search.svg", "search.png"] {
        assert!(out.join(file).is_file(), "{file}");
    }
}

#[test]
fn a_criterion_that_passes_above_a_failure_is_reported_as_not_monotone() {
    let (tmp, diagram) = common::temp_diagram("ramp.yaml", RAMP);
    let out = tmp.path().join("search");
    let result = search_k(&diagram, "peak < 2 || peak > 5", &[], &out);
    assert!(result.status.success());
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(stderr.contains("not monotone in k"), "{stderr}");
    assert_eq!(rows(&out)[0]["monotone"], "false");
    // a metric the run does not have is named, with the ones it has
    let result = search_k(&diagram, "peek < 2", &[], &tmp.path().join("bad"));
    assert_eq!(result.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        stderr.contains("`peek`") && stderr.contains("did you mean `peak`"),
        "{stderr}"
    );
}

#[test]
fn the_lane_change_boundary_equals_a_fine_sweeps() {
    let tmp = tempfile::tempdir().unwrap();
    let (search, sweep) = (tmp.path().join("search"), tmp.path().join("sweep"));
    let criterion = "track.passed && contact_loss_s.rr == 0";
    let tol = 0.25;
    let result = blocksim(&[
        "search",
        "diagrams/dlc.yaml",
        "--param",
        "speed_kmh",
        "--range",
        "60,100",
        "--until",
        criterion,
        "--tol",
        "0.25",
        "--variant",
        "suspension=mr",
        "--out",
        search.to_str().unwrap(),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let critical: f64 = rows(&search)[0]["speed_kmh_critical"].parse().unwrap();
    let speeds: Vec<String> = (0..=40)
        .map(|i| format!("{:.1}", 76.0 + 0.1 * i as f64))
        .collect();
    let result = blocksim(&[
        "sweep",
        "diagrams/dlc.yaml",
        "--set",
        &format!("speed_kmh={}", speeds.join(",")),
        "--variant",
        "suspension=mr",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let mut reader = csv::Reader::from_path(sweep.join("sweep.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let passes: Vec<(f64, bool)> = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            let ok = &r[col("track.passed")] == "true"
                && r[col("contact_loss_s.rr")].parse::<f64>().unwrap() == 0.0;
            (r[col("speed_kmh")].parse().unwrap(), ok)
        })
        .collect();
    let last_pass = passes.iter().rev().find(|(_, ok)| *ok).unwrap().0;
    assert!(
        passes.iter().all(|&(v, ok)| ok == (v <= last_pass)),
        "the fine sweep is monotone here: {passes:?}"
    );
    assert!(
        (critical - last_pass).abs() <= tol + 0.1,
        "search {critical} against the fine sweep's last pass {last_pass}"
    );
}

#[test]
fn a_run_that_fails_numerically_counts_as_failing_the_criterion() {
    // sqrt(3 − k) faults for k > 3: those runs fail, whatever the criterion says
    let yaml = "blocksim: 1\nname: fragile\nsolver: {method: rk4, dt: 0.1, t_end: 1}\nparameters:\n  k: 1.0\nblocks:\n  c: {type: constant, params: {value: 0}}\n  f: {type: expr, params: {inputs: [u], expr: \"sqrt(3 - k) + u\"}}\nconnections: [c.out -> f.u]\nmetrics:\n  level: {signal: f.out, reduce: max}\n";
    let (tmp, diagram) = common::temp_diagram("fragile.yaml", yaml);
    let out = tmp.path().join("search");
    let result = search_k(&diagram, "level >= 0", &["--tol", "0.01"], &out);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let row = &rows(&out)[0];
    let (critical, failing): (f64, f64) = (
        row["k_critical"].parse().unwrap(),
        row["k_failing"].parse().unwrap(),
    );
    assert!(
        critical <= 3.0 && 3.0 < failing && failing - critical <= 0.01,
        "{row:?}"
    );
}

//! Numerical faults and output integrity: a run that goes bad stops at that step with exit 3,
//! naming the block, the signal and the time, and keeps every row it had; an interrupted run
//! keeps a valid CSV and says so; an output folder is replaced as a whole.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn blocksim(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .args(args)
        .output()
        .expect("blocksim runs")
}

/// Writes `yaml` to a temporary diagram and runs it into `<temp>/out`; returns the folder guard,
/// the output folder and the process result.
fn run_temp(name: &str, yaml: &str) -> (tempfile::TempDir, std::path::PathBuf, Output) {
    let (dir, file) = common::temp_diagram(name, yaml);
    let out = dir.path().join("out");
    let result = blocksim(
        &[
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    (dir, out, result)
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The CSV's rows (header checked), each a list of numbers.
fn rows(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut reader = csv::Reader::from_path(dir.join("signals.csv")).unwrap();
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_string)
        .collect();
    assert_eq!(header[0], "t");
    let rows = reader
        .records()
        .map(|r| {
            r.unwrap()
                .iter()
                .map(|v| v.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (header, rows)
}

const BLOW_UP: &str = r#"
blocksim: 1
name: blow_up
description: x' = x², x(0) = 1, so x = 1/(1 − t) is infinite at t = 1.
solver: {dt: 0.001, t_end: 2.0}
blocks:
  x: {type: integrator, params: {x0: 1.0}}
  square: {type: product}
connections:
  - x.out -> square.in1
  - x.out -> square.in2
  - square.out -> x.in
"#;

#[test]
fn a_blow_up_stops_with_the_block_signal_and_time_and_keeps_the_rows() {
    let (_dir, out, result) = run_temp("blow_up.yaml", BLOW_UP);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("simulation failed at t = "), "{stderr}");
    assert!(
        stderr.contains("block `square`") || stderr.contains("block `x`"),
        "{stderr}"
    );
    assert!(stderr.contains("inf") || stderr.contains("NaN"), "{stderr}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().unwrap().contains("simulation failed"));
    // RK4's discrete solution runs a little past the exact singularity at t = 1
    let t_fail = s["failure"]["t"].as_f64().unwrap();
    assert!(t_fail > 0.99 && t_fail < 1.01, "failed at {t_fail}");
    let (header, data) = rows(&out);
    assert!(header.contains(&"x.out".to_string()));
    assert!(data.len() > 990, "only {} rows kept", data.len());
    assert!(
        data.iter().all(|r| r.iter().all(|v| v.is_finite())),
        "a non-finite row was written"
    );
    let last_t = data.last().unwrap()[0];
    assert_eq!(s["steps"].as_u64().unwrap() as usize + 1, data.len());
    assert!((last_t - s["t_reached"].as_f64().unwrap()).abs() < 1e-12);
}

#[test]
fn a_domain_fault_names_the_block_and_what_went_wrong() {
    let yaml = r#"
blocksim: 1
name: divide_by_zero
solver: {dt: 0.01, t_end: 1.0}
blocks:
  one: {type: constant, params: {value: 1.0}}
  denominator: {type: step, params: {time: 0.5, before: 1.0, after: 0.0}}
  ratio: {type: divide}
connections:
  - one.out -> ratio.in1
  - denominator.out -> ratio.in2
"#;
    let (_dir, out, result) = run_temp("divide.yaml", yaml);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("t = 0.5 s") && stderr.contains("block `ratio` (type `divide`)"),
        "{stderr}"
    );
    assert!(stderr.contains("division by zero"), "{stderr}");
    let (_, data) = rows(&out);
    assert_eq!(data.len(), 50, "rows up to t = 0.49 s are kept");
    assert_eq!(summary(&out)["failure"]["block"], "ratio");
}

#[test]
fn a_fault_at_the_start_still_writes_a_valid_csv_and_summary() {
    let yaml = r#"
blocksim: 1
name: sqrt_negative
blocks:
  minus: {type: constant, params: {value: -0.3}}
  root: {type: sqrt}
connections: [minus.out -> root.in]
"#;
    let (_dir, out, result) = run_temp("sqrt.yaml", yaml);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("t = 0 s") && stderr.contains("`root`") && stderr.contains("-0.3"),
        "{stderr}"
    );
    let (header, data) = rows(&out);
    assert_eq!(header.len(), 3);
    assert!(data.is_empty());
    assert_eq!(summary(&out)["status"], "failed");
}

#[cfg(unix)]
#[test]
fn an_interrupted_run_keeps_a_valid_csv_and_says_so() {
    let root = common::root();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(&root)
        .args([
            "run",
            "diagrams/quarter_car.yaml",
            "--t-end",
            "500000",
            "--log",
            "zs.out",
            "--log-every",
            "1000",
            "--out",
        ])
        .arg(&out)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let result = child.wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(130));
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    assert!(s["error"].as_str().unwrap().contains("interrupted at t ="));
    let (_, data) = rows(&out);
    assert!(data.len() >= 2, "{} rows", data.len());
    assert!(
        data.windows(2).all(|w| w[1][0] > w[0][0]),
        "times are not increasing"
    );
    assert!(s["t_reached"].as_f64().unwrap() < 500_000.0);
}

#[test]
fn an_existing_output_folder_is_replaced_as_a_whole() {
    let root = common::root();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // an older run's folder (blocksim's own, so it may be replaced), with a stale file in it
    let older = blocksim(
        &[
            "run",
            "diagrams/mass_spring_damper.yaml",
            "--out",
            out.to_str().unwrap(),
        ],
        &root,
    );
    assert!(older.status.success());
    std::fs::write(out.join("stale.txt"), "from an older run").unwrap();
    std::fs::write(out.join("signals.csv"), "t,old\n0,1\n").unwrap();
    let result = blocksim(
        &[
            "run",
            "diagrams/mass_spring_damper.yaml",
            "--out",
            out.to_str().unwrap(),
        ],
        &root,
    );
    assert!(result.status.success());
    assert!(
        !out.join("stale.txt").exists(),
        "a file of the old run survived"
    );
    let (header, data) = rows(&out);
    assert_eq!(header, ["t", "x.out", "v.out"]);
    assert_eq!(data.len(), 1001);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers, ["out"], "temporary folders were left behind");
}

#[test]
fn a_run_too_big_to_log_is_refused_up_front_with_the_way_out() {
    let root = common::root();
    let result = blocksim(
        &[
            "run",
            "diagrams/dlc.yaml",
            "--dt",
            "0.00001",
            "--max-log-mb",
            "100",
            "--out",
            "/tmp/blocksim-too-big",
        ],
        &root,
    );
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("MiB") && stderr.contains("--log-every") && stderr.contains("--log"),
        "{stderr}"
    );
    assert!(!Path::new("/tmp/blocksim-too-big").exists());
}

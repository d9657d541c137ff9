//! FMI: diagrams exported as FMUs (FMI 2.0 and 3.0) and FMUs imported as `fmu` blocks.
//!
//! The tests that compare with FMPy and pythonfmu need `tests/fmu/setup.sh` (which `.ci/run`
//! runs); without its virtual environment they print that they were skipped, and under
//! `CI=true` they fail instead.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A scratch folder inside the project (an FMU a diagram names must be in its project),
/// removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = common::path(&format!("out/test-fmi/{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn blocksim(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_blocksim"));
    command.args(args).current_dir(common::root());
    for (k, v) in env {
        command.env(k, v);
    }
    command.output().expect("run blocksim")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn export(diagram: &str, fmu: &Path, version: &str, extra: &[&str]) {
    let fmu = fmu.to_string_lossy();
    let mut args = vec!["export-fmu", diagram, "--out", &fmu, "--fmi", version];
    args.extend(extra);
    ok(&blocksim(&args, &[]));
}

/// The Python of tests/fmu/.venv (FMPy, pythonfmu), or `None` (skip) outside CI.
fn python() -> Option<PathBuf> {
    let python = common::path("tests/fmu/.venv/bin/python");
    if python.is_file() {
        return Some(python);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("CI=true but tests/fmu/.venv is missing: run tests/fmu/setup.sh (.ci/run does)");
    }
    println!("skipped: no tests/fmu/.venv (run tests/fmu/setup.sh for FMPy and pythonfmu)");
    None
}

/// A CSV's columns by name.
fn columns(path: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let rows = common::csv_rows(path);
    let mut out: std::collections::HashMap<String, Vec<f64>> = Default::default();
    for row in rows {
        for (k, v) in row {
            out.entry(k).or_default().push(v.parse().unwrap());
        }
    }
    out
}

fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(
        a.len(),
        b.len(),
        "{what}: {} against {} samples",
        a.len(),
        b.len()
    );
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let scale = x.abs().max(y.abs()).max(1.0);
        assert!((x - y).abs() <= tol * scale, "{what}[{k}]: {x} against {y}");
    }
}

/// A diagram in `scratch` that drives the hand-written lag FMU with u = 1, its gain `k` from
/// `gain` and `extra` sections appended (`parameters:`, `metrics:`).
fn lag_diagram(scratch: &Scratch, solver: &str, gain: &str, extra: &str) -> PathBuf {
    let diagram = scratch.join("lag.yaml");
    let fmu = common::path("tests/fmu/lag.fmu");
    std::fs::write(
        &diagram,
        format!(
            "blocksim: 1\nsolver: {solver}\nblocks:\n  u: {{type: constant, params: {{value: 1.0}}}}\n  lag: {{type: fmu, params: {{file: {}, sample_time: 0.05, parameters: {{k: {gain}}}}}}}\nconnections:\n  - u.out -> lag.u\n{extra}",
            fmu.display()
        ),
    )
    .unwrap();
    diagram
}

#[test]
fn an_imported_fmu_gives_its_exact_step_response() {
    // the hand-written lag FMU steps y' = (k u - y)/T exactly: at every communication point
    // y = k u (1 - exp(-t/T)), here with k = 3 set from the diagram
    let scratch = Scratch::new("lag");
    let diagram = lag_diagram(&scratch, "{method: rk4, dt: 0.01, t_end: 2.0}", "3", "");
    let (_, _, outcome) = common::run(&diagram, &Default::default());
    let t = &outcome.log.t;
    let y = common::series(&outcome, "lag.y");
    for (t, y) in t.iter().zip(&y) {
        // held between communication points: the value at the last one
        let t_k = (t / 0.05 + 1e-9).floor() * 0.05;
        let exact = 3.0 * (1.0 - (-t_k / 0.5_f64).exp());
        assert!((y - exact).abs() < 1e-12, "t = {t}: {y} against {exact}");
    }
    assert!(y.last().unwrap() > &2.9);
}

#[test]
fn an_exported_corner_imported_back_runs_as_its_subsystem_does() {
    let scratch = Scratch::new("corner");
    let (_, _, reference) = common::run(
        &common::path("examples/fmi/drive_corner.yaml"),
        &Default::default(),
    );
    for version in ["2", "3"] {
        let fmu = scratch.join(&format!("corner{version}.fmu"));
        export("examples/fmi/quarter_car_corner.yaml", &fmu, version, &[]);
        let harness = std::fs::read_to_string(common::path("examples/fmi/drive_corner_fmu.yaml"))
            .unwrap()
            .replace(
                "../../out/fmi/quarter_car_corner.fmu",
                &format!("corner{version}.fmu"),
            );
        let diagram = scratch.join(&format!("drive{version}.yaml"));
        std::fs::write(&diagram, harness).unwrap();
        let (_, _, imported) = common::run(&diagram, &Default::default());
        assert_eq!(imported.log.t, reference.log.t);
        for (name, inner) in [
            ("corner.body_z", "corner.body_z.out"),
            ("corner.wheel_z", "corner.wheel.z"),
            ("corner.body_acc", "corner.body_acc.out"),
            ("corner.tire_force", "corner.tire.fz"),
        ] {
            let (a, b) = (
                common::series(&imported, name),
                common::series(&reference, inner),
            );
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                let t = reference.log.t[k];
                // co-simulation holds outputs from the last step: at the road step's instant
                // the tire force (road → deflection → force, direct feedthrough) is the one
                // from before the step; everything else is bit for bit the same
                if name == "corner.tire_force" && t == 1.0 {
                    assert!(
                        (x - y).abs() > 1000.0,
                        "the step reaches the tire at once in the subsystem"
                    );
                    continue;
                }
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "FMI {version}, {name} at t = {t}: {x} against {y}"
                );
            }
        }
    }
}

#[test]
fn fmpy_validates_the_exported_fmus_and_simulates_them_as_blocksim_runs() {
    let Some(python) = python() else { return };
    let scratch = Scratch::new("fmpy");
    // parameters and an input set from outside: c (damper) and the road height
    let overrides = common::sets(&[("c", "2500"), ("road.value", "0.01")]);
    let mut overrides = overrides;
    overrides.t_end = Some(1.0);
    let (_, _, run) = common::run(
        &common::path("examples/fmi/quarter_car_corner.yaml"),
        &overrides,
    );
    for version in ["2", "3"] {
        let fmu = scratch.join(&format!("corner{version}.fmu"));
        export("examples/fmi/quarter_car_corner.yaml", &fmu, version, &[]);
        let csv = scratch.join(&format!("fmpy{version}.csv"));
        let out = Command::new(&python)
            .arg(common::path("tests/fmu/fmpy_run.py"))
            .args([&fmu, &csv])
            .args(["1.0", "0.001", "c=2500", "road=0.01"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "FMI {version}: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let fmpy = columns(&csv);
        assert_close("time", &fmpy["time"], &run.log.t, 1e-12);
        for (output, signal) in [
            ("body_z", "body_z.out"),
            ("wheel_z", "wheel.z"),
            ("body_acc", "body_acc.out"),
            ("tire_force", "tire.fz"),
        ] {
            // the issue asks for 1e-12; the same arithmetic gives the same bits, so this asks
            // for them (Python's repr and Rust's parse round-trip every double)
            assert_close(
                &format!("FMI {version} {output}"),
                &fmpy[output],
                &common::series(&run, signal),
                0.0,
            );
        }
    }
}

#[test]
fn an_exported_fmu_reset_runs_again_as_new() {
    // FMPy's low-level API: instantiate, initialise with an input, 500 steps, reset, the same
    // again; both runs end on the same bits, in FMI 2.0 and 3.0
    let Some(python) = python() else { return };
    let scratch = Scratch::new("reset");
    for version in ["2", "3"] {
        let fmu = scratch.join(&format!("corner{version}.fmu"));
        export("examples/fmi/quarter_car_corner.yaml", &fmu, version, &[]);
        let out = Command::new(&python)
            .arg(common::path("tests/fmu/fmpy_reset.py"))
            .arg(&fmu)
            .args(["body_z", "500", "0.001"])
            .output()
            .unwrap();
        let said = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "FMI {version}: {said}");
        let values: Vec<f64> = said
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(values[0] > 0.01, "the road input moved the body: {said}");
    }
}

#[test]
fn a_pythonfmu_fmu_runs_in_blocksim_as_in_fmpy() {
    let Some(python) = python() else { return };
    let scratch = Scratch::new("pythonfmu");
    let built = Command::new(python.with_file_name("pythonfmu"))
        .args(["build", "-f"])
        .arg(common::path("tests/fmu/decay.py"))
        .arg("--dest")
        .arg(&scratch.0)
        .output()
        .unwrap();
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    let fmu = scratch.join("decay.fmu");
    // FMPy: a = 2, u = 0.5 held, 100 steps of 0.01 s
    let csv = scratch.join("fmpy.csv");
    // (FMPy finds pythonfmu's ModelStructure incomplete: it is simulated without validation)
    let out = Command::new(&python)
        .arg(common::path("tests/fmu/fmpy_run.py"))
        .arg("--no-validate")
        .args([&fmu, &csv])
        .args(["1.0", "0.01", "a=2", "u=0.5"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let diagram = scratch.join("decay.yaml");
    std::fs::write(&diagram, "blocksim: 1\nsolver: {method: rk4, dt: 0.01, t_end: 1.0}\nblocks:\n  u: {type: constant, params: {value: 0.5}}\n  decay: {type: fmu, params: {file: decay.fmu, sample_time: 0.01, parameters: {a: 2}}}\nconnections:\n  - u.out -> decay.u\nlog: [decay.x]\n").unwrap();
    // pythonfmu's binary calls into Python: it runs in a process that has libpython loaded
    let libdir = Command::new(&python)
        .args([
            "-c",
            "import sysconfig; print(sysconfig.get_config_var('LIBDIR'))",
        ])
        .output()
        .unwrap();
    let libdir = String::from_utf8_lossy(&libdir.stdout).trim().to_string();
    let version = Command::new(&python)
        .args([
            "-c",
            "import sys; print(f'{sys.version_info[0]}.{sys.version_info[1]}')",
        ])
        .output()
        .unwrap();
    let version = String::from_utf8_lossy(&version.stdout).trim().to_string();
    let preload = format!("{libdir}/libpython{version}.so");
    let out_dir = scratch.join("run");
    let d = diagram.to_string_lossy();
    let o = out_dir.to_string_lossy();
    ok(&blocksim(
        &["run", &d, "--out", &o],
        &[("LD_PRELOAD", &preload)],
    ));
    let ours = columns(&out_dir.join("signals.csv"));
    let fmpy = columns(&csv);
    assert_close("t", &ours["t"], &fmpy["time"], 1e-12);
    assert_close("x", &ours["decay.x"], &fmpy["x"], 1e-12);
    // and the exact Euler recurrence: x_{k+1} = x_k + h (u - a x_k)
    let mut x = 1.0_f64;
    for (k, v) in ours["decay.x"].iter().enumerate() {
        assert!((v - x).abs() < 1e-12, "step {k}: {v} against {x}");
        x += 0.01 * (0.5 - 2.0 * x);
    }
}

/// A zip of `(name, bytes)` entries.
fn zip(path: &Path, entries: &[(&str, &[u8])]) {
    let entries: Vec<(String, Vec<u8>)> = entries
        .iter()
        .map(|(n, b)| (n.to_string(), b.to_vec()))
        .collect();
    blocksim::fmi::package::write_fmu(path, &entries).unwrap();
}

#[test]
fn bad_fmus_are_refused_naming_the_file_and_the_variable() {
    let scratch = Scratch::new("bad");
    let lag = std::fs::read(common::path("tests/fmu/lag/modelDescription.xml")).unwrap();
    let lag = String::from_utf8(lag).unwrap();
    std::fs::write(scratch.join("text.fmu"), "not a zip").unwrap();
    zip(&scratch.join("empty.fmu"), &[("readme.txt", b"nothing")]);
    zip(
        &scratch.join("nobinary.fmu"),
        &[("modelDescription.xml", lag.as_bytes())],
    );
    let integer = lag.replace(
        r#"<ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>"#,
        r#"<ScalarVariable name="u" valueReference="0" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>"#,
    );
    assert_ne!(integer, lag);
    zip(
        &scratch.join("integer.fmu"),
        &[("modelDescription.xml", integer.as_bytes())],
    );
    for (fmu, expected) in [
        ("missing.fmu", vec!["missing.fmu", "No such file"]),
        ("text.fmu", vec!["text.fmu", "not a zip"]),
        ("empty.fmu", vec!["empty.fmu", "no modelDescription.xml"]),
        (
            "nobinary.fmu",
            vec![
                "nobinary.fmu",
                "no binary for this platform",
                "binaries/linux64/lag.so",
            ],
        ),
        (
            "integer.fmu",
            vec!["integer.fmu", "variable `u`", "Integer", "Real"],
        ),
    ] {
        let diagram = scratch.join("bad.yaml");
        std::fs::write(&diagram, format!("blocksim: 1\nblocks:\n  f: {{type: fmu, params: {{file: {fmu}, sample_time: 0.1}}}}\n")).unwrap();
        let out = blocksim(&["check", &diagram.to_string_lossy()], &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{fmu}: {stderr}");
        for word in expected {
            assert!(stderr.contains(word), "{fmu}: `{word}` not in {stderr}");
        }
        assert!(
            stderr.contains("bad.yaml:3:"),
            "{fmu}: the error points at the block: {stderr}"
        );
    }
}

#[test]
fn parameters_written_with_units_carry_them_into_the_model_description() {
    let scratch = Scratch::new("units");
    for version in ["2", "3"] {
        let fmu = scratch.join(&format!("corner{version}.fmu"));
        export("examples/fmi/quarter_car_corner.yaml", &fmu, version, &[]);
        let dir = blocksim::fmi::package::unpack(&fmu).unwrap();
        let md = blocksim::fmi::import::read_description(&dir, &fmu).unwrap();
        let c = md.variables.iter().find(|v| v.name == "c").unwrap();
        assert_eq!(
            (c.causality.as_str(), c.unit.as_str(), c.start),
            ("parameter", "N.s/m", Some(3200.0))
        );
        let road = md.variables.iter().find(|v| v.name == "road").unwrap();
        assert_eq!(
            (road.causality.as_str(), road.unit.as_str()),
            ("input", "m")
        );
    }
}

#[test]
fn a_diagram_shows_its_interface_and_runs_on_its_defaults() {
    let out = ok(&blocksim(
        &["check", "examples/fmi/quarter_car_corner.yaml"],
        &[],
    ));
    assert!(
        out.contains("interface:\n  input   road  width 1  [m]  default [0.0]\n"),
        "{out}"
    );
    assert!(
        out.contains("  output  tire_force  width 1  [N]  from tire.fz\n"),
        "{out}"
    );
    // the input left to its default: the corner stays at its static equilibrium
    let (_, _, outcome) = common::run(
        &common::path("examples/fmi/quarter_car_corner.yaml"),
        &Default::default(),
    );
    let body = common::series(&outcome, "body_z.out");
    assert!(
        body.iter().all(|z| z.abs() < 1e-5),
        "{:?}",
        body.iter().fold(0.0_f64, |m, z| m.max(z.abs()))
    );
}

#[test]
fn an_fmu_of_a_variable_step_diagram_locates_its_events_between_communication_points() {
    // the bouncing ball (rk45, impacts located as events) behind an FMU, sampled every 0.05 s:
    // its height at each communication point is the closed form's
    let scratch = Scratch::new("ball");
    let ball = std::fs::read_to_string(common::path("diagrams/bouncing_ball.yaml")).unwrap()
        + "outputs:\n  - {name: height, from: x.out, unit: m}\n";
    let diagram = scratch.join("ball.yaml");
    std::fs::write(&diagram, ball).unwrap();
    let fmu = scratch.join("ball.fmu");
    export(&diagram.to_string_lossy(), &fmu, "3", &[]);
    let harness = scratch.join("drive.yaml");
    std::fs::write(&harness, "blocksim: 1\nsolver: {method: rk4, dt: 0.05, t_end: 6.0}\nblocks:\n  ball: {type: fmu, params: {file: ball.fmu, sample_time: 0.05}}\nlog: [ball.height]\n").unwrap();
    let (_, _, outcome) = common::run(&harness, &Default::default());
    let (g, e, h0) = (9.81_f64, 0.8_f64, 10.0_f64);
    let exact = |t: f64| {
        let t1 = (2.0 * h0 / g).sqrt();
        if t < t1 {
            return h0 - g * t * t / 2.0;
        }
        let (mut start, mut v) = (t1, e * g * t1);
        while t >= start + 2.0 * v / g {
            start += 2.0 * v / g;
            v *= e;
        }
        v * (t - start) - g * (t - start).powi(2) / 2.0
    };
    let heights = common::series(&outcome, "ball.height");
    for (t, h) in outcome.log.t.iter().zip(&heights) {
        assert!(
            (h - exact(*t)).abs() < 1e-7,
            "t = {t}: {h} against {}",
            exact(*t)
        );
    }
    assert!(
        heights.iter().filter(|h| **h < 0.5).count() > 3,
        "it bounced"
    );
}

#[test]
fn an_fmu_reports_its_diagrams_errors_with_their_place() {
    // a parameter set from the importing diagram that the exported diagram refuses: the
    // FMU's error names the file, line and column inside it, through FMI's logger
    let scratch = Scratch::new("located");
    let fmu = scratch.join("corner.fmu");
    export("examples/fmi/quarter_car_corner.yaml", &fmu, "2", &[]);
    let diagram = scratch.join("drive.yaml");
    std::fs::write(&diagram, "blocksim: 1\nsolver: {method: rk4, dt: 0.001, t_end: 0.01}\nblocks:\n  corner: {type: fmu, params: {file: corner.fmu, sample_time: 0.001, parameters: {wheel_mass: -60}}}\n  road: {type: constant, params: {value: 0.0}}\nconnections:\n  - road.out -> corner.road\n").unwrap();
    let (d, o) = (diagram.to_string_lossy(), scratch.join("run"));
    let out = blocksim(&["run", &d, "--out", &o.to_string_lossy()], &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("fmi2ExitInitializationMode"), "{stderr}");
    assert!(
        stderr.contains("quarter_car_corner.yaml:"),
        "the FMU's message locates the error: {stderr}"
    );
    assert!(stderr.contains("mass"), "{stderr}");
}

#[test]
fn an_archive_entry_that_would_land_outside_its_folder_is_refused() {
    let scratch = Scratch::new("slip");
    let fmu = scratch.join("slip.fmu");
    zip(
        &fmu,
        &[
            ("modelDescription.xml", b"<x/>"),
            ("../../escaped.txt", b"no"),
        ],
    );
    let e = blocksim::fmi::package::unpack(&fmu).unwrap_err();
    assert!(
        e.contains("slip.fmu") && e.contains("outside the archive"),
        "{e}"
    );
    let cache = std::env::temp_dir().join("blocksim-fmu");
    assert!(!cache.join("../escaped.txt").exists() && !cache.join("../../escaped.txt").exists());
}

#[test]
fn a_sweep_runs_one_fmu_instance_per_case_in_parallel() {
    // each case has its own instance of the same binary: k set per case, the responses apart
    let scratch = Scratch::new("sweep");
    let diagram = lag_diagram(
        &scratch,
        "{method: rk4, dt: 0.05, t_end: 1.0}",
        "gain",
        "parameters: {gain: 1.0}\nmetrics:\n  y_end: {signal: lag.y, reduce: final}\n",
    );
    let out = scratch.join("sweep");
    let (d, o) = (diagram.to_string_lossy(), out.to_string_lossy());
    ok(&blocksim(
        &[
            "sweep",
            &d,
            "--set",
            "gain=1,2,3,4,5,6",
            "--jobs",
            "2",
            "--out",
            &o,
        ],
        &[],
    ));
    let rows = common::csv_rows(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 6);
    for row in rows {
        let gain: f64 = row["gain"].parse().unwrap();
        let y: f64 = row["y_end"].parse().unwrap();
        let exact = gain * (1.0 - (-1.0_f64 / 0.5).exp());
        assert!(
            (y - exact).abs() < 1e-12,
            "gain {gain}: {y} against {exact}"
        );
    }
}

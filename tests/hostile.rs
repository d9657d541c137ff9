//! Hostile input: every defect of the safety issue as a regression test. Each command runs as a
//! child process under an address-space limit (`ulimit -v`) and a timeout, so that a resource
//! regression fails here instead of hanging CI or waking the OOM killer; none may panic, and
//! none may delete, overwrite or read what it should not.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// The address space a command may use (KiB).
const MEMORY_KIB: u64 = 4 << 20;
/// How long a command may take.
const TIMEOUT: Duration = Duration::from_secs(60);

/// What a command did.
struct Ran {
    code: i32,
    stdout: String,
    stderr: String,
}

/// Runs blocksim with `args` in `dir` under the memory limit and the timeout.
fn blocksim_in(dir: &Path, args: &[&str]) -> Ran {
    let child = spawn(dir, args, &[]);
    finish(child)
}

fn spawn(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> std::process::Child {
    let mut command = Command::new("sh");
    command
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_KIB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_blocksim"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        command.env(k, v);
    }
    command.spawn().expect("blocksim starts")
}

fn finish(child: std::process::Child) -> Ran {
    // the output is read while the child runs (a full pipe would stall it)
    let pid = child.id();
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(child.wait_with_output());
    });
    let Ok(out) = receive.recv_timeout(TIMEOUT) else {
        let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
        panic!("blocksim did not finish within {TIMEOUT:?}");
    };
    let out = out.expect("output");
    let ran = Ran {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert!(
        !ran.stderr.contains("panicked") && ran.code != 101 && ran.code != -1,
        "blocksim crashed (exit {}):\n{}",
        ran.code,
        ran.stderr
    );
    ran
}

/// A project folder in a fresh temporary folder: `blocks/` (so it is a project root),
/// `diagrams/msd.yaml` (a mass-spring-damper) and whatever `files` adds.
fn project(files: &[(&str, &str)]) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("blocks")).unwrap();
    std::fs::create_dir_all(tmp.path().join("diagrams")).unwrap();
    write(tmp.path(), "diagrams/msd.yaml", MSD);
    for (path, text) in files {
        write(tmp.path(), path, text);
    }
    tmp
}

fn write(root: &Path, rel: &str, text: &str) -> PathBuf {
    let path = root.join(rel);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, text).unwrap();
    path
}

const MSD: &str = "blocksim: 1
name: msd
solver: {dt: 0.01, t_end: 1}
parameters: {k: 4}
blocks:
  f: {type: step, params: {time: 0.1, after: 1}}
  sum: {type: sum, params: {signs: \"+-\"}}
  v: {type: integrator}
  x: {type: integrator}
  kx: {type: gain, params: {k: k}}
connections:
  - f.out -> sum.in1
  - kx.out -> sum.in2
  - sum.out -> v.in
  - v.out -> x.in
  - x.out -> kx.in
";

/// `MSD` with another first lines' worth of top-level keys (a name, plots, …).
fn msd_with(extra: &str) -> String {
    MSD.replacen("name: msd\n", extra, 1)
}

// ---- 1. the output folder is blocksim's own ----

#[test]
fn out_never_replaces_the_folder_holding_the_diagram() {
    let p = project(&[]);
    for target in [".", "diagrams", "./diagrams/.."] {
        let r = blocksim_in(
            p.path(),
            &["run", "diagrams/msd.yaml", "--out", target, "--force"],
        );
        assert_eq!(r.code, 1, "--out {target}: {}", r.stderr);
        assert!(p.path().join("diagrams/msd.yaml").is_file());
    }
    let r = blocksim_in(
        &p.path().join("diagrams"),
        &["run", "msd.yaml", "--out", "..", "--force"],
    );
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("current folder"), "{}", r.stderr);
    assert!(p.path().join("diagrams/msd.yaml").is_file());
}

#[test]
fn a_folder_blocksim_did_not_write_is_refused_unless_forced() {
    let p = project(&[("mine/thesis.tex", "precious")]);
    let r = blocksim_in(p.path(), &["run", "diagrams/msd.yaml", "--out", "mine"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("not written by blocksim") && r.stderr.contains("--force"),
        "{}",
        r.stderr
    );
    assert!(p.path().join("mine/thesis.tex").is_file());
    // blocksim's own folder is replaced without a word
    let r = blocksim_in(p.path(), &["run", "diagrams/msd.yaml", "--out", "res"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = blocksim_in(p.path(), &["run", "diagrams/msd.yaml", "--out", "res"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(p.path().join("res/.blocksim-output").is_file());
    // --force replaces the foreign one
    let r = blocksim_in(
        p.path(),
        &["run", "diagrams/msd.yaml", "--out", "mine", "--force"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(!p.path().join("mine/thesis.tex").exists());
}

#[test]
fn a_file_the_root_and_home_are_refused() {
    let p = project(&[("notes.txt", "keep")]);
    let r = blocksim_in(
        p.path(),
        &["run", "diagrams/msd.yaml", "--out", "notes.txt", "--force"],
    );
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("existing file"), "{}", r.stderr);
    assert_eq!(
        std::fs::read_to_string(p.path().join("notes.txt")).unwrap(),
        "keep"
    );
    let r = blocksim_in(
        p.path(),
        &["run", "diagrams/msd.yaml", "--out", "/", "--force"],
    );
    assert_eq!(r.code, 1, "{}", r.stderr);
    let home = p.path().join("home");
    std::fs::create_dir(&home).unwrap();
    let home_text = home.to_string_lossy().into_owned();
    let child = spawn(
        p.path(),
        &["run", "diagrams/msd.yaml", "--out", &home_text, "--force"],
        &[("HOME", &home_text)],
    );
    let r = finish(child);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("home folder"), "{}", r.stderr);
}

// ---- 2. names that become paths ----

#[test]
fn names_that_would_leave_the_output_folder_are_located_errors() {
    let cases = [
        ("name: ../../victim2\n", "3:7"),
        ("name: /tmp/victim\n", "3:7"),
        ("name: \"\"\n", "3:7"),
        (
            "name: msd\nplots: {\"../../victim/logo\": {series: [{y: x.out}]}}\n",
            "4:30",
        ),
        (
            "name: msd\nmetrics: {\"a/b\": {signal: x.out, reduce: max}}\n",
            "4:18",
        ),
    ];
    for (extra, place) in cases {
        let text = format!("# a hostile name\n{}", msd_with(extra));
        let p = project(&[("diagrams/bad.yaml", &text)]);
        let r = blocksim_in(p.path(), &["run", "diagrams/bad.yaml"]);
        assert_eq!(r.code, 1, "{extra}: {}", r.stderr);
        assert!(
            r.stderr.contains(&format!("bad.yaml:{place}: "))
                && r.stderr.contains("not a plain name"),
            "{extra}: {}",
            r.stderr
        );
        assert!(
            !p.path().join("out").exists(),
            "{extra}: nothing is written"
        );
    }
}

// ---- 3. staging, cleanup and concurrent runs ----

/// Entries of `dir` whose names start with a dot (staging, old folders, locks).
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

#[test]
fn failed_runs_leave_no_staging_behind_and_the_old_results_whole() {
    let p = project(&[]);
    assert_eq!(
        blocksim_in(p.path(), &["run", "diagrams/msd.yaml", "--out", "out/r"]).code,
        0
    );
    let before = std::fs::read(p.path().join("out/r/signals.csv")).unwrap();
    // a folder that cannot be used, a bad diagram
    for args in [
        vec!["run", "diagrams/msd.yaml", "--out", "."],
        vec!["run", "diagrams/nope.yaml", "--out", "out/r"],
        vec![
            "run",
            "diagrams/msd.yaml",
            "--out",
            "out/r",
            "--log",
            "nope.out",
        ],
    ] {
        let r = blocksim_in(p.path(), &args);
        assert_ne!(r.code, 0, "{args:?}");
        assert_eq!(
            std::fs::read(p.path().join("out/r/signals.csv")).unwrap(),
            before
        );
        assert!(
            hidden(&p.path().join("out")).is_empty(),
            "{args:?}: {:?}",
            hidden(&p.path().join("out"))
        );
        assert!(
            hidden(p.path()).is_empty(),
            "{args:?}: {:?}",
            hidden(p.path())
        );
    }
}

#[test]
fn a_hidden_sibling_with_the_old_fixed_name_is_never_touched() {
    let p = project(&[
        ("out/.r.old", "a user's file"),
        ("out/.r.partial-1", "another"),
    ]);
    for _ in 0..2 {
        assert_eq!(
            blocksim_in(p.path(), &["run", "diagrams/msd.yaml", "--out", "out/r"]).code,
            0
        );
    }
    assert_eq!(
        std::fs::read_to_string(p.path().join("out/.r.old")).unwrap(),
        "a user's file"
    );
    assert_eq!(
        std::fs::read_to_string(p.path().join("out/.r.partial-1")).unwrap(),
        "another"
    );
}

#[test]
fn concurrent_runs_on_one_folder_succeed_in_turn_or_say_it_is_in_use() {
    let p = project(&[]);
    for round in 0..6 {
        let children: Vec<_> = (0..2)
            .map(|_| {
                spawn(
                    p.path(),
                    &["run", "diagrams/msd.yaml", "--out", "out/same"],
                    &[],
                )
            })
            .collect();
        for child in children {
            let r = finish(child);
            assert!(
                r.code == 0 || (r.code == 1 && r.stderr.contains("in use")),
                "round {round}: exit {}: {}",
                r.code,
                r.stderr
            );
        }
        assert!(p.path().join("out/same/signals.csv").is_file());
        assert!(hidden(&p.path().join("out")).is_empty(), "round {round}");
    }
}

// ---- 4. signals ----

/// A diagram that runs for many seconds: a chain of gains, a million steps.
fn slow_diagram(p: &Path) -> PathBuf {
    let mut text = String::from(
        "blocksim: 1\nname: slow\nsolver: {dt: 1e-5, t_end: T}\nparameters: {T: 100}\nblocks:\n  c: {type: constant, params: {value: 1}}\n",
    );
    for i in 0..50 {
        text.push_str(&format!("  g{i}: {{type: gain, params: {{k: 1}}}}\n"));
    }
    text.push_str("  x: {type: integrator}\nconnections:\n  - c.out -> g0.in\n");
    for i in 1..50 {
        text.push_str(&format!("  - g{}.out -> g{i}.in\n", i - 1));
    }
    text.push_str("  - g49.out -> x.in\nlog: [x.out]\n");
    write(p, "diagrams/slow.yaml", &text)
}

/// A diagram `big`: a constant feeding a chain of `n` gains.
fn chain_of_gains(n: usize) -> String {
    let mut text = String::from("blocksim: 1\nname: big\nblocks:\n  c: {type: constant}\n");
    for i in 0..n {
        text.push_str(&format!("  g{i}: {{type: gain}}\n"));
    }
    text.push_str("connections:\n  - c.out -> g0.in\n");
    for i in 1..n {
        text.push_str(&format!("  - g{}.out -> g{i}.in\n", i - 1));
    }
    text
}

fn signal(child: &std::process::Child, sig: &str) {
    let status = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
}

#[test]
fn sigterm_keeps_the_rows_so_far_like_sigint() {
    let p = project(&[]);
    slow_diagram(p.path());
    let child = spawn(
        p.path(),
        &[
            "run",
            "diagrams/slow.yaml",
            "--out",
            "out/t",
            "--log-every",
            "100",
        ],
        &[],
    );
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "TERM");
    let r = finish(child);
    assert_eq!(r.code, 130, "{}", r.stderr);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(p.path().join("out/t/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["status"], "interrupted");
    let csv = std::fs::read_to_string(p.path().join("out/t/signals.csv")).unwrap();
    assert!(csv.lines().count() > 2 && csv.ends_with('\n'));
    assert!(
        hidden(&p.path().join("out")).is_empty(),
        "no staging or lock is left behind"
    );
}

#[test]
fn an_interrupt_while_the_diagram_is_built_leaves_the_old_results_alone() {
    let p = project(&[]);
    write(p.path(), "diagrams/big.yaml", &chain_of_gains(60_000));
    write(p.path(), "out/big/.blocksim-output", "{}");
    write(p.path(), "out/big/signals.csv", "t\n0\n");
    let child = spawn(
        p.path(),
        &["run", "diagrams/big.yaml", "--max-blocks", "100000"],
        &[],
    );
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, "INT");
    let r = finish(child);
    assert_eq!(r.code, 130, "{}", r.stderr);
    assert_eq!(
        std::fs::read_to_string(p.path().join("out/big/signals.csv")).unwrap(),
        "t\n0\n"
    );
    assert!(hidden(&p.path().join("out")).is_empty());
}

#[test]
fn an_interrupted_sweep_exits_130_and_keeps_what_ran() {
    let p = project(&[]);
    slow_diagram(p.path());
    let child = spawn(
        p.path(),
        &[
            "sweep",
            "diagrams/slow.yaml",
            "--set",
            "T=10,20,30,40",
            "--out",
            "out/s",
            "--jobs",
            "1",
            "--log",
            "none",
        ],
        &[],
    );
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "INT");
    let r = finish(child);
    assert_eq!(r.code, 130, "{}\n{}", r.stdout, r.stderr);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.path().join("out/s/sweep.json")).unwrap())
            .unwrap();
    assert_eq!(record["status"], "interrupted");
}

// ---- 5, 6. reading files ----

#[test]
fn use_outside_the_project_is_refused_and_never_echoed() {
    let outside = tempfile::tempdir().unwrap();
    let secret = write(
        outside.path(),
        "secret.yaml",
        "SECRET-LINE-1\nblocksim: 1\nSECRET-LINE-3\n",
    );
    let secret_text = secret.to_string_lossy().into_owned();
    for target in [
        secret_text.as_str(),
        "/etc/passwd",
        "../../../../../../../../etc/passwd",
    ] {
        let text = MSD.replace(
            "  x: {type: integrator}\n",
            &format!("  x: {{type: integrator}}\n  sub: {{use: \"{target}\"}}\n"),
        );
        let p = project(&[("diagrams/uses.yaml", &text)]);
        let r = blocksim_in(p.path(), &["check", "diagrams/uses.yaml"]);
        assert_eq!(r.code, 1, "{target}: {}", r.stderr);
        assert!(
            r.stderr.contains("outside the project"),
            "{target}: {}",
            r.stderr
        );
        assert!(
            !r.stderr.contains("SECRET") && !r.stderr.contains("root:"),
            "{}",
            r.stderr
        );
    }
    // named with --lib it is read; with --allow-outside too; a file that is no diagram shows
    // one line at most
    let text = MSD.replace(
        "  x: {type: integrator}\n",
        "  x: {type: integrator}\n  sub: {use: secret.yaml}\n",
    );
    let p = project(&[("diagrams/uses.yaml", &text)]);
    let lib = outside.path().to_string_lossy().into_owned();
    let r = blocksim_in(p.path(), &["check", "diagrams/uses.yaml", "--lib", &lib]);
    assert_eq!(r.code, 1);
    assert!(!r.stderr.contains("outside the project"), "{}", r.stderr);
    let shown = ["SECRET-LINE-1", "SECRET-LINE-3"]
        .iter()
        .filter(|s| r.stderr.contains(*s))
        .count();
    assert!(
        shown <= 1,
        "more than the offending line is shown:\n{}",
        r.stderr
    );
}

#[test]
fn subsystems_resolve_however_the_diagram_path_was_typed() {
    let diagrams = common::path("diagrams");
    let r = blocksim_in(&diagrams, &["check", "quarter_car_variants.yaml"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = blocksim_in(
        &common::root(),
        &["check", "diagrams/../diagrams/quarter_car_variants.yaml"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
}

// ---- 7–12. panics, hangs and unbounded resources ----

#[test]
fn an_error_past_column_65535_is_shown_without_panicking() {
    let p = project(&[(
        "diagrams/wide.yaml",
        &format!(
            "blocksim: 1\nblocks: {{{}g: {{type: gainn}}}}\n",
            " ".repeat(70_000)
        ),
    )]);
    let r = blocksim_in(p.path(), &["check", "diagrams/wide.yaml"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr
            .contains("wide.yaml:2:70020: unknown block type `gainn`"),
        "{}",
        &r.stderr[..r.stderr.len().min(400)]
    );
    assert!(r.stderr.len() < 4000, "the snippet is cut to a window");
}

#[test]
fn sweeps_count_their_cases_before_allocating_or_writing() {
    let p = project(&[]);
    let mut args: Vec<String> = ["sweep", "diagrams/msd.yaml", "--out", "out/sw"]
        .map(String::from)
        .to_vec();
    for i in 0..64 {
        args.push("--set".into());
        args.push(format!("p{i}=1,2"));
    }
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = blocksim_in(p.path(), &argv);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("more than the limit") && r.stderr.contains("--max-cases"),
        "{}",
        r.stderr
    );
    let values: String = (0..10_000)
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let mut args: Vec<String> = ["sweep", "diagrams/msd.yaml", "--out", "out/sw"]
        .map(String::from)
        .to_vec();
    for i in 0..5 {
        args.push("--set".into());
        args.push(format!("p{i}={values}"));
    }
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = blocksim_in(p.path(), &argv);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(!p.path().join("out").exists());
    let r = blocksim_in(
        p.path(),
        &[
            "sweep",
            "diagrams/msd.yaml",
            "--out",
            "out/sw",
            "--set",
            "k=1,2,3",
            "--max-cases",
            "2",
        ],
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
}

#[test]
fn long_expressions_are_refused_not_a_stack_overflow() {
    for expr in ["1+".repeat(15_000) + "1", "-".repeat(20_000) + "1"] {
        let text = MSD.replace("k: 4", &format!("k: \"{expr}\""));
        let p = project(&[("diagrams/deep.yaml", &text)]);
        let r = blocksim_in(p.path(), &["check", "diagrams/deep.yaml"]);
        assert_eq!(r.code, 1, "{}", r.stderr);
        assert!(
            r.stderr.contains("more than the limit"),
            "{}",
            &r.stderr[..r.stderr.len().min(600)]
        );
    }
}

#[test]
fn port_counts_and_flattened_sizes_are_bounded_with_the_limit_named() {
    for (kind, param) in [
        ("scope", "inputs"),
        ("product", "inputs"),
        ("max", "inputs"),
        ("min", "inputs"),
    ] {
        let text =
            format!("blocksim: 1\nblocks:\n  s: {{type: {kind}, params: {{{param}: 1e9}}}}\n");
        let p = project(&[("diagrams/ports.yaml", &text)]);
        let r = blocksim_in(p.path(), &["check", "diagrams/ports.yaml"]);
        assert_eq!(r.code, 1, "{kind}: {}", r.stderr);
        assert!(r.stderr.contains("limit of 10000"), "{kind}: {}", r.stderr);
    }
    // nine small files that fan out ten times each: 10^9 blocks
    let p = project(&[(
        "blocks/l0.yaml",
        "blocksim: 1\ninputs: []\noutputs: []\nblocks: {g: {type: constant}}\n",
    )]);
    for i in 1..10 {
        let mut text = String::from("blocksim: 1\nblocks:\n");
        for j in 0..10 {
            text.push_str(&format!("  s{j}: {{use: l{}.yaml}}\n", i - 1));
        }
        if i < 10 {
            text = text.replacen("blocks:\n", "inputs: []\noutputs: []\nblocks:\n", 1);
        }
        write(p.path(), &format!("blocks/l{i}.yaml"), &text);
    }
    write(
        p.path(),
        "diagrams/fan.yaml",
        "blocksim: 1\nblocks:\n  top: {use: l9.yaml}\n",
    );
    let r = blocksim_in(p.path(), &["check", "diagrams/fan.yaml"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("more than 200000 primitive blocks") && r.stderr.contains("--max-blocks"),
        "{}",
        r.stderr
    );
}

#[test]
fn devices_are_refused_as_diagrams_and_as_shards() {
    let p = project(&[]);
    for device in ["/dev/zero", "/dev/urandom"] {
        let r = blocksim_in(p.path(), &["check", device]);
        assert_eq!(r.code, 1);
        assert!(r.stderr.contains("not a regular file"), "{}", r.stderr);
    }
    let r = blocksim_in(
        p.path(),
        &[
            "sweep",
            "diagrams/msd.yaml",
            "--set",
            "k=1,2",
            "--out",
            "out/s1",
            "--shard",
            "1/2",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    std::fs::remove_file(p.path().join("out/s1/sweep.csv")).unwrap();
    std::os::unix::fs::symlink("/dev/urandom", p.path().join("out/s1/sweep.csv")).unwrap();
    let r = blocksim_in(p.path(), &["sweep-merge", "out/s1", "--out", "out/m"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("not a regular file"), "{}", r.stderr);
}

#[test]
fn jobs_are_capped_at_the_cores_and_zero_is_refused() {
    let p = project(&[]);
    let r = blocksim_in(
        p.path(),
        &[
            "sweep",
            "diagrams/msd.yaml",
            "--set",
            "k=1,2",
            "--out",
            "out/j",
            "--jobs",
            "100000",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains("warning: --jobs 100000 is more than"),
        "{}",
        r.stderr
    );
    let r = blocksim_in(
        p.path(),
        &[
            "sweep",
            "diagrams/msd.yaml",
            "--set",
            "k=1,2",
            "--out",
            "out/j",
            "--jobs",
            "0",
        ],
    );
    assert_eq!(r.code, 2);
}

// ---- 13, 14. sweeps ----

#[test]
fn sweep_merge_refuses_foreign_and_incomplete_shards() {
    let p = project(&[("diagrams/other.yaml", &MSD.replace("k: 4", "k: 5"))]);
    let sweep = |diagram: &str, list: &str, shard: &str, out: &str| {
        let r = blocksim_in(
            p.path(),
            &[
                "sweep", diagram, "--set", list, "--out", out, "--shard", shard,
            ],
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
    };
    sweep("diagrams/msd.yaml", "k=1,2,3", "1/2", "out/a1");
    sweep("diagrams/msd.yaml", "k=1,2,3", "2/2", "out/a2");
    sweep("diagrams/other.yaml", "k=1,2,3", "2/2", "out/b2");
    sweep("diagrams/msd.yaml", "k=1,2,4", "2/2", "out/c2");
    let r = blocksim_in(
        p.path(),
        &["sweep-merge", "out/a1", "out/b2", "--out", "out/m"],
    );
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("out/b2") && r.stderr.contains("differ"),
        "{}",
        r.stderr
    );
    let r = blocksim_in(
        p.path(),
        &["sweep-merge", "out/a1", "out/c2", "--out", "out/m"],
    );
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("out/c2") && r.stderr.contains("lists differ"),
        "{}",
        r.stderr
    );
    let r = blocksim_in(p.path(), &["sweep-merge", "out/a1", "--out", "out/m"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("1 (k=2)") && r.stderr.contains("in no shard"),
        "{}",
        r.stderr
    );
    let r = blocksim_in(
        p.path(),
        &["sweep-merge", "out/a1", "out/a2", "--out", "out/m"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = blocksim_in(
        p.path(),
        &["sweep-merge", "out/a1", "out/a2", "--out", "out/a1"],
    );
    assert_eq!(
        r.code, 1,
        "a shard cannot be the merge's output: {}",
        r.stderr
    );
}

#[test]
fn repeated_settings_are_refused_and_long_values_make_short_folders() {
    let p = project(&[]);
    let r = blocksim_in(
        p.path(),
        &["run", "diagrams/msd.yaml", "--set", "k=1", "--set", "k=2"],
    );
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("given twice"), "{}", r.stderr);
    let r = blocksim_in(
        p.path(),
        &[
            "sweep",
            "diagrams/msd.yaml",
            "--set",
            "k=1,2",
            "--set",
            "k=3",
            "--out",
            "out/r",
        ],
    );
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("given twice"), "{}", r.stderr);
    let long = format!("4{}", "0".repeat(300)).replace("40", "4.0");
    let r = blocksim_in(
        p.path(),
        &[
            "sweep",
            "diagrams/msd.yaml",
            "--set",
            &format!("k=1,{long}"),
            "--out",
            "out/l",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let dirs: Vec<String> = std::fs::read_dir(p.path().join("out/l"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir() && !e.file_name().to_string_lossy().starts_with("fig"))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(dirs.iter().all(|d| d.len() <= 64), "{dirs:?}");
    let case = dirs.iter().find(|d| d.starts_with("001_")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(p.path().join("out/l").join(case).join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["case"]["settings"]["k"], long.as_str());
}

// ---- 15, 16. wrong results without a word, poor messages ----

#[test]
fn a_fixed_step_run_ends_exactly_on_t_end() {
    let p = project(&[]);
    let r = blocksim_in(
        p.path(),
        &[
            "run",
            "diagrams/msd.yaml",
            "--dt",
            "3",
            "--t-end",
            "10",
            "--out",
            "out/dt",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let csv = std::fs::read_to_string(p.path().join("out/dt/signals.csv")).unwrap();
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times, ["0", "3", "6", "9", "10"]);
}

#[test]
fn non_finite_options_and_cut_messages_are_fixed() {
    let p = project(&[]);
    let r = blocksim_in(p.path(), &["run", "diagrams/msd.yaml", "--t-end", "inf"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("not a finite number"), "{}", r.stderr);
    let r = blocksim_in(
        p.path(),
        &["run", "diagrams/msd.yaml", "--max-log-mb", "nan"],
    );
    assert_eq!(r.code, 2);
    // billion laughs: the message names the limit and is whole
    let mut text = String::from("blocksim: 1\nparameters:\n  a0: &a0 \"1+1\"\n");
    for i in 1..12 {
        text.push_str(&format!(
            "  a{i}: &a{i} [{}]\n",
            vec![format!("*a{}", i - 1); 9].join(",")
        ));
    }
    text.push_str("blocks: {g: {type: gain}}\n");
    write(p.path(), "diagrams/laughs.yaml", &text);
    let r = blocksim_in(p.path(), &["check", "diagrams/laughs.yaml"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("the most blocksim reads from one file") && r.stderr.contains("(`use:`)"),
        "{}",
        r.stderr
    );
    // a 50 000-block diagram is read
    write(p.path(), "diagrams/big.yaml", &chain_of_gains(50_000));
    let r = blocksim_in(p.path(), &["check", "diagrams/big.yaml"]);
    assert_eq!(r.code, 0, "{}", &r.stderr[..r.stderr.len().min(400)]);
}

#[test]
fn csv_numbers_are_short() {
    let text = "blocksim: 1\nname: tiny\nsolver: {dt: 0.5, t_end: 1}\nblocks:\n  c: {type: constant, params: {value: 1e-300}}\n";
    let p = project(&[("diagrams/tiny.yaml", text)]);
    let r = blocksim_in(
        p.path(),
        &["run", "diagrams/tiny.yaml", "--out", "out/tiny"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let csv = std::fs::read_to_string(p.path().join("out/tiny/signals.csv")).unwrap();
    assert!(csv.lines().all(|l| l.len() < 40), "{csv}");
    assert!(csv.contains("1e-300"), "{csv}");
}

#[test]
fn a_second_interrupt_stops_a_csv_write() {
    let (_, _, outcome) = common::run(
        &common::path("diagrams/mass_spring_damper.yaml"),
        &Default::default(),
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("signals.csv");
    let abandon = std::sync::atomic::AtomicBool::new(true);
    let e = blocksim::output::csv::write_signals(&path, &outcome.log, Some(&abandon)).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::Interrupted);
    let calm = std::sync::atomic::AtomicBool::new(false);
    blocksim::output::csv::write_signals(&path, &outcome.log, Some(&calm)).unwrap();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap().lines().count(),
        outcome.log.len() + 1
    );
}

#[test]
fn a_variable_step_recording_stops_at_the_memory_limit_keeping_its_rows() {
    let p = project(&[]);
    let r = blocksim_in(
        p.path(),
        &[
            "run",
            "diagrams/msd.yaml",
            "--solver",
            "rk45",
            "--rtol",
            "1e-10",
            "--max-log-mb",
            "0.002",
            "--out",
            "out/m",
        ],
    );
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(
        r.stderr.contains("memory limit") && r.stderr.contains("--max-log-mb"),
        "{}",
        r.stderr
    );
    let csv = std::fs::read_to_string(p.path().join("out/m/signals.csv")).unwrap();
    assert!(csv.lines().count() > 10);
}

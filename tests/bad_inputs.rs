//! The bad-diagram corpus: every file in `tests/bad/` starts with
//! `# expect: LINE:COL fragment` (or `FILE:LINE:COL`, or `-` for a fault with no place in a
//! file) and may add `# args: …` for command-line arguments. `blocksim check` must exit 1 with
//! a message naming that place and holding that fragment, and never panic.

mod common;

use std::path::Path;
use std::process::Command;

struct Case {
    file: String,
    place: Option<String>,
    fragment: String,
    args: Vec<String>,
}

fn cases() -> Vec<Case> {
    let dir = common::path("tests/bad");
    let mut cases: Vec<Case> = std::fs::read_dir(&dir)
        .expect("tests/bad exists")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let file = p.file_name().unwrap().to_string_lossy().into_owned();
            let expect = text
                .lines()
                .next()
                .and_then(|l| l.strip_prefix("# expect: "))
                .unwrap_or_else(|| {
                    panic!("{file}: the first line must be `# expect: PLACE fragment`")
                });
            let (place, fragment) = expect.split_once(' ').unwrap_or((expect, ""));
            let args = text
                .lines()
                .nth(1)
                .and_then(|l| l.strip_prefix("# args: "))
                .map(|a| a.split_whitespace().map(str::to_string).collect())
                .unwrap_or_default();
            Case {
                place: match place {
                    "-" => None,
                    p if p.contains(".yaml:") => Some(p.to_string()),
                    p => Some(format!("{file}:{p}")),
                },
                file,
                fragment: fragment.to_string(),
                args,
            }
        })
        .collect();
    cases.sort_by(|a, b| a.file.cmp(&b.file));
    cases
}

fn blocksim(dir: &Path, args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .args(args)
        .output()
        .expect("blocksim runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code().unwrap_or(-1), stderr)
}

#[test]
fn the_corpus_is_large_enough() {
    assert!(cases().len() >= 40, "only {} bad diagrams", cases().len());
}

#[test]
fn every_bad_diagram_is_refused_at_its_place_with_its_message() {
    let dir = common::path("tests/bad");
    let mut failures = Vec::new();
    for case in cases() {
        for command in ["check", "run"] {
            let mut args = vec![command, case.file.as_str()];
            args.extend(case.args.iter().map(String::as_str));
            let out_dir = tempfile::tempdir().unwrap();
            let out = out_dir.path().to_string_lossy().into_owned();
            if command == "run" {
                args.extend(["--out", out.as_str()]);
            }
            let (code, stderr) = blocksim(&dir, &args);
            let place_ok = case
                .place
                .as_ref()
                .is_none_or(|p| stderr.contains(&format!("{p}: ")));
            if code != 1
                || !place_ok
                || !stderr.contains(&case.fragment)
                || stderr.contains("panicked")
            {
                failures.push(format!(
                    "{command} {}: exit {code}, expected 1 at {:?} with `{}`; stderr:\n{stderr}",
                    case.file, case.place, case.fragment
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn bad_command_line_values_are_refused_by_name() {
    let dir = common::root();
    let cases: &[(&[&str], i32, &str)] = &[
        (
            &[
                "run",
                "diagrams/quarter_car.yaml",
                "--log",
                "zs.outt",
                "--out",
                "/tmp/blocksim-bad-log",
            ],
            1,
            "--log zs.outt: unknown signal `zs.outt`; did you mean `zs.out`",
        ),
        (
            &[
                "run",
                "diagrams/quarter_car.yaml",
                "--log",
                "none,zs.out",
                "--out",
                "/tmp/blocksim-bad-log",
            ],
            1,
            "cannot be combined",
        ),
        (
            &["run", "diagrams/quarter_car.yaml", "--set", "ks"],
            2,
            "is not NAME=VALUE",
        ),
        (
            &["run", "diagrams/quarter_car.yaml", "--dt=-1"],
            1,
            "dt = -1 s",
        ),
        (
            &["run", "diagrams/quarter_car.yaml", "--set", "spring.kk=3"],
            1,
            "block `spring` (type `gain`) has no parameter `kk`",
        ),
        (
            &["run", "diagrams/quarter_car.yaml", "--set", "spring.k=[1,2"],
            1,
            "--set spring.k=[1,2",
        ),
        (
            &[
                "run",
                "diagrams/quarter_car_variants.yaml",
                "--variant",
                "suspension=active",
            ],
            1,
            "has no choice `active`; its choices are passive, skyhook",
        ),
        (
            &["run", "diagrams/does_not_exist.yaml"],
            1,
            "cannot read diagram",
        ),
        (&["blocks", "integrater"], 1, "did you mean `integrator`?"),
        (
            &["graph", "diagrams/quarter_car.yaml", "--format", "png"],
            2,
            "unknown graph format",
        ),
        (
            &[
                "run",
                "diagrams/quarter_car.yaml",
                "--max-log-mb",
                "0.001",
                "--out",
                "/tmp/blocksim-bad-log",
            ],
            1,
            "more than the limit",
        ),
    ];
    for (args, code, fragment) in cases {
        let (got, stderr) = blocksim(&dir, args);
        assert_eq!(got, *code, "{args:?}: {stderr}");
        assert!(
            stderr.contains(fragment),
            "{args:?}: expected `{fragment}` in:\n{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

#[test]
fn a_huge_diagram_resolves_and_an_oversized_file_is_refused() {
    use std::fmt::Write;
    let n = 20_000;
    let mut yaml = String::from(
        "blocksim: 1\nname: chain\nsolver: {dt: 0.1, t_end: 0.2}\nblocks:\n  b0: {type: constant}\n",
    );
    let mut wires = String::from("connections:\n");
    for i in 1..=n {
        let _ = writeln!(yaml, "  b{i}: {{type: gain, params: {{k: 1.0}}}}");
        let _ = writeln!(wires, "  - b{}.out -> b{i}.in", i - 1);
    }
    yaml.push_str(&wires);
    yaml.push_str("log: [b20000.out]\n");
    let (_dir, file) = common::temp_diagram("chain.yaml", &yaml);
    let (_, _, out) = common::run(&file, &Default::default());
    assert_eq!(out.steps, 2);

    let big = "#".repeat(17 << 20);
    let (_dir2, file) = common::temp_diagram("big.yaml", &big);
    let err = blocksim::diagram::resolve(&file, &Default::default()).unwrap_err();
    assert!(err.to_string().contains("at most"), "{err}");
}

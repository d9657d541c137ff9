//! `blocksim sweep` in parallel, in shards, and `sweep-merge`: the merged shards equal the
//! whole sweep, case by case.

mod common;

use std::path::Path;
use std::process::Command;

fn blocksim(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(common::root())
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The rows of a sweep.csv without the timing column, as text.
fn rows(dir: &Path) -> Vec<Vec<String>> {
    let mut reader = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_string)
        .collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| header[i] != "wall_s")
        .collect();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            keep.iter().map(|&i| r[i].to_string()).collect()
        })
        .collect()
}

#[test]
fn merged_shards_equal_the_whole_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |name: &str| tmp.path().join(name).to_string_lossy().into_owned();
    let base = [
        "sweep",
        "diagrams/quarter_car_variants.yaml",
        "--set",
        "ms=400,430,460",
        "--variant",
        "suspension=passive,skyhook",
        "--log",
        "none",
    ];
    fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        base.iter().chain(extra).copied().collect()
    }
    let (whole, one, two, merged) = (dir("whole"), dir("one"), dir("two"), dir("merged"));
    blocksim(&with(&base, &["--out", &whole, "--jobs", "2"]));
    blocksim(&with(
        &base,
        &["--out", &one, "--shard", "1/2", "--jobs", "1"],
    ));
    blocksim(&with(
        &base,
        &["--out", &two, "--shard", "2/2", "--jobs", "1"],
    ));
    blocksim(&["sweep-merge", &one, &two, "--out", &merged]);
    let whole_rows = rows(Path::new(&whole));
    assert_eq!(whole_rows.len(), 6);
    assert_eq!(rows(Path::new(&one)).len() + rows(Path::new(&two)).len(), 6);
    assert_eq!(rows(Path::new(&merged)), whole_rows);
    // every case has its own folder, named by its index and settings
    assert!(
        tmp.path()
            .join("whole/005_ms-460_suspension-skyhook/summary.json")
            .is_file()
    );
    assert!(
        tmp.path()
            .join("two/005_ms-460_suspension-skyhook/summary.json")
            .is_file()
    );
}

#[test]
fn a_shard_appearing_twice_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("one").to_string_lossy().into_owned();
    blocksim(&[
        "sweep",
        "diagrams/quarter_car_variants.yaml",
        "--set",
        "ms=400,430",
        "--log",
        "none",
        "--out",
        &one,
        "--shard",
        "1/2",
    ]);
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(common::root())
        .args(["sweep-merge", &one, &one, "--out"])
        .arg(tmp.path().join("merged"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("appears in more than one shard"));
}

#[test]
fn noise_gives_the_same_bits_in_a_rerun_and_in_any_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let diagram = tmp.path().join("noisy.yaml");
    std::fs::write(
        &diagram,
        "blocksim: 1\nname: noisy\nsolver: {method: rk4, dt: 0.01, t_end: 1}\nparameters:\n  seed: 1\nblocks:\n  w: {type: noise, params: {seed: seed, sample_time: 0.05}}\n  x: {type: integrator}\nconnections: [w.out -> x.in]\n",
    )
    .unwrap();
    let dir = |name: &str| tmp.path().join(name).to_string_lossy().into_owned();
    let diagram = diagram.to_string_lossy().into_owned();
    // a sweep writes a case's signals only when asked for them
    let base = [
        "sweep",
        diagram.as_str(),
        "--set",
        "seed=1,2,3",
        "--log",
        "w.out,x.out",
    ];
    let run = |extra: &[&str]| {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        blocksim(&args);
    };
    let (whole, again, shard) = (dir("whole"), dir("again"), dir("shard"));
    run(&["--out", &whole, "--jobs", "2"]);
    run(&["--out", &again, "--jobs", "1"]);
    run(&["--out", &shard, "--shard", "2/2"]);
    let signals = |root: &str, case: &str| {
        std::fs::read(Path::new(root).join(case).join("signals.csv"))
            .unwrap_or_else(|e| panic!("{root}/{case}: {e}"))
    };
    for case in ["000_seed-1", "001_seed-2", "002_seed-3"] {
        assert_eq!(signals(&whole, case), signals(&again, case), "{case}");
    }
    let shard_cases: Vec<String> = std::fs::read_dir(&shard)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("00"))
        .collect();
    assert!(!shard_cases.is_empty());
    for case in &shard_cases {
        assert_eq!(signals(&whole, case), signals(&shard, case), "{case}");
    }
    assert_ne!(signals(&whole, "000_seed-1"), signals(&whole, "001_seed-2"));
}

#[test]
fn a_sweep_case_equals_its_own_run_and_writes_only_what_was_asked() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |name: &str| tmp.path().join(name).to_string_lossy().into_owned();
    let (sweep, logged, figures) = (dir("sweep"), dir("logged"), dir("figures"));
    let diagram = "diagrams/quarter_car_variants.yaml";
    let base = ["sweep", diagram, "--variant", "suspension=passive,skyhook"];
    let args = |extra: &[&'static str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let run_args = |a: Vec<String>| blocksim(&a.iter().map(String::as_str).collect::<Vec<_>>());
    run_args([args(&[]), vec!["--out".into(), sweep.clone()]].concat());
    run_args([args(&["--log", "none"]), vec!["--out".into(), dir("none")]].concat());
    run_args(
        [
            args(&[
                "--log",
                "zs.out",
                "--plot",
                "zs.out",
                "--figures",
                "per-case",
            ]),
            vec!["--out".into(), logged.clone()],
        ]
        .concat(),
    );
    let case = "001_suspension-skyhook";
    let files = |root: &str| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(Path::new(root).join(case))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    // by default a case folder holds its summary only; signals and figures when asked
    assert_eq!(files(&sweep), ["summary.json"]);
    assert_eq!(files(&dir("none")), ["summary.json"]);
    let with = files(&logged);
    assert!(with.contains(&"signals.csv".to_string()), "{with:?}");
    assert!(with.iter().any(|n| n.ends_with(".svg")), "{with:?}");
    // the case's results are those of a run of the same settings
    blocksim(&[
        "run",
        diagram,
        "--variant",
        "suspension=skyhook",
        "--log",
        "zs.out",
        "--out",
        &figures,
    ]);
    let read = |p: std::path::PathBuf| std::fs::read_to_string(p).unwrap();
    assert_eq!(
        read(Path::new(&logged).join(case).join("signals.csv")),
        read(Path::new(&figures).join("signals.csv"))
    );
    let metrics = |p: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str::<serde_json::Value>(&read(p))
            .unwrap()
            .get("metrics")
            .cloned()
            .unwrap()
    };
    assert_eq!(
        metrics(Path::new(&sweep).join(case).join("summary.json")),
        metrics(Path::new(&figures).join("summary.json"))
    );
}

/// The rows of a Parquet file as (column name, value as text) lists, read with the parquet
/// crate's record reader.
fn parquet_rows(path: &Path) -> Vec<Vec<(String, String)>> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let reader = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    reader
        .get_row_iter(None)
        .unwrap()
        .map(|row| {
            row.unwrap()
                .get_column_iter()
                .map(|(name, field)| (name.clone(), field.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn a_parquet_sweep_holds_the_same_numbers_as_the_csv_one() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |name: &str| tmp.path().join(name).to_string_lossy().into_owned();
    let (csv_dir, parquet_dir) = (dir("csv"), dir("parquet"));
    let diagram = "diagrams/quarter_car_variants.yaml";
    for (out, format) in [(&csv_dir, "csv"), (&parquet_dir, "parquet")] {
        blocksim(&[
            "sweep",
            diagram,
            "--set",
            "ms=400,430",
            "--variant",
            "suspension=passive,skyhook",
            "--log",
            "zs.out,susp.force",
            "--format",
            format,
            "--out",
            out,
        ]);
    }
    let rows = parquet_rows(&Path::new(&parquet_dir).join("signals.parquet"));
    let mut checked = 0;
    for case in 0..4 {
        let folder = std::fs::read_dir(&csv_dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| {
                p.file_name()
                    .unwrap()
                    .to_string_lossy()
                    .starts_with(&format!("00{case}_"))
            })
            .unwrap();
        let mut reader = csv::Reader::from_path(folder.join("signals.csv")).unwrap();
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        let mine: Vec<&Vec<(String, String)>> = rows
            .iter()
            .filter(|r| r[0] == ("case".to_string(), case.to_string()))
            .collect();
        let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(mine.len(), records.len(), "case {case}");
        for (row, record) in mine.iter().zip(&records) {
            for (name, text) in header.iter().zip(record.iter()) {
                let value = &row.iter().find(|(n, _)| n == name).unwrap().1;
                let (a, b): (f64, f64) = (value.parse().unwrap(), text.parse().unwrap());
                assert_eq!(a.to_bits(), b.to_bits(), "case {case} {name}");
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "{checked}");
    // a run writes the same columns, without `case`
    let single = dir("single");
    blocksim(&[
        "run",
        diagram,
        "--set",
        "ms=400",
        "--log",
        "zs.out,susp.force",
        "--format",
        "parquet",
        "--out",
        &single,
    ]);
    let run_rows = parquet_rows(&Path::new(&single).join("signals.parquet"));
    let case0: Vec<Vec<(String, String)>> = rows
        .iter()
        .filter(|r| r[0].1 == "0")
        .map(|r| r[1..].to_vec())
        .collect();
    assert_eq!(run_rows, case0);
    // the table: typed columns with the CSV's values
    let table = parquet_rows(&Path::new(&parquet_dir).join("sweep.parquet"));
    let csv_rows = common::csv_rows(&Path::new(&csv_dir).join("sweep.csv"));
    assert_eq!(table.len(), csv_rows.len());
    for (row, csv_row) in table.iter().zip(&csv_rows) {
        let get = |name: &str| row.iter().find(|(n, _)| n == name).unwrap().1.clone();
        assert_eq!(get("case"), csv_row["case"]);
        assert_eq!(get("suspension").trim_matches('"'), csv_row["suspension"]);
        let peak: f64 = get("body_peak_m").parse().unwrap();
        assert_eq!(
            peak.to_bits(),
            csv_row["body_peak_m"].parse::<f64>().unwrap().to_bits()
        );
    }
}

/// Every logged value of a build, bit for bit.
fn logged_bits(model: &blocksim::model::Model, info: &blocksim::diagram::DiagramInfo) -> Vec<u64> {
    let recording = blocksim::sim::Recording {
        log: model.all_columns(),
        log_every: 1,
        probes: Vec::new(),
        max_rows: None,
    };
    let outcome = blocksim::sim::simulate(model, &info.solver, recording, None);
    outcome
        .log
        .data
        .iter()
        .chain(&outcome.log.t)
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn a_sweep_compiles_once_per_structure_and_each_case_equals_its_own_build() {
    use blocksim::pipeline::{BuildCache, build, build_cached};
    let path = common::path("diagrams/dlc.yaml");
    let cache = BuildCache::default();
    type Pairs<'a> = &'a [(&'a str, &'a str)];
    let cases: [(Pairs, Pairs); 6] = [
        (
            &[("speed_kmh", "40"), ("lane_change_length", "34.29")],
            &[("suspension", "mr")],
        ),
        (
            &[("speed_kmh", "60"), ("lane_change_length", "25")],
            &[("suspension", "mr")],
        ),
        (
            &[("speed_kmh", "55"), ("lane_change_length", "30")],
            &[("suspension", "mr")],
        ),
        (
            &[("speed_kmh", "60"), ("lane_change_length", "25")],
            &[("suspension", "passive")],
        ),
        (
            &[("speed_kmh", "45"), ("lane_change_length", "27")],
            &[("suspension", "passive")],
        ),
        (
            &[("speed_kmh", "70"), ("lane_change_length", "40")],
            &[("suspension", "passive")],
        ),
    ];
    for (sets, variants) in cases {
        let mut overrides = common::sets(sets);
        overrides.variants = variants
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let (rebound, rebound_info) = build_cached(&path, &overrides, &cache).unwrap();
        let (fresh, fresh_info) = build(&path, &overrides).unwrap();
        assert_eq!(rebound_info.parameters, fresh_info.parameters, "{sets:?}");
        assert_eq!(rebound_info.solver, fresh_info.solver, "{sets:?}");
        assert_eq!(
            logged_bits(&rebound, &rebound_info),
            logged_bits(&fresh, &fresh_info),
            "{sets:?} {variants:?}"
        );
    }
    // one full build per variant, the other four cases re-bound
    assert_eq!(cache.replays(), 4);
}

#[test]
fn a_case_whose_values_change_the_structure_is_built_afresh() {
    use blocksim::pipeline::{BuildCache, build_cached};
    let (_dir, path) = common::temp_diagram(
        "widths.yaml",
        "blocksim: 1\nparameters: {k: 2}\nblocks:\n  src: {type: constant, params: {value: [1.0]}}\n  g: {type: gain, params: {k: k}}\nconnections:\n  - src.out -> g.in\n",
    );
    let cache = BuildCache::default();
    let widths = |value: &str| {
        let overrides = common::sets(&[("k", "3"), ("src.value", value)]);
        let (model, _) = build_cached(&path, &overrides, &cache).unwrap();
        model.columns("g.out").unwrap().len()
    };
    assert_eq!(widths("[1.0]"), 1);
    assert_eq!(
        widths("[1.0, 2.0]"),
        2,
        "a wider constant: a full build, not the template's"
    );
    assert_eq!(cache.replays(), 0);
    assert_eq!(widths("[5.0]"), 1);
    assert_eq!(cache.replays(), 1);
}

#[test]
fn a_replay_shares_the_blocks_its_values_leave_alike_and_builds_the_others_again() {
    use blocksim::pipeline::{BuildCache, build, build_cached};
    let (_dir, path) = common::temp_diagram(
        "shared.yaml",
        "blocksim: 1\nparameters: {k: 2}\nblocks:\n  src: {type: constant, params: {value: 1.5}}\n  f: {type: expr, params: {inputs: [u], expr: \"u * k\"}}\n  fixed: {type: gain, params: {k: 4}}\n  scaled: {type: gain, params: {k: k}}\nconnections:\n  - src.out -> f.u\n  - src.out -> fixed.in\n  - src.out -> scaled.in\n",
    );
    let cache = BuildCache::default();
    let (first, _) = build_cached(&path, &common::sets(&[("k", "2")]), &cache).unwrap();
    let (second, info) = build_cached(&path, &common::sets(&[("k", "3")]), &cache).unwrap();
    assert_eq!(cache.replays(), 1);
    let block = |m: &blocksim::model::Model, path: &str| {
        let b = m.blocks.iter().find(|b| b.path == path).unwrap();
        b.block() as *const dyn blocksim::blocks::Block as *const ()
    };
    assert_eq!(
        block(&first, "src"),
        block(&second, "src"),
        "same values: shared"
    );
    assert_eq!(block(&first, "fixed"), block(&second, "fixed"));
    // a number that changed, and a formula reading the changed parameter: built again
    assert_ne!(block(&first, "scaled"), block(&second, "scaled"));
    assert_ne!(block(&first, "f"), block(&second, "f"));
    let (fresh, fresh_info) = build(&path, &common::sets(&[("k", "3")])).unwrap();
    assert_eq!(
        logged_bits(&second, &info),
        logged_bits(&fresh, &fresh_info)
    );
    let out = |m: &blocksim::model::Model, name: &str| {
        let c = m.columns(name).unwrap()[0].index;
        let mut ws = m.workspace();
        let (x, xd) = m.initial_state();
        m.outputs(0.0, &x, &xd, &mut ws).unwrap();
        ws.signals[c]
    };
    assert_eq!(out(&second, "f.out"), 4.5, "u * k with k = 3");
    assert_eq!(out(&second, "scaled.out"), 4.5);
    assert_eq!(out(&second, "fixed.out"), 6.0);
}

#[test]
fn a_block_that_keeps_something_of_a_run_is_built_again_for_each_case() {
    use blocksim::pipeline::{BuildCache, build, build_cached};
    let path = common::path("diagrams/dlc.yaml");
    let cache = BuildCache::default();
    let case = |mass: &str| {
        let mut overrides = common::sets(&[("speed_kmh", "50"), ("chassis.mass", mass)]);
        overrides.variants = vec![("driver".into(), "preview".into())];
        overrides
    };
    // the first case runs to the end, its driver's path search with it
    let (first, first_info) = build_cached(&path, &case("1500"), &cache).unwrap();
    logged_bits(&first, &first_info);
    let (second, info) = build_cached(&path, &case("1550"), &cache).unwrap();
    assert_eq!(cache.replays(), 1);
    let driver = |m: &blocksim::model::Model| {
        let b = m
            .blocks
            .iter()
            .find(|b| b.type_name == "driver_preview")
            .unwrap();
        assert!(b.block().holds_run_state());
        b.block() as *const dyn blocksim::blocks::Block as *const ()
    };
    assert_ne!(driver(&first), driver(&second), "the driver is not shared");
    let (fresh, fresh_info) = build(&path, &case("1550")).unwrap();
    assert_eq!(
        logged_bits(&second, &info),
        logged_bits(&fresh, &fresh_info)
    );
}

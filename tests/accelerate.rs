//! The accelerated mode gives what the interpreter gives: every diagram, every solver, the
//! faults, the sweeps; and it says when it cannot.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use blocksim::diagram::Overrides;
use blocksim::pipeline::build;
use blocksim::sim::{Outcome, Recording, Run, simulate};

/// A run of `path` with every output logged, accelerated or not; `None` when the diagram does
/// not build (then neither mode runs it).
fn run(path: &Path, overrides: &Overrides, accelerate: bool) -> Option<Outcome> {
    let overrides = Overrides {
        accelerate,
        ..overrides.clone()
    };
    let (model, info) = build(path, &overrides).ok()?;
    if accelerate {
        let report = info
            .acceleration
            .clone()
            .expect("acceleration was asked for");
        report.unwrap_or_else(|e| panic!("{}: not accelerated: {e}", path.display()));
    }
    let recording = Recording {
        log: model.all_columns(),
        log_every: 1,
        probes: Vec::new(),
        max_rows: None,
    };
    Some(simulate(&model, &info.solver, recording, None))
}

/// Asserts that two runs are the same to the bit: every logged value, the steps, the events,
/// the solver's work, the failure.
fn assert_same(what: &str, interpreted: &Outcome, accelerated: &Outcome) {
    assert_eq!(interpreted.status, accelerated.status, "{what}: status");
    assert_eq!(interpreted.failure, accelerated.failure, "{what}: failure");
    assert_eq!(interpreted.steps, accelerated.steps, "{what}: steps");
    assert_eq!(interpreted.stats, accelerated.stats, "{what}: solver stats");
    assert_eq!(
        format!("{:?}", interpreted.events),
        format!("{:?}", accelerated.events),
        "{what}: events"
    );
    let (a, b) = (&interpreted.log, &accelerated.log);
    assert_eq!(a.len(), b.len(), "{what}: rows");
    for k in 0..a.len() {
        let bits = |row: &[f64]| row.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        if bits(a.row(k)) != bits(b.row(k)) {
            let c = (0..a.columns.len())
                .find(|&c| a.row(k)[c].to_bits() != b.row(k)[c].to_bits())
                .unwrap();
            panic!(
                "{what}: row {k}, column {}: interpreted {} against accelerated {}",
                a.columns[c].name,
                a.row(k)[c],
                b.row(k)[c]
            );
        }
    }
}

/// Every diagram that runs on its own: `diagrams/` and the examples.
fn diagrams() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["diagrams", "examples/fmi"] {
        for entry in std::fs::read_dir(common::path(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|x| x == "yaml") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_diagram_gives_the_same_bits_accelerated() {
    let mut ran = 0;
    for path in diagrams() {
        let Some(interpreted) = run(&path, &Overrides::default(), false) else {
            continue;
        };
        let accelerated = run(&path, &Overrides::default(), true).unwrap();
        assert_same(&path.display().to_string(), &interpreted, &accelerated);
        ran += 1;
    }
    assert!(ran >= 14, "only {ran} diagrams ran");
}

#[test]
fn the_lane_change_gives_the_same_bits_accelerated_mr_and_passive_at_both_speeds() {
    let path = common::path("diagrams/dlc.yaml");
    for suspension in ["passive", "mr"] {
        for speed in ["40", "60"] {
            let overrides = Overrides {
                variants: vec![("suspension".into(), suspension.into())],
                ..common::sets(&[("speed_kmh", speed)])
            };
            let interpreted = run(&path, &overrides, false).unwrap();
            let accelerated = run(&path, &overrides, true).unwrap();
            assert_same(
                &format!("dlc {suspension} {speed} km/h"),
                &interpreted,
                &accelerated,
            );
        }
    }
}

#[test]
fn every_solver_gives_the_same_bits_accelerated() {
    // variable-step, stiff (Jacobians by finite differences on the compiled evaluation) and
    // events (the bouncing ball, the thermostat's relay)
    let mut ran = 0;
    for diagram in [
        "quarter_car",
        "two_mass_stiff",
        "bouncing_ball",
        "thermostat",
        "dc_motor_pi_sampled",
    ] {
        let path = common::path(&format!("diagrams/{diagram}.yaml"));
        for &method in blocksim::solver::Method::NAMES {
            let overrides = Overrides {
                method: Some(method.to_string()),
                ..Overrides::default()
            };
            let what = format!("{diagram} by {method}");
            // a fixed step is refused where the diagram sets tolerances
            let Some(interpreted) = run(&path, &overrides, false) else {
                continue;
            };
            let accelerated = run(&path, &overrides, true).unwrap();
            assert_same(&what, &interpreted, &accelerated);
            ran += 1;
        }
    }
    // all but rk4 and euler on the three diagrams with tolerances
    assert_eq!(ran, 5 * blocksim::solver::Method::NAMES.len() - 6);
}

/// A diagram whose run fails: an integrator's state through `chain`, then into `x.in`.
fn failing(chain: &str) -> String {
    format!(
        "blocksim: 1\nname: fails\nsolver: {{method: rk4, dt: 0.01, t_end: 2.0}}\nblocks:\n\
         \x20 x: {{type: integrator, params: {{x0: 1.0}}}}\n{chain}"
    )
}

#[test]
fn faults_name_the_same_block_signal_and_time_accelerated() {
    let cases = [
        // a blow-up: x' = 1e3·x² (the product is compiled arithmetic)
        (
            "blow_up",
            "  sq: {type: product}\n  k: {type: gain, params: {k: 1e3}}\n\
             connections:\n  - x.out -> sq.in1\n  - x.out -> sq.in2\n  - sq.out -> k.in\n  - k.out -> x.in\n",
        ),
        // a non-finite value hidden by a min that only the log reads (compiled arithmetic),
        // so it must be checked where it is made
        (
            "hidden_by_min",
            "  big: {type: gain, params: {k: 1e308}}\n  huge: {type: gain, params: {k: 1e3}}\n\
             \x20 one: {type: constant, params: {value: 1.0}}\n  cap: {type: min}\n\
             \x20 slow: {type: gain, params: {k: 0.5}}\n\
             connections:\n  - x.out -> big.in\n  - big.out -> huge.in\n  - huge.out -> cap.in1\n\
             \x20 - one.out -> cap.in2\n  - x.out -> slow.in\n  - slow.out -> x.in\n",
        ),
        // a division by zero in a compiled fold
        (
            "division",
            "  zero: {type: constant, params: {value: 0.0}}\n  q: {type: divide}\n\
             connections:\n  - x.out -> q.in1\n  - zero.out -> q.in2\n  - q.out -> x.in\n",
        ),
        // a tire at rest has no slip angle (an emitted block's fault)
        (
            "slip_at_rest",
            "  v: {type: constant, params: {value: [0.0, 0.0]}}\n  s: {type: slip_angle}\n\
             connections:\n  - v.out -> s.contact_velocity\n  - x.out -> s.delta\n  - s.alpha -> x.in\n",
        ),
        // an infinity read only through an arc tangent, which hides it: checked where made
        (
            "hidden_by_atan",
            "  z: {type: constant, params: {value: 0.0}}\n  inv: {type: expr, params: {inputs: [u], expr: \"1 / u\"}}\n\
             \x20 h: {type: expr, params: {inputs: [u], expr: \"atan(u) * 0.01\"}}\n\
             connections:\n  - z.out -> inv.u\n  - inv.out -> h.u\n  - h.out -> x.in\n",
        ),
        // a NaN carried through another formula into a derivative: checked only there, and
        // still named where it was made
        (
            "carried_by_formula",
            "  f: {type: expr, params: {inputs: [u], expr: \"-1 - u\"}}\n  r: {type: expr, params: {inputs: [u], expr: \"sqrt(u)\"}}\n\
             \x20 d: {type: expr, params: {inputs: [u], expr: \"2 * u\"}}\n\
             connections:\n  - x.out -> f.u\n  - f.out -> r.u\n  - r.out -> d.u\n  - d.out -> x.in\n",
        ),
        // a blow-up through a memory (a discrete state: the compiled step starts with the
        // evaluation after the memory's update)
        (
            "blow_up_through_memory",
            "  m: {type: memory}\n  sq: {type: product}\n  k: {type: gain, params: {k: 1e3}}\n\
             connections:\n  - x.out -> m.in\n  - m.out -> sq.in1\n  - x.out -> sq.in2\n  - sq.out -> k.in\n  - k.out -> x.in\n",
        ),
        // blow-ups a hundred steps in, inside the run of compiled steps: x' = x² from 1 ends
        // at t = 1 s; the second through a memory (the update between the compiled steps)
        (
            "blow_up_later",
            "  sq: {type: product}\n\
             connections:\n  - x.out -> sq.in1\n  - x.out -> sq.in2\n  - sq.out -> x.in\n",
        ),
        (
            "blow_up_later_through_memory",
            "  m: {type: memory}\n  sq: {type: product}\n\
             connections:\n  - x.out -> m.in\n  - m.out -> sq.in1\n  - x.out -> sq.in2\n  - sq.out -> x.in\n",
        ),
        // an expression outside its domain (compiled formula)
        (
            "expr_domain",
            "  f: {type: expr, params: {inputs: [u], expr: \"-1 - u\"}}\n  r: {type: expr, params: {inputs: [u], expr: \"ln(u)\"}}\n\
             connections:\n  - x.out -> f.u\n  - f.out -> r.u\n  - r.out -> x.in\n",
        ),
    ];
    for (name, chain) in cases {
        let (_dir, path) = common::temp_diagram(&format!("{name}.yaml"), &failing(chain));
        let interpreted = run(&path, &Overrides::default(), false)
            .unwrap_or_else(|| panic!("{name} does not build"));
        assert!(interpreted.failure.is_some(), "{name} should fail");
        let accelerated = run(&path, &Overrides::default(), true).unwrap();
        assert_same(name, &interpreted, &accelerated);
        if name.contains("later") {
            let steps = interpreted.steps;
            assert!(
                (90..110).contains(&steps),
                "{name}: failed after {steps} steps"
            );
        }
    }
}

/// The lane change (MR: its memories latch between the steps, its track keeps a history), its
/// first 6 s, and the quarter car, accelerated or not, for the tests of a run's pieces.
fn step_models(
    accelerate: bool,
) -> Vec<(
    String,
    blocksim::model::Model,
    blocksim::diagram::SolverSettings,
)> {
    let mr = Overrides {
        variants: vec![("suspension".into(), "mr".into())],
        t_end: Some(6.0),
        accelerate,
        ..Overrides::default()
    };
    let plain = Overrides {
        accelerate,
        ..Overrides::default()
    };
    [("dlc", mr), ("quarter_car", plain)]
        .into_iter()
        .map(|(name, overrides)| {
            let path = common::path(&format!("diagrams/{name}.yaml"));
            let (model, info) = build(&path, &overrides).unwrap();
            assert_eq!(model.has_rk4_step(), accelerate, "{name}");
            (name.to_string(), model, info.solver)
        })
        .collect()
}

#[test]
fn compiled_steps_taken_in_pieces_or_logged_every_nth_give_the_interpreters_bits() {
    let interpreted = step_models(false);
    let accelerated = step_models(true);
    for ((name, model, settings), (_, fast, _)) in interpreted.iter().zip(&accelerated) {
        for every in [1, 7] {
            let recording = || Recording {
                log: model.all_columns(),
                log_every: every,
                probes: model.all_columns()[..3].to_vec(),
                max_rows: None,
            };
            let whole = simulate(model, settings, recording(), None);
            // a co-simulation's communication steps: pieces of 1, 2, 3, … steps
            let mut run = Run::new(fast, settings, recording());
            let mut piece = 1;
            while !run.finished() {
                run.advance(piece, None);
                piece += 1;
            }
            let pieces = run.finish();
            let what = format!("{name}, every {every}th step logged, in pieces");
            assert_same(&what, &whole, &pieces);
            assert_eq!(whole.probes.data, pieces.probes.data, "{what}: probes");
            assert_eq!(whole.probes.t, pieces.probes.t, "{what}: probe times");
            assert_eq!(whole.x, pieces.x, "{what}: final state");
        }
    }
}

#[test]
fn an_interrupt_stops_a_run_of_compiled_steps() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let (_, model, settings) = step_models(true).pop().unwrap();
    // the quarter car for 10⁶ s: 10⁸ steps, far more than the run takes before the interrupt
    // (the times of their rows are reserved, not written)
    let settings = blocksim::diagram::SolverSettings {
        t_end: 1e6,
        ..settings
    };
    let recording = Recording {
        log: Vec::new(),
        log_every: 1,
        probes: Vec::new(),
        max_rows: None,
    };
    let interrupt = AtomicBool::new(false);
    // the run made before the clock starts, so that its steps start at once
    let mut run = Run::new(&model, &settings, recording);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            std::thread::sleep(std::time::Duration::from_millis(200));
            interrupt.store(true, Ordering::Relaxed);
        });
        run.advance(u64::MAX, Some(&interrupt));
    });
    let outcome = run.finish();
    assert_eq!(outcome.status, blocksim::sim::Status::Interrupted);
    assert!(outcome.steps > 0 && outcome.steps < settings.steps());
    // a row for the start and one for each step taken, the last at the time reached
    assert_eq!(outcome.log.len() as u64, outcome.steps + 1);
    assert_eq!(*outcome.log.t.last().unwrap(), outcome.t_reached);
    assert_eq!(outcome.t_reached, outcome.steps as f64 * settings.dt);
}

fn blocksim(args: &[&str], cache: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(args)
        .env("BLOCKSIM_CACHE_DIR", cache)
        .output()
        .expect("blocksim runs")
}

fn accelerate_report(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    summary["accelerate"].clone()
}

/// `blocksim run DIAGRAM --accelerate --out OUT` with the cache in `cache`; its `accelerate`.
fn run_accelerated(diagram: &Path, out: &Path, cache: &Path) -> serde_json::Value {
    let args = ["run", diagram.to_str().unwrap(), "--accelerate", "--out"];
    let o = blocksim(&[&args[..], &[out.to_str().unwrap()]].concat(), cache);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    accelerate_report(out)
}

#[test]
fn a_second_run_reads_the_compiled_code_from_the_disk_cache() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let diagram = common::path("diagrams/quarter_car.yaml");
    let sources: Vec<String> = (0..2)
        .map(|i| {
            let report = run_accelerated(&diagram, &tmp.path().join(format!("run{i}")), &cache);
            assert!(report["compiled"]["compile_s"].as_f64().unwrap() >= 0.0);
            assert_eq!(report["compiled"]["rk4_step"], true, "{report}");
            report["compiled"]["source"].as_str().unwrap().to_string()
        })
        .collect();
    assert_eq!(sources, ["compiled", "disk"]);
    let signals = |i: usize| std::fs::read(tmp.path().join(format!("run{i}/signals.csv"))).unwrap();
    assert_eq!(signals(0), signals(1));
    // a cache file that is not whole is not used (nor replaced): the run compiles again
    let file = std::fs::read_dir(&cache)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() - 1]).unwrap();
    let report = run_accelerated(&diagram, &tmp.path().join("run2"), &cache);
    assert_eq!(report["compiled"]["source"], "compiled");
    assert!(
        report["compiled"]["cache_note"]
            .as_str()
            .unwrap()
            .contains("exists with another model"),
        "{report}"
    );
    assert_eq!(std::fs::read(&file).unwrap(), &bytes[..bytes.len() - 1]);
}

/// Runs a sweep of `diagram` over `sets` interpreted and accelerated (every signal logged, on
/// `jobs` workers), checks that each case's signals are the same bytes both ways, and returns
/// the accelerated cases' code sources, in case order.
fn sweep_both_ways(diagram: &Path, sets: &[&str], jobs: &str) -> Vec<serde_json::Value> {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let sweep = |out: &Path, accelerate: bool| {
        let mut args = vec!["sweep", diagram.to_str().unwrap()];
        for set in sets {
            args.extend(["--set", set]);
        }
        args.extend(["--log", "all", "--jobs", jobs, "--no-progress"]);
        args.extend(["--out", out.to_str().unwrap()]);
        if accelerate {
            args.push("--accelerate");
        }
        let o = blocksim(&args, &cache);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (plain, fast) = (tmp.path().join("plain"), tmp.path().join("fast"));
    sweep(&plain, false);
    sweep(&fast, true);
    let mut cases: Vec<PathBuf> = std::fs::read_dir(&plain)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("summary.json").exists())
        .collect();
    cases.sort();
    cases
        .iter()
        .map(|a| {
            let b = fast.join(a.file_name().unwrap());
            assert_eq!(
                std::fs::read(a.join("signals.csv")).unwrap(),
                std::fs::read(b.join("signals.csv")).unwrap(),
                "{}",
                b.display()
            );
            accelerate_report(&b)["compiled"]["source"].clone()
        })
        .collect()
}

#[test]
fn a_sweep_compiles_once_and_its_cases_equal_the_interpreted_ones() {
    let diagram = common::path("diagrams/quarter_car.yaml");
    let sources = sweep_both_ways(&diagram, &["cs=1000,2000,3000,4000", "ks=20000,30000"], "2");
    assert_eq!(sources.len(), 8);
    let compiled = sources.iter().filter(|s| *s == "compiled").count();
    assert_eq!(compiled, 1, "one compilation for the sweep: {sources:?}");
    assert!(sources.iter().all(|s| *s == "compiled" || *s == "memory"));
}

#[test]
fn a_case_that_moves_a_number_the_probe_found_shared_reads_its_whole_table() {
    // max(k, 10) is 10 for the first case (k = 5) and its probe (k moved a little), so the
    // sweep's code has it as a constant; k = 20 and 30 move it: their cases must read it
    let (_dir, diagram) = common::temp_diagram(
        "clamped.yaml",
        "blocksim: 1\nname: clamped\nparameters: {k: 5}\n\
         solver: {method: rk4, dt: 0.01, t_end: 0.5}\nblocks:\n\
         \x20 rate: {type: expr, params: {inputs: [x], expr: \"max(k, 10) * x\"}}\n\
         \x20 x: {type: integrator, params: {x0: 1.0}}\n\
         connections:\n  - x.out -> rate.x\n  - rate.out -> x.in\n",
    );
    let sources = sweep_both_ways(&diagram, &["k=5,6,20,30"], "1");
    assert_eq!(sources, ["compiled", "memory", "compiled", "memory"]);
}

#[test]
fn a_model_too_wide_to_compile_says_so_and_runs_interpreted() {
    // blocks of 10 000 elements (the most a block may have), more in all than a compiled
    // evaluation may hold
    let n = blocksim::model::MAX_PROGRAM_OPS / 10_000 + 1;
    let mut yaml = String::from(
        "blocksim: 1\nname: wide\nsolver: {method: rk4, dt: 0.1, t_end: 0.2, accelerate: true}\n\
         blocks:\n",
    );
    let zeros = vec!["0"; 10_000].join(", ");
    yaml.push_str(&format!(
        "  src: {{type: constant, params: {{value: [{zeros}]}}}}\n"
    ));
    for i in 0..n {
        yaml.push_str(&format!(
            "  d{i}: {{type: derivative, params: {{width: 10000}}}}\n  k{i}: {{type: gain, params: {{k: 2.0}}}}\n"
        ));
    }
    yaml.push_str("connections:\n");
    for i in 0..n {
        yaml.push_str(&format!(
            "  - src.out -> d{i}.in\n  - d{i}.out -> k{i}.in\n"
        ));
    }
    let (dir, path) = common::temp_diagram("wide.yaml", &yaml);
    let out = dir.path().join("out");
    let o = blocksim(
        &[
            "run",
            path.to_str().unwrap(),
            "--log",
            "none",
            "--out",
            out.to_str().unwrap(),
        ],
        &dir.path().join("cache"),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let said: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("not accelerated"))
        .collect();
    assert_eq!(said.len(), 1, "{stderr}");
    assert!(said[0].contains("scalar operations"), "{stderr}");
    let reason = accelerate_report(&out)["interpreted"].clone();
    assert!(reason.as_str().unwrap().contains("no loops"), "{reason}");
}

/// A diagram of two integrators, each driven by the same long formula of its own state (a
/// formula of more than 200 operations, reading the parameter `k`), and, with `twins` false,
/// only the first of them.
fn long_formulas(twins: bool) -> (tempfile::TempDir, PathBuf) {
    let terms: Vec<String> = (1..=60)
        .map(|i| format!("sin(x + {}) * k", f64::from(i) / 10.0))
        .collect();
    let expr = format!("-x + 0.001 * ({})", terms.join(" + "));
    let mut yaml = format!(
        "blocksim: 1\nname: twins\nparameters: {{k: 0.5}}\n\
         solver: {{method: rk4, dt: 0.01, t_end: 0.2}}\nblocks:\n\
         \x20 x1: {{type: integrator, params: {{x0: 1.0}}}}\n\
         \x20 f1: {{type: expr, params: {{inputs: [x], expr: \"{expr}\"}}}}\n"
    );
    if twins {
        yaml.push_str(&format!(
            "  x2: {{type: integrator, params: {{x0: 2.0}}}}\n\
             \x20 f2: {{type: expr, params: {{inputs: [x], expr: \"{expr}\"}}}}\n"
        ));
    }
    yaml.push_str("connections:\n  - x1.out -> f1.x\n  - f1.out -> x1.in\n");
    if twins {
        yaml.push_str("  - x2.out -> f2.x\n  - f2.out -> x2.in\n");
    }
    common::temp_diagram("twins.yaml", &yaml)
}

#[test]
fn a_long_formula_computed_twice_is_compiled_once_and_gives_the_same_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let functions = |twins: bool| {
        let (_dir, diagram) = long_formulas(twins);
        let out = tmp.path().join(format!("twins_{twins}"));
        run_accelerated(&diagram, &out, &cache)["compiled"]["functions"].clone()
    };
    // the outputs with the derivatives, a stage, the RK4 step; and the formula's function
    assert_eq!(functions(false), 3);
    assert_eq!(functions(true), 4);
    // its number `k` read from a sweep's table: an input of the function, and the same bits
    let (_dir, diagram) = long_formulas(true);
    let sources = sweep_both_ways(&diagram, &["k=0.5,0.7,0.9"], "1");
    assert_eq!(sources, ["compiled", "memory", "memory"]);
}

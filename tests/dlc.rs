//! The paper's model end to end: equilibrium, symmetry, signs, the variant swap, the 40 km/h
//! runs, the step-size check and the sweep command.

mod common;

use blocksim::diagram::Overrides;
use blocksim::metrics::MetricSet;
use blocksim::pipeline::{Checked, build};
use blocksim::sim::{Outcome, Recording, Status, simulate};
use common::{path, series};
use serde_json::Value;

const DLC: &str = "diagrams/dlc.yaml";

fn overrides(sets: &[(&str, &str)], suspension: &str) -> Overrides {
    Overrides {
        sets: sets
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        variants: vec![("suspension".into(), suspension.into())],
        ..Overrides::default()
    }
}

/// Runs the lane change, logging everything, and evaluates its metrics.
fn run(o: &Overrides) -> (Outcome, Value) {
    let (model, info) = build(&path(DLC), o).unwrap_or_else(|e| panic!("{e}"));
    let metrics = MetricSet::new(&info, &model).unwrap();
    let recording = Recording {
        log: model.all_columns(),
        log_every: 1,
        probes: metrics.probes.clone(),
        max_rows: None,
    };
    let outcome = simulate(&model, &info.solver, recording, None);
    let values = metrics.evaluate(&outcome, &model);
    (outcome, values)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn the_car_stays_in_static_equilibrium_without_steering() {
    for suspension in ["passive", "mr"] {
        let o = Overrides {
            t_end: Some(5.0),
            ..overrides(&[("steer_1", "0"), ("steer_2", "0")], suspension)
        };
        let (out, _) = run(&o);
        assert_eq!(out.status, Status::Ok);
        let v0 = 40.0 / 3.6;
        let x = series(&out, "chassis.position[0]");
        let drift_x = out
            .log
            .t
            .iter()
            .zip(&x)
            .map(|(t, x)| (x - v0 * t).abs())
            .fold(0.0, f64::max);
        assert!(drift_x < 1e-9, "{suspension}: x drifts {drift_x:e} m");
        for name in [
            "chassis.position[1]",
            "chassis.position[2]",
            "corner_fl.wheel.z",
            "corner_rr.wheel.z",
        ] {
            let d = max_abs(&series(&out, name));
            assert!(d < 1e-9, "{suspension}: {name} drifts {d:e} m");
        }
        for name in ["chassis.euler[0]", "chassis.euler[1]", "chassis.euler[2]"] {
            let d = max_abs(&series(&out, name));
            assert!(d < 1e-9, "{suspension}: {name} drifts {d:e} rad");
        }
    }
}

#[test]
fn a_mirrored_manoeuvre_mirrors_y_roll_and_yaw() {
    for suspension in ["passive", "mr"] {
        let (left, _) = run(&overrides(&[], suspension));
        let (right, _) = run(&overrides(
            &[
                // both lane changes' amplitudes negated (steer_1 and steer_2 scale with it)
                ("steer_gain", "-1"),
            ],
            suspension,
        ));
        for name in [
            "chassis.position[1]",
            "chassis.euler[0]",
            "chassis.euler[2]",
            "chassis.omega[2]",
        ] {
            let (a, b) = (series(&left, name), series(&right, name));
            let scale = max_abs(&a);
            assert!(scale > 1e-3, "{name} barely moves");
            let worst = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x + y).abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-9 * scale.max(1.0),
                "{suspension}: {name} is not mirrored: {worst:e}"
            );
        }
        let same = |name: &str| {
            let (a, b) = (series(&left, name), series(&right, name));
            a.iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        assert!(
            same("chassis.position[0]") < 1e-9,
            "{suspension}: x differs"
        );
        assert!(
            same("chassis.position[2]") < 1e-9,
            "{suspension}: heave differs"
        );
    }
}

#[test]
fn a_constant_left_steer_turns_left_and_rolls_outward() {
    let yaml = std::fs::read_to_string(path(DLC)).unwrap();
    // the driver variant (up to its last choice's line) becomes a step; it reads nothing
    let start = yaml.find("  driver:").expect("a driver block");
    let end = start
        + yaml[start..]
            .find("rear_axle: a2, preview_time: preview_time}\n")
            .expect("the test's copy of the driver block is out of date")
        + "rear_axle: a2, preview_time: preview_time}\n".len();
    let mut yaml = yaml.clone();
    yaml.replace_range(
        start..end,
        "  driver: {type: step, params: {time: 1.0, after: 0.03}}\n",
    );
    let yaml = yaml
        .replace("  - chassis.position -> driver.position\n", "")
        .replace("  - chassis.euler[2] -> driver.yaw\n", "")
        .replace("  - chassis.speed -> driver.speed\n", "")
        .replace("driver.delta", "driver.out");
    let dir = tempfile::tempdir().unwrap();
    let diagrams = dir.path().join("diagrams");
    std::fs::create_dir(&diagrams).unwrap();
    let file = diagrams.join("left.yaml");
    std::fs::write(&file, yaml).unwrap();
    let blocks = dir.path().join("blocks");
    copy_dir(&path("blocks"), &blocks);
    let o = Overrides {
        t_end: Some(4.0),
        ..Overrides::default()
    };
    let (model, info) = build(&file, &o).unwrap_or_else(|e| panic!("{e}"));
    let recording = Recording {
        log: model.all_columns(),
        log_every: 1,
        probes: Vec::new(),
        max_rows: None,
    };
    let out = simulate(&model, &info.solver, recording, None);
    let last = |name: &str| *series(&out, name).last().unwrap();
    assert!(
        last("chassis.omega[2]") > 0.05,
        "yaw rate {}",
        last("chassis.omega[2]")
    );
    assert!(
        last("chassis.position[1]") > 0.5,
        "y {}",
        last("chassis.position[1]")
    );
    assert!(
        last("chassis.lateral_accel") > 1.0,
        "lateral accel {}",
        last("chassis.lateral_accel")
    );
    // ISO 8855: positive roll lowers the right side, i.e. outward in a left turn
    assert!(
        last("chassis.euler[0]") > 0.005,
        "roll {}",
        last("chassis.euler[0]")
    );
    // the outer (right) tires carry more load
    assert!(last("corner_fr.tire.fz") > last("corner_fl.tire.fz"));
    assert!(last("corner_rr.tire.fz") > last("corner_rl.tire.fz"));
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

#[test]
fn the_variant_swap_changes_only_the_suspension_blocks() {
    let flat = |suspension: &str| {
        let checked = Checked::load(&path(DLC), &overrides(&[], suspension)).unwrap();
        checked
            .flat
            .blocks
            .iter()
            .map(|b| (b.path.clone(), b.block_type.name, format!("{:?}", b.params)))
            .collect::<Vec<_>>()
    };
    let (passive, mr) = (flat("passive"), flat("mr"));
    let in_suspension = |p: &str| {
        ["susp_fl.", "susp_fr.", "susp_rl.", "susp_rr."]
            .iter()
            .any(|s| p.starts_with(s))
    };
    let outside = |v: &[(String, &'static str, String)]| -> Vec<(String, &'static str, String)> {
        v.iter().filter(|b| !in_suspension(&b.0)).cloned().collect()
    };
    assert_eq!(outside(&passive), outside(&mr));
    for corner in ["susp_fl", "susp_fr", "susp_rl", "susp_rr"] {
        assert!(
            mr.iter()
                .any(|b| b.0 == format!("{corner}.damper") && b.1 == "damper_mr_tanh")
        );
        assert!(
            passive
                .iter()
                .any(|b| b.0 == format!("{corner}.damper") && b.1 == "damper_linear")
        );
        assert!(
            mr.iter()
                .any(|b| b.0 == format!("{corner}.controller.fis") && b.1 == "fuzzy_sugeno")
        );
    }
}

#[test]
fn at_40_kmh_both_suspensions_complete_upright_with_the_track_checked() {
    for suspension in ["passive", "mr"] {
        let (out, metrics) = run(&overrides(&[], suspension));
        assert_eq!(out.status, Status::Ok, "{suspension}: {:?}", out.failure);
        let roll = metrics["roll_peak_deg"].as_f64().unwrap();
        assert!(roll > 0.5 && roll < 10.0, "{suspension}: roll peak {roll}°");
        let track = &metrics["track"];
        assert!(track["passed"].is_boolean(), "{suspension}: {track}");
        for gate in ["gate1", "gate3", "gate5"] {
            assert!(
                track["margin_min_m"][gate].is_number(),
                "{suspension}: {gate} not checked: {track}"
            );
        }
        if suspension == "mr" {
            for corner in ["fl", "fr", "rl", "rr"] {
                for i in series(&out, &format!("susp_{corner}.damper.i")) {
                    assert!(
                        (0.0..=1.0).contains(&i),
                        "{corner}: current {i} A outside [0, i_max]"
                    );
                }
            }
            assert!(
                metrics["mr_current_peak_a"].as_f64().unwrap() > 0.0,
                "the MR controller never acted"
            );
        }
    }
}

#[test]
fn a_tenfold_smaller_step_changes_no_metric_by_more_than_a_few_percent() {
    // the MR damper's tanh is stiff near zero velocity (43 kN·s/m at 0.5 A on a 60 kg wheel)
    let names = [
        "roll_peak_deg",
        "roll_rms_deg",
        "pitch_peak_deg",
        "lateral_accel_peak_g",
        "yaw_rate_peak_deg_s",
        "speed_final_kmh",
        "mr_current_peak_a",
    ];
    for (speed, suspension) in [
        ("40", "passive"),
        ("60", "passive"),
        ("40", "mr"),
        ("60", "mr"),
    ] {
        let (_, coarse) = run(&overrides(&[("speed_kmh", speed)], suspension));
        let fine_o = Overrides {
            dt: Some(0.001),
            ..overrides(&[("speed_kmh", speed)], suspension)
        };
        let (_, fine) = run(&fine_o);
        for name in names {
            let (a, b) = (coarse[name].as_f64().unwrap(), fine[name].as_f64().unwrap());
            assert!(
                (a - b).abs() <= 0.03 * b.abs() + 1e-6,
                "{speed} km/h {suspension}: {name} {a} (h = 0.01) vs {b} (h = 0.001)"
            );
        }
        for corner in ["fl", "fr", "rl", "rr"] {
            let (a, b) = (
                coarse["tire_deflection_min_m"][corner].as_f64().unwrap(),
                fine["tire_deflection_min_m"][corner].as_f64().unwrap(),
            );
            assert!(
                (a - b).abs() <= 0.03 * b.abs() + 1e-5,
                "{speed} {suspension}: deflection {corner}: {a} vs {b}"
            );
        }
        for gate in ["gate1", "gate3", "gate5"] {
            let (a, b) = (
                coarse["track"]["margin_min_m"][gate].as_f64().unwrap(),
                fine["track"]["margin_min_m"][gate].as_f64().unwrap(),
            );
            assert!(
                (a - b).abs() <= 0.03 * b.abs() + 1e-3,
                "{speed} {suspension}: {gate}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn the_sweep_command_writes_one_row_per_case_with_all_metrics() {
    let out = tempfile::tempdir().unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(common::root())
        .args([
            "sweep",
            DLC,
            "--set",
            "speed_kmh=40,60",
            "--variant",
            "suspension=passive,mr",
            "--log",
            "none",
            "--out",
        ])
        .arg(out.path().join("paper"))
        .status()
        .unwrap();
    assert!(status.success());
    let mut reader = csv::Reader::from_path(out.path().join("paper/sweep.csv")).unwrap();
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_string)
        .collect();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 4);
    for column in [
        "speed_kmh",
        "suspension",
        "status",
        "roll_peak_deg",
        "roll_rms_deg",
        "roll_settle_s",
        "pitch_peak_deg",
        "lateral_accel_peak_g",
        "yaw_rate_peak_deg_s",
        "speed_final_kmh",
        "tire_deflection_min_m.rr",
        "contact_loss_s.rr",
        "mr_current_peak_a",
        "track.passed",
        "track.cones_hit",
        "track.margin_min_m.gate3",
    ] {
        let c = header
            .iter()
            .position(|h| h == column)
            .unwrap_or_else(|| panic!("no column {column}"));
        for row in &rows {
            assert!(
                !row[c].is_empty() || column == "roll_settle_s",
                "{column} is empty"
            );
        }
    }
    for figure in ["trajectory", "roll", "rr_tire_deflection", "mr_current"] {
        let svg = std::fs::read_to_string(out.path().join(format!("paper/figures/{figure}.svg")))
            .unwrap();
        assert!(
            svg.contains("<svg") && svg.matches("<polyline").count() >= 4,
            "{figure}.svg lacks its four cases"
        );
    }
}

#[test]
fn the_papers_qualitative_claims_as_this_model_shows_them() {
    let metric = |sets: &[(&str, &str)], suspension: &str| run(&overrides(sets, suspension)).1;
    let roll = |m: &Value| m["roll_peak_deg"].as_f64().unwrap();
    let lost = |m: &Value| {
        ["fl", "fr", "rl", "rr"]
            .iter()
            .map(|c| m["contact_loss_s"][c].as_f64().unwrap())
            .sum::<f64>()
    };
    let p40 = metric(&[], "passive");
    let m40 = metric(&[], "mr");
    let p60 = metric(&[("speed_kmh", "60")], "passive");
    let m60 = metric(&[("speed_kmh", "60")], "mr");
    // 1: at 40 km/h both complete the course; MR rolls a little less
    assert_eq!(p40["track"]["passed"], true);
    assert_eq!(m40["track"]["passed"], true);
    assert!(roll(&m40) < roll(&p40));
    // 4: the MR advantage grows with speed
    let gain = |p: &Value, m: &Value| (roll(p) - roll(m)) / roll(p);
    assert!(gain(&p60, &m60) > gain(&p40, &m40));
    // 3 is not reproduced with the default steering: no tire lifts at 60 km/h...
    assert_eq!(lost(&p60), 0.0);
    assert_eq!(p60["track"]["passed"], true);
    // ...but with a harder lane change (25 m instead of 34.29 m) the passive car lifts a tire
    // and leaves the course while the MR car keeps contact and passes (docs/model.md §9)
    let hard = [("speed_kmh", "60"), ("lane_change_length", "25")];
    let (p, m) = (metric(&hard, "passive"), metric(&hard, "mr"));
    assert!(
        lost(&p) > 0.0 && p["track"]["passed"] == false,
        "passive: {}",
        p["contact_loss_s"]
    );
    assert!(
        lost(&m) == 0.0 && m["track"]["passed"] == true,
        "mr: {}",
        m["contact_loss_s"]
    );
}

#[test]
fn lift_off_is_located_as_events_under_rk45() {
    let overrides = Overrides {
        sets: vec![
            ("speed_kmh".into(), "60".into()),
            ("lane_change_length".into(), "25".into()),
        ],
        variants: vec![("suspension".into(), "passive".into())],
        method: Some("rk45".into()),
        rtol: Some(1e-6),
        atol: Some(1e-9),
        ..Overrides::default()
    };
    let (_, _, out) = common::run(&common::path("diagrams/dlc.yaml"), &overrides);
    let contact: Vec<_> = out
        .events
        .iter()
        .filter(|e| e.signal == "corner_rl.tire.contact")
        .collect();
    assert!(contact.len() >= 2, "{:?}", out.events);
    assert_eq!(
        (contact[0].direction, contact[1].direction),
        ("falling", "rising")
    );
    let airborne = contact[1].t - contact[0].t;
    assert!(
        (0.05..0.2).contains(&airborne),
        "the rear left is off the ground {airborne} s"
    );
}

#[test]
fn an_acting_event_block_leaves_the_fixed_step_results_and_the_track_report_whole() {
    // a `stop` that never fires makes the rk4 run watch events, so its recordings grow:
    // the track's input history must grow with them, past its first 1024 rows
    let text = std::fs::read_to_string(path(DLC)).unwrap();
    let text = text
        .replacen(
            "blocks:\n",
            "blocks:\n  never: {type: constant, params: {value: 0}}\n  halt: {type: stop}\n",
            1,
        )
        .replacen(
            "connections:\n",
            "connections:\n  - never.out -> halt.in\n",
            1,
        );
    let (_dir, file) = common::temp_diagram("dlc_stop.yaml", &text);
    let mut with_stop = overrides(&[], "passive");
    with_stop.access.libs = vec![common::root()];
    let (model, info) = build(&file, &with_stop).unwrap_or_else(|e| panic!("{e}"));
    let metrics = MetricSet::new(&info, &model).unwrap();
    let recording = Recording {
        log: Vec::new(),
        log_every: 1,
        probes: metrics.probes.clone(),
        max_rows: None,
    };
    let out = simulate(&model, &info.solver, recording, None);
    assert!(out.steps > 1024);
    let (_, plain) = run(&overrides(&[], "passive"));
    let watched = metrics.evaluate(&out, &model);
    assert_eq!(watched["track"], plain["track"]);
    assert_eq!(watched["roll_peak_deg"], plain["roll_peak_deg"]);
}

//! Events: the bouncing ball built from the resettable integrator (impacts against the closed
//! form under rk45 and under rk4 with `zero_crossing: true`), the rows logged around an event,
//! a Zeno run stopped as chattering, and the `stop` and `assert` blocks.

mod common;

use blocksim::diagram::Overrides;
use blocksim::sim::Status;

const G: f64 = 9.81;
const E: f64 = 0.8;
const H0: f64 = 10.0;

/// The first `n` impact times of a ball dropped from `H0` with restitution `E`: the first at
/// √(2·H0/g), then flights of 2·Eᵏ·v₁/g.
fn impacts(n: usize) -> Vec<f64> {
    let t1 = (2.0 * H0 / G).sqrt();
    let v1 = G * t1;
    (0..n)
        .map(|i| {
            t1 + (1..=i)
                .map(|k| 2.0 * E.powi(k as i32) * v1 / G)
                .sum::<f64>()
        })
        .collect()
}

/// The ball diagram with another `solver:` line.
fn ball_with(solver: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let text = std::fs::read_to_string(common::path("diagrams/bouncing_ball.yaml")).unwrap();
    let line = text.lines().find(|l| l.starts_with("solver:")).unwrap();
    common::temp_diagram("ball.yaml", &text.replace(line, solver))
}

fn check_impacts(outcome: &blocksim::sim::Outcome) {
    let exact = impacts(7);
    assert!(outcome.events.len() >= 7, "{:?}", outcome.events);
    for (event, t) in outcome.events.iter().zip(&exact) {
        assert!(
            (event.t - t).abs() < 1e-9,
            "impact at {} instead of {t}",
            event.t
        );
        assert_eq!(
            (event.signal.as_str(), event.direction),
            ("v.reset", "falling")
        );
    }
}

#[test]
fn the_bouncing_ball_meets_its_closed_form_under_rk45() {
    let (_, _, out) = common::run(
        &common::path("diagrams/bouncing_ball.yaml"),
        &Overrides::default(),
    );
    assert_eq!(out.status, Status::Ok);
    check_impacts(&out);
    assert_eq!(out.stats.events, out.events.len() as u64);
}

#[test]
fn the_bouncing_ball_meets_its_closed_form_under_rk4_with_zero_crossing() {
    let (_dir, file) = ball_with("solver: {method: rk4, dt: 0.01, t_end: 10, zero_crossing: true}");
    let (_, _, out) = common::run(&file, &Overrides::default());
    check_impacts(&out);
    // two rows at each event: the velocity just before and just after the reset
    let t = &out.log.t;
    let v = common::series(&out, "v.out");
    let k = t.iter().position(|&x| x == out.events[0].t).unwrap();
    assert_eq!(t[k + 1], t[k]);
    assert!(
        (v[k + 1] + E * v[k]).abs() < 1e-9,
        "{} then {}",
        v[k],
        v[k + 1]
    );
    // back on the grid after the event
    assert!(t.contains(&1.43), "{:?}", &t[k - 2..k + 4]);
}

#[test]
fn without_zero_crossing_a_fixed_step_resets_at_the_step_that_sees_the_crossing() {
    let (_dir, file) = ball_with("solver: {method: rk4, dt: 0.01, t_end: 2}");
    let (_, _, out) = common::run(&file, &Overrides::default());
    assert_eq!(out.events.len(), 1);
    assert_eq!(out.events[0].t, 1.43, "on the grid, not located");
}

#[test]
fn a_zeno_ball_stops_naming_the_block() {
    let (_dir, file) = ball_with("solver: {method: rk45, t_end: 20, rtol: 1e-10, atol: 1e-12}");
    let (_, _, out) = common::run(&file, &Overrides::default());
    assert_eq!(out.status, Status::Failed);
    let f = out.failure.unwrap();
    assert_eq!(f.block, "v");
    assert!(f.message.contains("Zeno"), "{}", f.message);
    // the impacts accumulate at t1 + 2·v1/g·E/(1 − E)
    let t_inf = impacts(1)[0] * (1.0 + 2.0 * E / (1.0 - E));
    assert!(
        (f.t - t_inf).abs() < 1e-6,
        "stopped at {} (accumulation at {t_inf})",
        f.t
    );
    assert!(out.events.len() > 50, "{} impacts first", out.events.len());
}

#[test]
fn more_events_per_second_than_allowed_is_chattering() {
    let (_dir, file) = ball_with(
        "solver: {method: rk45, t_end: 20, rtol: 1e-10, atol: 1e-12, max_events_per_s: 3}",
    );
    let (_, _, out) = common::run(&file, &Overrides::default());
    let f = out.failure.unwrap();
    assert!(
        f.message.contains("more than 3 events in one second"),
        "{}",
        f.message
    );
    // the first impact with three others in the second before it ends the run
    let exact = impacts(40);
    let first = (0..exact.len())
        .find(|&i| exact[..=i].iter().filter(|&&t| t > exact[i] - 1.0).count() > 3)
        .unwrap();
    assert_eq!(out.events.len(), first + 1);
    assert!((f.t - exact[first]).abs() < 1e-9);
}

fn with_condition(kind: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let text = std::fs::read_to_string(common::path("diagrams/bouncing_ball.yaml")).unwrap();
    let condition = if kind == "stop" {
        "if(x < 5, 1, 0)"
    } else {
        "if(x >= 5, 1, 0)"
    };
    let text = text
        .replace(
            "  rebound:",
            &format!(
                "  below: {{type: expr, params: {{inputs: [x], expr: \"{condition}\"}}}}\n  halt: {{type: {kind}, params: {{message: \"below 5 m\"}}}}\n  rebound:"
            ),
        )
        .replace(
            "  - rebound.out -> v.x0\n",
            "  - rebound.out -> v.x0\n  - x.out -> below.x\n  - below.out -> halt.in\n",
        );
    common::temp_diagram("cond.yaml", &text)
}

#[test]
fn stop_ends_the_run_at_the_located_instant() {
    let (_dir, file) = with_condition("stop");
    let (_, _, out) = common::run(&file, &Overrides::default());
    assert_eq!(out.status, Status::Stopped);
    assert_eq!(out.stop_message.as_deref(), Some("below 5 m"));
    let exact = (2.0 * (H0 - 5.0) / G).sqrt();
    assert!(
        (out.t_reached - exact).abs() < 1e-9,
        "{} vs {exact}",
        out.t_reached
    );
    assert_eq!(*out.log.t.last().unwrap(), out.t_reached);
}

#[test]
fn assert_fails_the_run_with_its_message() {
    let (_dir, file) = with_condition("assert");
    let (_, _, out) = common::run(&file, &Overrides::default());
    assert_eq!(out.status, Status::Failed);
    let f = out.failure.unwrap();
    assert_eq!(f.block, "halt");
    assert!(f.message.contains("below 5 m"), "{}", f.message);
    let exact = (2.0 * (H0 - 5.0) / G).sqrt();
    assert!((f.t - exact).abs() < 1e-9);
}

#[test]
fn variable_steps_land_on_every_sample_hit() {
    let text = "blocksim: 1\nname: sampled\nsolver: {method: rk45, t_end: 1}\nblocks:\n  c: {type: clock}\n  h: {type: zoh, params: {sample_time: 0.025, offset: 0.01}}\nconnections:\n  - c.out -> h.in\n";
    let (_dir, file) = common::temp_diagram("sampled.yaml", text);
    let (_, _, out) = common::run(&file, &Overrides::default());
    let t = &out.log.t;
    let held = common::series(&out, "h.out");
    for k in 0..39 {
        let hit = 0.01 + k as f64 * 0.025;
        let i = t
            .iter()
            .position(|&x| (x - hit).abs() < 1e-12)
            .unwrap_or_else(|| panic!("no step ends on the hit at {hit}"));
        assert!(
            (held[i] - hit).abs() < 1e-12,
            "the sample at {hit} is {}",
            held[i]
        );
    }
    assert_eq!(held[0], 0.0, "x0 before the first hit");
}

#[test]
fn output_dt_logs_a_regular_grid_plus_the_event_rows() {
    let (_dir, file) =
        ball_with("solver: {method: rk45, t_end: 10, rtol: 1e-10, atol: 1e-12, output_dt: 0.1}");
    let (_, _, out) = common::run(&file, &Overrides::default());
    let t = &out.log.t;
    let x = common::series(&out, "x.out");
    let grid: Vec<usize> = (0..t.len())
        .filter(|&i| !out.events.iter().any(|e| e.t == t[i]))
        .collect();
    assert_eq!(grid.len(), 101, "0, 0.1, …, 10");
    for (k, &i) in grid.iter().enumerate() {
        assert!((t[i] - 0.1 * k as f64).abs() < 1e-9, "row {i} at {}", t[i]);
    }
    assert_eq!(t.len(), 101 + 2 * out.events.len(), "two rows per event");
    // before the first impact the height is the closed form, read from the interpolant
    for &i in grid.iter().take(14) {
        let exact = H0 - 0.5 * G * t[i] * t[i];
        assert!(
            (x[i] - exact).abs() < 1e-9,
            "x({}) = {} vs {exact}",
            t[i],
            x[i]
        );
    }
}

#[test]
fn a_saturation_limit_is_located_as_a_kink() {
    let text = "blocksim: 1\nname: kinks\nsolver: {method: rk45, t_end: 1, rtol: 1e-8, atol: 1e-10}\nblocks:\n  s: {type: sine, params: {frequency: 1}}\n  sat: {type: saturation, params: {lower: -0.5, upper: 0.5}}\n  x: {type: integrator}\nconnections:\n  - s.out -> sat.in\n  - sat.out -> x.in\n";
    let (_dir, file) = common::temp_diagram("kinks.yaml", text);
    let (_, _, out) = common::run(&file, &Overrides::default());
    // sin(2πt) = ±0.5 at t = 1/12, 5/12, 7/12, 11/12
    let exact = [1.0 / 12.0, 5.0 / 12.0, 7.0 / 12.0, 11.0 / 12.0];
    let times: Vec<f64> = out.events.iter().map(|e| e.t).collect();
    assert_eq!(times.len(), 4, "{:?}", out.events);
    for (t, e) in times.iter().zip(exact) {
        assert!((t - e).abs() < 1e-9, "kink at {t} instead of {e}");
    }
    assert!(out.events.iter().all(|e| e.signal == "sat.kink"));
    // ∫ sat(sin 2πt) over a period is zero
    assert!(out.x[0].abs() < 1e-7, "{}", out.x[0]);
}

#[test]
fn a_switch_threshold_is_located_where_it_drives_a_state_and_left_alone_where_it_is_only_logged() {
    let text = "blocksim: 1\nname: limits\nsolver: {method: rk45, t_end: 1}\nblocks:\n  one: {type: constant, params: {value: 1}}\n  x: {type: integrator}\n  c: {type: clock}\n  sw: {type: switch, params: {threshold: 0.25}}\n  y: {type: integrator}\nconnections:\n  - one.out -> x.in\n  - one.out -> sw.in1\n  - c.out -> sw.in2\n  - x.out -> sw.in3\n  - sw.out -> y.in\n";
    let (_dir, file) = common::temp_diagram("switch.yaml", text);
    let (_, _, out) = common::run(&file, &Overrides::default());
    assert_eq!(out.events.len(), 1, "{:?}", out.events);
    assert_eq!(out.events[0].signal, "sw.switch");
    assert!(
        (out.events[0].t - 0.25).abs() < 1e-11,
        "{}",
        out.events[0].t
    );
    // y = ∫ x dt = t²/2 until 0.25, then + (t − 0.25)
    let y = out.x[1];
    assert!((y - (0.25f64.powi(2) / 2.0 + 0.75)).abs() < 1e-9, "{y}");
    // the same switch feeding only the log: no event, its output still exact at every row
    let logged_only = text
        .replace("  - sw.out -> y.in\n", "")
        .replace("  y: {type: integrator}\n", "");
    let (_dir, file) = common::temp_diagram("switch.yaml", &logged_only);
    let (_, _, out) = common::run(&file, &Overrides::default());
    assert!(out.events.is_empty(), "{:?}", out.events);
    let sw = common::series(&out, "sw.out");
    for (t, v) in out.log.t.iter().zip(&sw) {
        let exact = if *t >= 0.25 { 1.0 } else { *t };
        assert!((v - exact).abs() < 1e-12, "at {t}: {v}");
    }
}

/// An integrator of cos t limited to [−0.5, 0.5] from 0: it reaches the upper limit at π/6
/// (sin t = 0.5), is held there until the input turns negative at π/2, falls as
/// 0.5 + sin t − 1 to the lower limit at π, is held until 3π/2, and rises as sin t + 0.5 to
/// the upper limit again at 2π.
fn limited_integrator(solver: &str) -> blocksim::sim::Outcome {
    let text = format!(
        "blocksim: 1\nname: limits\nsolver: {solver}\nblocks:\n  u: {{type: sine, params: {{frequency: 0.15915494309189535, phase: 1.5707963267948966}}}}\n  x: {{type: integrator, params: {{lower: -0.5, upper: 0.5}}}}\nconnections:\n  - u.out -> x.in\n"
    );
    let (_dir, file) = common::temp_diagram("limits.yaml", &text);
    common::run(&file, &Overrides::default()).2
}

#[test]
fn an_integrators_limits_are_entered_and_left_at_the_located_instants() {
    use std::f64::consts::PI;
    let expected = [
        (PI / 6.0, "x.upper", "rising"),
        (PI / 2.0, "x.upper", "falling"),
        (PI, "x.lower", "falling"),
        (1.5 * PI, "x.lower", "rising"),
        (2.0 * PI, "x.upper", "rising"),
    ];
    for (solver, tolerance) in [
        ("{method: rk45, t_end: 7, rtol: 1e-8, atol: 1e-10}", 1e-8),
        ("{method: radau5, t_end: 7, rtol: 1e-8, atol: 1e-10}", 1e-8),
        ("{method: rk45, t_end: 7}", 1e-6),
        (
            "{method: rk4, dt: 0.01, t_end: 7, zero_crossing: true}",
            1e-8,
        ),
    ] {
        let out = limited_integrator(solver);
        assert_eq!(out.status, Status::Ok, "{solver}");
        let found: Vec<_> = out
            .events
            .iter()
            .map(|e| (e.t, e.signal.as_str(), e.direction))
            .collect();
        assert_eq!(found.len(), expected.len(), "{solver}: {found:?}");
        for (got, want) in found.iter().zip(&expected) {
            println!(
                "{solver}: {} at {:.12} (exact {:.12})",
                got.1, got.0, want.0
            );
            assert_eq!((got.1, got.2), (want.1, want.2), "{solver}");
            assert!(
                (got.0 - want.0).abs() < tolerance,
                "{solver}: {} at {} instead of {}",
                got.1,
                got.0,
                want.0
            );
        }
        // held: the output is the limit itself on every row between entering and leaving
        let y = common::series(&out, "x.out");
        for (ti, yi) in out.log.t.iter().zip(&y) {
            if *ti > PI / 6.0 + 1e-6 && *ti < PI / 2.0 - 1e-6 {
                assert_eq!(*yi, 0.5, "{solver}: at t = {ti}");
            }
        }
        assert_eq!(*y.last().unwrap(), 0.5, "{solver}");
    }
}

#[test]
fn the_periodic_waves_breakpoints_make_their_integrals_exact() {
    let (_, _, out) = common::run(
        &common::path("diagrams/signal_generators.yaml"),
        &Overrides::default(),
    );
    assert_eq!(out.status, Status::Ok);
    // ∫ square (±1 every half second): 0.5 at each half-integer t, back to 0 at each integer
    let t = &out.log.t;
    let x = common::series(&out, "x_square.out");
    for (ti, xi) in t.iter().zip(&x) {
        let s = ti.fract();
        let exact = if s <= 0.5 { s } else { 1.0 - s };
        assert!(
            (xi - exact).abs() < 1e-9,
            "∫ square at {ti}: {xi} vs {exact}"
        );
    }
    // a sawtooth and a triangle have zero mean over whole periods (2 s)
    assert!(
        out.x[1].abs() < 1e-9 && out.x[2].abs() < 1e-9,
        "{:?}",
        out.x
    );
    // every switch of the square wave and corner of the triangle is a step end
    for k in 1..8 {
        let at = k as f64 * 0.5;
        assert!(
            t.iter().any(|ti| (ti - at).abs() < 1e-12),
            "no step ends at {at}"
        );
    }
}

#[test]
fn the_thermostats_relay_switches_at_its_thresholds_with_the_closed_form_periods() {
    let (_, _, out) = common::run(
        &common::path("diagrams/thermostat.yaml"),
        &Overrides::default(),
    );
    assert_eq!(out.status, Status::Ok);
    let tau: f64 = 1000.0;
    // from 15 °C heating toward 30 °C until 20.5 °C, then cooling toward 5 °C until 19.5 °C, …
    let first = tau * (15.0f64 / 9.5).ln();
    let (heating, cooling) = (tau * (10.5f64 / 9.5).ln(), tau * (15.5f64 / 14.5).ln());
    let t: Vec<f64> = out.events.iter().map(|e| e.t).collect();
    assert!(t.len() > 20, "{:?}", out.events);
    assert!((t[0] - first).abs() < 1e-7, "{}", t[0]);
    for (k, pair) in t.windows(2).enumerate() {
        let want = if k % 2 == 0 { cooling } else { heating };
        assert!(
            (pair[1] - pair[0] - want).abs() < 1e-7,
            "phase {k}: {}",
            pair[1] - pair[0]
        );
    }
    assert!(out.events.iter().all(|e| e.signal == "heater.switch"));
    // the room's temperature at each switch is the threshold
    let room = common::series(&out, "room.out");
    for (ti, temp) in out.log.t.iter().zip(&room) {
        if t.iter().any(|te| te == ti) {
            assert!(
                (temp - 20.5).abs() < 1e-7 || (temp - 19.5).abs() < 1e-7,
                "{temp} at {ti}"
            );
        }
    }
}

#[test]
fn a_coulomb_slide_ends_at_the_closed_form_instant_where_the_sign_model_turns_zeno() {
    // m v' = −F_c·sign(v), v(0) = 1 m/s, F_c = 2 N, m = 1 kg: v = 1 − 2t until 0.5 s; there
    // the sign model cannot stick, and the run stops naming the friction block
    let text = "blocksim: 1\nname: slide\nsolver: {method: rk45, t_end: 1}\nblocks:\n  v: {type: integrator, params: {x0: 1.0}}\n  friction: {type: coulomb_viscous_friction, params: {offset: 2.0}}\n  decel: {type: gain, params: {k: -1}}\nconnections:\n  - v.out -> friction.in\n  - friction.out -> decel.in\n  - decel.out -> v.in\n";
    let (_dir, file) = common::temp_diagram("slide.yaml", text);
    let (_, _, out) = common::run(&file, &Overrides::default());
    assert_eq!(out.events[0].signal, "friction.kink");
    assert!((out.events[0].t - 0.5).abs() < 1e-12, "{}", out.events[0].t);
    assert_eq!(out.status, Status::Failed);
    let f = out.failure.unwrap();
    assert_eq!(f.block, "friction");
    assert!(f.message.contains("Zeno"), "{}", f.message);
    assert!((f.t - 0.5).abs() < 1e-9, "{}", f.t);
}

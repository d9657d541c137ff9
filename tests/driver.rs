//! `driver_preview` on a kinematic bicycle (rear-axle reference): the offset step and the
//! circle against the linear analysis of pure pursuit in docs/model.md (ζ = 1/√2, so a 4.3 %
//! overshoot; no steady-state error on a line or a circle), and stability on the ISO 3888-1
//! path of the lane change from 20 to 150 km/h.

mod common;

/// A kinematic bicycle of wheelbase `l` at speed `u` (its reference point the rear axle) steered
/// by the driver along `path`.
fn bicycle(u: f64, path_x: &[f64], path_y: &[f64], y0: f64, t_end: f64) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    [
        "blocksim: 1".to_string(),
        "name: bicycle".into(),
        format!("solver: {{method: rk4, dt: 0.005, t_end: {t_end}}}"),
        "parameters:".into(),
        format!("  u: {u}"),
        "  l: 2.5".into(),
        "blocks:".into(),
        format!(
            "  driver: {{type: driver_preview, params: {{course: path, path_x: [{}], path_y: [{}], preview_time: 1.0, min_preview: 1.0, wheelbase: l, rear_axle: 0, lag: 0.005, rate_limit: 100, max_angle: 0.6}}}}",
            list(path_x),
            list(path_y)
        ),
        "  speed: {type: constant, params: {value: u}}".into(),
        "  kin: {type: expr, params: {inputs: [psi, delta], expr: [\"u*cos(psi)\", \"u*sin(psi)\", \"u*tan(delta)/l\"]}}".into(),
        "  rates: {type: demux, params: {widths: [1, 1, 1]}}".into(),
        "  x: {type: integrator}".into(),
        format!("  y: {{type: integrator, params: {{x0: {y0}}}}}"),
        "  psi: {type: integrator}".into(),
        "  pos: {type: mux, params: {widths: [1, 1]}}".into(),
        "connections:".into(),
        "  - kin.out -> rates.in".into(),
        "  - rates.out1 -> x.in".into(),
        "  - rates.out2 -> y.in".into(),
        "  - rates.out3 -> psi.in".into(),
        "  - x.out -> pos.in1".into(),
        "  - y.out -> pos.in2".into(),
        "  - pos.out -> driver.position".into(),
        "  - psi.out -> driver.yaw".into(),
        "  - speed.out -> driver.speed".into(),
        "  - psi.out -> kin.psi".into(),
        "  - driver.delta -> kin.delta".into(),
    ]
    .join("\n")
}

#[test]
fn an_offset_step_overshoots_as_the_linear_analysis_says_and_settles_on_the_line() {
    // the path is the line y = 0.2 m; the car starts on y = 0, heading along it
    let u = 20.0;
    let yaml = bicycle(u, &[-50.0, 5000.0], &[0.2, 0.2], 0.0, 12.0);
    let (_dir, path) = common::temp_diagram("bicycle.yaml", &yaml);
    let (_, _, outcome) = common::run(&path, &Default::default());
    let y = common::series(&outcome, "y.out");
    let peak = y.iter().cloned().fold(f64::MIN, f64::max);
    let overshoot = (peak - 0.2) / 0.2;
    // ζ = 1/√2: exp(−π) = 4.32 %; the lag and the finite step move it a little
    let predicted = (-std::f64::consts::PI).exp();
    eprintln!("offset step: overshoot {overshoot:.5}, predicted {predicted:.5}");
    assert!(
        (overshoot - predicted).abs() < 0.006,
        "overshoot {overshoot:.4} against {predicted:.4}"
    );
    let last = *y.last().unwrap();
    assert!(
        (last - 0.2).abs() < 1e-5,
        "steady-state error {}",
        last - 0.2
    );
}

#[test]
fn a_circle_is_followed_without_steady_state_error() {
    let (u, r) = (10.0, 60.0);
    let angles: Vec<f64> = (0..=144).map(|k| k as f64 * 5f64.to_radians()).collect();
    let xs: Vec<f64> = angles.iter().map(|a| r * a.sin()).collect();
    let ys: Vec<f64> = angles.iter().map(|a| r * (1.0 - a.cos())).collect();
    // two laps take 2·2π·60/10 = 75 s; judge the second half of the run
    let yaml = bicycle(u, &xs, &ys, 0.0, 60.0);
    let (_dir, path) = common::temp_diagram("circle.yaml", &yaml);
    let (_, _, outcome) = common::run(&path, &Default::default());
    let (x, y) = (
        common::series(&outcome, "x.out"),
        common::series(&outcome, "y.out"),
    );
    let n = x.len();
    let worst = (n / 2..n)
        .map(|k| (x[k].hypot(y[k] - r) - r).abs())
        .fold(0.0, f64::max);
    eprintln!("circle: largest radial error over the second half {worst:.2e} m");
    // the spline's chords and the lag leave millimetres
    assert!(worst < 0.01, "radial error up to {worst} m");
}

#[test]
fn the_preview_driver_is_stable_on_the_lane_change_from_20_to_150_kmh() {
    let path = common::path("diagrams/dlc.yaml");
    for speed in ["20", "60", "100", "150"] {
        let overrides = blocksim::diagram::Overrides {
            sets: vec![("speed_kmh".into(), speed.into())],
            variants: vec![("driver".into(), "preview".into())],
            ..Default::default()
        };
        let (_, info, outcome) = common::run(&path, &overrides);
        let entry = info.parameters["entry_x"];
        let exit_centre = info.parameters["lane_offset"] - info.parameters["exit_offset"];
        let (x, y) = (
            common::series(&outcome, "chassis.position[0]"),
            common::series(&outcome, "chassis.position[1]"),
        );
        // from the exit lane on, the deviation from its centre line must not grow: the largest
        // in the last third of that stretch is below the largest in its first third
        let tail: Vec<f64> = x
            .iter()
            .zip(&y)
            .filter(|(x, _)| **x >= entry + 95.0)
            .map(|(_, y)| (y - exit_centre).abs())
            .collect();
        let third = tail.len() / 3;
        assert!(
            third > 10,
            "{speed} km/h: the run ends before the exit lane"
        );
        let peak = |part: &[f64]| part.iter().cloned().fold(0.0, f64::max);
        let (first, last) = (peak(&tail[..third]), peak(&tail[2 * third..]));
        eprintln!("{speed} km/h: exit-lane deviation {first:.3} m → {last:.3} m");
        assert!(
            last < first.max(0.02),
            "{speed} km/h: the deviation grows from {first} to {last} m"
        );
        assert!(
            y.iter().all(|v| v.is_finite() && v.abs() < 20.0),
            "{speed} km/h"
        );
    }
}

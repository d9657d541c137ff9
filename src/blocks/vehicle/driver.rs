//! `driver_preview`: a closed-loop path-following driver, pure pursuit (Coulter 1992) with a
//! preview time, a first-order neuromuscular lag and a steer-rate limit.

use crate::blocks::params::typed::Positive;
use crate::blocks::params::{BuildError, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{Block, BlockSpec, Context, Fault, Feedthrough, Outputs, PortSpec};

use super::Finite;
use super::course::{Layout, Path};

crate::param_choice! {
    /// The path a driver follows.
    pub enum Course {
        /// The ISO 3888-1 double lane change's lane centres.
        Iso3888_1 = "iso3888_1",
        /// The ISO 3888-2 obstacle avoidance's lane centres.
        Iso3888_2 = "iso3888_2",
        /// A smooth curve through `path_x`, `path_y`.
        Path = "path",
    }
}

crate::block_params! {
    /// The parameters of `driver_preview`.
    pub struct DriverParams {
        course: Course = iso3888_1, "", "the path: the ISO 3888-1 or ISO 3888-2 lane centres, or a curve through path_x, path_y";
        entry_x: Finite = 0.0, "m", "inertial x of the course's entry (as the track's) [A]";
        vehicle_width: Positive = 1.9, "m", "overall vehicle width b, which sets the lanes (as the track's) [A]";
        offset: Finite = 3.5, "m", "ISO 3888-1: lane 3's centre from lane 1's, to the left (as the track's) [A]";
        path_x: Option<Vec<f64>>, "m", "inertial x of the path's points (course: path)";
        path_y: Option<Vec<f64>>, "m", "inertial y of the path's points (course: path)";
        preview_time: Positive = 1.0, "s", "look-ahead time T_p: the goal point is u·T_p ahead along the path [A: a typical human preview, 0.5–2 s]";
        min_preview: Positive = 5.0, "m", "the shortest look-ahead distance (at low speed) [A]";
        wheelbase: Positive = 3.537, "m", "wheelbase l of the pure-pursuit law [P]";
        rear_axle: Finite = 1.885, "m", "CG to rear axle: pure pursuit steers the rear axle's point onto the arc through the goal [P: a2]";
        lag: Positive = 0.1, "s", "neuromuscular time constant τ_n of the steering [A: the order McRuer's crossover models give]";
        rate_limit: Positive = 0.8, "rad/s", "the fastest road-wheel steer rate [A: 800°/s at the handwheel over a ratio of 18]";
        max_angle: Positive = 0.6, "rad", "the largest road-wheel angle commanded [A]";
    }
}

/// `driver_preview`: closed-loop steering along a path.
pub const DRIVER_PREVIEW: BlockType = BlockType {
    name: "driver_preview",
    family: Family::Vehicle,
    summary: "path-following driver: pure pursuit with preview time, neuromuscular lag and steer-rate limit; road-wheel angle delta (rad)",
    doc: "The goal point G lies L = max(u·T_p, min_preview) ahead along the path, from the path \
point nearest to the rear axle R = CG − rear_axle·(cos ψ, sin ψ). With α the angle of G − R from \
the heading and L_d = |G − R|, pure pursuit (Coulter 1992) commands the road-wheel angle of the \
arc through R tangent to the heading and through G: δ_c = atan(2 l sin α / L_d), clipped to \
±max_angle. The steering follows through a first-order lag with a rate limit: \
δ' = clamp((δ_c − δ)/lag, ±rate_limit), δ(0) = 0; the output is δ (no direct feedthrough). \
Linearised about a straight path with the kinematic bicycle (small angles, lag → 0) the lateral \
error obeys e'' + (2u/L) e' + (2u²/L²) e = 0: ζ = 1/√2 and ω_n = √2·u/L at every speed, a 4.3 % \
overshoot after an offset step, and no steady-state error on a straight line or (rear-axle \
reference, kinematic) on a circle; docs/model.md derives it. course: iso3888_1 and iso3888_2 build \
the lane centres of the track's layout (`iso3888_track`), held in lanes 1, 3 and 5 and joined \
across sections 2 and 4 by quintics of zero slope and curvature at their ends; course: path a \
Catmull–Rom spline through (path_x, path_y). Both \
run on straight for 200 m past their end.",
    params: DriverParams::SPECS,
    build: build_driver,
};

/// How far a path runs on straight past its end (m), so the goal point always exists.
const RUN_OUT: f64 = 200.0;

/// The driver (see [`DRIVER_PREVIEW`]). Continuous state: the road-wheel angle δ.
#[derive(Debug)]
pub struct PreviewDriver {
    path: Path,
    preview_time: f64,
    min_preview: f64,
    wheelbase: f64,
    rear_axle: f64,
    lag: f64,
    rate_limit: f64,
    max_angle: f64,
}

fn build_driver(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let q = DriverParams::read(p)?;
    let path = match q.course {
        Course::Iso3888_1 => Path::course(
            &Layout::iso3888_1(q.vehicle_width.0, q.offset.0),
            q.entry_x.0,
            RUN_OUT,
        ),
        Course::Iso3888_2 => {
            Path::course(&Layout::iso3888_2(q.vehicle_width.0), q.entry_x.0, RUN_OUT)
        }
        Course::Path => {
            let (Some(x), Some(y)) = (q.path_x, q.path_y) else {
                return Err(BuildError::param(
                    "course",
                    "`course: path` needs `path_x` and `path_y`",
                ));
            };
            if x.len() != y.len() {
                return Err(BuildError::param(
                    "path_y",
                    format!(
                        "`path_y` has {} points, `path_x` {}: give one y per x",
                        y.len(),
                        x.len()
                    ),
                ));
            }
            let points: Vec<[f64; 2]> = x.iter().zip(&y).map(|(&x, &y)| [x, y]).collect();
            Path::through(&points, RUN_OUT).map_err(|m| BuildError::param("path_x", m))?
        }
    };
    Ok(Box::new(PreviewDriver {
        path,
        preview_time: q.preview_time.0,
        min_preview: q.min_preview.0,
        wheelbase: q.wheelbase.0,
        rear_axle: q.rear_axle.0,
        lag: q.lag.0,
        rate_limit: q.rate_limit.0,
        max_angle: q.max_angle.0,
    }))
}

impl PreviewDriver {
    /// The commanded road-wheel angle δ_c at CG position (x, y), yaw ψ and speed u.
    pub fn command(&self, x: f64, y: f64, yaw: f64, speed: f64) -> f64 {
        let (sin, cos) = yaw.sin_cos();
        let rear = [x - self.rear_axle * cos, y - self.rear_axle * sin];
        let ahead = (speed.abs() * self.preview_time).max(self.min_preview);
        let goal = self.path.at(self.path.station(rear) + ahead);
        let (dx, dy) = (goal[0] - rear[0], goal[1] - rear[1]);
        let lateral = -sin * dx + cos * dy;
        let distance = dx.hypot(dy).max(1e-9);
        let sin_alpha = lateral / distance;
        (2.0 * self.wheelbase * sin_alpha / distance)
            .atan()
            .clamp(-self.max_angle, self.max_angle)
    }
}

impl Block for PreviewDriver {
    /// Its path keeps where the last lookup found the vehicle, where the next one starts
    /// searching (a run's; `Path::station`).
    fn holds_run_state(&self) -> bool {
        true
    }

    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![
                PortSpec::inherit(
                    "position",
                    "m",
                    "CG position, inertial (x, y[, z]: z unused)",
                ),
                PortSpec::scalar("yaw", "rad", "yaw angle ψ"),
                PortSpec::scalar("speed", "m/s", "forward speed u"),
            ],
            outputs: vec![PortSpec::scalar("delta", "rad", "road-wheel steer angle δ")],
            n_states: 1,
            n_discrete: 0,
            feedthrough: Feedthrough::None,
        }
    }

    fn check_widths(&self, input_widths: &[usize]) -> Result<(), String> {
        match input_widths.first() {
            Some(&w) if w >= 2 => Ok(()),
            Some(&w) => Err(format!(
                "`position` has width {w}; it needs x and y (width 2 or 3)"
            )),
            None => Ok(()),
        }
    }

    fn initial_state(&self, x0: &mut [f64], _xd0: &mut [f64]) {
        x0[0] = 0.0;
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, ctx.x[0]);
        Ok(())
    }

    fn derivatives(&self, ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        let position = ctx.u.port(0);
        let command = self.command(position[0], position[1], ctx.u.scalar(1), ctx.u.scalar(2));
        dx[0] = ((command - ctx.x[0]) / self.lag).clamp(-self.rate_limit, self.rate_limit);
        Ok(())
    }
}

//! The ISO 3888-1 double-lane-change track: a sink that checks the vehicle's footprint
//! against the cone lines of the three gated sections after the run.

use serde_json::{Value, json};

use crate::blocks::params::typed::{NonNegative, Positive};
use crate::blocks::params::{BuildError, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{
    Block, BlockSpec, ConeGate, Context, CourseDrawing, Fault, Feedthrough, History, Outputs,
    PortSpec,
};

use super::Finite;
use super::course::Layout;

crate::param_choice! {
    /// Which ISO 3888 course the track lays out.
    pub enum TrackCourse {
        /// Part 1, the double lane change.
        Iso3888_1 = "iso3888_1",
        /// Part 2, obstacle avoidance.
        Iso3888_2 = "iso3888_2",
    }
}

crate::block_params! {
    /// The parameters of `iso3888_track`.
    pub struct Iso3888TrackParams {
        entry_x: Finite, example 10, "m", "inertial x of the start of section 1 [A]";
        course: TrackCourse = iso3888_1, "", "the course: iso3888_1 (double lane change) or iso3888_2 (obstacle avoidance; `offset` and `boundaries` then do not apply) [S]";
        vehicle_width: Positive = 1.9, "m", "overall vehicle width b, also sets the lane widths [A]";
        offset: Finite = 3.5, "m", "lateral offset of lane 3's centre from lane 1's (to the left) [A; Chrono reads it edge to edge]";
        overhang_front: NonNegative = 0.8, "m", "body overhang ahead of the front axle [A]";
        overhang_rear: NonNegative = 0.9, "m", "body overhang behind the rear axle [A]";
        a1: Positive = 1.652, "m", "CG to front axle, as in chassis_6dof [P]";
        a2: Positive = 1.885, "m", "CG to rear axle, as in chassis_6dof [P]";
        boundaries: Vec<f64> = [0, 15, 45, 70, 95, 125], "m", "section boundaries from the entry: start of 1, 2, 3, 4, 5 and end of 5 [S, ISO 3888-1]";
    }
}

/// `iso3888_track`: pass/fail and cone margins of the double lane change.
pub const ISO3888_TRACK: BlockType = BlockType {
    name: "iso3888_track",
    family: Family::Vehicle,
    summary: "ISO 3888-1 double-lane-change (or ISO 3888-2 obstacle-avoidance) check: per-gate cone margins and pass/fail, reported after the run",
    doc: "Sections along inertial x from entry_x (boundaries, default 0, 15, 45, 70, 95, 125 m):\n\
  1 entry   lane width 1.1 b + 0.25, centre y = 0\n\
  2         free\n\
  3 offset  lane width 1.2 b + 0.25, centre y = offset (centre to centre)\n\
  4         free\n\
  5 exit    lane width 1.3 b + 0.25, centre y = (w5 − w1)/2 (right edges of lanes 1 and 5 aligned)\n\
with b = vehicle_width. course: iso3888_2 lays out ISO 3888-2 instead (obstacle avoidance, \
61 m): sections of 12, 13.5, 11, 12.5 and 12 m; lane 1 1.1 b + 0.25 wide at 0, lane 3 b + 1 wide \
with its right edge 1 m left of lane 1's left edge, lane 5 3 m wide with its right edge in line \
with lane 1's [S: ISO 3888-2:2011 as Project Chrono encodes it]. The footprint is the rectangle from −(a2 + overhang_rear) to \
a1 + overhang_front along the body x axis, vehicle_width wide, turned by the yaw only and placed \
at the CG (x, y). At each recorded sample and for each gate, the footprint is clipped to the \
gate's strip x_start ≤ x ≤ x_end; the clipped polygon's y range gives the margins \
y_left − y_max and y_min − y_right (m, positive = inside). Samples where the footprint misses a \
gate do not count for it. The report holds, per gate, the smallest margins over the run and \
whether a cone line was crossed (margin < 0); `cones_hit` counts the crossed (gate, side) \
edges; `passed` needs every gate completed (the footprint wholly past its end at some sample) \
and none crossed; a gate never reached has margin null. The gate geometry is included for plots.",
    params: Iso3888TrackParams::SPECS,
    build: build_iso3888_track,
};

/// One gated section: where its cone lines are, in inertial coordinates (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// Section number on the track: 1 (entry), 3 (offset) or 5 (exit).
    pub section: u8,
    /// Inertial x where the section starts.
    pub x_start: f64,
    /// Inertial x where it ends.
    pub x_end: f64,
    /// Inertial y of the left cone line.
    pub y_left: f64,
    /// Inertial y of the right cone line.
    pub y_right: f64,
}

/// The track and the vehicle footprint it checks (see [`ISO3888_TRACK`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Iso3888Track {
    gates: [Gate; 3],
    front: f64,
    rear: f64,
    half_width: f64,
}

/// A convex polygon of at most 8 vertices, on the stack.
#[derive(Clone, Copy)]
struct Polygon {
    points: [[f64; 2]; 8],
    len: usize,
}

impl Polygon {
    fn push(&mut self, p: [f64; 2]) {
        if self.len < self.points.len() {
            self.points[self.len] = p;
            self.len += 1;
        }
    }

    /// The part where `inside(p) ≥ 0`, `inside` affine (Sutherland–Hodgman, one edge).
    fn clip(&self, inside: impl Fn([f64; 2]) -> f64) -> Polygon {
        let mut out = Polygon {
            points: [[0.0; 2]; 8],
            len: 0,
        };
        for i in 0..self.len {
            let (p, q) = (self.points[i], self.points[(i + 1) % self.len]);
            let (dp, dq) = (inside(p), inside(q));
            if dp >= 0.0 {
                out.push(p);
            }
            if (dp >= 0.0) != (dq >= 0.0) {
                let s = dp / (dp - dq);
                out.push([p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])]);
            }
        }
        out
    }
}

/// Per gate, what the run did to it.
#[derive(Debug, Clone, Copy)]
struct GateRecord {
    reached: bool,
    completed: bool,
    /// Smallest margin to the left and right lines and when it occurred.
    left: (f64, f64),
    right: (f64, f64),
}

impl Iso3888Track {
    /// The track from the parameters `iso3888_track` takes.
    pub fn new(q: Iso3888TrackParams) -> Result<Self, BuildError> {
        let Iso3888TrackParams {
            entry_x: Finite(entry),
            course,
            vehicle_width: Positive(b),
            offset: Finite(offset),
            overhang_front: NonNegative(overhang_front),
            overhang_rear: NonNegative(overhang_rear),
            a1: Positive(a1),
            a2: Positive(a2),
            boundaries: bounds,
        } = q;
        if bounds.len() != 6
            || bounds.iter().any(|x| !x.is_finite())
            || bounds.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(BuildError::param(
                "boundaries",
                format!(
                    "`boundaries` must be 6 increasing numbers (starts of sections 1–5 and the end of 5), found {bounds:?}"
                ),
            ));
        }
        let layout = match course {
            TrackCourse::Iso3888_1 => Layout {
                bounds: [
                    bounds[0], bounds[1], bounds[2], bounds[3], bounds[4], bounds[5],
                ],
                ..Layout::iso3888_1(b, offset)
            },
            TrackCourse::Iso3888_2 => Layout::iso3888_2(b),
        };
        let gate = |section: u8, lane: usize| Gate {
            section,
            x_start: entry + layout.bounds[2 * lane],
            x_end: entry + layout.bounds[2 * lane + 1],
            y_left: layout.centres[lane] + layout.widths[lane] / 2.0,
            y_right: layout.centres[lane] - layout.widths[lane] / 2.0,
        };
        Ok(Self {
            gates: [gate(1, 0), gate(3, 1), gate(5, 2)],
            front: a1 + overhang_front,
            rear: a2 + overhang_rear,
            half_width: b / 2.0,
        })
    }

    /// The three gates (sections 1, 3 and 5), for tests and plots.
    pub fn gates(&self) -> [Gate; 3] {
        self.gates
    }

    /// The footprint's corners (inertial x, y) with the CG at (`x`, `y`) and heading `yaw`.
    pub fn footprint(&self, x: f64, y: f64, yaw: f64) -> [[f64; 2]; 4] {
        let (s, c) = yaw.sin_cos();
        let (f, r, w) = (self.front, self.rear, self.half_width);
        [[f, w], [-r, w], [-r, -w], [f, -w]]
            .map(|[bx, by]| [x + c * bx - s * by, y + s * bx + c * by])
    }

    /// The (y_min, y_max) of the footprint's part inside the gate's strip, or `None` when the
    /// footprint misses the strip.
    fn lateral_extent(corners: &[[f64; 2]; 4], gate: &Gate) -> Option<(f64, f64)> {
        let mut quad = Polygon {
            points: [[0.0; 2]; 8],
            len: 4,
        };
        quad.points[..4].copy_from_slice(corners);
        let strip = quad
            .clip(|p| p[0] - gate.x_start)
            .clip(|p| gate.x_end - p[0]);
        let ys = strip.points[..strip.len].iter().map(|p| p[1]);
        (strip.len > 0).then(|| {
            ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(y), hi.max(y))
            })
        })
    }

    /// What a run given as samples (t, CG (x, y), yaw) did to each gate, and the CG's last x.
    fn records(&self, samples: impl Iterator<Item = Sample>) -> ([GateRecord; 3], f64) {
        let mut records = [GateRecord {
            reached: false,
            completed: false,
            left: (f64::INFINITY, f64::NAN),
            right: (f64::INFINITY, f64::NAN),
        }; 3];
        let mut last_x = f64::NAN;
        let reach = self.front.max(self.rear).hypot(self.half_width);
        for (t, [x, y], yaw) in samples {
            last_x = x;
            // every gate wholly ahead of or behind the footprint, with room for the corners'
            // rounding: what the footprint would find is known without it
            let room = reach + 1e-6 * (1.0 + x.abs());
            let ahead = |g: &Gate| x + room < g.x_start;
            let behind = |g: &Gate| x - room > g.x_end;
            if self.gates.iter().all(|g| ahead(g) || behind(g)) {
                for (gate, record) in self.gates.iter().zip(records.iter_mut()) {
                    record.completed |= behind(gate);
                }
                continue;
            }
            let corners = self.footprint(x, y, yaw);
            let rear_x = corners.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
            let front_x = corners
                .iter()
                .map(|p| p[0])
                .fold(f64::NEG_INFINITY, f64::max);
            for (gate, record) in self.gates.iter().zip(records.iter_mut()) {
                record.completed |= rear_x >= gate.x_end;
                // wholly before or past the strip: the clip would keep nothing (exactly so:
                // no corner changes sides of the first line it meets)
                if front_x < gate.x_start || rear_x > gate.x_end {
                    continue;
                }
                if let Some((y_min, y_max)) = Self::lateral_extent(&corners, gate) {
                    record.reached = true;
                    let (left, right) = (gate.y_left - y_max, y_min - gate.y_right);
                    if left < record.left.0 {
                        record.left = (left, t);
                    }
                    if right < record.right.0 {
                        record.right = (right, t);
                    }
                }
            }
        }
        (records, last_x)
    }

    /// The report over a run given as samples (t, CG (x, y), yaw).
    fn assess(&self, samples: impl Iterator<Item = Sample>) -> Value {
        let (records, last_x) = self.records(samples);
        let mut problems = Vec::new();
        let mut cones_hit = 0;
        let mut gates_json = Vec::new();
        let mut margins = serde_json::Map::new();
        for (gate, record) in self.gates.iter().zip(&records) {
            let name = format!("gate{}", gate.section);
            let margin = |m: f64| record.reached.then_some(m);
            let (crossed_left, crossed_right) = (record.left.0 < 0.0, record.right.0 < 0.0);
            for (crossed, side, (m, t)) in [
                (crossed_left, "left", record.left),
                (crossed_right, "right", record.right),
            ] {
                if crossed {
                    cones_hit += 1;
                    problems.push(format!(
                        "gate {}: {side} cone line crossed by {:.3} m at t = {t:.2} s",
                        gate.section, -m
                    ));
                }
            }
            if !record.reached {
                let ended = if last_x.is_nan() {
                    "no sample was recorded".to_string()
                } else {
                    format!("the run ended with the CG at x = {last_x:.2} m")
                };
                problems.push(format!(
                    "gate {} never reached: {ended}, the gate starts at x = {:.2} m",
                    gate.section, gate.x_start
                ));
            } else if !record.completed {
                problems.push(format!(
                    "gate {}: the run ended before the vehicle left it (x_end = {:.2} m)",
                    gate.section, gate.x_end
                ));
            }
            let (min, t_min) = if record.left.0 <= record.right.0 {
                record.left
            } else {
                record.right
            };
            margins.insert(name.clone(), json!(margin(min)));
            gates_json.push(json!({
                "name": name,
                "section": gate.section,
                "x_start": gate.x_start,
                "x_end": gate.x_end,
                "y_left": gate.y_left,
                "y_right": gate.y_right,
                "reached": record.reached,
                "completed": record.completed,
                "margin_left_m": margin(record.left.0),
                "margin_right_m": margin(record.right.0),
                "margin_min_m": margin(min),
                "t_margin_min": margin(t_min),
                "crossed_left": crossed_left,
                "crossed_right": crossed_right,
            }));
        }
        let passed = problems.is_empty();
        json!({
            "passed": passed,
            "reason": if passed { "the footprint stayed inside the cone lines of gates 1, 3 and 5".to_string() } else { problems.join("; ") },
            "cones_hit": cones_hit,
            "margin_min_m": margins,
            "gates": gates_json,
            "footprint": {"front_m": self.front, "rear_m": self.rear, "width_m": 2.0 * self.half_width},
        })
    }
}

impl Block for Iso3888Track {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![
                PortSpec::new("position", 3, "m", "CG position, inertial (x, y used)"),
                PortSpec::new("euler", 3, "rad", "roll, pitch, yaw (yaw used)"),
            ],
            outputs: Vec::new(),
            n_states: 0,
            n_discrete: 0,
            feedthrough: Feedthrough::None,
        }
    }

    fn outputs(&self, _ctx: &Context, _y: &mut Outputs) -> Result<(), Fault> {
        Ok(())
    }

    fn reports(&self) -> bool {
        true
    }

    fn report(&self, history: &History) -> Option<Value> {
        Some(self.assess(samples(history)))
    }

    fn course_drawing(&self, history: &History) -> Option<CourseDrawing> {
        let (records, _) = self.records(samples(history));
        let clearance_m = records
            .iter()
            .map(|r| r.reached.then_some(r.left.0.min(r.right.0)))
            .try_fold(f64::INFINITY, |least, m| Some(least.min(m?)));
        let mut outlines = Vec::new();
        let mut last: Option<[f64; 2]> = None;
        for (_, cg, yaw) in samples(history) {
            let far_enough =
                last.is_none_or(|p| (cg[0] - p[0]).hypot(cg[1] - p[1]) >= OUTLINE_SPACING_M);
            if far_enough && cg.iter().all(|v| v.is_finite()) && yaw.is_finite() {
                outlines.push(self.footprint(cg[0], cg[1], yaw));
                last = Some(cg);
            }
        }
        let gates = self
            .gates
            .iter()
            .map(|g| ConeGate {
                x_start: g.x_start,
                x_end: g.x_end,
                y_left: g.y_left,
                y_right: g.y_right,
            })
            .collect();
        Some(CourseDrawing {
            gates,
            outlines,
            clearance_m,
        })
    }
}

/// One sample of a run as the track reads it: t (s), CG (x, y) (m), yaw (rad).
type Sample = (f64, [f64; 2], f64);

/// The samples of the block's input history.
fn samples(history: &History) -> impl Iterator<Item = Sample> + '_ {
    history.t.iter().enumerate().map(|(k, &t)| {
        let (p, e) = (history.sample(0, k), history.sample(1, k));
        (t, [p[0], p[1]], e[2])
    })
}

/// The distance the CG travels between two footprint outlines of a figure (m): about one car
/// length, so that the outlines along a lane change neither overlap nor leave gaps.
const OUTLINE_SPACING_M: f64 = 6.0;

fn build_iso3888_track(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Iso3888Track::new(Iso3888TrackParams::read(p)?)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{list, num};
    use crate::blocks::testing::{build, build_error};

    const ENTRY: f64 = 20.0;
    const B: f64 = 1.9;

    fn track() -> Iso3888Track {
        let params = ISO3888_TRACK
            .params_with(vec![("entry_x", num(ENTRY))], false)
            .unwrap();
        Iso3888Track::new(Iso3888TrackParams::read(&params).unwrap()).unwrap()
    }

    /// A run through the block's `report`, CG at `path(x)` with yaw 0, x every 5 cm.
    fn drive(x_end: f64, path: impl Fn(f64) -> (f64, f64)) -> Value {
        let block = build(&ISO3888_TRACK, vec![("entry_x", num(ENTRY))]);
        block.report(&history(x_end, path)).unwrap()
    }

    /// The input history of a run with the CG at `path(x)` (y, yaw), x every 5 cm.
    fn history(x_end: f64, path: impl Fn(f64) -> (f64, f64)) -> History {
        let mut history = History {
            t: Vec::new(),
            ports: vec![(3, Vec::new()), (3, Vec::new())],
        };
        let mut x = 0.0;
        while x <= x_end {
            let (y, yaw) = path(x);
            history.t.push(x / 10.0);
            history.ports[0].1.extend([x, y, 0.3]);
            history.ports[1].1.extend([0.0, 0.0, yaw]);
            x += 0.05;
        }
        history
    }

    fn gate(report: &Value, k: usize) -> &Value {
        &report["gates"][k]
    }

    fn close(v: &Value, expected: f64) -> bool {
        (v.as_f64().unwrap() - expected).abs() < 1e-9
    }

    #[test]
    fn geometry_follows_the_standard() {
        let [g1, g3, g5] = track().gates();
        let (w1, w3, w5) = (1.1 * B + 0.25, 1.2 * B + 0.25, 1.3 * B + 0.25);
        assert_eq!(
            (
                g1.x_start, g1.x_end, g3.x_start, g3.x_end, g5.x_start, g5.x_end
            ),
            (20.0, 35.0, 65.0, 90.0, 115.0, 145.0)
        );
        assert!((g1.y_left - w1 / 2.0).abs() < 1e-15 && (g1.y_right + w1 / 2.0).abs() < 1e-15);
        assert!(
            ((g3.y_left + g3.y_right) / 2.0 - 3.5).abs() < 1e-15
                && (g3.y_left - g3.y_right - w3).abs() < 1e-15
        );
        assert!(
            (g5.y_right - g1.y_right).abs() < 1e-15 && (g5.y_left - g5.y_right - w5).abs() < 1e-15
        );
        let err = build_error(
            &ISO3888_TRACK,
            vec![
                ("entry_x", num(0.0)),
                ("boundaries", list(&[0.0, 15.0, 10.0, 70.0, 95.0, 125.0])),
            ],
        );
        assert_eq!(err.param.as_deref(), Some("boundaries"));
    }

    #[test]
    fn straight_along_the_axis_misses_the_offset_gate() {
        let report = drive(180.0, |_| (0.0, 0.0));
        assert_eq!(report["passed"], false);
        assert_eq!(report["cones_hit"], 1);
        let (w1, w3, w5) = (1.1 * B + 0.25, 1.2 * B + 0.25, 1.3 * B + 0.25);
        assert!(close(&report["margin_min_m"]["gate1"], (w1 - B) / 2.0));
        assert!(close(&gate(&report, 0)["margin_left_m"], (w1 - B) / 2.0));
        assert_eq!(gate(&report, 0)["crossed_left"], false);
        // Gate 3 lies wholly to the left: the right cone line is crossed by the whole width.
        assert_eq!(gate(&report, 1)["crossed_right"], true);
        assert!(close(
            &gate(&report, 1)["margin_right_m"],
            -B / 2.0 - (3.5 - w3 / 2.0)
        ));
        assert!(close(&gate(&report, 2)["margin_right_m"], (w1 - B) / 2.0));
        assert!(close(
            &gate(&report, 2)["margin_left_m"],
            (w5 - w1) / 2.0 + (w5 - B) / 2.0
        ));
        assert_eq!(gate(&report, 2)["crossed_left"], false);
        assert!(
            report["reason"]
                .as_str()
                .unwrap()
                .contains("gate 3: right cone line"),
            "{}",
            report["reason"]
        );
    }

    #[test]
    fn the_drawing_has_the_cones_the_least_clearance_and_a_footprint_every_six_metres() {
        let block = build(&ISO3888_TRACK, vec![("entry_x", num(ENTRY))]);
        let drawing = block
            .course_drawing(&history(180.0, |_| (0.0, 0.0)))
            .unwrap();
        let g3 = track().gates()[1];
        assert_eq!(drawing.gates[1].x_start, g3.x_start);
        assert_eq!(drawing.gates[1].y_left, g3.y_left);
        // the least clearance is gate 3's right cone line, crossed by the whole width
        let w3 = 1.2 * B + 0.25;
        let crossing = -B / 2.0 - (3.5 - w3 / 2.0);
        assert!((drawing.clearance_m.unwrap() - crossing).abs() < 1e-9);
        assert_eq!(drawing.outlines[0], track().footprint(0.0, 0.0, 0.0));
        // samples 5 cm apart put each outline up to 5 cm past the next 6 m: 30 over 180 m
        assert_eq!(drawing.outlines.len(), 30);
        for pair in drawing.outlines.windows(2) {
            let step = pair[1][0][0] - pair[0][0][0];
            assert!((6.0..6.05 + 1e-9).contains(&step), "{step}");
        }
        // a run that stops before the offset lane reaches no gate 3: no clearance to give
        let short = block.course_drawing(&history(60.0, |_| (0.0, 0.0)));
        assert_eq!(short.unwrap().clearance_m, None);
    }

    #[test]
    fn centred_in_every_lane_passes_with_the_lane_clearances() {
        let t = track();
        let [g1, g3, g5] = t.gates();
        let centre = |g: &Gate| (g.y_left + g.y_right) / 2.0;
        // Centred in whichever gate the footprint overlaps; the jumps happen in the free sections.
        let report = drive(180.0, |x| {
            let y = if x < 0.5 * (g1.x_end + g3.x_start) {
                centre(&g1)
            } else if x < 0.5 * (g3.x_end + g5.x_start) {
                centre(&g3)
            } else {
                centre(&g5)
            };
            (y, 0.0)
        });
        assert_eq!(report["passed"], true, "{}", report["reason"]);
        assert_eq!(report["cones_hit"], 0);
        for (k, g) in [g1, g3, g5].iter().enumerate() {
            let clearance = (g.y_left - g.y_right - B) / 2.0;
            assert!(
                close(&gate(&report, k)["margin_left_m"], clearance),
                "gate {}",
                g.section
            );
            assert!(
                close(&gate(&report, k)["margin_right_m"], clearance),
                "gate {}",
                g.section
            );
            assert!(close(
                &report["margin_min_m"][format!("gate{}", g.section)],
                clearance
            ));
        }
    }

    #[test]
    fn a_car_off_centre_hits_a_cone() {
        let report = drive(180.0, |x| (if x < 45.0 { 1.5 } else { 0.0 }, 0.0));
        assert_eq!(gate(&report, 0)["crossed_left"], true);
        assert!(close(
            &gate(&report, 0)["margin_left_m"],
            (1.1 * B + 0.25) / 2.0 - 1.5 - B / 2.0
        ));
        assert_eq!(report["cones_hit"], 2);
        assert_eq!(report["passed"], false);
    }

    #[test]
    fn yaw_turns_the_footprint_and_the_strip_clips_it() {
        let t = track();
        let g1 = t.gates()[0];
        let (front, rear, w) = (1.652 + 0.8, 1.885 + 0.9, B / 2.0);
        let yaw: f64 = 0.05;
        let (s, c) = yaw.sin_cos();
        // Wholly inside the strip: the extremes are the front-left and rear-right corners.
        let corners = t.footprint(27.0, 0.0, yaw);
        let (lo, hi) = Iso3888Track::lateral_extent(&corners, &g1).unwrap();
        assert!(
            (hi - (front * s + w * c)).abs() < 1e-12 && (lo + (rear * s + w * c)).abs() < 1e-12
        );
        // Straddling the entry: the lowest point inside is where the right side meets x_start.
        let x_cg = g1.x_start - 1.0;
        let corners = t.footprint(x_cg, 0.0, yaw);
        let (lo, hi) = Iso3888Track::lateral_extent(&corners, &g1).unwrap();
        // Right side: body (σ, −w) ↦ (x_cg + σ c + w s, σ s − w c); x = x_start at σ = (1 − w s)/c.
        let sigma = (1.0 - w * s) / c;
        assert!((lo - (sigma * s - w * c)).abs() < 1e-12, "{lo}");
        assert!((hi - (front * s + w * c)).abs() < 1e-12, "{hi}");
        assert!(
            Iso3888Track::lateral_extent(&t.footprint(g1.x_start - front - 0.01, 0.0, 0.0), &g1)
                .is_none()
        );
        // Through the report: a slightly yawed straight run loses margin on the left.
        let report = drive(180.0, |_| (0.0, yaw));
        assert!(close(
            &gate(&report, 0)["margin_left_m"],
            (1.1 * B + 0.25) / 2.0 - front * s - w * c
        ));
    }

    #[test]
    fn the_obstacle_avoidance_course_has_the_iso_3888_2_layout() {
        let params = ISO3888_TRACK
            .params_with(
                vec![
                    ("entry_x", num(ENTRY)),
                    ("course", crate::blocks::params::text("iso3888_2")),
                ],
                false,
            )
            .unwrap();
        let gates = Iso3888Track::new(Iso3888TrackParams::read(&params).unwrap())
            .unwrap()
            .gates();
        let w1 = 1.1 * B + 0.25;
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // lane 1: 12 m, 1.1 b + 0.25 wide about 0
        assert!(near(gates[0].x_start, ENTRY) && near(gates[0].x_end, ENTRY + 12.0));
        assert!(near(gates[0].y_left, w1 / 2.0) && near(gates[0].y_right, -w1 / 2.0));
        // lane 3: from 25.5 to 36.5 m, b + 1 wide, its right edge 1 m left of lane 1's left
        assert!(near(gates[1].x_start, ENTRY + 25.5) && near(gates[1].x_end, ENTRY + 36.5));
        assert!(near(gates[1].y_right, w1 / 2.0 + 1.0));
        assert!(near(gates[1].y_left - gates[1].y_right, B + 1.0));
        // lane 5: from 49 to 61 m, 3 m wide, its right edge in line with lane 1's
        assert!(near(gates[2].x_start, ENTRY + 49.0) && near(gates[2].x_end, ENTRY + 61.0));
        assert!(near(gates[2].y_right, -w1 / 2.0) && near(gates[2].y_left, 3.0 - w1 / 2.0));
    }

    #[test]
    fn a_short_run_leaves_gates_unreached() {
        let report = drive(60.0, |_| (0.0, 0.0));
        assert_eq!(report["passed"], false);
        assert!(report["margin_min_m"]["gate5"].is_null());
        assert!(report["margin_min_m"]["gate3"].is_null());
        assert_eq!(gate(&report, 2)["reached"], false);
        let reason = report["reason"].as_str().unwrap();
        assert!(
            reason.contains("gate 5 never reached: the run ended with the CG at x = 60"),
            "{reason}"
        );
        let empty = build(&ISO3888_TRACK, vec![("entry_x", num(ENTRY))])
            .report(&History {
                t: Vec::new(),
                ports: vec![(3, Vec::new()), (3, Vec::new())],
            })
            .unwrap();
        assert_eq!(empty["passed"], false);
        assert!(
            empty["reason"]
                .as_str()
                .unwrap()
                .contains("no sample was recorded")
        );
        // Stopping inside gate 3 is not a pass either.
        let report = drive(70.0, |x| (if x < 40.0 { 0.0 } else { 3.5 }, 0.0));
        assert_eq!(gate(&report, 1)["reached"], true);
        assert_eq!(gate(&report, 1)["completed"], false);
        assert!(
            report["reason"]
                .as_str()
                .unwrap()
                .contains("gate 3: the run ended before")
        );
    }
}

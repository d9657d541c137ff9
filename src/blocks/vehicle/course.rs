//! Reference paths a driver follows: the ISO 3888-1 double lane change's lane centres joined by
//! smooth transitions, or a smooth curve through given (x, y) points. A path is kept as a dense
//! polyline (every [`SPACING`] m) with its arc length, and answers "the point `ahead` metres
//! along the path beyond the point nearest to `p`" in O(1) amortised for a vehicle moving
//! forward.

use std::sync::atomic::{AtomicUsize, Ordering};

/// The spacing of the polyline (m): fine enough that the chords of a 10 m radius bend stay
/// within 1 mm of the arc.
pub const SPACING: f64 = 0.25;

/// A path as a dense polyline.
#[derive(Debug)]
pub struct Path {
    points: Vec<[f64; 2]>,
    /// Arc length at each point (m).
    s: Vec<f64>,
    /// The segment nearest to the vehicle at the last lookup: where the next one starts.
    hint: AtomicUsize,
}

/// The lanes of an ISO 3888 course, from its entry: x along the course, y from lane 1's
/// centre, to the left (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Where sections 1–5 start and 5 ends.
    pub bounds: [f64; 6],
    /// The widths of the gated lanes 1, 3 and 5.
    pub widths: [f64; 3],
    /// Their centres.
    pub centres: [f64; 3],
}

impl Layout {
    /// ISO 3888-1 (double lane change) for a car `b` wide, lane 3's centre `offset` to the left
    /// of lane 1's: sections of 15, 30, 25, 25 and 30 m; lanes 1.1 b + 0.25, 1.2 b + 0.25 and
    /// 1.3 b + 0.25 wide; lane 5's right edge in line with lane 1's.
    pub fn iso3888_1(b: f64, offset: f64) -> Self {
        let (w1, w3, w5) = (1.1 * b + 0.25, 1.2 * b + 0.25, 1.3 * b + 0.25);
        Self {
            bounds: [0.0, 15.0, 45.0, 70.0, 95.0, 125.0],
            widths: [w1, w3, w5],
            centres: [0.0, offset, (w5 - w1) / 2.0],
        }
    }

    /// ISO 3888-2 (obstacle avoidance) for a car `b` wide: sections of 12, 13.5, 11, 12.5 and
    /// 12 m (61 m in all); lane 1 1.1 b + 0.25 wide, lane 3 b + 1 wide with its right edge 1 m
    /// left of lane 1's left edge, lane 5 3 m wide with its right edge in line with lane 1's
    /// [S: ISO 3888-2:2011 as Project Chrono's double-lane-change demo encodes it].
    pub fn iso3888_2(b: f64) -> Self {
        let (w1, w3, w5) = (1.1 * b + 0.25, b + 1.0, 3.0);
        Self {
            bounds: [0.0, 12.0, 25.5, 36.5, 49.0, 61.0],
            widths: [w1, w3, w5],
            centres: [0.0, w3 / 2.0 + w1 / 2.0 + 1.0, (w5 - w1) / 2.0],
        }
    }

    /// The lane centre line at `x` from the entry: the centres of lanes 1, 3 and 5 (held before
    /// and after the course), joined across sections 2 and 4 by quintics of zero slope and
    /// curvature at their ends (so the path's curvature is continuous).
    pub fn centre(&self, x: f64) -> f64 {
        let blend = |from: f64, to: f64, a: f64, b: f64| {
            let u = ((x - from) / (to - from)).clamp(0.0, 1.0);
            a + (b - a) * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
        };
        let [_, s2, s3, s4, s5, _] = self.bounds;
        let [c1, c3, c5] = self.centres;
        if x < s3 {
            blend(s2, s3, c1, c3)
        } else {
            blend(s4, s5, c3, c5)
        }
    }
}

impl Path {
    /// The path through `points` (at least two, distinct in turn): a centripetal-free uniform
    /// Catmull–Rom spline sampled every [`SPACING`] m, extended straight for `run_out` m past
    /// its last point so that a driver previewing beyond the end still has a line to aim at.
    pub fn through(points: &[[f64; 2]], run_out: f64) -> Result<Self, String> {
        if points.len() < 2 {
            return Err(format!(
                "a path needs at least two points, found {}",
                points.len()
            ));
        }
        if let Some(i) = points
            .windows(2)
            .position(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) == 0.0)
        {
            return Err(format!("path points {i} and {} are the same", i + 1));
        }
        let n = points.len();
        let at = |i: isize| -> [f64; 2] {
            // the ends are extended by reflection, so the spline leaves them straight
            if i < 0 {
                let (a, b) = (points[0], points[1]);
                [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]]
            } else if i as usize >= n {
                let (a, b) = (points[n - 1], points[n - 2]);
                [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]]
            } else {
                points[i as usize]
            }
        };
        let mut dense = vec![points[0]];
        for i in 0..n - 1 {
            let (p0, p1, p2, p3) = (
                at(i as isize - 1),
                at(i as isize),
                at(i as isize + 1),
                at(i as isize + 2),
            );
            let chord = (p2[0] - p1[0]).hypot(p2[1] - p1[1]);
            let steps = (chord / SPACING).ceil().max(1.0) as usize;
            for k in 1..=steps {
                let t = k as f64 / steps as f64;
                let (t2, t3) = (t * t, t * t * t);
                let c = |a: f64, b: f64, c: f64, d: f64| {
                    0.5 * (2.0 * b
                        + (-a + c) * t
                        + (2.0 * a - 5.0 * b + 4.0 * c - d) * t2
                        + (-a + 3.0 * b - 3.0 * c + d) * t3)
                };
                dense.push([c(p0[0], p1[0], p2[0], p3[0]), c(p0[1], p1[1], p2[1], p3[1])]);
            }
        }
        Ok(Self::polyline(dense, run_out))
    }

    /// The reference path of an ISO 3888 course entered at inertial `entry_x`: its lane centre
    /// line ([`Layout::centre`]) from 20 m before the entry to the end of the exit lane and
    /// `run_out` m beyond.
    pub fn course(layout: &Layout, entry_x: f64, run_out: f64) -> Self {
        let start = -20.0;
        let end = layout.bounds[5];
        let steps = ((end - start) / SPACING).round() as usize;
        let dense = (0..=steps)
            .map(|k| {
                let x = start + (end - start) * k as f64 / steps as f64;
                [entry_x + x, layout.centre(x)]
            })
            .collect();
        Self::polyline(dense, run_out)
    }

    /// A path through the dense `points`, extended straight by `run_out` m.
    fn polyline(mut points: Vec<[f64; 2]>, run_out: f64) -> Self {
        let n = points.len();
        let (a, b) = (points[n - 2], points[n - 1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let dir = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        let extra = (run_out / SPACING).ceil() as usize;
        for k in 1..=extra {
            let d = k as f64 * SPACING;
            points.push([b[0] + d * dir[0], b[1] + d * dir[1]]);
        }
        let mut s = Vec::with_capacity(points.len());
        let mut total = 0.0;
        s.push(0.0);
        for w in points.windows(2) {
            total += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            s.push(total);
        }
        Self {
            points,
            s,
            hint: AtomicUsize::new(0),
        }
    }

    /// The arc length of the point of the path nearest to `p` (searched forward and back from
    /// the last answer, so a vehicle moving along the path costs O(1)).
    pub fn station(&self, p: [f64; 2]) -> f64 {
        let last = self.points.len() - 2;
        let project = |i: usize| -> (f64, f64) {
            let (a, b) = (self.points[i], self.points[i + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let u = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
            let (qx, qy) = (a[0] + u * dx, a[1] + u * dy);
            ((p[0] - qx).hypot(p[1] - qy), self.s[i] + u * len2.sqrt())
        };
        let mut i = self.hint.load(Ordering::Relaxed).min(last);
        let mut best = project(i);
        // walk towards the nearer neighbour while it gets closer
        loop {
            let forward = (i < last).then(|| project(i + 1));
            let back = (i > 0).then(|| project(i - 1));
            match (forward, back) {
                (Some(f), _) if f.0 < best.0 => {
                    i += 1;
                    best = f;
                }
                (_, Some(b)) if b.0 < best.0 => {
                    i -= 1;
                    best = b;
                }
                _ => break,
            }
        }
        self.hint.store(i, Ordering::Relaxed);
        best.1
    }

    /// The point at arc length `s` (clamped to the path).
    pub fn at(&self, s: f64) -> [f64; 2] {
        let s = s.clamp(0.0, self.s[self.s.len() - 1]);
        let i = self
            .s
            .partition_point(|&x| x <= s)
            .clamp(1, self.s.len() - 1)
            - 1;
        let u = (s - self.s[i]) / (self.s[i + 1] - self.s[i]);
        let (a, b) = (self.points[i], self.points[i + 1]);
        [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iso_centre_lines_hold_the_lanes_and_blend_smoothly() {
        let b = 1.9;
        let one = Layout::iso3888_1(b, 3.5);
        let exit = (1.3 * b + 0.25 - (1.1 * b + 0.25)) / 2.0;
        for (xs, y) in [
            ([0.0, 10.0, 15.0], 0.0),
            ([45.0, 60.0, 70.0], 3.5),
            ([95.0, 110.0, 125.0], exit),
        ] {
            for x in xs {
                assert!((one.centre(x) - y).abs() < 1e-12, "{x}");
            }
        }
        // half way through a transition the quintic is at half the step
        assert!((one.centre(30.0) - 1.75).abs() < 1e-12);
        // ISO 3888-2: 61 m; lane 3's right edge 1 m left of lane 1's left edge; lane 5's right
        // edge in line with lane 1's
        let two = Layout::iso3888_2(b);
        assert_eq!(two.bounds[5], 61.0);
        let [w1, w3, w5] = two.widths;
        assert!((two.centres[1] - w3 / 2.0 - (w1 / 2.0 + 1.0)).abs() < 1e-12);
        assert!((two.centres[2] - w5 / 2.0 - (-w1 / 2.0)).abs() < 1e-12);
        assert_eq!(two.centre(30.0), two.centres[1]);
    }

    #[test]
    fn a_circle_through_points_keeps_its_radius_and_stations_advance() {
        let r = 50.0;
        let points: Vec<[f64; 2]> = (0..=72)
            .map(|k| {
                let a = k as f64 * 5f64.to_radians();
                [r * a.sin(), r * (1.0 - a.cos())]
            })
            .collect();
        let path = Path::through(&points, 10.0).unwrap();
        // away from the ends (there the spline leaves by reflection, not along the circle)
        for k in 0..190 {
            let p = path.at(10.0 + k as f64 * 1.5);
            let radius = p[0].hypot(p[1] - r);
            assert!((radius - r).abs() < 2e-3, "{k}: {radius}");
        }
        // a point 1 m inside the circle projects onto the arc length of its angle
        let a = 30f64.to_radians();
        let p = [(r - 1.0) * a.sin(), r - (r - 1.0) * a.cos()];
        assert!((path.station(p) - r * a).abs() < 0.01);
        assert!(Path::through(&[[0.0, 0.0]], 0.0).is_err());
        assert!(Path::through(&[[0.0, 0.0], [0.0, 0.0]], 0.0).is_err());
    }
}

//! Breakpoints in time: when a step start counts as having reached one (the left-limit rule
//! of the piecewise blocks, see the [blocks module](crate::blocks)).

/// Relative tolerance (of `max(1, |breakpoint|)`) within which a time counts as having reached
/// a breakpoint.
pub const TIME_TOL: f64 = 1e-9;

/// Whether `t` is at or past `breakpoint`, within [`TIME_TOL`]. Monotone in `breakpoint`, so it
/// can drive a binary search over increasing breakpoints.
pub(crate) fn reached(t: f64, breakpoint: f64) -> bool {
    t >= reached_from(breakpoint)
}

/// The earliest time that has reached `breakpoint` (what an emitted comparison compares with).
pub(crate) fn reached_from(breakpoint: f64) -> f64 {
    breakpoint - TIME_TOL * breakpoint.abs().max(1.0)
}

/// `breakpoint` when `t` has not reached it yet.
pub(crate) fn ahead(t: f64, breakpoint: f64) -> Option<f64> {
    (!reached(t, breakpoint)).then_some(breakpoint)
}

//! Events in the run loop: finding a crossing of a zero-crossing function inside the step just
//! taken, cutting the step back to it, and firing it (the rows around it, the block's action,
//! the Zeno and chattering checks). The locating itself is [`crate::events`].

use super::{Run, Status};
use crate::blocks::EventAction;
use crate::events::{EventRecord, illinois};
use crate::model::ModelFault;

/// Events of one function closer than this (relative to t) are Zeno: time cannot separate
/// them, so the run would lose them one by one.
const ZENO_GAP: f64 = 1e-9;

/// Interior samples of a step that starts on an event of a function, to see it leave zero and
/// come back within the step.
const RETURN_SAMPLES: usize = 8;

/// What the run keeps to find events: the zero-crossing functions' values at the current point
/// and buffers for locating a crossing inside a step.
pub(super) struct Crossings {
    /// Values at the current point (after any event there).
    pub(super) z: Vec<f64>,
    /// Values at the end of the step just taken, or at a probe.
    pub(super) z_new: Vec<f64>,
    /// Whether crossings are located inside steps (else they act at the step that sees them).
    pub(super) locate: bool,
    /// The functions that fired at the current point.
    pub(super) fired: Vec<bool>,
    /// The functions this run watches: all when it locates, else only those that act.
    pub(super) active: Vec<bool>,
    /// Per step: the functions to locate, their values at the start, and the crossings found
    /// (function, time, value just before); allocated once.
    pub(super) ends: Vec<usize>,
    pub(super) before: Vec<f64>,
    pub(super) found: Vec<(usize, f64, f64)>,
    pub(super) max_per_s: f64,
    pub(super) log: Vec<EventRecord>,
}

/// The side a function's value holds as a mode: `+1` above zero, `−1` below, `0` on it (not
/// held: the block decides from its inputs).
fn side(z: f64) -> f64 {
    if z > 0.0 {
        1.0
    } else if z < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Crossings {
    /// Holds the modes for the next step at the sides of the values at the current point,
    /// when this run locates crossings (otherwise no mode is ever held), for the functions it
    /// watches (a kink of a block that only feeds the log is not held).
    pub(super) fn hold(&self, modes: &mut [f64]) {
        if self.locate {
            for (k, mode) in modes.iter_mut().enumerate() {
                *mode = if self.active[k] { side(self.z[k]) } else { 0.0 };
            }
        }
    }
}

impl Run<'_> {
    /// Whether a zero-crossing function crossed in the step from `t` to `t_next` (whose
    /// outputs are evaluated): the time the step is cut back to, with the state there in
    /// `self.x`; the event itself is left to [`Run::fire`].
    pub(super) fn crossing_in(&mut self, t: f64, t_next: f64) -> Result<Option<f64>, ModelFault> {
        let model = self.model;
        let Some(c) = self.crossings.as_deref_mut() else {
            return Ok(None);
        };
        model.crossings(t_next, t_next, &self.x, &self.xd, &self.ws, &mut c.z_new);
        let crossed = |k: usize, before: f64, after: f64| {
            model.crossing(k).1.direction.crossed(before, after)
        };
        // the functions that crossed between the step's ends, and those that fired at its
        // start: those sit on zero there and may leave it and come back within the step (a
        // ball's rise and fall), which the ends cannot show
        c.ends.clear();
        c.ends
            .extend((0..c.z.len()).filter(|&k| c.active[k] && crossed(k, c.z[k], c.z_new[k])));
        let returning = (0..c.z.len()).any(|k| c.fired[k] && !c.ends.contains(&k));
        if c.ends.is_empty() && (!returning || !c.locate) {
            c.fired.fill(false);
            c.z.copy_from_slice(&c.z_new);
            c.hold(self.ws.modes_mut());
            return Ok(None);
        }
        if !c.locate {
            c.fired.fill(false);
            return Ok(Some(t_next));
        }
        for k in 0..c.z.len() {
            if c.fired[k] && !c.ends.contains(&k) {
                c.ends.push(k);
            }
        }
        c.fired.fill(false);
        let Some(d) = self.dense.as_deref_mut() else {
            return Ok(None);
        };
        let h = t_next - t;
        c.before.copy_from_slice(&c.z);
        let mut t_event = f64::INFINITY;
        c.found.clear();
        for index in 0..c.ends.len() {
            let k = c.ends[index];
            let crosses_ends = crossed(k, c.before[k], c.z_new[k]);
            let mut probe = |tau: f64| -> Result<f64, ModelFault> {
                d.at(tau, &self.x, self.solver.as_ref());
                model.outputs_within(tau, t, &d.x, &self.xd, &mut self.ws)?;
                model.crossings(tau, t, &d.x, &self.xd, &self.ws, &mut c.z_new);
                Ok(c.z_new[k])
            };
            // the first bracket that crosses, from the start or between interior samples
            let mut left = (t, c.before[k]);
            for j in 1..=RETURN_SAMPLES {
                let tau = if j == RETURN_SAMPLES {
                    t_next
                } else {
                    t + h * j as f64 / RETURN_SAMPLES as f64
                };
                let value = probe(tau)?;
                if crossed(k, left.1, value) {
                    let at = illinois(&mut probe, |v| crossed(k, left.1, v), left, (tau, value))?;
                    t_event = t_event.min(at);
                    c.found.push((k, at, left.1));
                    break;
                }
                left = (tau, value);
                if !crosses_ends && j == RETURN_SAMPLES {
                    break;
                }
            }
        }
        if t_event == f64::INFINITY {
            // the returning functions stayed off zero: an ordinary step
            model.outputs(t_next, &self.x, &self.xd, &mut self.ws)?;
            model.crossings(t_next, t_next, &self.x, &self.xd, &self.ws, &mut c.z);
            c.hold(self.ws.modes_mut());
            return Ok(None);
        }
        // what each function that crossed at the event was just before it (for `fire`)
        for &(k, at, before) in &c.found {
            if at <= t_event {
                c.z[k] = before;
            }
        }
        if t_event < t_next {
            d.at(t_event, &self.x, self.solver.as_ref());
            self.x.copy_from_slice(&d.x);
        }
        model.check_states(&self.x, t_event)?;
        model.outputs(t_event, &self.x, &self.xd, &mut self.ws)?;
        Ok(Some(t_event))
    }

    /// The events at `t_event` (outputs evaluated there): a row just before, each crossed
    /// function's action, a row just after; a chattering run fails.
    pub(super) fn fire(&mut self, t_event: f64) -> Result<(), ModelFault> {
        let model = self.model;
        self.record(true);
        let Some(c) = self.crossings.as_deref_mut() else {
            return Ok(());
        };
        model.crossings(t_event, t_event, &self.x, &self.xd, &self.ws, &mut c.z_new);
        let mut status = None;
        let previous = c.log.last().map(|e| e.t);
        for k in 0..c.z.len() {
            let (b, crossing) = model.crossing(k);
            if !c.active[k] || !crossing.direction.crossed(c.z[k], c.z_new[k]) {
                continue;
            }
            let name = crossing.name;
            let path = &model.blocks[b].path;
            c.log.push(EventRecord {
                t: t_event,
                block: path.clone(),
                signal: format!("{path}.{name}"),
                direction: crate::blocks::Direction::of(c.z[k], c.z_new[k]),
            });
            let signal = format!("{path}.{name}");
            let gap = c
                .log
                .iter()
                .rev()
                .skip(1)
                .find(|e| e.signal == signal)
                .map_or(f64::INFINITY, |e| t_event - e.t);
            if gap < ZENO_GAP * t_event.abs().max(1.0) {
                return Err(ModelFault {
                    block: b,
                    signal: Some(signal),
                    message: format!(
                        "two events of one function {gap:e} s apart, closer than time can resolve them (Zeno behaviour: infinitely many events in finite time)"
                    ),
                    t: t_event,
                });
            }
            let recent = c
                .log
                .iter()
                .rev()
                .take_while(|e| e.t > t_event - 1.0)
                .count();
            if recent as f64 > c.max_per_s {
                return Err(ModelFault {
                    block: b,
                    signal: Some(format!("{path}.{name}")),
                    message: format!(
                        "more than {} events in one second of simulated time (chattering or Zeno behaviour); raise `max_events_per_s` if that is intended",
                        c.max_per_s
                    ),
                    t: t_event,
                });
            }
            c.fired[k] = true;
            if !crossing.acts {
                continue;
            }
            match model.apply_event(k, t_event, &mut self.x, &self.xd, &self.ws) {
                EventAction::Continue => {}
                EventAction::Stop(message) => status = Some((Status::Stopped, message, b)),
                EventAction::Fail(message) => status = Some((Status::Failed, message, b)),
            }
        }
        if let Some(before) = previous.filter(|&p| p < t_event) {
            self.event_cap = Some(0.5 * (t_event - before));
        }
        if c.locate {
            // the modes after the event: a function that fired holds the side it crossed to
            // (it sits on zero), the others the side they are on
            for (k, mode) in self.ws.modes_mut().iter_mut().enumerate() {
                *mode = if !c.active[k] {
                    0.0
                } else if !c.fired[k] {
                    side(c.z_new[k])
                } else if c.z_new[k] > c.z[k] {
                    1.0
                } else {
                    -1.0
                };
            }
        }
        model.outputs(t_event, &self.x, &self.xd, &mut self.ws)?;
        self.outputs_evaluated += 1;
        if let Some(c) = self.crossings.as_deref_mut() {
            model.crossings(t_event, t_event, &self.x, &self.xd, &self.ws, &mut c.z);
        }
        self.record(true);
        match status {
            Some((Status::Failed, message, block)) => Err(ModelFault {
                block,
                signal: None,
                message: format!("assertion failed: {message}"),
                t: t_event,
            }),
            Some((_, message, _)) => {
                self.stop_message = Some(message);
                self.status = Some(Status::Stopped);
                Ok(())
            }
            None => Ok(()),
        }
    }
}

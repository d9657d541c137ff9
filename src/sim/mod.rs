//! The simulation loop: evaluate, record, update discrete states, step, repeat.
//!
//! At every major time `t_n = t0 + n·h` the outputs are evaluated and recorded, then the
//! discrete states advance (memory blocks latch their input), then the solver integrates to
//! `t_{n+1}`. A block fault or a non-finite signal or state stops the run at that step, naming
//! the block, the signal and the time; everything recorded up to then is kept. An interrupt
//! (Ctrl-C) stops the run at the current step in the same way (compiled steps read it every
//! 256 steps). A variable-step method chooses
//! its steps, ending them on breakpoints and sample hits; zero crossings cut a step back to the
//! event (`src/sim/crossings.rs`). The buffers of a fixed-step run without events are
//! allocated before the loop starts, so the loop allocates nothing; recordings of unknown
//! length grow.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

mod crossings;
mod rows;

use crossings::Crossings;
use rows::OpenRows;

use crate::blocks::History;
use crate::diagram::SolverSettings;
use crate::events::{EventRecord, StepInterpolant};
use crate::model::{Column, Model, ModelFault, Rk4Steps, StepBuffers, Workspace};
use crate::solver::{Method, Solver, Stats, StepError, System, new_solver};

/// Rows first allocated for a variable-step run (the buffer grows beyond).
const UNBOUNDED_ROWS: usize = 1024;

/// Time series of chosen signal columns, in a buffer allocated once for the whole run.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// The recorded columns (as made: a row copies the signals they named then).
    pub columns: Vec<Column>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Samples, row after row (`t.len() × columns.len()`).
    pub data: Vec<f64>,
    /// The columns' indices into the signal buffer, side by side (what a row copies).
    indices: Vec<usize>,
    every: u64,
    /// Whether the buffer is sized for the whole run (a fixed-step run): it never grows.
    bounded: bool,
}

impl Recorder {
    /// A recorder of `columns` that keeps every `every`-th step of a run of `steps` steps (plus
    /// the first and the last), with its whole buffer allocated now; with `steps` unknown (a
    /// variable-step run) the buffer starts small and grows.
    pub fn new(columns: Vec<Column>, every: u64, steps: Option<u64>) -> Self {
        let rows = steps.map_or(UNBOUNDED_ROWS, |n| Self::rows(every, n));
        Self {
            data: Vec::with_capacity(rows * columns.len()),
            t: Vec::with_capacity(rows),
            indices: columns.iter().map(|c| c.index).collect(),
            columns,
            every: every.max(1),
            bounded: steps.is_some(),
        }
    }

    /// How many rows a run of `steps` steps records when keeping every `every`-th.
    pub fn rows(every: u64, steps: u64) -> usize {
        (steps / every.max(1)) as usize + 2
    }

    #[inline]
    fn record(&mut self, step: u64, last: bool, t: f64, signals: &[f64]) {
        let full = self.bounded && self.t.len() == self.t.capacity();
        let kept = self.every == 1 || step.is_multiple_of(self.every);
        if !(kept || last) || full {
            return;
        }
        self.t.push(t);
        self.data.extend(self.indices.iter().map(|&i| signals[i]));
    }

    /// Number of recorded rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Row `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        let n = self.columns.len();
        &self.data[k * n..(k + 1) * n]
    }

    /// The series of the column that records signal buffer index `index`, if recorded.
    pub fn series_of(&self, index: usize) -> Option<impl Iterator<Item = f64> + '_> {
        let c = self.columns.iter().position(|c| c.index == index)?;
        Some(self.series(c))
    }

    /// The series of column `c`.
    pub fn series(&self, c: usize) -> impl Iterator<Item = f64> + '_ {
        let n = self.columns.len();
        self.data.iter().skip(c).step_by(n.max(1)).copied()
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// It reached `t_end`.
    Ok,
    /// A block fault or a non-finite value stopped it.
    Failed,
    /// It was interrupted.
    Interrupted,
    /// A `stop` block ended it.
    Stopped,
}

impl Status {
    /// The word written to `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
            Status::Stopped => "stopped",
        }
    }
}

/// Why a run failed: the block, the signal and the time.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Path of the block at fault.
    pub block: String,
    /// Its type.
    pub block_type: String,
    /// The signal or state that went bad, if one did.
    pub signal: Option<String>,
    /// Stage time (s) of the fault.
    pub t: f64,
    /// What happened.
    pub message: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.block == "-" {
            // a limit of the run itself, not a block's fault
            return write!(
                f,
                "simulation stopped at t = {} s: {}",
                self.t, self.message
            );
        }
        write!(
            f,
            "simulation failed at t = {} s in block `{}` (type `{}`): {}",
            self.t, self.block, self.block_type, self.message
        )?;
        if let Some(s) = &self.signal
            && !self.message.contains(s.as_str())
        {
            write!(f, " (signal `{s}`)")?;
        }
        Ok(())
    }
}

/// Everything a run produced.
#[derive(Debug)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Why it failed, when it did.
    pub failure: Option<Failure>,
    /// Steps completed.
    pub steps: u64,
    /// Seconds spent in the loop (recording into memory included).
    pub wall_s: f64,
    /// The logged columns (possibly decimated).
    pub log: Recorder,
    /// The columns metrics need, at every step.
    pub probes: Recorder,
    /// Per reporting block (index): the history of its inputs.
    pub histories: Vec<(usize, History)>,
    /// The final continuous state.
    pub x: Vec<f64>,
    /// The solver's work.
    pub stats: Stats,
    /// The time reached (s).
    pub t_reached: f64,
    /// The events, in order.
    pub events: Vec<EventRecord>,
    /// Why a `stop` block ended the run.
    pub stop_message: Option<String>,
}

/// What to record.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// Columns for `signals.csv`.
    pub log: Vec<Column>,
    /// Keep every N-th step in the log (1 = all).
    pub log_every: u64,
    /// Columns the metrics read, kept at every step.
    pub probes: Vec<Column>,
    /// The most rows a recorder may hold (`--max-log-mb`); a run that needs more stops there,
    /// failed, with what it has. `None`: no limit.
    pub max_rows: Option<usize>,
}

/// The model as an ODE system for the solver, during the step that starts at `t_step`
/// (sources hold the piece they had there: the left-limit rule).
struct ModelSystem<'a> {
    model: &'a Model,
    ws: &'a mut Workspace,
    xd: &'a [f64],
    t_step: f64,
}

impl System for ModelSystem<'_> {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelFault> {
        self.model.rhs(t, self.t_step, x, self.xd, self.ws, dx)
    }
}

/// What a run taking the model's compiled RK4 steps ([`Model::rk4_steps`]) keeps: their
/// buffers, their work (the solver's own counts the others) and the rows they record.
struct CompiledStep {
    buffers: StepBuffers,
    stats: Stats,
    /// The room in the recorders the steps write their rows into.
    rows: OpenRows,
}

/// A run in progress: states, workspace, solver and recorders, all allocated by [`Run::new`]
/// so that [`Run::advance`] allocates nothing.
pub struct Run<'m> {
    model: &'m Model,
    settings: SolverSettings,
    /// Fixed steps in the run (`u64::MAX` for a variable-step method: it ends at `t_end`).
    steps: u64,
    /// Whether the last step is shorter, to end on `t_end`.
    short_last: bool,
    done: u64,
    /// The time reached (s).
    t: f64,
    /// Evaluations of the outputs at major steps (`t0` included).
    outputs_evaluated: u64,
    /// Event finding, when the model has zero-crossing functions.
    crossings: Option<Box<Crossings>>,
    /// A fixed-step run cut by an event is between grid points until its next step.
    off_grid: bool,
    /// The longest next variable step, right after an event.
    event_cap: Option<f64>,
    /// The step's interpolant, for events and the output grid.
    dense: Option<Box<StepInterpolant>>,
    /// The index of the next row of the output grid (`output_dt`).
    next_output: u64,
    /// The most rows a recorder may hold.
    max_rows: Option<usize>,
    /// A variable step ends here, and the run pauses ([`Run::advance_to`]).
    horizon: f64,
    stop_message: Option<String>,
    x: Vec<f64>,
    xd: Vec<f64>,
    ws: Workspace,
    solver: Box<dyn Solver>,
    log: Recorder,
    probes: Recorder,
    histories: Vec<(usize, History)>,
    /// The compiled RK4 step's buffers, when the model has one and the run can take it.
    compiled_step: Option<Box<CompiledStep>>,
    status: Option<Status>,
    failure: Option<Failure>,
    wall_s: f64,
}

impl<'m> Run<'m> {
    /// Prepares a run of `model`: initial states, buffers for every step, and the outputs at
    /// `t0` evaluated and recorded.
    pub fn new(model: &'m Model, settings: &SolverSettings, recording: Recording) -> Self {
        let variable = settings.method.is_variable_step();
        let steps = if variable { u64::MAX } else { settings.steps() };
        let locate = variable || settings.zero_crossing;
        let active: Vec<bool> = (0..model.n_crossings())
            .map(|k| locate && model.crossing_matters(k) || model.crossing(k).1.always)
            .collect();
        let n_crossings = if active.contains(&true) {
            active.len()
        } else {
            0
        };
        // event rows come on top of the steps: the recorders then grow
        let known =
            (!variable && n_crossings == 0 && settings.output_dt.is_none()).then_some(steps);
        let (x, xd) = model.initial_state();
        let rows = known.map_or(UNBOUNDED_ROWS, |n| Recorder::rows(1, n));
        let histories = model
            .reporters()
            .into_iter()
            .map(|b| {
                let ports = model
                    .input_slots(b)
                    .iter()
                    .map(|s| (s.len, Vec::with_capacity(rows * s.len)))
                    .collect();
                (
                    b,
                    History {
                        t: Vec::with_capacity(rows),
                        ports,
                    },
                )
            })
            .collect();
        let mut run = Self {
            model,
            settings: settings.clone(),
            steps,
            short_last: !variable && !settings.on_grid(),
            done: 0,
            t: settings.t0,
            outputs_evaluated: 1,
            crossings: (n_crossings > 0).then(|| {
                let v = |n: usize| vec![0.0; n];
                Box::new(Crossings {
                    z: v(n_crossings),
                    z_new: v(n_crossings),
                    locate,
                    fired: vec![false; n_crossings],
                    active,
                    ends: Vec::with_capacity(n_crossings),
                    before: v(n_crossings),
                    found: Vec::with_capacity(n_crossings),
                    max_per_s: settings.max_events_per_s,
                    log: Vec::new(),
                })
            }),
            off_grid: false,
            event_cap: None,
            dense: (n_crossings > 0 || settings.output_dt.is_some())
                .then(|| Box::new(StepInterpolant::new(x.len()))),
            next_output: 1,
            // a limit above every row a fixed-step run records is none
            max_rows: recording
                .max_rows
                .filter(|&max| known.is_none_or(|n| Recorder::rows(1, n) > max)),
            horizon: f64::INFINITY,
            stop_message: None,
            solver: new_solver(
                settings.method,
                x.len(),
                settings.tolerances,
                model.jacobian_pattern(),
            ),
            x,
            xd,
            ws: model.workspace(),
            log: Recorder::new(recording.log, recording.log_every, known),
            probes: Recorder::new(recording.probes, 1, known),
            histories,
            compiled_step: None,
            status: None,
            failure: None,
            wall_s: 0.0,
        };
        // a step that locates no event and fills no output grid
        if settings.method == Method::Rk4
            && run.crossings.is_none()
            && run.dense.is_none()
            && model.has_rk4_step()
        {
            run.compiled_step = Some(Box::new(CompiledStep {
                buffers: model.step_buffers(),
                stats: Stats::default(),
                rows: OpenRows::new(model, &run.histories),
            }));
        }
        let t0 = settings.t0;
        match model.outputs(t0, &run.x, &run.xd, &mut run.ws) {
            Ok(()) => run.record(false),
            Err(fault) => run.fail(fault),
        }
        if let Some(c) = &mut run.crossings {
            model.crossings(t0, t0, &run.x, &run.xd, &run.ws, &mut c.z);
            c.hold(run.ws.modes_mut());
        }
        run
    }

    /// Steps completed so far.
    pub fn steps_done(&self) -> u64 {
        self.done
    }

    /// Whether the run has ended (reached `t_end`, failed or was interrupted).
    pub fn finished(&self) -> bool {
        self.status.is_some() || self.reached_end()
    }

    /// Whether the last step has been taken.
    fn reached_end(&self) -> bool {
        self.done == self.steps || self.t >= self.settings.t_end
    }

    /// The time reached (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The current continuous state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The current discrete state (memory blocks' latched inputs, held samples).
    pub fn discrete_state(&self) -> &[f64] {
        &self.xd
    }

    /// Why the run failed, once it has.
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }

    /// The current signal buffer (outputs at the last major time).
    pub fn signals(&self) -> &[f64] {
        &self.ws.signals
    }

    /// Advances to time `t` (a co-simulation's communication point), stopping early at the end,
    /// at a fault or when `interrupt` is set: a fixed-step method takes its grid's steps up to
    /// the point nearest `t`, a variable-step method ends a step exactly on `t`.
    pub fn advance_to(&mut self, t: f64, interrupt: Option<&AtomicBool>) {
        if self.settings.method.is_variable_step() {
            self.horizon = t;
            self.advance(u64::MAX, interrupt);
            self.horizon = f64::INFINITY;
        } else {
            let grid = ((t - self.settings.t0) / self.settings.dt).round().max(0.0) as u64;
            self.advance(grid.saturating_sub(self.done), interrupt);
        }
    }

    /// Replaces discrete states `range` (a top-level input's `inport`) between steps, and
    /// evaluates the outputs at the current time again with them.
    pub fn set_discrete_state(&mut self, range: std::ops::Range<usize>, values: &[f64]) {
        self.xd[range].copy_from_slice(values);
        self.solver.rhs_changed();
        if let Err(fault) = self.model.outputs(self.t, &self.x, &self.xd, &mut self.ws) {
            self.fail(fault);
        }
    }

    /// Takes up to `n` steps, stopping early at the end, at a fault or when `interrupt` is set.
    pub fn advance(&mut self, n: u64, interrupt: Option<&AtomicBool>) {
        let started = Instant::now();
        let model = self.model;
        let has_discrete = model.n_discrete() > 0;
        let last_step = self.done.saturating_add(n).min(self.steps);
        let (dt, t_end) = (self.settings.dt, self.settings.t_end);
        let variable = self.settings.method.is_variable_step();
        while self.status.is_none()
            && self.done < last_step
            && !self.reached_end()
            && self.t < self.horizon
        {
            if interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
                self.status = Some(Status::Interrupted);
                break;
            }
            let (k, t) = (self.done, self.t);
            if has_discrete {
                model.update(t, &self.x, &mut self.xd, &mut self.ws);
                self.solver.rhs_changed();
            }
            // a fixed step is `dt` except a last one that ends exactly on `t_end` (or one that
            // returns to the grid after an event); a variable step goes at most to the next
            // breakpoint or `t_end`
            let stop = if variable {
                model.next_breakpoint(t).min(t_end).min(self.horizon)
            } else {
                t_end
            };
            // right after an event a variable step is kept below half the time since the one
            // before, so that a function leaving zero and coming back (a ball's ever shorter
            // bounces) is sampled finely enough to be seen
            let cap = self.event_cap.take().unwrap_or(f64::INFINITY);
            let lands = !variable || cap >= stop - t;
            let h_max = if variable {
                (stop - t).min(cap)
            } else if self.off_grid || (k + 1 == self.steps && self.short_last) {
                self.fixed_time(k + 1) - t
            } else {
                dt
            };
            let t_fixed = self.fixed_time(k + 1);
            let compiled = if self.off_grid {
                None
            } else {
                self.compiled_rk4_steps(t, h_max, t_fixed, last_step, interrupt)
            };
            if let Some(stepped) = compiled {
                if let Err(fault) = stepped {
                    self.fail(fault);
                }
                continue;
            }
            if let Some(d) = &mut self.dense {
                d.t = t;
                d.x0.copy_from_slice(&self.x);
                if let Err(fault) = model.rhs(t, t, &self.x, &self.xd, &mut self.ws, &mut d.f0) {
                    self.fail(fault);
                    break;
                }
            }
            let mut system = ModelSystem {
                model,
                ws: &mut self.ws,
                xd: &self.xd,
                t_step: t,
            };
            let stepped = self.solver.step(&mut system, t, h_max, &mut self.x);
            let t_next = match stepped {
                Ok(h) if variable && (h != h_max || !lands) => t + h,
                Ok(_) if variable => stop,
                _ => self.fixed_time(k + 1),
            };
            let stepped = stepped
                .map_err(|e| self.step_fault(e))
                .and_then(|_| model.check_states(&self.x, t_next))
                .and_then(|()| model.outputs(t_next, &self.x, &self.xd, &mut self.ws))
                .and_then(|()| self.end_interpolant(t_next))
                .and_then(|()| self.crossing_in(t, t_next));
            match stepped {
                Ok(None) => {
                    if variable && t_next == stop && lands {
                        // a source changed piece: the last stage's derivative is stale
                        self.solver.rhs_changed();
                    }
                    self.done = k + 1;
                    self.off_grid = false;
                    self.outputs_evaluated += 1;
                    match self.record_step(t_next) {
                        Ok(()) => self.t = t_next,
                        Err(fault) => self.fail(fault),
                    }
                }
                Ok(Some(t_event)) => {
                    if variable || t_event == t_next {
                        self.done = k + 1;
                        self.off_grid = false;
                    } else {
                        self.off_grid = true;
                    }
                    self.outputs_evaluated += 1;
                    let fired = self.grid_rows(t_event).and_then(|()| {
                        self.t = t_event;
                        self.fire(t_event)
                    });
                    if let Err(fault) = fired {
                        self.fail(fault);
                    }
                    self.solver.restart();
                }
                Err(fault) => self.fail(fault),
            }
        }
        self.wall_s += started.elapsed().as_secs_f64();
    }

    /// Takes steps compiled from `t`, the first of length `h` to `t_next`, up to step
    /// `last_step`, when the run can ([`Model::rk4_steps`]): `None` when it took none (the
    /// solver then takes the step), else whether the outputs at the end of the last were fine.
    /// The steps record their rows themselves when the recorders keep every step and have
    /// room; else the run takes one step and records it.
    fn compiled_rk4_steps(
        &mut self,
        t: f64,
        h: f64,
        t_next: f64,
        last_step: u64,
        interrupt: Option<&AtomicBool>,
    ) -> Option<Result<(), ModelFault>> {
        let step = self.compiled_step.as_deref_mut()?;
        let k = self.done;
        // the steps after the first are whole steps of the grid (not a short last one)
        let whole = self.steps - u64::from(self.short_last);
        let mut steps = last_step.min(whole).saturating_sub(k).max(1);
        let every_step = self.max_rows.is_none() && self.log.every == 1;
        let rows = usize::try_from(steps).unwrap_or(usize::MAX);
        let open = every_step
            && step
                .rows
                .open(rows, &mut self.log, &mut self.probes, &mut self.histories);
        if !open {
            steps = 1;
        }
        let request = Rk4Steps {
            t,
            h,
            t_next,
            t0: self.settings.t0,
            dt: self.settings.dt,
            end_index: k + 1,
            steps,
            times: step.rows.times(),
            sinks: &step.rows.sinks,
            interrupt,
        };
        // SAFETY: the times and sinks are the room just opened (or the spare time, for one
        // step), for `steps` rows, of the recorders of this model's columns and inputs.
        let taken = unsafe {
            self.model.rk4_steps(
                &request,
                &mut self.x,
                &mut step.buffers,
                &mut self.xd,
                &mut self.ws,
            )
        };
        if open {
            let rows = taken.as_ref().map_or(0, |taken| taken.done);
            let rows = usize::try_from(rows).expect("rows that fit the buffers");
            // SAFETY: the room was opened just now, and the steps that went well recorded
            // their rows into it.
            unsafe {
                step.rows
                    .commit(rows, &mut self.log, &mut self.probes, &mut self.histories);
            }
        }
        let taken = taken?;
        let n = taken.done + u64::from(taken.last.is_some());
        step.stats.rhs_evaluations += 4 * n;
        step.stats.accept_steps(h, self.settings.dt, n);
        // a step whose outputs failed counts its stages, not its outputs
        self.outputs_evaluated += taken.done + u64::from(matches!(taken.last, Some(Ok(()))));
        self.done = k + taken.done;
        if !open && taken.done == 1 {
            // one step, which the run records
            if let Err(fault) = self.record_step(t_next) {
                return Some(Err(fault));
            }
        } else if taken.done > 0 {
            self.t = self.fixed_time(self.done);
        }
        Some(match taken.last {
            Some(Ok(())) => {
                self.done += 1;
                self.record_step(self.fixed_time(self.done))
            }
            Some(Err(fault)) => Err(fault),
            None => Ok(()),
        })
    }

    /// The time after `step` fixed steps: `t0 + step·dt` (computed, never accumulated), except
    /// that the last step of a run whose span is not a whole number of steps ends exactly on
    /// `t_end`.
    fn fixed_time(&self, step: u64) -> f64 {
        if step == self.steps && self.short_last {
            self.settings.t_end
        } else {
            self.settings.t0 + step as f64 * self.settings.dt
        }
    }

    /// A step error as the fault that ends the run: an underflowing step (or a singular
    /// iteration matrix) is blamed on the block that owns the state the method could not
    /// handle.
    fn step_fault(&self, error: StepError) -> ModelFault {
        match error {
            StepError::Fault(fault) => fault,
            StepError::Underflow { t, h, state } => ModelFault {
                block: self.model.state_owner(state).0,
                signal: Some(self.model.state_name(state)),
                message: format!(
                    "step size underflow: the error control wants a step of {h:e} s at t = {t} s, below 16 ulp of t; the state is stiff or discontinuous here (try `method: stiff`, or loosen rtol/atol)"
                ),
                t,
            },
            StepError::Singular { t, state } => ModelFault {
                block: self.model.state_owner(state).0,
                signal: Some(self.model.state_name(state)),
                message: "singular iteration matrix: the implicit method's σ·I − J (σ its shift, about 1/h) has a zero or non-finite pivot in this state's column; the Jacobian has an eigenvalue at the shift or is not finite here (try another `initial_step` or method)".into(),
                t,
            },
        }
    }

    /// Records the current signals: at every `log_every`-th step and the last, and always
    /// when `event` (the rows just before and after an event).
    fn record(&mut self, event: bool) {
        if self.recorders_full() {
            return;
        }
        let (step, last) = (self.done, self.reached_end() || event);
        let t = self.t;
        let signals = &self.ws.signals;
        self.log.record(step, last, t, signals);
        self.probes.record(step, last, t, signals);
        for (b, history) in &mut self.histories {
            // a history sized for the whole run never grows (nor does a full one record more)
            if self.log.bounded && history.t.len() == history.t.capacity() {
                continue;
            }
            history.t.push(t);
            for (slot, (_, data)) in self.model.input_slots(*b).iter().zip(&mut history.ports) {
                data.extend_from_slice(&signals[slot.range()]);
            }
        }
    }

    /// Completes the step's interpolant with the derivative at its end `t_next` (outputs
    /// evaluated there).
    fn end_interpolant(&mut self, t_next: f64) -> Result<(), ModelFault> {
        if let Some(d) = self.dense.as_deref_mut() {
            d.h = t_next - d.t;
            self.model
                .rhs(t_next, t_next, &self.x, &self.xd, &mut self.ws, &mut d.f1)?;
        }
        Ok(())
    }

    /// Records the step that ended at `t_next`: its row, or with `output_dt` the rows of the
    /// output grid inside it.
    fn record_step(&mut self, t_next: f64) -> Result<(), ModelFault> {
        if self.settings.output_dt.is_none() {
            self.t = t_next;
            self.record(false);
            return Ok(());
        }
        self.grid_rows(t_next)?;
        self.t = t_next;
        if self.reached_end() {
            self.record(true);
        }
        Ok(())
    }

    /// The rows of the output grid `t0 + k·output_dt` up to `until` (inside the step just taken,
    /// read from its interpolant with the step's pieces held), then the outputs at the step's
    /// end again. A grid point on the step's end takes the major evaluation itself.
    fn grid_rows(&mut self, until: f64) -> Result<(), ModelFault> {
        let Some(every) = self.settings.output_dt else {
            return Ok(());
        };
        let (t0, model) = (self.settings.t0, self.model);
        let Some(d) = self.dense.as_deref_mut() else {
            return Ok(());
        };
        let (t_step, end) = (d.t, d.t + d.h);
        let mut interpolated = false;
        loop {
            let g = t0 + self.next_output as f64 * every;
            if g > until + 1e-12 * until.abs().max(1.0) || g > self.settings.t_end {
                break;
            }
            self.next_output += 1;
            if (g - end).abs() <= 1e-12 * end.abs().max(1.0) {
                continue;
            }
            d.at(g, &self.x, self.solver.as_ref());
            model.outputs_within(g, t_step, &d.x, &self.xd, &mut self.ws)?;
            interpolated = true;
            let rows = self.log.len().max(self.probes.len());
            if self.max_rows.is_some_and(|max| rows >= max) {
                break;
            }
            let signals = &self.ws.signals;
            self.log.record(0, true, g, signals);
            self.probes.record(0, true, g, signals);
        }
        // a grid point on the step's end is recorded from the major evaluation
        let g = t0 + self.next_output as f64 * every;
        let on_end = (g - end).abs() <= 1e-12 * end.abs().max(1.0) && end <= until;
        if interpolated {
            model.outputs(until, &self.x, &self.xd, &mut self.ws)?;
        }
        if self.recorders_full() {
            return Ok(());
        }
        if on_end {
            self.next_output += 1;
            let signals = &self.ws.signals;
            self.log.record(0, true, end, signals);
            self.probes.record(0, true, end, signals);
        }
        Ok(())
    }

    /// Whether a recorder reached its row limit; then the run fails there, keeping its rows.
    #[inline]
    fn recorders_full(&mut self) -> bool {
        match self.max_rows {
            Some(max) if self.log.len().max(self.probes.len()) >= max => self.stop_full(max),
            _ => false,
        }
    }

    /// Fails the run at the recorders' row limit `max` (once); true.
    #[cold]
    fn stop_full(&mut self, max: usize) -> bool {
        if self.status.is_none() {
            self.failure = Some(Failure {
                block: "-".into(),
                block_type: "-".into(),
                signal: None,
                t: self.t,
                message: format!(
                    "the recording reached its memory limit ({max} rows); log fewer signals (`--log`), use a coarser `--output-dt`, or raise `--max-log-mb`"
                ),
            });
            self.status = Some(Status::Failed);
        }
        true
    }

    /// The solver's work, with the model's output evaluations at each major step counted in.
    pub fn stats(&self) -> Stats {
        let mut stats = self.solver.stats();
        if let Some(step) = &self.compiled_step {
            stats.merge(&step.stats);
        }
        stats.rhs_evaluations += self.outputs_evaluated;
        stats
    }

    fn fail(&mut self, fault: ModelFault) {
        let block = &self.model.blocks[fault.block];
        self.failure = Some(Failure {
            block: block.path.clone(),
            block_type: block.type_name.to_string(),
            signal: fault.signal,
            t: fault.t,
            message: fault.message,
        });
        self.status = Some(Status::Failed);
    }

    /// Ends the run and hands over what it produced.
    pub fn finish(self) -> Outcome {
        Outcome {
            stats: {
                let mut stats = self.stats();
                stats.events = self.crossings.as_ref().map_or(0, |c| c.log.len() as u64);
                stats
            },
            t_reached: self.t,
            events: self.crossings.map(|c| c.log).unwrap_or_default(),
            stop_message: self.stop_message,
            status: self.status.unwrap_or(Status::Ok),
            failure: self.failure,
            steps: self.done,
            wall_s: self.wall_s,
            log: self.log,
            probes: self.probes,
            histories: self.histories,
            x: self.x,
        }
    }
}

/// Runs `model` with `settings`, recording as asked, until `t_end`, a fault or `interrupt`.
pub fn simulate(
    model: &Model,
    settings: &SolverSettings,
    recording: Recording,
    interrupt: Option<&AtomicBool>,
) -> Outcome {
    let started = Instant::now();
    let mut run = Run::new(model, settings, recording);
    run.advance(u64::MAX, interrupt);
    let mut outcome = run.finish();
    outcome.wall_s = started.elapsed().as_secs_f64();
    outcome
}

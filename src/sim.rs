//! The simulation loop: evaluate, record, update discrete states, step, repeat.
//!
//! At every major time `t_n = t0 + n·h` the outputs are evaluated and recorded, then the
//! discrete states advance (memory blocks latch their input), then the solver integrates to
//! `t_{n+1}`. A block fault or a non-finite signal or state stops the run at that step, naming
//! the block, the signal and the time; everything recorded up to then is kept. An interrupt
//! (Ctrl-C) stops the run at the current step in the same way. All buffers are allocated before
//! the loop starts: the loop itself allocates nothing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::blocks::History;
use crate::diagram::SolverSettings;
use crate::model::{Column, Model, ModelFault, Workspace};
use crate::solver::{Solver, Stats, StepError, System, new_solver};

/// Rows first allocated for a variable-step run (the buffer grows beyond).
const UNBOUNDED_ROWS: usize = 1024;

/// Time series of chosen signal columns, in a buffer allocated once for the whole run.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// The recorded columns.
    pub columns: Vec<Column>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Samples, row after row (`t.len() × columns.len()`).
    pub data: Vec<f64>,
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
            columns,
            every: every.max(1),
            bounded: steps.is_some(),
        }
    }

    /// How many rows a run of `steps` steps records when keeping every `every`-th.
    pub fn rows(every: u64, steps: u64) -> usize {
        (steps / every.max(1)) as usize + 2
    }

    fn record(&mut self, step: u64, last: bool, t: f64, signals: &[f64]) {
        let full = self.bounded && self.t.len() == self.t.capacity();
        if !(step.is_multiple_of(self.every) || last) || full {
            return;
        }
        self.t.push(t);
        self.data
            .extend(self.columns.iter().map(|c| signals[c.index]));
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
}

impl Status {
    /// The word written to `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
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
}

/// The model as an ODE system for the solver, during the step that starts at `t_step`
/// (sources and modes hold the piece they had there: the left-limit rule).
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
    x: Vec<f64>,
    xd: Vec<f64>,
    ws: Workspace,
    solver: Box<dyn Solver>,
    log: Recorder,
    probes: Recorder,
    histories: Vec<(usize, History)>,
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
        let known = (!variable).then_some(steps);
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
            status: None,
            failure: None,
            wall_s: 0.0,
        };
        let t0 = settings.t0;
        match model.outputs(t0, &run.x, &run.xd, &mut run.ws) {
            Ok(()) => run.record(),
            Err(fault) => run.fail(fault),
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

    /// The current signal buffer (outputs at the last major time).
    pub fn signals(&self) -> &[f64] {
        &self.ws.signals
    }

    /// Takes up to `n` steps, stopping early at the end, at a fault or when `interrupt` is set.
    pub fn advance(&mut self, n: u64, interrupt: Option<&AtomicBool>) {
        let started = Instant::now();
        let model = self.model;
        let has_discrete = model.n_discrete() > 0;
        let last_step = self.done.saturating_add(n).min(self.steps);
        let (dt, t_end) = (self.settings.dt, self.settings.t_end);
        let variable = self.settings.method.is_variable_step();
        while self.status.is_none() && self.done < last_step && !self.reached_end() {
            if interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
                self.status = Some(Status::Interrupted);
                break;
            }
            let (k, t) = (self.done, self.t);
            if has_discrete {
                model.update(t, &self.x, &mut self.xd, &mut self.ws);
                self.solver.restart();
            }
            // a fixed step is `dt` except a last one that ends exactly on `t_end`; a variable
            // step goes at most to `t_end`
            let stop = if variable {
                model.next_breakpoint(t).min(t_end)
            } else {
                t_end
            };
            let h_max = if variable || (k + 1 == self.steps && self.short_last) {
                stop - t
            } else {
                dt
            };
            let mut system = ModelSystem {
                model,
                ws: &mut self.ws,
                xd: &self.xd,
                t_step: t,
            };
            let stepped = self.solver.step(&mut system, t, h_max, &mut self.x);
            let t_next = match stepped {
                Ok(h) if variable && h != h_max => t + h,
                Ok(_) if variable => stop,
                _ => self.fixed_time(k + 1),
            };
            let stepped = stepped
                .map_err(|e| self.step_fault(e))
                .and_then(|_| model.check_states(&self.x, t_next))
                .and_then(|()| model.outputs(t_next, &self.x, &self.xd, &mut self.ws));
            match stepped {
                Ok(()) => {
                    if variable && t_next == stop {
                        // a source changed piece: the last stage's derivative is stale
                        self.solver.restart();
                    }
                    self.done = k + 1;
                    self.t = t_next;
                    self.outputs_evaluated += 1;
                    self.record();
                }
                Err(fault) => self.fail(fault),
            }
        }
        self.wall_s += started.elapsed().as_secs_f64();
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
                message: "the implicit method's iteration matrix I − h·d·J is singular here".into(),
                t,
            },
        }
    }

    fn record(&mut self) {
        let (step, last) = (self.done, self.reached_end());
        let t = self.t;
        let signals = &self.ws.signals;
        self.log.record(step, last, t, signals);
        self.probes.record(step, last, t, signals);
        for (b, history) in &mut self.histories {
            if self.steps != u64::MAX && history.t.len() == history.t.capacity() {
                continue;
            }
            history.t.push(t);
            for (slot, (_, data)) in self.model.input_slots(*b).iter().zip(&mut history.ports) {
                data.extend_from_slice(&signals[slot.range()]);
            }
        }
    }

    /// The solver's work, with the model's output evaluations at each major step counted in.
    pub fn stats(&self) -> Stats {
        let mut stats = self.solver.stats();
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
            stats: self.stats(),
            t_reached: self.t,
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

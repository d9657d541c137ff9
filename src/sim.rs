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
use crate::solver::{Solver, System, new_solver};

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
}

impl Recorder {
    /// A recorder of `columns` that keeps every `every`-th step of a run of `steps` steps (plus
    /// the first and the last), with its whole buffer allocated now.
    pub fn new(columns: Vec<Column>, every: u64, steps: u64) -> Self {
        let rows = Self::rows(every, steps);
        Self {
            data: Vec::with_capacity(rows * columns.len()),
            t: Vec::with_capacity(rows),
            columns,
            every: every.max(1),
        }
    }

    /// How many rows a run of `steps` steps records when keeping every `every`-th.
    pub fn rows(every: u64, steps: u64) -> usize {
        (steps / every.max(1)) as usize + 2
    }

    fn record(&mut self, step: u64, last: bool, t: f64, signals: &[f64]) {
        if !(step.is_multiple_of(self.every) || last) || self.t.len() == self.t.capacity() {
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

struct ModelSystem<'a> {
    model: &'a Model,
    ws: &'a mut Workspace,
    xd: &'a [f64],
}

impl System for ModelSystem<'_> {
    fn rhs(
        &mut self,
        t: f64,
        t_step: f64,
        x: &[f64],
        dx: &mut [f64],
        fresh: bool,
    ) -> Result<(), ModelFault> {
        self.model.rhs(t, t_step, x, self.xd, self.ws, dx, fresh)
    }
}

/// A run in progress: states, workspace, solver and recorders, all allocated by [`Run::new`]
/// so that [`Run::advance`] allocates nothing.
pub struct Run<'m> {
    model: &'m Model,
    settings: SolverSettings,
    steps: u64,
    /// Whether the last step is shorter, to end on `t_end`.
    short_last: bool,
    done: u64,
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
        let steps = settings.steps();
        let (x, xd) = model.initial_state();
        let rows = Recorder::rows(1, steps);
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
            short_last: !settings.on_grid(),
            done: 0,
            solver: new_solver(settings.method, x.len()),
            x,
            xd,
            ws: model.workspace(),
            log: Recorder::new(recording.log, recording.log_every, steps),
            probes: Recorder::new(recording.probes, 1, steps),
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
        self.status.is_some() || self.done == self.steps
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
        let stop = (self.done + n).min(self.steps);
        while self.status.is_none() && self.done < stop {
            if interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
                self.status = Some(Status::Interrupted);
                break;
            }
            let k = self.done;
            let t = self.time(k);
            if has_discrete {
                model.update(t, &self.x, &mut self.xd, &mut self.ws);
            }
            let t_next = self.time(k + 1);
            // every step is `dt` except a last one that ends exactly on `t_end`
            let h = if k + 1 == self.steps && self.short_last {
                t_next - t
            } else {
                self.settings.dt
            };
            let mut system = ModelSystem {
                model,
                ws: &mut self.ws,
                xd: &self.xd,
            };
            // The outputs at `t` were evaluated at the end of the previous step (or in `new`):
            // the first stage starts from them.
            let stepped = self
                .solver
                .step(&mut system, t, h, &mut self.x, true)
                .and_then(|()| model.check_states(&self.x, t_next))
                .and_then(|()| model.outputs(t_next, &self.x, &self.xd, &mut self.ws));
            match stepped {
                Ok(()) => {
                    self.done = k + 1;
                    self.record();
                }
                Err(fault) => self.fail(fault),
            }
        }
        self.wall_s += started.elapsed().as_secs_f64();
    }

    /// The time after `step` steps: `t0 + step·dt` (computed, never accumulated), except that
    /// the last step of a run whose span is not a whole number of steps ends exactly on `t_end`.
    fn time(&self, step: u64) -> f64 {
        if step == self.steps && self.short_last {
            self.settings.t_end
        } else {
            self.settings.t0 + step as f64 * self.settings.dt
        }
    }

    fn record(&mut self) {
        let (step, last) = (self.done, self.done == self.steps);
        let t = self.time(step);
        let signals = &self.ws.signals;
        self.log.record(step, last, t, signals);
        self.probes.record(step, last, t, signals);
        for (b, history) in &mut self.histories {
            if history.t.len() == history.t.capacity() {
                continue;
            }
            history.t.push(t);
            for (slot, (_, data)) in self.model.input_slots(*b).iter().zip(&mut history.ports) {
                data.extend_from_slice(&signals[slot.range()]);
            }
        }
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

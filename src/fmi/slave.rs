//! One co-simulation instance of a diagram, whatever the FMI version calling it: parameters and
//! inputs set from outside, the diagram built at the end of initialisation and stepped by its
//! own solver from communication point to communication point.

use std::path::PathBuf;

use crate::diagram::Overrides;
use crate::model::Model;
use crate::sim::{Recording, Run};

use super::variables::{Causality, Place, Variable, variables};

/// A diagram being co-simulated.
pub struct Slave {
    diagram: PathBuf,
    /// The settings the FMU was exported with (`--set`, `--variant`).
    base: Overrides,
    /// The variables, by value reference.
    pub variables: Vec<Variable>,
    /// What was set (else the start values) of the parameters and inputs, by value reference.
    values: Vec<f64>,
    start_time: f64,
    stop_time: Option<f64>,
    /// A fixed-step method's grid (t0, dt): communication points must lie on it.
    grid: Option<(f64, f64)>,
    live: Option<Live>,
}

/// The built model and its run.
struct Live {
    run: Option<Run<'static>>,
    model: *mut Model,
}

// SAFETY: `model` is owned by `Live` alone (a leaked box, freed in `drop`), and the run that
// borrows it is dropped first; nothing else aliases either.
unsafe impl Send for Live {}

impl Live {
    fn new(model: Model, settings: &crate::diagram::SolverSettings) -> Self {
        let model = Box::into_raw(Box::new(model));
        // SAFETY: the model lives until `drop`, which ends the run first.
        let borrowed: &'static Model = unsafe { &*model };
        let recording = Recording {
            log_every: 1,
            ..Recording::default()
        };
        Self {
            run: Some(Run::new(borrowed, settings, recording)),
            model,
        }
    }

    fn run(&mut self) -> &mut Run<'static> {
        self.run.as_mut().expect("a live instance has its run")
    }

    fn signals(&self) -> &[f64] {
        self.run
            .as_ref()
            .expect("a live instance has its run")
            .signals()
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        self.run = None;
        // SAFETY: `model` came from `Box::into_raw` in `new`, and the run borrowing it is gone.
        drop(unsafe { Box::from_raw(self.model) });
    }
}

impl Slave {
    /// An instance of the diagram at `diagram` with the export's settings `base`: built once
    /// to list its variables (and to report a broken diagram now).
    pub fn new(diagram: PathBuf, base: Overrides) -> Result<Self, String> {
        let (model, info) = crate::pipeline::build(&diagram, &base).map_err(|e| e.to_string())?;
        let variables = variables(&model, &info).map_err(|e| e.to_string())?;
        let values = variables.iter().map(|v| v.start.unwrap_or(0.0)).collect();
        Ok(Self {
            diagram,
            base,
            variables,
            values,
            start_time: info.solver.t0,
            stop_time: None,
            grid: None,
            live: None,
        })
    }

    /// The experiment's start and (if given) stop time.
    pub fn setup(&mut self, start_time: f64, stop_time: Option<f64>) {
        self.start_time = start_time;
        self.stop_time = stop_time;
    }

    fn variable(&self, vr: u32) -> Result<&Variable, String> {
        self.variables.get(vr as usize).ok_or_else(|| {
            format!(
                "no variable has value reference {vr} (the FMU has {})",
                self.variables.len()
            )
        })
    }

    /// Sets a parameter (before the end of initialisation) or an input.
    pub fn set(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let variable = self.variable(vr)?.clone();
        if !value.is_finite() {
            return Err(format!("`{}` cannot be set to {value}", variable.name));
        }
        match (&variable.causality, &variable.place, &mut self.live) {
            (Causality::Parameter, _, Some(_)) => Err(format!(
                "parameter `{}` is fixed once initialisation has ended; set it before fmi2ExitInitializationMode / fmi3ExitInitializationMode",
                variable.name
            )),
            (Causality::Parameter, _, None) => {
                self.values[vr as usize] = value;
                Ok(())
            }
            (Causality::Input, Place::Discrete(xd), live) => {
                let xd = *xd;
                self.values[vr as usize] = value;
                if let Some(live) = live {
                    live.run().set_discrete_state(xd..xd + 1, &[value]);
                }
                Ok(())
            }
            _ => Err(format!(
                "`{}` is an {} and cannot be set",
                variable.name,
                variable.causality.as_str()
            )),
        }
    }

    /// The value of a variable: a parameter's or input's as set, a signal's at the current
    /// communication point (after initialisation).
    pub fn get(&self, vr: u32) -> Result<f64, String> {
        let variable = self.variable(vr)?;
        match (&variable.place, &self.live) {
            (Place::Time, _) => Ok(self.time()),
            (Place::Signal(i), Some(live)) => Ok(live.signals()[*i]),
            (Place::Signal(_), None) => Err(format!(
                "`{}` is computed: it has a value once initialisation has ended",
                variable.name
            )),
            _ => Ok(self.values[vr as usize]),
        }
    }

    /// Ends initialisation: builds the diagram with the parameters set and starts its run at
    /// the start time with the inputs set.
    pub fn initialize(&mut self) -> Result<(), String> {
        let mut overrides = self.base.clone();
        overrides.sets.extend(
            self.variables
                .iter()
                .filter(|v| {
                    v.causality == Causality::Parameter
                        && Some(self.values[v.vr as usize]) != v.start
                })
                .map(|v| (v.name.clone(), self.values[v.vr as usize].to_string())),
        );
        let (model, info) =
            crate::pipeline::build(&self.diagram, &overrides).map_err(|e| e.to_string())?;
        let table = variables(&model, &info).map_err(|e| e.to_string())?;
        let same = |a: &Variable, b: &Variable| a.name == b.name && a.place == b.place;
        if table.len() != self.variables.len()
            || table.iter().zip(&self.variables).any(|(a, b)| !same(a, b))
        {
            return Err(
                "the parameters set change the diagram's structure (its signals or their widths); an FMU's variables are fixed when it is exported"
                    .into(),
            );
        }
        let mut settings = info.solver.clone();
        settings.t0 = self.start_time;
        settings.t_end = self
            .stop_time
            .unwrap_or(settings.t_end.max(self.start_time));
        if settings.t_end < settings.t0 {
            return Err(format!(
                "the stop time {} s is before the start time {} s",
                settings.t_end, settings.t0
            ));
        }
        self.grid = (!settings.method.is_variable_step()).then_some((settings.t0, settings.dt));
        let mut live = Live::new(model, &settings);
        for v in self
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
        {
            if let Place::Discrete(xd) = v.place {
                live.run()
                    .set_discrete_state(xd..xd + 1, &[self.values[v.vr as usize]]);
            }
        }
        if let Some(failure) = live.run().failure() {
            return Err(failure.to_string());
        }
        self.live = Some(live);
        Ok(())
    }

    /// One communication step from `t` to `t + h`, the inputs held.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let live = self
            .live
            .as_mut()
            .ok_or("doStep before initialisation has ended")?;
        let run = live.run();
        let now = run.time();
        let tol = 1e-9 * now.abs().max(1.0);
        if (t - now).abs() > tol {
            return Err(format!(
                "doStep from t = {t} s, but the diagram is at t = {now} s"
            ));
        }
        if h.is_nan() || h <= 0.0 {
            return Err(format!("the communication step must be > 0, not {h}"));
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + tol
        {
            return Err(format!(
                "doStep to t = {} s passes the stop time {stop} s",
                t + h
            ));
        }
        if let Some((t0, dt)) = self.grid {
            let steps = (t + h - t0) / dt;
            if (steps - steps.round()).abs() > 1e-6 {
                return Err(format!(
                    "t = {} s is not on the diagram's fixed-step grid (t0 = {t0} s, dt = {dt} s): make the communication step a multiple of dt",
                    t + h
                ));
            }
        }
        run.advance_to(t + h, None);
        match run.failure() {
            Some(failure) => Err(failure.to_string()),
            None => Ok(()),
        }
    }

    /// Back to the state after instantiation: values to their starts, no run.
    pub fn reset(&mut self) {
        self.live = None;
        for (value, v) in self.values.iter_mut().zip(&self.variables) {
            *value = v.start.unwrap_or(0.0);
        }
    }

    /// The current time of the run (the start time before initialisation has ended).
    pub fn time(&self) -> f64 {
        self.live
            .as_ref()
            .and_then(|l| l.run.as_ref())
            .map_or(self.start_time, |r| r.time())
    }
}

//! The model's side of the accelerated mode ([`crate::accel`]): its plans lowered into
//! programs, and the helpers through which the compiled code calls the blocks it does not
//! inline.

use std::collections::HashMap;
use std::ffi::c_void;
use std::sync::atomic::AtomicBool;

use super::emitted::{EmittedForms, Form};
use super::{Evaluation, Held, Kernel, Model, ModelFault, Plan, Point, Task, Workspace};
use crate::accel::program::{FormulaOp, Instr, Program};
use crate::accel::runtime::{BINARY, Frame, Helpers, SIN_COS, Sink, StepFrame, UNARY};
use crate::accel::{Compiled, Constants, Report, Rk4Step};
use crate::blocks::Inline;
use crate::blocks::emit::{Binary, Emitter, Num, Unary};

/// The most signals, states or numbers an accelerated model may index (the code's offsets
/// are 32-bit).
const MAX_INDEX: usize = 1 << 28;

/// The most scalar operations one compiled evaluation may hold: the code is straight-line
/// (no loops), so a model of wider signals runs interpreted rather than compile for minutes.
pub const MAX_PROGRAM_OPS: usize = 1_000_000;

/// A model's compiled evaluations: one function for each of [`Model::compiled_evaluations`].
#[derive(Debug)]
pub(super) struct Accelerated {
    compiled: Compiled,
    evaluations: &'static [Evaluation],
    /// The compiled solver stage, which the compiled RK4 step calls when it does not hold
    /// its stages inline (the code lives as long as `compiled`).
    stage: Option<crate::accel::runtime::Entry>,
}

/// The buffer a run taking compiled RK4 steps ([`Model::rk4_steps`]) keeps for them: a called
/// stage's states and derivatives.
#[derive(Debug)]
pub struct StepBuffers {
    work: Vec<f64>,
}

/// Fixed RK4 steps for [`Model::rk4_steps`] to take: the first from `t` of `h` to `t_next`,
/// each after it of `dt` to the next point `t0 + k·dt` of the grid, at most `steps` (at least
/// one), each step's end recorded into `times` and its row into `sinks`; the steps stop early
/// when `interrupt` is set.
#[derive(Debug, Clone, Copy)]
pub struct Rk4Steps<'s> {
    /// The first step's start (s).
    pub t: f64,
    /// Its length (s).
    pub h: f64,
    /// Its end (s).
    pub t_next: f64,
    /// The grid's start (s).
    pub t0: f64,
    /// The grid's step (s).
    pub dt: f64,
    /// The index `k` of the grid point the first step ends on.
    pub end_index: u64,
    /// The most steps.
    pub steps: u64,
    /// Where each step's end goes, with room for a time per step.
    pub times: *mut f64,
    /// The recorders that take each step's row, with room for a row per step.
    pub sinks: &'s [Sink],
    /// The run's interrupt.
    pub interrupt: Option<&'s AtomicBool>,
}

/// What [`Model::rk4_steps`] took.
#[derive(Debug)]
pub struct Rk4Taken {
    /// The steps that went well, each one's row recorded into the sinks.
    pub done: u64,
    /// The step after them, when it was taken but did not go all well (its row not
    /// recorded): fine but without the derivatives at its end (`Ok`), or its outputs' fault.
    pub last: Option<Result<(), ModelFault>>,
}

/// The most scalar operations of a solver stage that a compiled RK4 step holds inline three
/// times; a larger stage is called (its code then stays in the instruction cache).
const STAGE_INLINE_OPS: usize = 1000;

/// What the helpers need during one compiled evaluation.
struct Env<'a> {
    model: &'a Model,
    plan: &'a Plan,
    p: &'a Point<'a>,
    base: *mut f64,
    scratch: &'a mut [f64],
    /// The derivatives (the model's `n_states`), null when the evaluation computes none.
    dx: *mut f64,
}

/// The evaluation's derivatives at `dx` (`n` values), when it computes them (`dx` not null).
///
/// # Safety
/// A non-null `dx` points to `n` values that nothing else uses while the slice lives (the
/// compiled code waits for the helper).
unsafe fn derivatives<'a>(dx: *mut f64, n: usize) -> Option<&'a mut [f64]> {
    // SAFETY: as the caller promises.
    (!dx.is_null()).then(|| unsafe { std::slice::from_raw_parts_mut(dx, n) })
}

/// What a model's lowering shares between its programs.
struct Lowering<'a> {
    /// Whether the run holds zero-crossing modes ([`Model::accelerate`]).
    holds_modes: bool,
    /// The table of numbers the programs read.
    consts: &'a mut Vec<f64>,
    /// Per block, whether a program calls it through the engine.
    called: &'a mut [bool],
    /// Each block's compiled forms, made once for every program that has them (with their
    /// numbers once in the table).
    forms: &'a mut HashMap<Form, Option<Vec<Instr>>>,
    /// The forms an earlier case of the model's structure emitted (a sweep's).
    earlier: Option<&'a EmittedForms>,
}

/// A model's programs, the table of numbers they read, and how many blocks they call.
struct Lowered {
    programs: Vec<Program>,
    consts: Vec<f64>,
    called: usize,
}

/// Which of a block's emissions a formula holds.
#[derive(Debug, Clone, Copy)]
enum Emitted<'t> {
    /// The outputs the task writes.
    Outputs(&'t Task),
    Derivatives,
}

/// The emitter that records a block's arithmetic as a formula of the program, its numbers
/// appended to the model's table.
struct Formula<'a> {
    ops: Vec<FormulaOp>,
    consts: &'a mut Vec<f64>,
}

impl Formula<'_> {
    fn push(&mut self, op: FormulaOp) -> Num {
        self.ops.push(op);
        Num(self.ops.len() - 1)
    }

    /// The number of value `n` when it is a constant of the table.
    fn constant_of(&self, n: Num) -> Option<f64> {
        match self.ops[n.0] {
            FormulaOp::Const(i) => Some(self.consts[i]),
            _ => None,
        }
    }
}

impl Emitter for Formula<'_> {
    fn constant(&mut self, value: f64) -> Num {
        self.consts.push(value);
        self.push(FormulaOp::Const(self.consts.len() - 1))
    }

    fn time(&mut self) -> Num {
        self.push(FormulaOp::Time)
    }

    fn step_time(&mut self) -> Num {
        self.push(FormulaOp::StepTime)
    }

    /// An operation on two constants is computed now (the same Rust operation, so the same
    /// bits): in a sweep its result is one more number of each case's table.
    fn binary(&mut self, op: Binary, a: Num, b: Num) -> Num {
        match (self.constant_of(a), self.constant_of(b)) {
            (Some(x), Some(y)) => self.constant(op.apply(x, y)),
            _ => self.push(FormulaOp::Binary(op, a.0, b.0)),
        }
    }

    /// A function of a constant is computed now, as [`Formula::binary`].
    fn unary(&mut self, f: Unary, a: Num) -> Num {
        match self.constant_of(a) {
            Some(x) => self.constant(f.apply(x)),
            None => self.push(FormulaOp::Unary(f, a.0)),
        }
    }

    fn select(&mut self, condition: Num, a: Num, b: Num) -> Num {
        self.push(FormulaOp::Select(condition.0, a.0, b.0))
    }
}

static HELPERS: Helpers = Helpers {
    task: task_helper,
    derivatives: derivatives_helper,
    unary: UNARY,
    binary: BINARY,
    sin_cos: SIN_COS,
};

/// Runs task `index` of the plan through the block (the compiled code checks what it wrote;
/// the derivatives it computes are checked here). A panic does not cross into the compiled
/// code: it makes the evaluation fail, and the reference evaluation meets it again in Rust.
///
/// # Safety
/// `env` is the [`Env`] of the running evaluation.
unsafe extern "C" fn task_helper(env: *mut c_void, index: u64) -> u32 {
    // SAFETY: as the caller promises.
    let call = || unsafe { run_task(env, index) };
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)).unwrap_or(1)
}

/// [`task_helper`]'s work.
///
/// # Safety
/// As for [`task_helper`].
unsafe fn run_task(env: *mut c_void, index: u64) -> u32 {
    // SAFETY: the compiled code passes back the frame's env (caller).
    let Env {
        model,
        plan,
        p,
        base,
        scratch,
        dx,
    } = unsafe { &mut *env.cast::<Env>() };
    // SAFETY: the index is a task of the plan the program was lowered from.
    let task = unsafe { plan.tasks.get_unchecked(index as usize) };
    // SAFETY: as in `Model::fast`: the buffers have the model's sizes and only `base`
    // reaches the signal buffer during the evaluation; the code waits for the call.
    let mut dx = unsafe { derivatives(*dx, model.n_states) };
    let fine = unsafe { model.run_task(task, p, *base, scratch, dx.as_deref_mut()) }.is_ok();
    let derivatives_finite = match dx {
        Some(dx) if task.derivatives => dx[task.x.clone()].iter().all(|v| v.is_finite()),
        _ => true,
    };
    u32::from(!(fine && derivatives_finite))
}

/// Computes block `index`'s derivatives through the block, then checks them (a panic as in
/// [`task_helper`]).
///
/// # Safety
/// `env` is the [`Env`] of the running evaluation, with derivatives.
unsafe extern "C" fn derivatives_helper(env: *mut c_void, index: u64) -> u32 {
    // SAFETY: as the caller promises.
    let call = || unsafe { run_derivatives(env, index) };
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)).unwrap_or(1)
}

/// [`derivatives_helper`]'s work.
///
/// # Safety
/// As for [`derivatives_helper`].
unsafe fn run_derivatives(env: *mut c_void, index: u64) -> u32 {
    // SAFETY: as in `task_helper`.
    let env = unsafe { &*env.cast::<Env>() };
    let b = index as usize;
    let model = env.model;
    // SAFETY: the code waits for the call.
    let Some(dx) = (unsafe { derivatives(env.dx, model.n_states) }) else {
        return 1;
    };
    // SAFETY: the signal buffer is read only, between the code's writes.
    let signals = unsafe { std::slice::from_raw_parts(env.base, model.n_signals) };
    let fine = model.block_derivatives(b, env.p, signals, dx).is_ok();
    u32::from(!(fine && dx[model.blocks[b].x.clone()].iter().all(|v| v.is_finite())))
}

impl Model {
    /// Compiles the model's evaluations ([`crate::accel`]); afterwards every evaluation runs
    /// the compiled code. `holds_modes`: whether the run holds zero-crossing modes (it locates
    /// crossings); if not, a block with kinks is compiled as it computes with no mode held.
    /// `rk4`: whether the run takes fixed RK4 steps; then a model whose blocks are all
    /// compiled has its whole step compiled too ([`Model::rk4_steps`]). `earlier`: the forms
    /// an earlier case of the same structure emitted (a sweep's), which the blocks it shares
    /// with this model take over.
    /// `Err` says why it cannot be (the model then stays interpreted).
    pub fn accelerate(
        &mut self,
        constants: &Constants,
        holds_modes: bool,
        rk4: bool,
        earlier: Option<&EmittedForms>,
    ) -> Result<Report, String> {
        let Lowered {
            programs,
            consts,
            called,
        } = self.lower(holds_modes, earlier)?;
        let evaluations = self.compiled_evaluations();
        let at = |e: Evaluation| evaluations.iter().position(|&f| f == e);
        // a step starts with the derivatives the outputs left; after a discrete update, with
        // those the step before computed after its outputs when the update only latches
        // signals, else with the after-update stage
        let after_update = at(Evaluation::StageAfterUpdate);
        let (first, next, outputs) = match &self.latches {
            _ if self.n_discrete == 0 => (None, None, at(Evaluation::OutputsAndDerivatives)),
            Some(latches) => (
                None,
                after_update.map(|i| (i, latches.clone())),
                at(Evaluation::Outputs),
            ),
            None => (after_update, None, at(Evaluation::Outputs)),
        };
        let rk4_step = match (at(Evaluation::Stage), outputs) {
            (Some(stage), Some(outputs))
                if rk4 && self.n_states > 0 && !programs.iter().any(Program::calls_the_engine) =>
            {
                Some(Rk4Step {
                    first,
                    stage,
                    outputs,
                    next,
                    n_states: self.n_states,
                    n_discrete: self.n_discrete,
                    call_stages: programs[stage].scalar_ops() > STAGE_INLINE_OPS,
                })
            }
            _ => None,
        };
        let (compiled, report) = Compiled::new(
            &programs,
            rk4_step.as_ref(),
            consts,
            constants,
            (self.blocks.len() - called, called),
        )?;
        let stage = at(Evaluation::Stage).map(|i| {
            // SAFETY: function `i` is the stage compiled from this model's program.
            unsafe { compiled.entry(i) }
        });
        self.accelerated = Some(Accelerated {
            compiled,
            evaluations,
            stage,
        });
        Ok(report)
    }

    /// The evaluations the model's runs ask for, which it compiles: its outputs alone and
    /// the two kinds of stage when it has discrete states; else its outputs with its
    /// derivatives (which [`Model::outputs_within`] uses for the outputs alone) and a stage.
    fn compiled_evaluations(&self) -> &'static [Evaluation] {
        if self.n_discrete > 0 {
            &[
                Evaluation::Outputs,
                Evaluation::Stage,
                Evaluation::StageAfterUpdate,
            ]
        } else {
            &[Evaluation::OutputsAndDerivatives, Evaluation::Stage]
        }
    }

    /// The table of numbers the model's compiled evaluations would read (what a sweep
    /// compares between the cases of a structure, [`crate::accel::SharedNumbers`]).
    pub fn accelerated_numbers(&self, holds_modes: bool) -> Result<Vec<f64>, String> {
        Ok(self.lower(holds_modes, None)?.consts)
    }

    /// The model's [`Model::compiled_evaluations`] as programs (the blocks' forms taken
    /// over from `earlier` where it has them), or why they cannot be compiled.
    fn lower(&self, holds_modes: bool, earlier: Option<&EmittedForms>) -> Result<Lowered, String> {
        if [self.n_signals, self.n_states, self.n_discrete]
            .iter()
            .any(|&n| n > MAX_INDEX)
        {
            return Err(format!(
                "the model has more than {MAX_INDEX} signals or states"
            ));
        }
        if let Some(&(i, v)) = self.defaults.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!(
                "the unconnected input at signal {i} reads {v}: every evaluation would fail"
            ));
        }
        let mut consts = Vec::new();
        let mut called = vec![false; self.blocks.len()];
        let mut forms = HashMap::new();
        let mut programs = Vec::new();
        for &evaluation in self.compiled_evaluations() {
            let mut lowering = Lowering {
                holds_modes,
                consts: &mut consts,
                called: &mut called,
                forms: &mut forms,
                earlier,
            };
            let with_dx = evaluation != Evaluation::Outputs;
            let program = self.program(self.plan_of(evaluation), with_dx, &mut lowering);
            programs.push(match evaluation {
                Evaluation::Stage | Evaluation::StageAfterUpdate => program.without_signal_writes(),
                Evaluation::Outputs | Evaluation::OutputsAndDerivatives => program,
            });
        }
        if let Some(ops) = programs
            .iter()
            .map(Program::scalar_ops)
            .find(|&ops| ops > MAX_PROGRAM_OPS)
        {
            return Err(format!(
                "an evaluation of this model is {ops} scalar operations, more than the \
                 {MAX_PROGRAM_OPS} the accelerated mode compiles (its code has no loops)"
            ));
        }
        Ok(Lowered {
            programs,
            consts,
            called: called.iter().filter(|&&c| c).count(),
        })
    }

    /// Plan `plan` as a program (with the derivatives it computes when `with_dx`).
    fn program(&self, plan: &Plan, with_dx: bool, lowering: &mut Lowering) -> Program {
        let Lowering {
            holds_modes,
            ref mut consts,
            ref mut called,
            ref mut forms,
            earlier,
        } = *lowering;
        let mut instrs = Vec::with_capacity(plan.tasks.len());
        let slot = |consts: &mut Vec<f64>, v: f64| {
            consts.push(v);
            consts.len() - 1
        };
        for (index, task) in plan.tasks.iter().enumerate() {
            let before = instrs.len();
            match task.kernel {
                Kernel::Call => {}
                Kernel::Fold {
                    init,
                    ref terms,
                    out,
                } => instrs.push(Instr::Fold {
                    init: slot(consts, init),
                    terms: self.kernels.fold_terms[terms.clone()].to_vec(),
                    out,
                }),
                Kernel::Scale {
                    gain,
                    from,
                    to,
                    len,
                } => instrs.push(Instr::Scale {
                    gain: slot(consts, gain),
                    from,
                    to,
                    len,
                }),
                Kernel::Copy { ref pieces } => {
                    instrs.extend(
                        self.kernels.copies[pieces.clone()]
                            .iter()
                            .map(|&(from, to, len)| Instr::Copy { from, to, len }),
                    );
                }
                Kernel::Values { from, to, len } => {
                    let start = consts.len();
                    consts.extend_from_slice(&self.kernels.constants[from..from + len]);
                    instrs.push(Instr::Values {
                        from: start,
                        to,
                        len,
                    });
                }
                Kernel::Discrete { from, to, len } => {
                    instrs.push(Instr::Discrete { from, to, len })
                }
            }
            if task.kernel == Kernel::Call {
                let key = Form::Task {
                    block: task.block,
                    ports: task.ports.clone(),
                    derivatives: task.derivatives && with_dx,
                };
                let found = forms.entry(key.clone()).or_insert_with(|| {
                    self.form_of(earlier, &key, task.block, holds_modes, consts, |consts| {
                        self.task_forms(task, with_dx, holds_modes, consts)
                    })
                });
                instrs.extend(found.iter().flatten().cloned());
            }
            if instrs.len() == before {
                let writes = self
                    .port_ranges(task)
                    .map(|r| (r.start, r.end - r.start))
                    .collect();
                instrs.push(Instr::Call {
                    task: index,
                    writes,
                });
                called[task.block] = true;
            }
        }
        if with_dx {
            for &b in &plan.derivatives {
                let key = Form::Derivatives(b);
                let emitted = forms.entry(key.clone()).or_insert_with(|| {
                    self.form_of(earlier, &key, b, holds_modes, consts, |consts| {
                        (!self.may_hold_modes(b, holds_modes))
                            .then(|| self.formula(b, Emitted::Derivatives, consts))
                            .flatten()
                            .map(|f| vec![f])
                    })
                });
                match emitted {
                    Some(formula) => instrs.extend(formula.iter().cloned()),
                    None => {
                        called[b] = true;
                        instrs.push(Instr::CallDerivatives { block: b });
                    }
                }
            }
        }
        Program::new(instrs, self.n_signals)
    }

    /// Block `b`'s form `form` as `emit` makes it, or as `earlier` kept it from this same
    /// block; a form that is none leaves no numbers in `consts`.
    fn form_of(
        &self,
        earlier: Option<&EmittedForms>,
        form: &Form,
        b: usize,
        holds_modes: bool,
        consts: &mut Vec<f64>,
        emit: impl FnOnce(&mut Vec<f64>) -> Option<Vec<Instr>>,
    ) -> Option<Vec<Instr>> {
        match earlier {
            Some(kept) => kept.form(form, holds_modes, self.blocks[b].block.arc(), consts, emit),
            None => {
                let mark = consts.len();
                let found = emit(consts);
                if found.is_none() {
                    consts.truncate(mark);
                }
                found
            }
        }
    }

    /// A called task as compiled arithmetic, when each part of it has a form and its block
    /// holds no mode (`holds_modes`: the run may hold them): the outputs it writes and the
    /// derivatives it computes with them; its numbers appended to `consts`.
    fn task_forms(
        &self,
        task: &Task,
        with_dx: bool,
        holds_modes: bool,
        consts: &mut Vec<f64>,
    ) -> Option<Vec<Instr>> {
        let cb = &self.blocks[task.block];
        if self.may_hold_modes(task.block, holds_modes) {
            return None;
        }
        let written: usize = self.port_ranges(task).map(|r| r.len()).sum();
        let mut instrs = Vec::new();
        if written > 0 {
            match cb.block.inline() {
                Some(Inline::ContinuousState)
                    if cb.x.len() == cb.out_len && written == cb.out_len =>
                {
                    instrs.push(Instr::State {
                        from: cb.x.start,
                        to: cb.out_start,
                        len: cb.out_len,
                    })
                }
                // a formula reads all its inputs before it writes an output, so it may write
                // in place even where the block's call may not
                _ => instrs.push(self.formula(task.block, Emitted::Outputs(task), consts)?),
            }
        }
        if task.derivatives && with_dx {
            instrs.push(self.formula(task.block, Emitted::Derivatives, consts)?);
        }
        Some(instrs)
    }

    /// Whether block `b` may hold a zero-crossing mode in this run (`holds_modes`: the run
    /// locates crossings): then it is called, as its evaluation depends on the mode.
    fn may_hold_modes(&self, b: usize, holds_modes: bool) -> bool {
        holds_modes && self.blocks[b].zc.clone().any(|k| self.crossing_matters[k])
    }

    /// What block `b` emits ([`Block::emit`](crate::blocks::Block::emit) or
    /// [`Block::emit_derivatives`](crate::blocks::Block::emit_derivatives)) as one formula
    /// (of the outputs, those the task writes), its numbers appended to `consts`; `None` (and
    /// `consts` as it was) when it emits none.
    fn formula(&self, b: usize, what: Emitted, consts: &mut Vec<f64>) -> Option<Instr> {
        let cb = &self.blocks[b];
        let mark = consts.len();
        let mut formula = Formula {
            ops: Vec::new(),
            consts,
        };
        let inputs: Vec<Num> = self.input_slots[cb.inputs.clone()]
            .iter()
            .flat_map(|s| s.range())
            .map(|i| formula.push(FormulaOp::Signal(i)))
            .collect();
        let x: Vec<Num> =
            cb.x.clone()
                .map(|i| formula.push(FormulaOp::State(i)))
                .collect();
        let (values, n) = match what {
            Emitted::Outputs(_) => (cb.block.emit(&mut formula, &x, &inputs), cb.out_len),
            Emitted::Derivatives => (
                cb.block.emit_derivatives(&mut formula, &x, &inputs),
                cb.x.len(),
            ),
        };
        let ops = formula.ops;
        let Some(values) = values.filter(|v| v.len() == n) else {
            consts.truncate(mark);
            return None;
        };
        Some(match what {
            Emitted::Outputs(task) => {
                let outputs = self
                    .port_ranges(task)
                    .flatten()
                    .map(|i| (i, values[i - cb.out_start].0))
                    .collect();
                Instr::formula(ops, outputs, Vec::new())
            }
            Emitted::Derivatives => {
                let derivatives = cb.x.clone().zip(values.iter().map(|v| v.0)).collect();
                Instr::formula(ops, Vec::new(), derivatives)
            }
        })
    }

    /// `evaluation` compiled (`dx` given exactly when it computes the derivatives): whether
    /// it went well, as [`Model::fast`]. Not inlined, so that the interpreter's loop in
    /// `fast` keeps its registers.
    #[inline(never)]
    pub(super) fn fast_compiled(
        &self,
        accelerated: &Accelerated,
        evaluation: Evaluation,
        p: &Point,
        signals: &mut [f64],
        scratch: &mut [f64],
        dx: Option<&mut [f64]>,
    ) -> bool {
        let Some(entry) = accelerated
            .evaluations
            .iter()
            .position(|&e| e == evaluation)
        else {
            // not compiled for this model (no caller asks for it): the reference evaluation
            return false;
        };
        debug_assert_eq!(dx.is_some(), evaluation != Evaluation::Outputs);
        let plan = self.plan_of(evaluation);
        let base = signals.as_mut_ptr();
        let dx = dx.map_or(std::ptr::null_mut(), |dx| dx.as_mut_ptr());
        let mut env = Env {
            model: self,
            plan,
            p,
            base,
            scratch,
            dx,
        };
        let mut frame = Frame {
            signals: base,
            x: p.x.as_ptr(),
            xd: p.xd.as_ptr(),
            dx,
            consts: std::ptr::null(),
            t: p.t,
            t_step: p.t_step,
            env: (&raw mut env).cast(),
            helpers: &HELPERS,
            outlined: std::ptr::null(),
        };
        // SAFETY: the buffers have the model's sizes (`check_lengths`), the programs were
        // lowered from this model, and the env is this evaluation's.
        unsafe { accelerated.compiled.run(entry, &mut frame) }
    }

    /// Fixed RK4 steps, all compiled, as `steps` asks ([`Rk4Steps`]), when the model has them
    /// and the workspace holds what [`Model::outputs`] (and [`Model::update`], for a model
    /// with discrete states) left at `(steps.t, x)`: `None` when none was taken (no compiled
    /// step, or a non-finite value in the first step's stages or new state: nothing the
    /// engine's own step reads has changed, and it takes the step and finds the fault). Taken,
    /// `x` is the state at the end of the last step taken (`buffers`, from
    /// [`Model::step_buffers`], hold a called stage's values), the discrete states those the
    /// updates between the steps latched, and the workspace holds the outputs there as after
    /// [`Model::outputs`] ([`Rk4Taken`] says how many went well and how the last ended; when
    /// the compiled outputs were not all finite it evaluates them itself, to name the fault).
    ///
    /// # Safety
    /// `steps.times` has room for `steps.steps` times, each sink's `data` for as many of its
    /// rows, and each sink's `indices` are indices into this model's signal buffer.
    pub unsafe fn rk4_steps(
        &self,
        steps: &Rk4Steps,
        x: &mut [f64],
        buffers: &mut StepBuffers,
        xd: &mut [f64],
        ws: &mut Workspace,
    ) -> Option<Rk4Taken> {
        let work = &mut buffers.work;
        let accelerated = self.accelerated.as_ref()?;
        self.check_lengths(x, xd, ws);
        let t = steps.t;
        // the same point to the bit (stricter than the engine's test, which then decides)
        let same_x = x
            .iter()
            .zip(&ws.major_x)
            .fold(0, |differ, (a, b)| differ | (a.to_bits() ^ b.to_bits()))
            == 0;
        if !same_x || ws.major_t != t || work.len() != 2 * x.len() {
            return None;
        }
        let discrete = self.n_discrete > 0;
        let latches = discrete && self.latches.is_some();
        match ws.held {
            Held::Major { derivatives: true } if !discrete => {}
            Held::Updated { derivatives: true } if latches => {}
            // the first step after the update needs the derivatives there
            Held::Updated { derivatives: false } if latches => {
                let Workspace {
                    signals,
                    scratch,
                    dx,
                    modes,
                    ..
                } = &mut *ws;
                let p = Point::new(t, t, x, xd, modes);
                let after = Evaluation::StageAfterUpdate;
                if !self.fast_path(after, &p, signals, scratch, Some(&mut dx[..])) {
                    return None;
                }
            }
            Held::Updated { derivatives: false } if discrete && !latches => {}
            _ => return None,
        }
        let mut frame = Frame {
            signals: ws.signals.as_mut_ptr(),
            // written by each step, once the state at its end is finite
            x: x.as_mut_ptr(),
            // written by the updates between the steps
            xd: xd.as_mut_ptr(),
            dx: ws.dx.as_mut_ptr(),
            consts: std::ptr::null(),
            t,
            t_step: t,
            env: std::ptr::null_mut(),
            helpers: &HELPERS,
            outlined: std::ptr::null(),
        };
        /// What the code reads when no one can interrupt the run.
        static NEVER: AtomicBool = AtomicBool::new(false);
        let mut done = 0;
        let step = StepFrame {
            h: steps.h,
            t_next: steps.t_next,
            stage: accelerated.stage,
            work: work.as_mut_ptr(),
            steps: steps.steps.max(1),
            t0: steps.t0,
            dt: steps.dt,
            end_index: steps.end_index,
            done: &raw mut done,
            interrupt: steps.interrupt.unwrap_or(&NEVER).as_ptr().cast(),
            times: steps.times,
            sinks: steps.sinks.as_ptr(),
            n_sinks: steps.sinks.len() as u64,
        };
        // SAFETY: the buffers have the model's sizes (checked above), the times and sinks
        // room for a row per step and indices into the signals (the caller's promise), the
        // step was compiled from this model's programs, which call no block through the
        // engine (so `env` is not read). The interrupt is a byte that the code reads with a
        // plain load (atomic on the machines Cranelift compiles for).
        let status = unsafe { accelerated.compiled.run_rk4_step(&mut frame, &step) }?;
        if status == 1 && done == 0 {
            return None;
        }
        // the time step `j` of the call ended at
        let end_of = |j: u64| match j {
            0 => steps.t_next,
            _ => steps.t0 + (steps.end_index + j) as f64 * steps.dt,
        };
        // the workspace's copy of the state its outputs are of
        ws.major_x.copy_from_slice(x);
        let last = match status {
            // `x` is the state at the step's end, and the workspace's copy of it
            2 => {
                let outputs = self.outputs(end_of(done), x, xd, ws);
                return Some(Rk4Taken {
                    done,
                    last: Some(outputs),
                });
            }
            3 => Some(Ok(())),
            _ => None,
        };
        // the derivatives at the end (or after its update) came with the outputs
        let derivatives = last.is_none() && (!discrete || latches);
        ws.held = match (derivatives, discrete) {
            (true, false) => Held::Major { derivatives: true },
            (true, true) => Held::MajorBeforeUpdate,
            (false, _) => Held::Major { derivatives: false },
        };
        ws.major_t = match last {
            Some(_) => end_of(done),
            None => end_of(done - 1),
        };
        Some(Rk4Taken { done, last })
    }

    /// The buffers of a run's compiled RK4 steps.
    pub fn step_buffers(&self) -> StepBuffers {
        let n = self.n_states;
        StepBuffers {
            work: vec![0.0; 2 * n],
        }
    }

    /// Whether the model's fast path has `evaluation`: the interpreter has every one, the
    /// compiled code those of [`Model::compiled_evaluations`].
    pub(super) fn evaluates(&self, evaluation: Evaluation) -> bool {
        self.accelerated
            .as_ref()
            .is_none_or(|a| a.evaluations.contains(&evaluation))
    }

    /// Whether the model has its RK4 step compiled ([`Model::rk4_steps`]).
    pub fn has_rk4_step(&self) -> bool {
        self.accelerated
            .as_ref()
            .is_some_and(|a| a.compiled.has_rk4_step())
    }
}

//! Machine code for a [`Program`], by Cranelift.
//!
//! Each program becomes one function `fn(frame: *const Frame) -> u32` (0: fine, 1: the
//! evaluation failed and the interpreter's reference evaluation must find out why). A value
//! written in the function stays in a register for its later readers; only the buffer writes
//! remain. Every call (a block through the engine, a library function) goes through a pointer
//! in the frame's [`Helpers`], so the code holds no address: it is position-independent and
//! can be cached on disk and mapped again by another process (`super::cache`).

use std::collections::{HashMap, HashSet};

use cranelift_codegen::control::ControlPlane;
use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::{
    AbiParam, Block as IrBlock, BlockArg, Function, InstBuilder, MemFlagsData, Opcode, SigRef,
    Signature, StackSlot, StackSlotData, StackSlotKind, UserFuncName, Value, ValueDef, types,
};
use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};

use super::outline::{self, Outlines};
use super::program::{FormulaOp, Instr, Latch, Program};
use super::runtime::{Frame, Helpers, Sink, StepFrame};
use crate::blocks::FoldOp;
use crate::blocks::emit::{Binary, Unary};

/// The host's code generator, with the settings every program is compiled with (made once
/// per process).
pub fn host_isa() -> Result<&'static OwnedTargetIsa, String> {
    static ISA: std::sync::OnceLock<Result<OwnedTargetIsa, String>> = std::sync::OnceLock::new();
    ISA.get_or_init(make_host_isa)
        .as_ref()
        .map_err(Clone::clone)
}

fn make_host_isa() -> Result<OwnedTargetIsa, String> {
    let mut flags = settings::builder();
    for (name, value) in [
        ("opt_level", "speed"),
        ("enable_probestack", "true"),
        ("probestack_strategy", "inline"),
        ("unwind_info", "false"),
    ] {
        flags
            .set(name, value)
            .map_err(|e| format!("code generator setting {name}: {e}"))?;
    }
    let isa = cranelift_native::builder()
        .map_err(|e| format!("no code generator for this machine ({e})"))?;
    isa.finish(settings::Flags::new(flags))
        .map_err(|e| format!("code generator: {e}"))
}

/// What identifies the code generator: the part of the cache key that is not the program
/// (the target, the settings, and how this build's `min` and `max` break ties).
pub fn target_key(isa: &OwnedTargetIsa) -> String {
    let isa_flags: Vec<String> = isa.isa_flags().iter().map(|v| v.to_string()).collect();
    let ties = [Tie::of(Binary::Min), Tie::of(Binary::Max)];
    format!(
        "{} {} [{}] min/max ties {ties:?}",
        isa.triple(),
        isa.flags(),
        isa_flags.join(" ")
    )
}

/// Which of two equal operands Rust's `f64::min` or `max` returns, as this build computes it:
/// equal values have the same bits except +0 and −0, whose order Rust leaves to the
/// platform, so it is found by asking.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tie {
    /// The first operand (x86-64): the code computes it.
    First,
    /// Another rule: the code calls Rust's own `min` or `max`.
    Other,
}

impl Tie {
    fn of(op: Binary) -> Tie {
        // at run time, as the interpreter computes it (the compiler folds constant operands
        // by another rule)
        let negative = |a: f64, b: f64| {
            let (a, b) = std::hint::black_box((a, b));
            op.apply(a, b).is_sign_negative()
        };
        match (negative(0.0, -0.0), negative(-0.0, 0.0)) {
            (false, true) => Tie::First,
            _ => Tie::Other,
        }
    }
}

/// The machine code of `program`, which must need no relocation; the numbers of the table
/// that `in_code` gives are written into the code, the others read from the frame's table.
pub fn compile(
    program: &Program,
    in_code: &[Option<f64>],
    outlines: &Outlines,
    isa: &OwnedTargetIsa,
) -> Result<Vec<u8>, String> {
    let sig = status_signature(isa, 1);
    function(
        program,
        in_code,
        outlines,
        isa,
        sig,
        Returns::Status(1),
        |w| {
            w.instrs(program);
            Ok(None)
        },
    )
}

/// Function `k` of `outlines`, `fn(frame: *const Frame, rest: *mut f64, inputs: f64…) ->
/// f64` ([`outlined_signature`]): the formula's inputs in the order the formula reads them
/// ([`outline::is_input`]); it returns its first result and writes the others to `rest` (a
/// formula of one result has no `rest`). A formula cannot fail: a non-finite result is
/// checked where its caller writes it.
pub fn compile_outlined(
    outlines: &Outlines,
    k: usize,
    in_code: &[Option<f64>],
    isa: &OwnedTargetIsa,
) -> Result<Vec<u8>, String> {
    let none = Program::new(Vec::new(), 0);
    let formula = &outlines.functions()[k];
    let inputs = formula
        .ops
        .iter()
        .filter(|op| outline::is_input(op, in_code))
        .count();
    let n = formula.results.len();
    let sig = outlined_signature(isa.default_call_conv(), isa.pointer_type(), n, inputs);
    let pointers = 1 + usize::from(n > 1);
    function(&none, in_code, outlines, isa, sig, Returns::Number, |w| {
        let values = w.formula(formula.ops, Some(pointers));
        let (&first, others) = formula
            .results
            .split_first()
            .ok_or("a formula of no result")?;
        for (j, &v) in others.iter().enumerate() {
            let rest = w.params[1];
            w.store(rest, j, values[v]);
        }
        Ok(Some(values[first]))
    })
}

/// The signature of an outlined formula's function of `results` results and `inputs` inputs
/// ([`compile_outlined`]).
fn outlined_signature(
    call_conv: cranelift_codegen::isa::CallConv,
    pointer: types::Type,
    results: usize,
    inputs: usize,
) -> Signature {
    let mut sig = Signature::new(call_conv);
    let pointers = 1 + usize::from(results > 1);
    sig.params
        .extend(std::iter::repeat_n(AbiParam::new(pointer), pointers));
    sig.params
        .extend(std::iter::repeat_n(AbiParam::new(types::F64), inputs));
    sig.returns.push(AbiParam::new(types::F64));
    sig
}

/// What a compiled function returns.
#[derive(Debug, Clone, Copy)]
enum Returns {
    /// 0 when it went well, else the code of the exit it failed by; `u32` is the code of a
    /// failure after the body's last checkpoint.
    Status(u32),
    /// The number its body gives (an outlined formula's first result; it cannot fail).
    Number,
}

/// The signature of a function of `pointers` pointers returning a status.
fn status_signature(isa: &OwnedTargetIsa, pointers: usize) -> Signature {
    let mut sig = Signature::new(isa.default_call_conv());
    sig.params.extend(std::iter::repeat_n(
        AbiParam::new(isa.pointer_type()),
        pointers,
    ));
    sig.returns.push(AbiParam::new(types::I32));
    sig
}

/// What an RK4 step is made of ([`compile_rk4_step`]).
#[derive(Debug, Clone, Copy)]
pub struct StepPrograms<'a> {
    /// The first stage's program, when the derivatives at the step's start are not given
    /// (after a discrete update).
    pub first: Option<&'a Program>,
    /// A solver stage's program.
    pub stage: &'a Program,
    /// The program of the outputs at the step's end (with the derivatives, for a model
    /// without discrete states).
    pub outputs: &'a Program,
    /// The next step's first stage, after a discrete update that only latches signals into
    /// discrete states: computed at the step's end, as its derivatives.
    pub next: Option<(&'a Program, &'a [Latch])>,
    /// The model's continuous states.
    pub n_states: usize,
    /// The model's discrete states.
    pub n_discrete: usize,
    /// Whether the step calls the compiled `stage` ([`StepFrame::stage`]) rather than hold
    /// its three stages inline (a large model: code that fits the instruction cache).
    pub call_stages: bool,
}

/// Fixed RK4 steps as one function, `fn(frame: *const Frame, step: *const StepFrame) -> u32`:
/// a loop of at most `step.steps` steps, the first of `step.h` to `step.t_next`, each after it
/// of `step.dt` to the next point of the grid. Each has the arithmetic of
/// [`crate::solver::Rk4`] in its order: from the state `frame.x` at its start, the derivatives
/// there (the `first` stage's, when given, else read from `frame.dx`), the three stages
/// (inline, their states in registers, or calls of the compiled stage), the state at the end
/// (into `frame.x`, once it is finite), the outputs there, into the signals (with the
/// derivatives into `frame.dx`, or the `next` stage's after the latches), and its row into
/// the step frame's times and sinks; between two steps it writes the latched discrete states.
/// It returns 0 when every step went well (or the run was interrupted), else the code of the
/// step that failed: 1 when a stage or the new state did (having written nothing but
/// `step.work`), 2 when the outputs at the end did, 3 when only the `next` stage did; the
/// steps that went well before it are counted in `step.done`. A step that starts with the
/// `first` stage is the only one (the run makes the update before it). A
/// program that calls the engine cannot be part of it (the engine's blocks read the state
/// from the engine), and every stage must set every derivative.
pub fn compile_rk4_step(
    step: StepPrograms,
    in_code: &[Option<f64>],
    outlines: &Outlines,
    isa: &OwnedTargetIsa,
) -> Result<Vec<u8>, String> {
    let programs = [
        step.first,
        Some(step.stage),
        Some(step.outputs),
        step.next.map(|n| n.0),
    ];
    if programs.iter().flatten().any(|p| p.calls_the_engine()) {
        return Err("a block is called through the engine".into());
    }
    let stages = [step.first, Some(step.stage), step.next.map(|n| n.0)];
    if !stages
        .iter()
        .flatten()
        .all(|p| p.sets_every_derivative(step.n_states))
    {
        return Err("a stage leaves a derivative unset".into());
    }
    let last_code = if step.next.is_some() { 3 } else { 2 };
    let sig = status_signature(isa, 2);
    let returns = Returns::Status(last_code);
    function(step.stage, in_code, outlines, isa, sig, returns, |w| {
        w.rk4_step(step).map(|()| None)
    })
}

/// A function of signature `sig` returning what `returns` says, its body written by `body`
/// (the writer starts on `program`), which gives the number a [`Returns::Number`] function
/// returns.
#[allow(clippy::too_many_arguments)]
fn function<'a>(
    program: &'a Program,
    in_code: &'a [Option<f64>],
    outlines: &'a Outlines<'a>,
    isa: &OwnedTargetIsa,
    sig: Signature,
    returns: Returns,
    body: impl FnOnce(&mut FunctionWriter<'_, 'a>) -> Result<Option<Value>, String>,
) -> Result<Vec<u8>, String> {
    let pointer = isa.pointer_type();
    let call_conv = isa.default_call_conv();
    let mut func = Function::with_name_signature(UserFuncName::default(), sig);
    let mut fctx = FunctionBuilderContext::new();
    let builder = FunctionBuilder::new(&mut func, &mut fctx);
    let mut writer = FunctionWriter::new(builder, program, in_code, outlines, pointer, call_conv);
    let number = body(&mut writer)?;
    match (returns, number) {
        (Returns::Status(fail_code), None) => writer.finish(fail_code, isa.frontend_config()),
        (Returns::Number, Some(v)) => writer.finish_number(v, isa.frontend_config())?,
        _ => return Err("a function's body gave the wrong kind of result".into()),
    }
    let mut ctx = cranelift_codegen::Context::for_function(func);
    let code = ctx
        .compile(&**isa, &mut ControlPlane::default())
        .map_err(|e| {
            // the first line of Cranelift's report (a verifier's list can be long)
            let report = format!("{:?}", e.inner);
            let first: String = report.chars().take(300).collect();
            format!("code generation failed: {first}")
        })?;
    if !code.buffer.relocs().is_empty() {
        return Err("the generated code needs relocations".into());
    }
    Ok(code.code_buffer().to_vec())
}

/// Byte offset of a field of a `#[repr(C)]` struct, as Cranelift wants it.
macro_rules! offset {
    ($ty:ty, $field:ident) => {
        i32::try_from(std::mem::offset_of!($ty, $field)).expect("small struct")
    };
}

/// The pointers and numbers of the frame, loaded once at the function's entry.
struct FrameValues {
    signals: Value,
    x: Value,
    xd: Value,
    dx: Value,
    consts: Value,
    t: Value,
    t_step: Value,
    env: Value,
    helpers: Value,
    outlined: Value,
}

/// A value that depends on nothing but its operands during an evaluation (the table, the
/// states and the helpers do not change while it runs, the library functions are pure): the
/// function computes each once, where its first reader needs it. Cranelift merges equal
/// arithmetic itself, but not loads after stores nor calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Pure {
    Const(usize),
    State(usize),
    Helper(i32),
    Unary(Unary, Value),
    Binary(Binary, Value, Value),
}

/// How many elements of a list of the step frame (its sinks: a run's log and probes, then its
/// histories' ports) the code handles inline, before a loop takes the rest.
const INLINE_ELEMENTS: i64 = 2;

/// How often compiled RK4 steps read the run's interrupt: every this many steps (a power of
/// two).
const INTERRUPT_EVERY: i64 = 256;

/// How many sums the checked values go to.
const CHECK_SUMS: usize = 4;

/// Writes one program's function.
struct FunctionWriter<'b, 'a> {
    b: FunctionBuilder<'b>,
    program: &'a Program,
    /// The table's numbers that are written into the code.
    in_code: &'a [Option<f64>],
    /// The formulas the code holds once, which this function calls.
    outlines: &'a Outlines<'a>,
    frame: FrameValues,
    /// Each signal's value where this function computed it.
    known: Vec<Option<Value>>,
    /// The pure values computed so far.
    computed: HashMap<Pure, Value>,
    /// The condition each truth value (1.0 or 0.0 of a comparison) was made from, so that a
    /// choice or a logical operation by it tests the condition itself.
    conditions: HashMap<Value, Value>,
    /// Sums of the checked values, taken in turn: finite while they are all finite (a
    /// finite sum that overflows only sends the evaluation to the reference one, which
    /// finds nothing). Several, so that the additions do not wait on each other.
    checks: [Value; CHECK_SUMS],
    /// The sum the next checked value goes to.
    next_check: usize,
    /// Whether a value went to the sums since the last checkpoint.
    checked_since: bool,
    /// Whether the function can leave by a failure exit (a test of a check or a status).
    may_fail: bool,
    fail: IrBlock,
    /// The failure exits already closed by a checkpoint, with the code each returns.
    exits: Vec<(IrBlock, u32)>,
    sig_task: SigRef,
    /// A compiled evaluation's ([`super::runtime::Entry`]).
    sig_stage: SigRef,
    sig_unary: SigRef,
    sig_binary: SigRef,
    sig_sin_cos: SigRef,
    /// The calling convention (of the outlines' functions, whose signatures differ).
    call_conv: cranelift_codegen::isa::CallConv,
    /// Where a [`Helpers::sin_cos`] call writes its two values.
    sin_cos_slot: StackSlot,
    /// The frame of the compiled stage an RK4 step calls, once made.
    stage_frame: Option<StackSlot>,
    /// The function's parameters (the frame, and a step's [`StepFrame`]).
    params: Vec<Value>,
    /// The states the program reads, when they are values of this function (an RK4 step's
    /// stages) rather than the frame's `x`.
    states: Option<Vec<Value>>,
    /// The derivatives the program computes, kept as values rather than written to the
    /// frame's `dx` (an RK4 step's stages).
    derivatives: Option<Vec<Option<Value>>>,
    /// The discrete states the program reads, when they are values of this function (the
    /// next step's first stage, after the update) rather than the frame's `xd`.
    discrete: Option<Vec<Value>>,
    /// The steps an RK4 step's loop has done, which a failure exit writes
    /// ([`StepFrame::done`]).
    steps_done: Option<Value>,
}

/// Memory that only this evaluation touches, in bounds and aligned.
fn flags() -> MemFlagsData {
    MemFlagsData::trusted()
}

/// Memory that nothing writes while the function runs (the frame, the table of numbers, the
/// helpers): a load of it is a pure value, which the code generator drops where it is unused
/// and may move.
fn fixed() -> MemFlagsData {
    MemFlagsData::trusted().with_readonly().with_can_move()
}

impl<'b, 'a> FunctionWriter<'b, 'a> {
    fn new(
        mut b: FunctionBuilder<'b>,
        program: &'a Program,
        in_code: &'a [Option<f64>],
        outlines: &'a Outlines<'a>,
        pointer: types::Type,
        call_conv: cranelift_codegen::isa::CallConv,
    ) -> Self {
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        let params = b.block_params(entry).to_vec();
        let frame_ptr = params[0];
        let mut load = |ty, offset| b.ins().load(ty, fixed(), frame_ptr, offset);
        let frame = FrameValues {
            signals: load(pointer, offset!(Frame, signals)),
            x: load(pointer, offset!(Frame, x)),
            xd: load(pointer, offset!(Frame, xd)),
            dx: load(pointer, offset!(Frame, dx)),
            consts: load(pointer, offset!(Frame, consts)),
            t: load(types::F64, offset!(Frame, t)),
            t_step: load(types::F64, offset!(Frame, t_step)),
            env: load(pointer, offset!(Frame, env)),
            helpers: load(pointer, offset!(Frame, helpers)),
            outlined: load(pointer, offset!(Frame, outlined)),
        };
        let signature = |params: &[types::Type], ret: types::Type| {
            let mut sig = Signature::new(call_conv);
            sig.params.extend(params.iter().map(|&t| AbiParam::new(t)));
            sig.returns.push(AbiParam::new(ret));
            sig
        };
        let sig_task = b.import_signature(signature(&[pointer, types::I64], types::I32));
        let sig_stage = b.import_signature(signature(&[pointer], types::I32));
        let sig_unary = b.import_signature(signature(&[types::F64], types::F64));
        let sig_binary = b.import_signature(signature(&[types::F64, types::F64], types::F64));
        let mut sig = Signature::new(call_conv);
        sig.params.extend([
            AbiParam::new(types::F64),
            AbiParam::new(pointer),
            AbiParam::new(pointer),
        ]);
        let sig_sin_cos = b.import_signature(sig);
        let sin_cos_slot =
            b.create_sized_stack_slot(StackSlotData::new(StackSlotKind::ExplicitSlot, 16, 3));
        let zero = b.ins().f64const(0.0);
        let fail = b.create_block();
        Self {
            b,
            program,
            in_code,
            outlines,
            frame,
            known: vec![None; program.checked.len()],
            computed: HashMap::new(),
            conditions: HashMap::new(),
            checks: [zero; CHECK_SUMS],
            next_check: 0,
            checked_since: false,
            may_fail: false,
            fail,
            exits: Vec::new(),
            sig_task,
            sig_stage,
            sig_unary,
            sig_binary,
            sig_sin_cos,
            call_conv,
            sin_cos_slot,
            stage_frame: None,
            params,
            states: None,
            derivatives: None,
            discrete: None,
            steps_done: None,
        }
    }

    /// The instructions of `program`, whose signals are all unknown to the function so far.
    fn instrs(&mut self, program: &'a Program) {
        self.program = program;
        self.known.clear();
        self.known.resize(program.checked.len(), None);
        for instr in &program.instrs {
            self.instr(instr);
        }
    }

    /// The body of the RK4 steps ([`compile_rk4_step`]): a loop whose head holds the step's
    /// start, length and end, the grid index of its end and the steps done, and reads the
    /// state from the frame (the step before wrote it: carried in registers, it was spilled).
    fn rk4_step(&mut self, programs: StepPrograms<'a>) -> Result<(), String> {
        let StepPrograms {
            first,
            stage,
            outputs,
            next,
            n_states: n,
            n_discrete,
            call_stages,
        } = programs;
        let step = self.params[1];
        let field = |w: &mut Self, ty, offset| w.b.ins().load(ty, fixed(), step, offset);
        let h = field(self, types::F64, offset!(StepFrame, h));
        let t_next = field(self, types::F64, offset!(StepFrame, t_next));
        let end = field(self, types::I64, offset!(StepFrame, end_index));
        let (x0, dx0) = (self.frame.x, self.frame.dx);
        let head = self.b.create_block();
        let zero = self.b.ins().iconst(types::I64, 0);
        let start = [self.frame.t, h, t_next, end, zero].map(BlockArg::Value);
        self.b.ins().jump(head, &start);
        self.b.switch_to_block(head);
        let param = |w: &mut Self, ty| w.b.append_block_param(head, ty);
        let [t, h, t_next] = [(); 3].map(|()| param(self, types::F64));
        let [end, done] = [(); 2].map(|()| param(self, types::I64));
        let x: Vec<Value> = (0..n).map(|i| self.load(x0, i)).collect();
        // a failure exit says how many steps were done
        self.steps_done = Some(done);
        // the stages' sources hold the pieces they had at the step's start
        self.frame.t = t;
        self.frame.t_step = t;
        let k1: Vec<Value> = match first {
            Some(first) => self.stage(first, x.clone(), t)?,
            None => (0..n).map(|i| self.load(dx0, i)).collect(),
        };
        let half = self.b.ins().f64const(0.5);
        let half = self.b.ins().fmul(half, h);
        let t_half = self.b.ins().fadd(t, half);
        let t_end = self.b.ins().fadd(t, h);
        let stage_at = |w: &mut Self, states: Vec<Value>, t: Value| {
            if call_stages {
                Ok(w.call_stage(states, t))
            } else {
                w.stage(stage, states, t)
            }
        };
        let states = self.along(&x, half, &k1);
        let k2 = stage_at(self, states, t_half)?;
        let states = self.along(&x, half, &k2);
        let k3 = stage_at(self, states, t_half)?;
        let states = self.along(&x, h, &k3);
        let k4 = stage_at(self, states, t_end)?;
        // x + h/6 (k1 + 2 k2 + 2 k3 + k4)
        let six = self.b.ins().f64const(6.0);
        let sixth = self.b.ins().fdiv(h, six);
        let two = self.b.ins().f64const(2.0);
        let mut x_end = Vec::with_capacity(n);
        for i in 0..n {
            let b2 = self.b.ins().fmul(k2[i], two);
            let c2 = self.b.ins().fmul(k3[i], two);
            let sum = self.b.ins().fadd(k1[i], b2);
            let sum = self.b.ins().fadd(sum, c2);
            let sum = self.b.ins().fadd(sum, k4[i]);
            let change = self.b.ins().fmul(sixth, sum);
            let v = self.b.ins().fadd(x[i], change);
            self.add_check(v);
            x_end.push(v);
        }
        // nothing the engine reads is written before here
        self.checkpoint(1);
        for (i, &v) in x_end.iter().enumerate() {
            self.store(x0, i, v);
        }
        self.states = Some(x_end);
        self.derivatives = None;
        self.frame.t = t_next;
        self.frame.t_step = t_next;
        self.instrs(outputs);
        let last_code = if let Some((program, latches)) = next {
            self.checkpoint(2);
            // the update latches signals this function knows into the discrete states
            let mut discrete = vec![None; n_discrete];
            for &Latch { from, to, len } in latches {
                for k in 0..len {
                    discrete[to + k] = Some(self.signal(from + k));
                }
            }
            let discrete = discrete.into_iter().collect::<Option<Vec<Value>>>();
            self.discrete = Some(discrete.ok_or("a discrete state is not latched")?);
            // the signals the update does not change are those just computed
            self.program = program;
            for instr in &program.instrs {
                self.instr(instr);
            }
            3
        } else {
            2
        };
        // the step went well: its row, then the next step (a step that starts with an update
        // the run makes is always the last)
        self.checkpoint(last_code);
        self.record_rows(done, t_next);
        let done = self.b.ins().iadd_imm_s(done, 1);
        let stop = self.b.create_block();
        if first.is_some() {
            // the run's update comes first
            self.b.ins().jump(stop, &[]);
        } else {
            self.next_step(head, done, end, t_next, stop);
        }
        self.b.switch_to_block(stop);
        self.write_steps_done(done);
        Ok(())
    }

    /// Writes `done`, the steps the loop completed, where the step frame says.
    fn write_steps_done(&mut self, done: Value) {
        let step = self.params[1];
        let pointer = self.b.func.dfg.value_type(step);
        let done_at = self
            .b
            .ins()
            .load(pointer, fixed(), step, offset!(StepFrame, done));
        self.b.ins().store(flags(), done, done_at, 0);
    }

    /// Goes on to the step after the `done`-th of the call, which ended at `t` on grid point
    /// `end`: at the loop's `head`, or to `stop` after the last one or when the run is
    /// interrupted (read every [`INTERRUPT_EVERY`] steps).
    fn next_step(&mut self, head: IrBlock, done: Value, end: Value, t: Value, stop: IrBlock) {
        let step = self.params[1];
        let pointer = self.b.func.dfg.value_type(step);
        let field = |w: &mut Self, ty, offset| w.b.ins().load(ty, fixed(), step, offset);
        let [due, read, again] = [(); 3].map(|()| self.b.create_block());
        let steps = field(self, types::I64, offset!(StepFrame, steps));
        let more = self.b.ins().icmp(IntCC::UnsignedLessThan, done, steps);
        self.b.ins().brif(more, due, &[], stop, &[]);
        self.b.switch_to_block(due);
        let phase = self.b.ins().band_imm_s(done, INTERRUPT_EVERY - 1);
        self.b.ins().brif(phase, again, &[], read, &[]);
        self.b.switch_to_block(read);
        let interrupt = field(self, pointer, offset!(StepFrame, interrupt));
        let interrupted = self.b.ins().load(types::I8, flags(), interrupt, 0);
        self.b.ins().brif(interrupted, stop, &[], again, &[]);
        self.b.switch_to_block(again);
        // the update at the next step's start, which its first stage was computed after
        if let Some(discrete) = self.discrete.take() {
            for (i, v) in discrete.into_iter().enumerate() {
                self.store(self.frame.xd, i, v);
            }
        }
        let (t0, dt) = (
            field(self, types::F64, offset!(StepFrame, t0)),
            field(self, types::F64, offset!(StepFrame, dt)),
        );
        // the end of the next step: t0 + k·dt, as the run computes it (k below 2^63)
        let end = self.b.ins().iadd_imm_s(end, 1);
        let k = self.b.ins().fcvt_from_sint(types::F64, end);
        let offset = self.b.ins().fmul(k, dt);
        let t_after = self.b.ins().fadd(t0, offset);
        let args = [t, dt, t_after, end, done].map(BlockArg::Value);
        self.b.ins().jump(head, &args);
    }

    /// Row `i` of the step frame's times and sinks ([`StepFrame::times`], [`Sink`]): the
    /// time `t`, and the signals each sink names, read from the buffer.
    fn record_rows(&mut self, i: Value, t: Value) {
        let step = self.params[1];
        let pointer = self.b.func.dfg.value_type(step);
        let times = self
            .b
            .ins()
            .load(pointer, fixed(), step, offset!(StepFrame, times));
        let offset = self.b.ins().ishl_imm_s(i, 3);
        let time_at = self.b.ins().iadd(times, offset);
        self.b.ins().store(flags(), t, time_at, 0);
        let (sinks, n_sinks) = (offset!(StepFrame, sinks), offset!(StepFrame, n_sinks));
        self.each(sinks, n_sinks, std::mem::size_of::<Sink>(), |w, at| {
            let field = |w: &mut Self, ty, offset| w.b.ins().load(ty, fixed(), at, offset);
            let columns = field(w, types::I64, offset!(Sink, columns));
            let data = field(w, pointer, offset!(Sink, data));
            let indices = field(w, pointer, offset!(Sink, indices));
            let first = w.b.ins().imul(i, columns);
            let first = w.b.ins().ishl_imm_s(first, 3);
            let row = w.b.ins().iadd(data, first);
            let zero = w.b.ins().iconst(types::I64, 0);
            w.counted_loop(zero, columns, |w, c| {
                let at_c = w.b.ins().ishl_imm_s(c, 3);
                let index_at = w.b.ins().iadd(indices, at_c);
                let index = w.b.ins().load(types::I64, fixed(), index_at, 0);
                let index = w.b.ins().ishl_imm_s(index, 3);
                let signal_at = w.b.ins().iadd(w.frame.signals, index);
                let v = w.b.ins().load(types::F64, flags(), signal_at, 0);
                let value_at = w.b.ins().iadd(row, at_c);
                w.b.ins().store(flags(), v, value_at, 0);
            });
        });
    }

    /// `body` for the address of each element of the step frame's list at offset `list`
    /// (`count` at offset `count`, each `size` bytes): inline for the first
    /// [`INLINE_ELEMENTS`], in a loop for the rest.
    fn each(&mut self, list: i32, count: i32, size: usize, mut body: impl FnMut(&mut Self, Value)) {
        let step = self.params[1];
        let pointer = self.b.func.dfg.value_type(step);
        let base = self.b.ins().load(pointer, fixed(), step, list);
        let n = self.b.ins().load(types::I64, fixed(), step, count);
        let size = i64::try_from(size).expect("a small element");
        let end = self.b.create_block();
        for k in 0..INLINE_ELEMENTS {
            let here = self.b.create_block();
            let given = self.b.ins().icmp_imm_s(IntCC::SignedGreaterThan, n, k);
            self.b.ins().brif(given, here, &[], end, &[]);
            self.b.switch_to_block(here);
            let at = self.b.ins().iadd_imm_s(base, k * size);
            body(self, at);
        }
        // the rest
        let first = self.b.ins().iconst(types::I64, INLINE_ELEMENTS);
        self.counted_loop(first, n, |w, k| {
            let at = w.b.ins().imul_imm_s(k, size);
            let at = w.b.ins().iadd(base, at);
            body(w, at);
        });
        self.b.ins().jump(end, &[]);
        self.b.switch_to_block(end);
    }

    /// `body` for each `k` from `from` up to (not including) `until`, in a loop.
    fn counted_loop(&mut self, from: Value, until: Value, mut body: impl FnMut(&mut Self, Value)) {
        let [head, next, after] = [(); 3].map(|()| self.b.create_block());
        self.b.ins().jump(head, &[BlockArg::Value(from)]);
        self.b.switch_to_block(head);
        let k = self.b.append_block_param(head, types::I64);
        let ended = self.b.ins().icmp(IntCC::SignedGreaterThanOrEqual, k, until);
        self.b.ins().brif(ended, after, &[], next, &[]);
        self.b.switch_to_block(next);
        body(self, k);
        let k = self.b.ins().iadd_imm_s(k, 1);
        self.b.ins().jump(head, &[BlockArg::Value(k)]);
        self.b.switch_to_block(after);
    }

    /// The derivatives of the compiled stage ([`StepFrame::stage`]) at time `t` and
    /// `states`, which go to the step's work buffer, through a frame on the stack.
    fn call_stage(&mut self, states: Vec<Value>, t: Value) -> Vec<Value> {
        let n = states.len();
        let step = self.params[1];
        let pointer = self.b.func.dfg.value_type(step);
        let work = self
            .b
            .ins()
            .load(pointer, fixed(), step, offset!(StepFrame, work));
        let callee = self
            .b
            .ins()
            .load(pointer, fixed(), step, offset!(StepFrame, stage));
        for (i, &v) in states.iter().enumerate() {
            self.store(work, i, v);
        }
        let dx = self.b.ins().iadd_imm_s(work, i64::from(element_offset(n)));
        // the stage's frame is the same for the three calls but for the time: written whole
        // by the first
        let slot = match self.stage_frame {
            Some(slot) => slot,
            None => {
                let size = u32::try_from(std::mem::size_of::<Frame>()).expect("a small struct");
                let slot = self.b.create_sized_stack_slot(StackSlotData::new(
                    StackSlotKind::ExplicitSlot,
                    size,
                    3,
                ));
                let f = &self.frame;
                let fields = [
                    (f.signals, offset!(Frame, signals)),
                    (work, offset!(Frame, x)),
                    (f.xd, offset!(Frame, xd)),
                    (dx, offset!(Frame, dx)),
                    (f.consts, offset!(Frame, consts)),
                    (f.t_step, offset!(Frame, t_step)),
                    (f.env, offset!(Frame, env)),
                    (f.helpers, offset!(Frame, helpers)),
                    (f.outlined, offset!(Frame, outlined)),
                ];
                for (v, offset) in fields {
                    self.b.ins().stack_store(pointer, v, slot, offset);
                }
                self.stage_frame = Some(slot);
                slot
            }
        };
        self.b
            .ins()
            .stack_store(pointer, t, slot, offset!(Frame, t));
        let frame = self.b.ins().stack_addr(pointer, slot, 0);
        let inst = self.b.ins().call_indirect(self.sig_stage, callee, &[frame]);
        let status = self.b.inst_results(inst)[0];
        self.or_fail(status);
        (0..n).map(|i| self.load(dx, i)).collect()
    }

    /// `x + a·k`, element by element.
    fn along(&mut self, x: &[Value], a: Value, k: &[Value]) -> Vec<Value> {
        x.iter()
            .zip(k)
            .map(|(&xi, &ki)| {
                let change = self.b.ins().fmul(a, ki);
                self.b.ins().fadd(xi, change)
            })
            .collect()
    }

    /// The derivatives of `stage` at time `t` and `states`; the frame's `t_step`, the step's
    /// start, stays the sources' step time.
    fn stage(
        &mut self,
        stage: &'a Program,
        states: Vec<Value>,
        t: Value,
    ) -> Result<Vec<Value>, String> {
        let n = states.len();
        self.states = Some(states);
        self.derivatives = Some(vec![None; n]);
        let start = self.frame.t;
        self.frame.t = t;
        self.instrs(stage);
        self.frame.t = start;
        self.derivatives
            .take()
            .into_iter()
            .flatten()
            .collect::<Option<Vec<Value>>>()
            .ok_or_else(|| "a stage leaves a derivative unset".into())
    }

    /// Goes on when every value checked so far is finite, else leaves by the current failure
    /// exit, returning `code` there; later failures leave by a new exit.
    fn checkpoint(&mut self, code: u32) {
        let zero = self.b.ins().f64const(0.0);
        let next = self.b.create_block();
        if self.checked_since {
            let check = self.checks[1..]
                .iter()
                .fold(self.checks[0], |sum, &v| self.b.ins().fadd(sum, v));
            // s − s is 0 for a finite s, NaN for an infinite or NaN one
            let zero_if_finite = self.b.ins().fsub(check, check);
            let fine = self.b.ins().fcmp(FloatCC::Equal, zero_if_finite, zero);
            self.b.ins().brif(fine, next, &[], self.fail, &[]);
            self.may_fail = true;
        } else {
            // nothing checked since the last checkpoint: only the failures before (a call's
            // status, a fold's division) leave by its exit
            self.b.ins().jump(next, &[]);
        }
        self.checked_since = false;
        self.exits.push((self.fail, code));
        self.fail = self.b.create_block();
        self.checks = [zero; CHECK_SUMS];
        self.b.switch_to_block(next);
    }

    /// Ends a function that returns `v` and cannot fail (an outlined formula's).
    fn finish_number(
        mut self,
        v: Value,
        config: cranelift_codegen::isa::TargetFrontendConfig,
    ) -> Result<(), String> {
        if self.may_fail || self.checked_since {
            return Err("an outlined formula can fail".into());
        }
        self.b.ins().return_(&[v]);
        self.b.seal_all_blocks();
        self.b.finalize(config);
        Ok(())
    }

    /// Ends the function: 0 when every checked value is finite, else the code of the exit it
    /// failed by (1, or [`FunctionWriter::checkpoint`]'s).
    fn finish(mut self, code: u32, config: cranelift_codegen::isa::TargetFrontendConfig) {
        self.checkpoint(code);
        let ok = self.b.ins().iconst(types::I32, 0);
        self.b.ins().return_(&[ok]);
        // the exit made by the last checkpoint is never taken
        self.exits.push((self.fail, code));
        for (exit, code) in std::mem::take(&mut self.exits) {
            self.b.switch_to_block(exit);
            if let Some(done) = self.steps_done {
                self.write_steps_done(done);
            }
            let failed = self.b.ins().iconst(types::I32, i64::from(code));
            self.b.ins().return_(&[failed]);
        }
        self.b.seal_all_blocks();
        self.b.finalize(config);
    }

    fn instr(&mut self, instr: &Instr) {
        match *instr {
            Instr::Fold {
                init,
                ref terms,
                out,
            } => {
                let mut acc = self.constant(init);
                for &(op, i) in terms {
                    let u = self.signal(i);
                    acc = match op {
                        FoldOp::Add => self.b.ins().fadd(acc, u),
                        FoldOp::Sub => self.b.ins().fsub(acc, u),
                        FoldOp::Mul => self.b.ins().fmul(acc, u),
                        FoldOp::Div => {
                            self.fail_if_zero(u);
                            self.b.ins().fdiv(acc, u)
                        }
                        FoldOp::Min => self.binary(Binary::Min, acc, u),
                        FoldOp::Max => self.binary(Binary::Max, acc, u),
                    };
                }
                self.write(out, acc);
            }
            Instr::Scale {
                gain,
                from,
                to,
                len,
            } => {
                for k in 0..len {
                    // u · gain: the same product as gain · u, the interpreter's
                    let u = self.signal(from + k);
                    let g = self.constant(gain);
                    let v = self.b.ins().fmul(u, g);
                    self.write(to + k, v);
                }
            }
            Instr::Copy { from, to, len } => {
                for k in 0..len {
                    let v = self.signal(from + k);
                    self.write(to + k, v);
                }
            }
            Instr::Values { from, to, len } => {
                for k in 0..len {
                    let v = self.constant(from + k);
                    self.write(to + k, v);
                }
            }
            Instr::Discrete { from, to, len } => {
                for k in 0..len {
                    let v = match &self.discrete {
                        Some(latched) => latched[from + k],
                        None => self.load(self.frame.xd, from + k),
                    };
                    self.write(to + k, v);
                }
            }
            Instr::State { from, to, len } => {
                for k in 0..len {
                    let v = self.state(from + k);
                    self.write(to + k, v);
                }
            }
            Instr::Formula {
                ref ops,
                ref outputs,
                ref derivatives,
            } => {
                let results = outline::results(outputs, derivatives);
                let function = self
                    .outlines
                    .function_of(ops, results.clone(), self.in_code);
                let values = match function {
                    Some(k) => self.call_outlined(k, ops, results.len()),
                    None => {
                        let values = self.formula(ops, None);
                        results.iter().map(|&v| values[v]).collect()
                    }
                };
                let (outs, derivs) = values.split_at(outputs.len());
                for (&(i, _), &v) in outputs.iter().zip(outs) {
                    self.write(i, v);
                }
                for (&(i, _), &v) in derivatives.iter().zip(derivs) {
                    self.derivative(i, v);
                }
            }
            Instr::Call { task, ref writes } => {
                self.call_engine(offset!(Helpers, task), task);
                for &(start, len) in writes {
                    for i in start..start + len {
                        self.known[i] = None;
                        if self.program.checked[i] {
                            let v = self.signal(i);
                            self.add_check(v);
                            self.known[i] = Some(v);
                        }
                    }
                }
            }
            Instr::CallDerivatives { block } => {
                self.call_engine(offset!(Helpers, derivatives), block);
            }
        }
    }

    /// The results of the formula `ops`, computed by function `k` of the outlines, which it
    /// calls with the formula's inputs ([`compile_outlined`]).
    fn call_outlined(&mut self, k: usize, ops: &[FormulaOp], results: usize) -> Vec<Value> {
        let inputs: Vec<Value> = ops
            .iter()
            .filter(|op| outline::is_input(op, self.in_code))
            .map(|op| self.leaf(op).expect("an input is a leaf"))
            .collect();
        let pointer = self.b.func.dfg.value_type(self.frame.outlined);
        // the results after the first, when there are more, through a slot of the stack
        let rest = (results > 1).then(|| {
            let size = u32::try_from(8 * (results - 1)).expect("a formula of few values");
            let slot = self.b.create_sized_stack_slot(StackSlotData::new(
                StackSlotKind::ExplicitSlot,
                size,
                3,
            ));
            self.b.ins().stack_addr(pointer, slot, 0)
        });
        let callee = self
            .b
            .ins()
            .load(pointer, fixed(), self.frame.outlined, element_offset(k));
        let sig = self.b.import_signature(outlined_signature(
            self.call_conv,
            pointer,
            results,
            inputs.len(),
        ));
        let arguments: Vec<Value> = std::iter::once(self.params[0])
            .chain(rest)
            .chain(inputs)
            .collect();
        let inst = self.b.ins().call_indirect(sig, callee, &arguments);
        let first = self.b.inst_results(inst)[0];
        std::iter::once(first)
            .chain((0..results - 1).map(|j| self.load(rest.expect("more results"), j)))
            .collect()
    }

    /// The value of a formula's leaf (a number, a signal, a state, a time); `None` for an
    /// operation.
    fn leaf(&mut self, op: &FormulaOp) -> Option<Value> {
        Some(match *op {
            FormulaOp::Const(i) => self.constant(i),
            FormulaOp::Signal(i) => self.signal(i),
            FormulaOp::State(i) => self.state(i),
            FormulaOp::Time => self.frame.t,
            FormulaOp::StepTime => self.frame.t_step,
            FormulaOp::Binary(..) | FormulaOp::Unary(..) | FormulaOp::Select(..) => return None,
        })
    }

    /// The values of an emitted formula, in order; with `first_input`, an outlined formula's
    /// (its inputs are the function's parameters from that one on, [`compile_outlined`]).
    fn formula(&mut self, ops: &[FormulaOp], first_input: Option<usize>) -> Vec<Value> {
        // the operands whose sine and cosine both are needed: one call computes the two
        let operands_of = |f: Unary| -> HashSet<usize> {
            ops.iter()
                .filter_map(|op| match *op {
                    FormulaOp::Unary(g, a) if g == f => Some(a),
                    _ => None,
                })
                .collect()
        };
        let both: HashSet<usize> = &operands_of(Unary::Sin) & &operands_of(Unary::Cos);
        let mut values: Vec<Value> = Vec::with_capacity(ops.len());
        let mut next_input = first_input;
        for op in ops {
            let v = match *op {
                _ if next_input.is_some() && outline::is_input(op, self.in_code) => {
                    let k = next_input.expect("an outlined formula");
                    next_input = Some(k + 1);
                    self.params[k]
                }
                FormulaOp::Const(_)
                | FormulaOp::Signal(_)
                | FormulaOp::State(_)
                | FormulaOp::Time
                | FormulaOp::StepTime => self.leaf(op).expect("a leaf"),
                FormulaOp::Binary(op, a, b) => {
                    let (a, b) = (values[a], values[b]);
                    self.once(Pure::Binary(op, a, b), |w| w.binary(op, a, b))
                }
                FormulaOp::Unary(f @ (Unary::Sin | Unary::Cos), i) if both.contains(&i) => {
                    let a = values[i];
                    self.sin_cos(a);
                    self.computed[&Pure::Unary(f, a)]
                }
                FormulaOp::Unary(f, a) => {
                    let a = values[a];
                    self.once(Pure::Unary(f, a), |w| w.unary(f, a))
                }
                FormulaOp::Select(c, a, b) => {
                    let c = self.condition(values[c]);
                    self.b.ins().select(c, values[a], values[b])
                }
            };
            values.push(v);
        }
        values
    }

    /// A function of the expressions: the machine's where it computes the same bits, else
    /// the Rust one through the helper.
    fn unary(&mut self, f: Unary, x: Value) -> Value {
        match f {
            Unary::Abs => self.b.ins().fabs(x),
            Unary::Sqrt => self.b.ins().sqrt(x),
            Unary::Neg => self.b.ins().fneg(x),
            // `sign`: 1 above 0, −1 below, else the value itself (±0, NaN)
            Unary::Sign => {
                let zero = self.b.ins().f64const(0.0);
                let above = self.b.ins().fcmp(FloatCC::GreaterThan, x, zero);
                let below = self.b.ins().fcmp(FloatCC::LessThan, x, zero);
                let (one, minus_one) = (self.b.ins().f64const(1.0), self.b.ins().f64const(-1.0));
                let other = self.b.ins().select(below, minus_one, x);
                self.b.ins().select(above, one, other)
            }
            // Rust's `to_degrees` and `to_radians` are one product by these constants
            Unary::Deg | Unary::Rad => {
                let factor = if f == Unary::Deg {
                    1f64.to_degrees()
                } else {
                    1f64.to_radians()
                };
                let factor = self.b.ins().f64const(factor);
                self.b.ins().fmul(x, factor)
            }
            _ => {
                let callee = self.helper(offset!(Helpers, unary) + 8 * f as i32);
                let inst = self.b.ins().call_indirect(self.sig_unary, callee, &[x]);
                let result = self.b.inst_results(inst)[0];
                self.new_block();
                result
            }
        }
    }

    /// An operator of the expressions (and a fold's min and max).
    fn binary(&mut self, op: Binary, l: Value, r: Value) -> Value {
        let compare = |cc| Some(cc);
        let cc = match op {
            Binary::Add => {
                let (l, r) = self.constant_second(l, r);
                return self.b.ins().fadd(l, r);
            }
            Binary::Sub => return self.b.ins().fsub(l, r),
            Binary::Mul => {
                let (l, r) = self.constant_second(l, r);
                return self.b.ins().fmul(l, r);
            }
            Binary::Div => return self.b.ins().fdiv(l, r),
            Binary::Eq => compare(FloatCC::Equal),
            Binary::Ne => compare(FloatCC::NotEqual),
            Binary::Gt => compare(FloatCC::GreaterThan),
            Binary::Lt => compare(FloatCC::LessThan),
            Binary::Ge => compare(FloatCC::GreaterThanOrEqual),
            Binary::Le => compare(FloatCC::LessThanOrEqual),
            Binary::And | Binary::Or => {
                let a = self.condition(l);
                let c = self.condition(r);
                let both = if op == Binary::And {
                    self.b.ins().band(a, c)
                } else {
                    self.b.ins().bor(a, c)
                };
                return self.truth(both);
            }
            Binary::Min | Binary::Max if Tie::of(op) == Tie::First => {
                return self.min_max(op, l, r);
            }
            // library functions, and Rust's min and max where they break ties otherwise
            Binary::Rem
            | Binary::Pow
            | Binary::Atan2
            | Binary::Hypot
            | Binary::Min
            | Binary::Max => None,
        };
        match cc {
            Some(cc) => {
                let c = self.b.ins().fcmp(cc, l, r);
                self.truth(c)
            }
            None => {
                let callee = self.helper(offset!(Helpers, binary) + 8 * op as i32);
                let inst = self.b.ins().call_indirect(self.sig_binary, callee, &[l, r]);
                let result = self.b.inst_results(inst)[0];
                self.new_block();
                result
            }
        }
    }

    /// The operands of a sum or a product with a number written into the code second (the
    /// same bits either way, but for which of two NaNs' payloads a NaN result carries): the
    /// machine reads a second operand from memory, so the number needs no register (a first
    /// one is moved into one through an integer register).
    fn constant_second(&self, l: Value, r: Value) -> (Value, Value) {
        let is_constant = |v| {
            let dfg = &self.b.func.dfg;
            matches!(dfg.value_def(v), ValueDef::Result(inst, _)
                if dfg.insts[inst].opcode() == Opcode::F64const)
        };
        if is_constant(l) && !is_constant(r) {
            (r, l)
        } else {
            (l, r)
        }
    }

    /// Rust's `min` or `max` of `x` and `y` where it returns the first of two equal
    /// operands ([`Tie::First`]): a NaN gives the other operand (the machine's `minsd` would
    /// not).
    fn min_max(&mut self, op: Binary, x: Value, y: Value) -> Value {
        let beats = if op == Binary::Min {
            FloatCC::LessThan
        } else {
            FloatCC::GreaterThan
        };
        // one choice: y where it beats x or x is NaN, else x
        let y_beats = self.b.ins().fcmp(beats, y, x);
        let x_nan = self.b.ins().fcmp(FloatCC::Unordered, x, x);
        let take_y = self.b.ins().bor(y_beats, x_nan);
        self.b.ins().select(take_y, y, x)
    }

    /// 1.0 where the condition holds, else 0.0.
    fn truth(&mut self, condition: Value) -> Value {
        let one = self.b.ins().f64const(1.0);
        let zero = self.b.ins().f64const(0.0);
        let truth = self.b.ins().select(condition, one, zero);
        self.conditions.insert(truth, condition);
        truth
    }

    /// Whether `v` is not 0 (NaN included): the comparison it is the truth of, if it is one.
    fn condition(&mut self, v: Value) -> Value {
        match self.conditions.get(&v) {
            Some(&condition) => condition,
            None => {
                let zero = self.b.ins().f64const(0.0);
                self.b.ins().fcmp(FloatCC::NotEqual, v, zero)
            }
        }
    }

    /// The sine and the cosine of `x`, by one call, as the pure values they are (unless they
    /// are known already).
    fn sin_cos(&mut self, x: Value) {
        let keys = [Pure::Unary(Unary::Sin, x), Pure::Unary(Unary::Cos, x)];
        if keys.iter().all(|k| self.computed.contains_key(k)) {
            return;
        }
        let pointer = self.b.func.dfg.value_type(self.frame.helpers);
        let callee = self.helper(offset!(Helpers, sin_cos));
        let sin = self.b.ins().stack_addr(pointer, self.sin_cos_slot, 0);
        let cos = self.b.ins().stack_addr(pointer, self.sin_cos_slot, 8);
        self.b
            .ins()
            .call_indirect(self.sig_sin_cos, callee, &[x, sin, cos]);
        for (k, key) in keys.into_iter().enumerate() {
            let offset = 8 * k as i32;
            let v = self
                .b
                .ins()
                .stack_load(pointer, types::F64, self.sin_cos_slot, offset);
            self.computed.insert(key, v);
        }
        self.new_block();
    }

    /// Continues in a new block (falling through, so no jump is emitted): Cranelift makes a
    /// constant again in each block that uses it rather than keep it in a register across
    /// calls, where it would be spilled to the stack and reloaded.
    fn new_block(&mut self) {
        let next = self.b.create_block();
        self.b.ins().jump(next, &[]);
        self.b.switch_to_block(next);
    }

    /// Calls the engine's helper at `offset` for item `index`; a non-zero answer fails.
    fn call_engine(&mut self, offset: i32, index: usize) {
        let callee = self.helper(offset);
        let index = self.b.ins().iconst(types::I64, index as i64);
        let inst = self
            .b
            .ins()
            .call_indirect(self.sig_task, callee, &[self.frame.env, index]);
        let status = self.b.inst_results(inst)[0];
        self.or_fail(status);
    }

    /// Goes to the failure exit when `u` is zero (a fold's division).
    fn fail_if_zero(&mut self, u: Value) {
        let zero = self.b.ins().f64const(0.0);
        let is_zero = self.b.ins().fcmp(FloatCC::Equal, u, zero);
        self.or_fail(is_zero);
    }

    /// Leaves by the current failure exit where `failed` is not zero, else goes on.
    fn or_fail(&mut self, failed: Value) {
        let next = self.b.create_block();
        self.b.ins().brif(failed, self.fail, &[], next, &[]);
        self.may_fail = true;
        self.b.switch_to_block(next);
    }

    /// The value of `key`, made by `make` the first time.
    fn once(&mut self, key: Pure, make: impl FnOnce(&mut Self) -> Value) -> Value {
        if let Some(&v) = self.computed.get(&key) {
            return v;
        }
        let v = make(self);
        self.computed.insert(key, v);
        v
    }

    fn helper(&mut self, offset: i32) -> Value {
        self.once(Pure::Helper(offset), |w| {
            let pointer = w.b.func.dfg.value_type(w.frame.helpers);
            w.b.ins().load(pointer, fixed(), w.frame.helpers, offset)
        })
    }

    fn constant(&mut self, i: usize) -> Value {
        match self.in_code[i] {
            Some(value) => self.b.ins().f64const(value),
            None => self.once(Pure::Const(i), |w| {
                let consts = w.frame.consts;
                w.b.ins()
                    .load(types::F64, fixed(), consts, element_offset(i))
            }),
        }
    }

    /// Continuous state `i`: the stage's, or read from the frame once.
    fn state(&mut self, i: usize) -> Value {
        match &self.states {
            Some(states) => states[i],
            None => self.once(Pure::State(i), |w| w.load(w.frame.x, i)),
        }
    }

    /// The derivative of state `i` is `v`: kept, or checked and written to the frame's `dx`.
    fn derivative(&mut self, i: usize, v: Value) {
        match &mut self.derivatives {
            // a stage's: the state at the step's end, which it enters (times a coefficient
            // that is not zero), is checked
            Some(kept) => kept[i] = Some(v),
            None => {
                self.add_check(v);
                self.store(self.frame.dx, i, v);
            }
        }
    }

    fn signal(&mut self, i: usize) -> Value {
        match self.known[i] {
            Some(v) => v,
            None => self.load(self.frame.signals, i),
        }
    }

    /// Signal `i` is `v`: checked when the program says so, written to the buffer when it
    /// writes its signals.
    fn write(&mut self, i: usize, v: Value) {
        if self.program.checked[i] {
            self.add_check(v);
        }
        if self.program.writes_signals {
            self.store(self.frame.signals, i, v);
        }
        self.known[i] = Some(v);
    }

    fn add_check(&mut self, v: Value) {
        let k = self.next_check;
        self.checked_since = true;
        self.checks[k] = self.b.ins().fadd(self.checks[k], v);
        self.next_check = (k + 1) % CHECK_SUMS;
    }

    fn load(&mut self, base: Value, i: usize) -> Value {
        let offset = element_offset(i);
        self.b.ins().load(types::F64, flags(), base, offset)
    }

    fn store(&mut self, base: Value, i: usize, v: Value) {
        let offset = element_offset(i);
        self.b.ins().store(flags(), v, base, offset);
    }
}

/// The byte offset of element `i` of an `f64` array (programs are limited so that it fits).
fn element_offset(i: usize) -> i32 {
    i32::try_from(i * 8).expect("programs index fewer than 2^28 elements")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::runtime::{BINARY, Code, SIN_COS, UNARY};

    unsafe extern "C" fn no_engine(_: *mut std::ffi::c_void, _: u64) -> u32 {
        1
    }

    static HELPERS: Helpers = Helpers {
        task: no_engine,
        derivatives: no_engine,
        unary: UNARY,
        binary: BINARY,
        sin_cos: SIN_COS,
    };

    /// The frame of a program that reads and writes `signals` alone.
    fn signals_frame(
        signals: &mut [f64],
        outlined: *const crate::accel::runtime::OutlinedEntry,
    ) -> Frame {
        Frame {
            signals: signals.as_mut_ptr(),
            x: std::ptr::null(),
            xd: std::ptr::null(),
            dx: std::ptr::null_mut(),
            consts: std::ptr::null(),
            t: 0.0,
            t_step: 0.0,
            env: std::ptr::null_mut(),
            helpers: &HELPERS,
            outlined,
        }
    }

    /// Two formulas alike but for the signals they read, computed by one outlined function,
    /// give the bits they give inline, and a non-finite result fails the evaluation alike.
    #[test]
    fn an_outlined_formula_gives_the_inline_bits() {
        use FormulaOp::{Binary as B, Const, Signal, Unary as U};
        // sin(a)·cos(a) / (b + 0.5), then its max with b, of (s0, s1) into s4, s5 and of
        // (s2, s3) into s6, s7
        let formula = |a, b, out| Instr::Formula {
            ops: vec![
                Signal(a),
                Signal(b),
                Const(0),
                B(Binary::Add, 1, 2),
                U(Unary::Sin, 0),
                U(Unary::Cos, 0),
                B(Binary::Mul, 4, 5),
                B(Binary::Div, 6, 3),
                B(Binary::Max, 7, 1),
            ],
            outputs: vec![(out, 7), (out + 1, 8)],
            derivatives: Vec::new(),
        };
        let programs = [Program::new(vec![formula(0, 1, 4), formula(2, 3, 6)], 8)];
        let in_code = [Some(0.5)];
        let outlined = Outlines::find(&programs, &in_code, 1);
        assert_eq!(outlined.functions().len(), 1);
        let isa = host_isa().unwrap();
        let run = |outlines: &Outlines, signals: &mut [f64]| {
            let mut bodies = vec![compile(&programs[0], &in_code, outlines, isa).unwrap()];
            for k in 0..outlines.functions().len() {
                bodies.push(compile_outlined(outlines, k, &in_code, isa).unwrap());
            }
            let code = Code::map(&bodies).unwrap();
            // SAFETY: the functions after the first are the outlined ones.
            let entries: Vec<crate::accel::runtime::OutlinedEntry> = (1..bodies.len())
                .map(|i| unsafe { code.outlined_entry(i) })
                .collect();
            let frame = signals_frame(signals, entries.as_ptr());
            // SAFETY: the program reads and writes only `signals`, of its size.
            unsafe { code.entry(0)(&frame) }
        };
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        // the last divides by zero: an infinite output
        for (inputs, status) in [([0.3, 1.2, -2.0, 4.5], 0), ([1.0, -0.5, 2.0, 0.1], 1)] {
            let mut inline = inputs.to_vec();
            inline.resize(8, 0.0);
            let mut called = inline.clone();
            assert_eq!(run(&Outlines::default(), &mut inline), status);
            assert_eq!(run(&outlined, &mut called), status);
            assert_eq!(bits(&inline), bits(&called), "{inputs:?}");
        }
    }

    /// Every operation of the expressions, compiled (inline or through a helper), gives the
    /// bits the interpreter's gives, for a spread of operands and the special values.
    #[test]
    fn every_operation_compiles_to_the_interpreters_bits() {
        let mut x = 0.4217_f64;
        let mut operands: Vec<f64> = (0..300)
            .map(|_| {
                x = (x * 3.9 * (1.0 - x)).abs().fract();
                (x - 0.5) * 10f64.powf(8.0 * x - 4.0)
            })
            .collect();
        operands.extend([
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            2.5,
            -2.5,
            1e308,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ]);
        let n = operands.len();
        // signals: the operands, then each unary of each, then each binary of each pair
        // (a, b) = (operands[i], operands[n − 1 − i]), of each ordered pair of the special
        // values, of a number in the code and each special value, then the choices
        let mut ops: Vec<FormulaOp> = (0..n).map(FormulaOp::Signal).collect();
        let mut outputs = Vec::new();
        let mut expected = Vec::new();
        let mut push = |ops: &mut Vec<FormulaOp>, op, value: f64| {
            ops.push(op);
            outputs.push((n + outputs.len(), ops.len() - 1));
            expected.push(value);
        };
        for &f in &Unary::ALL {
            for (i, &a) in operands.iter().enumerate() {
                push(&mut ops, FormulaOp::Unary(f, i), f.apply(a));
            }
        }
        for &op in &Binary::ALL {
            for (i, &a) in operands.iter().enumerate() {
                let b = operands[n - 1 - i];
                push(
                    &mut ops,
                    FormulaOp::Binary(op, i, n - 1 - i),
                    op.apply(a, b),
                );
            }
        }
        // every ordered pair of the special values, for every operation (the signed zeros and
        // NaNs of min and max above all)
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let at = |v: f64| {
            operands
                .iter()
                .position(|o| o.to_bits() == v.to_bits())
                .unwrap()
        };
        for &op in &Binary::ALL {
            for &a in &special {
                for &b in &special {
                    push(
                        &mut ops,
                        FormulaOp::Binary(op, at(a), at(b)),
                        op.apply(a, b),
                    );
                }
            }
        }
        // a number written into the code, first and second, for every operation (a sum's or a
        // product's number is the machine's second operand wherever it stands)
        let numbers = [2.5, -0.0, f64::INFINITY, f64::NAN];
        for (c, &v) in numbers.iter().enumerate() {
            ops.push(FormulaOp::Const(c));
            let number = ops.len() - 1;
            for &op in &Binary::ALL {
                for &a in &special {
                    push(
                        &mut ops,
                        FormulaOp::Binary(op, number, at(a)),
                        op.apply(v, a),
                    );
                    push(
                        &mut ops,
                        FormulaOp::Binary(op, at(a), number),
                        op.apply(a, v),
                    );
                }
            }
        }
        let choose = |c: f64, a: f64, b: f64| if c != 0.0 { a } else { b };
        for (i, &c) in operands.iter().enumerate() {
            push(
                &mut ops,
                FormulaOp::Select(i, 0, 1),
                choose(c, operands[0], operands[1]),
            );
        }
        // choices and logic by comparisons (which test the comparison's condition itself)
        for (i, &a) in operands.iter().enumerate() {
            let (j, k) = (n - 1 - i, (i + 7) % n);
            let (b, c) = (operands[j], operands[k]);
            let less = Binary::Lt.apply(a, b);
            push(&mut ops, FormulaOp::Binary(Binary::Lt, i, j), less);
            let lt = ops.len() - 1;
            let at_least = Binary::Ge.apply(a, c);
            push(&mut ops, FormulaOp::Binary(Binary::Ge, i, k), at_least);
            let ge = ops.len() - 1;
            push(&mut ops, FormulaOp::Select(lt, j, i), choose(less, b, a));
            for logic in [Binary::And, Binary::Or] {
                let both = logic.apply(less, at_least);
                push(&mut ops, FormulaOp::Binary(logic, lt, ge), both);
                let l = ops.len() - 1;
                push(&mut ops, FormulaOp::Select(l, k, i), choose(both, c, a));
            }
        }
        let size = n + expected.len();
        let program = Program::new(
            vec![Instr::Formula {
                ops,
                outputs,
                derivatives: Vec::new(),
            }],
            size,
        );
        let none = Outlines::default();
        let in_code = numbers.map(Some);
        let code = compile(&program, &in_code, &none, host_isa().unwrap()).unwrap();
        let code = Code::map(&[code]).unwrap();
        let mut signals = operands.clone();
        signals.resize(size, 0.0);
        let frame = signals_frame(&mut signals, std::ptr::null());
        // SAFETY: the program reads and writes only `signals`, of its size.
        let failed = unsafe { code.entry(0)(&frame) };
        assert_eq!(failed, 1, "a NaN result fails the evaluation");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (k, (got, want)) in bits(&signals[n..]).iter().zip(bits(&expected)).enumerate() {
            assert!(
                *got == want || (f64::from_bits(*got).is_nan() && f64::from_bits(want).is_nan()),
                "result {k}: {} for {}",
                f64::from_bits(*got),
                f64::from_bits(want)
            );
        }
    }
}

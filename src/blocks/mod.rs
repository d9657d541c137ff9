//! The block abstraction and the library of primitive blocks.
//!
//! A block is a small, immutable value: it declares its ports, its continuous and discrete state
//! sizes and which outputs read which inputs directly (feedthrough), and it provides pure
//! functions for its outputs `y = g(t, x, xd, u)`, derivatives `ẋ = f(t, x, xd, u)` and discrete
//! update `xd⁺ = h(t, x, xd, u)`. All state lives in the engine's vectors, never inside a block, so
//! a compiled diagram is one pure function that any solver can drive and that sweeps can run on
//! many threads at once (the split of Drake's System and Context).
//!
//! Ports carry SI units (angles in radians). A port's width is fixed by the block's parameters or
//! inherited from what drives it ([`Width::Inherit`], for element-wise blocks).
//!
//! # The left-limit rule for discontinuities
//!
//! Sources that are piecewise in time (`step`, `pulse`, `from_table`, the lane-change driver)
//! choose their piece from [`Context::t_step`], the start of the current solver step, and
//! evaluate that piece at the stage time [`Context::t`]. Inside a step the input is therefore one
//! smooth function (a step's value is held, a table's segment is extended), so RK4 keeps its
//! fourth order on inputs whose breakpoints lie on the step grid; a breakpoint off the grid acts
//! at the first step boundary after it. At a major time `t_n` the piece is the one that starts at
//! or before `t_n` (right-continuous), so the logged value at a breakpoint is the new value.

pub mod continuous;
pub mod control;
pub mod data;
pub mod delay;
pub mod discrete;
pub mod discrete_systems;
pub mod emit;
pub mod fmu;
pub mod fuzzy;
pub mod generators;
pub(crate) mod kit;
pub mod logic;
pub mod math;
pub mod nonlinear;
pub mod params;
pub mod registry;
pub mod routing;
pub(crate) mod sampled;
pub mod sinks;
pub mod sources;
#[cfg(test)]
pub(crate) mod testing;
pub mod vehicle;

use std::fmt;
use std::marker::PhantomData;

pub use math::FoldOp;
pub use params::{ParamDefault, ParamKind, ParamSpec, ParamValue, Params};
pub use registry::{BlockType, Family, find_block_type, registry};

/// The width of a port: a fixed number of scalar elements, or inherited from the driving signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// Exactly this many elements (1 = scalar).
    Fixed(usize),
    /// Element-wise ports: an input takes the width of the signal connected to it; an output
    /// takes the largest width among the block's inherited inputs (width-1 inputs broadcast).
    Inherit,
}

impl fmt::Display for Width {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Width::Fixed(n) => write!(f, "{n}"),
            Width::Inherit => f.write_str("inherited"),
        }
    }
}

/// One input or output port of a block.
#[derive(Debug, Clone, PartialEq)]
pub struct PortSpec {
    /// Port name as written in connections (`in`, `in2`, `alpha`, `fz`).
    pub name: String,
    /// Number of scalar elements.
    pub width: Width,
    /// SI unit of every element (`"m"`, `"N"`, `"rad"`, `"1"` for dimensionless, `"-"` for any).
    pub unit: &'static str,
    /// One line on what the port carries.
    pub doc: &'static str,
    /// For inputs only: the value an unconnected input takes. `None` = the input must be wired.
    pub default: Option<f64>,
}

impl PortSpec {
    /// A port of fixed width.
    pub fn new(
        name: impl Into<String>,
        width: usize,
        unit: &'static str,
        doc: &'static str,
    ) -> Self {
        Self {
            name: name.into(),
            width: Width::Fixed(width),
            unit,
            doc,
            default: None,
        }
    }

    /// A scalar port.
    pub fn scalar(name: impl Into<String>, unit: &'static str, doc: &'static str) -> Self {
        Self::new(name, 1, unit, doc)
    }

    /// A port whose width comes from the signal it carries (element-wise blocks).
    pub fn inherit(name: impl Into<String>, unit: &'static str, doc: &'static str) -> Self {
        Self {
            width: Width::Inherit,
            ..Self::new(name, 1, unit, doc)
        }
    }

    /// Makes an input optional: unconnected, it reads `value` in every element.
    pub fn optional(mut self, value: f64) -> Self {
        self.default = Some(value);
        self
    }
}

/// Which outputs depend directly (within the same instant) on which inputs.
#[derive(Debug, Clone, PartialEq)]
pub enum Feedthrough {
    /// No output reads an input directly (integrators, memories, sources, state-only outputs).
    None,
    /// Every output may read every input.
    All,
    /// `deps[o]` lists the inputs that output `o` reads directly; the scheduler then orders the
    /// state-only outputs before the input-dependent ones, so a block can expose both without a
    /// false algebraic loop.
    PerOutput(Vec<Vec<usize>>),
}

impl Feedthrough {
    /// Whether output `output` reads input `input` directly.
    pub fn depends(&self, output: usize, input: usize) -> bool {
        match self {
            Feedthrough::None => false,
            Feedthrough::All => true,
            Feedthrough::PerOutput(deps) => deps.get(output).is_some_and(|d| d.contains(&input)),
        }
    }

    /// Whether output `output` reads any input directly.
    pub fn output_has_feedthrough(&self, output: usize, n_inputs: usize) -> bool {
        (0..n_inputs).any(|i| self.depends(output, i))
    }
}

/// What a block declares about itself once its parameters are known.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockSpec {
    /// Input ports, in order.
    pub inputs: Vec<PortSpec>,
    /// Output ports, in order.
    pub outputs: Vec<PortSpec>,
    /// Number of continuous states (integrated by the solver).
    pub n_states: usize,
    /// Number of discrete states (changed by [`Block::update`] at major steps only).
    pub n_discrete: usize,
    /// Direct input-to-output dependencies.
    pub feedthrough: Feedthrough,
}

impl BlockSpec {
    /// A stateless block whose every output reads every input (a math function).
    pub fn function(inputs: Vec<PortSpec>, outputs: Vec<PortSpec>) -> Self {
        Self {
            inputs,
            outputs,
            n_states: 0,
            n_discrete: 0,
            feedthrough: Feedthrough::All,
        }
    }

    /// A block with no inputs (a source).
    pub fn source(outputs: Vec<PortSpec>) -> Self {
        Self {
            inputs: Vec::new(),
            outputs,
            n_states: 0,
            n_discrete: 0,
            feedthrough: Feedthrough::None,
        }
    }

    /// Index of the input port called `name`.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|p| p.name == name)
    }

    /// Index of the output port called `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|p| p.name == name)
    }
}

/// A contiguous range of the engine's signal buffer: where one port's elements live.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Slot {
    /// Index of the first element.
    pub start: usize,
    /// Number of elements.
    pub len: usize,
}

impl Slot {
    /// The range `start..start + len`.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start..self.start + self.len
    }
}

/// A block's view of its input signals, one slice per input port, read straight from the
/// engine's signal buffer (no copy).
///
/// It holds a pointer to the buffer rather than a slice of all of it, so that the engine can
/// let a block write its own outputs into the same buffer while it reads its inputs: a slice
/// is made only of the ports read. Every slot is checked to lie in the buffer when the view is
/// made, so reads need no bounds check.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    signals: *const f64,
    slots: &'a [Slot],
    buffer: PhantomData<&'a [f64]>,
}

impl<'a> Inputs<'a> {
    /// Inputs read from `signals` at the given per-port `slots`; panics if a slot is not
    /// within `signals`.
    pub fn new(signals: &'a [f64], slots: &'a [Slot]) -> Self {
        assert!(
            slots.iter().all(|s| s
                .start
                .checked_add(s.len)
                .is_some_and(|end| end <= signals.len())),
            "an input slot lies outside the signal buffer"
        );
        Self {
            signals: signals.as_ptr(),
            slots,
            buffer: PhantomData,
        }
    }

    /// Inputs read from the buffer at `signals` without a check.
    ///
    /// # Safety
    /// Every slot lies within the buffer that `signals` points to, and no element of a slot is
    /// written while the view is in use.
    pub(crate) unsafe fn from_raw(signals: *const f64, slots: &'a [Slot]) -> Self {
        Self {
            signals,
            slots,
            buffer: PhantomData,
        }
    }

    /// All elements of input port `port`.
    #[inline]
    pub fn port(&self, port: usize) -> &'a [f64] {
        let slot = self.slots[port];
        // SAFETY: the slot lies in the buffer and is not written meanwhile (constructors).
        unsafe { std::slice::from_raw_parts(self.signals.add(slot.start), slot.len) }
    }

    /// The first (for a scalar port, the only) element of input port `port`.
    #[inline]
    pub fn scalar(&self, port: usize) -> f64 {
        self.port(port)[0]
    }

    /// Element `k` of input `port`, a width-1 input broadcasting to every `k`.
    #[inline]
    pub fn elem(&self, port: usize, k: usize) -> f64 {
        let values = self.port(port);
        if values.len() == 1 {
            values[0]
        } else {
            values[k]
        }
    }

    /// Number of input ports.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether the block has no inputs.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

/// Where a block writes its outputs: one slice per output port. [`Outputs::wanted`] tells which
/// ports the engine needs in this call (a block may skip the others).
#[derive(Debug)]
pub struct Outputs<'a> {
    buffer: &'a mut [f64],
    slots: &'a [Slot],
    wanted: Wanted,
}

/// Which of a block's outputs one evaluation needs (see [`Feedthrough::PerOutput`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wanted {
    /// Every output.
    All,
    /// Only the outputs that read no input directly (evaluated before the inputs are ready).
    StateOnly,
    /// Only the outputs that read an input directly.
    InputDependent,
}

impl<'a> Outputs<'a> {
    /// Outputs written into `buffer` (indexed from 0) at the given per-port `slots`.
    pub fn new(buffer: &'a mut [f64], slots: &'a [Slot], wanted: Wanted) -> Self {
        Self {
            buffer,
            slots,
            wanted,
        }
    }

    /// All elements of output port `port`, to be written.
    #[inline]
    pub fn port(&mut self, port: usize) -> &mut [f64] {
        let slot = self.slots[port];
        &mut self.buffer[slot.start..slot.start + slot.len]
    }

    /// Writes a scalar output (the first element of `port`).
    #[inline]
    pub fn set(&mut self, port: usize, value: f64) {
        self.buffer[self.slots[port].start] = value;
    }

    /// Which outputs this evaluation needs; see [`Wanted`].
    pub fn wanted(&self) -> Wanted {
        self.wanted
    }

    /// Number of output ports.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether the block has no outputs.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

/// A block's outputs in a form the engine evaluates itself, without calling the block: the
/// small blocks that make up most of a diagram by count (sums, gains, constants, routing,
/// memories). See [`Block::inline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Inline<'a> {
    /// A scalar output folded from scalar inputs, `((init ∘₁ in1) ∘₂ in2) …`, each step by
    /// [`FoldOp::apply`].
    Fold {
        /// The start value.
        init: f64,
        /// How each input enters, in input order.
        ops: &'a [FoldOp],
    },
    /// Each element of the one output is this gain times the same element of the one input.
    Scale(f64),
    /// The outputs, port after port, are the elements of the inputs, port after port.
    Concat,
    /// The outputs, port after port, are these values.
    Values(&'a [f64]),
    /// The outputs, port after port, are the block's discrete states.
    DiscreteState,
    /// The outputs, port after port, are the block's continuous states (an integrator
    /// without limits or reset, a wheel). The interpreter calls such a block; an accelerated
    /// model ([`crate::accel`]) reads its states directly.
    ContinuousState,
}

/// Everything a block may read in one evaluation: time, its own states, its inputs.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// Stage time (s): where the solver evaluates the model.
    pub t: f64,
    /// Start of the current solver step (s); equals `t` at major times. Piecewise sources pick
    /// their piece from it (the left-limit rule, see the module docs).
    pub t_step: f64,
    /// The block's continuous states.
    pub x: &'a [f64],
    /// The block's discrete states.
    pub xd: &'a [f64],
    /// The block's inputs.
    pub u: Inputs<'a>,
    /// The modes held for this step, one per zero-crossing function of the block
    /// ([`Block::zero_crossings`]): `+1` where the function was above zero at the step's start
    /// (or crossed upward at the event it starts on), `−1` below, `0` not held. Empty when the
    /// run holds no modes (a fixed step without `zero_crossing`). A block with modes evaluates
    /// the piece its held sides select, extended smoothly past the kink, so that every stage
    /// of a step sees one smooth function (Simulink's rule); see [`Context::held`].
    pub modes: &'a [f64],
}

impl Context<'_> {
    /// The held side of the block's zero-crossing function `k`: `Some(true)` above zero,
    /// `Some(false)` below, `None` not held (then the block decides from its inputs).
    pub fn held(&self, k: usize) -> Option<bool> {
        match self.modes.get(k) {
            Some(&m) if m > 0.0 => Some(true),
            Some(&m) if m < 0.0 => Some(false),
            _ => None,
        }
    }

    /// The held piece of a piecewise function of one input whose `n` ordered kinks have the
    /// functions `first..first + n` (each `input − kink`): how many kinks lie below the input;
    /// `None` when one of them is not held.
    pub fn held_piece(&self, first: usize, n: usize) -> Option<usize> {
        (first..first + n).try_fold(0, |below, k| Some(below + usize::from(self.held(k)?)))
    }
}

crate::param_choice! {
    /// Which sign changes of a zero-crossing function are events.
    pub enum Direction {
        /// From negative to positive.
        Rising = "rising",
        /// From positive to negative.
        Falling = "falling",
        /// Either way.
        Either = "either",
    }
}

impl Direction {
    /// The word in `summary.json`'s `events` (of a crossing from `before` to `after`).
    pub fn of(before: f64, after: f64) -> &'static str {
        if after > before { "rising" } else { "falling" }
    }

    /// Whether a change from `before` to `after` is an event: a change of sign, or a move from
    /// a non-zero value onto zero (leaving zero is not one, so an event is not counted twice).
    pub fn crossed(self, before: f64, after: f64) -> bool {
        let rising = before < 0.0 && after >= 0.0;
        let falling = before > 0.0 && after <= 0.0;
        match self {
            Direction::Rising => rising,
            Direction::Falling => falling,
            Direction::Either => rising || falling,
        }
    }
}

/// One zero-crossing function of a block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Crossing {
    /// Its name in event records (`reset`, `contact`, `upper`).
    pub name: &'static str,
    /// Which sign changes are events.
    pub direction: Direction,
    /// Whether its event calls [`Block::on_event`] (a reset, a stop, a state put onto a
    /// limit); else it only marks a kink where a variable step should end.
    pub acts: bool,
    /// Whether every run watches it (a fixed step without `zero_crossing` acts on it at the
    /// step that sees it); else only a run that locates crossings does.
    pub always: bool,
}

impl Crossing {
    /// A kink of the output, either way, not acting.
    pub const fn kink(name: &'static str) -> Self {
        Self {
            name,
            direction: Direction::Either,
            acts: false,
            always: false,
        }
    }

    /// An acting event, watched by every run.
    pub const fn acting(name: &'static str, direction: Direction) -> Self {
        Self {
            name,
            direction,
            acts: true,
            always: true,
        }
    }

    /// A mode change that acts (an integrator's state put onto the limit it reaches), either
    /// way, watched only where crossings are located.
    pub const fn mode_change(name: &'static str) -> Self {
        Self {
            name,
            direction: Direction::Either,
            acts: true,
            always: false,
        }
    }
}

/// What an event asks of the run.
#[derive(Debug, Clone, PartialEq)]
pub enum EventAction {
    /// Go on (states may have been reset).
    Continue,
    /// End the run here with status `stopped` and this message (exit 0).
    Stop(String),
    /// End the run here with status `failed` and this message (exit 3).
    Fail(String),
}

/// A block's refusal to go on: a value outside its domain (sqrt of a negative, atan2(0, 0),
/// division by zero). The engine stops the run and names the block, the time and this message.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    /// What went wrong, e.g. "input `in` is -0.3, sqrt needs a value ≥ 0".
    pub message: String,
}

impl Fault {
    /// A fault with the given message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// The recorded history of a reporting sink's inputs over a whole run, handed to
/// [`Block::report`].
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Per input port: its width and its samples, row after row (`t.len() × width`).
    pub ports: Vec<(usize, Vec<f64>)>,
}

impl History {
    /// Input `port` at sample `k`.
    pub fn sample(&self, port: usize, k: usize) -> &[f64] {
        let (w, data) = &self.ports[port];
        &data[k * w..(k + 1) * w]
    }
}

/// A gated section of a course, drawn as two cone lines (inertial coordinates, m).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ConeGate {
    /// Start of the section along x (m).
    pub x_start: f64,
    /// End of the section along x (m).
    pub x_end: f64,
    /// Left cone line (m).
    pub y_left: f64,
    /// Right cone line (m).
    pub y_right: f64,
}

/// What a block that stands for a course draws on the x–y figures that name it (`cones:`),
/// from its input history ([`Block::course_drawing`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CourseDrawing {
    /// The cone lines.
    pub gates: Vec<ConeGate>,
    /// The vehicle's footprint outline (four corners, inertial x, y in m) every few metres
    /// along the run.
    pub outlines: Vec<[[f64; 2]; 4]>,
    /// The run's least clearance to a cone line (m, negative where a line was crossed);
    /// `None` when the run never reached a gate. The smallest marks a sweep's worst case.
    pub clearance_m: Option<f64>,
}

/// A primitive block. See the module docs for the contract.
pub trait Block: Send + Sync + fmt::Debug {
    /// Ports, state sizes and feedthrough.
    fn spec(&self) -> BlockSpec;

    /// Checks the widths of the signals wired to the inputs, once widths are known (after
    /// inheritance); `Err` says what would be right ("`in` has width 3, `k` is 2×4: needs 4").
    fn check_widths(&self, _input_widths: &[usize]) -> Result<(), String> {
        Ok(())
    }

    /// Initial continuous (`x0`) and discrete (`xd0`) states. A block with states sets every
    /// element: what the buffers held before is unspecified (the engine zeroes them, the
    /// registry's contract test fills them with NaN and with zeros and compares).
    fn initial_state(&self, x0: &mut [f64], xd0: &mut [f64]) {
        x0.fill(0.0);
        xd0.fill(0.0);
    }

    /// Computes the outputs `y = g(t, x, xd, u)`; called at every solver stage.
    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault>;

    /// Computes the state derivatives `dx = f(t, x, xd, u)`; called at every solver stage. A
    /// block with continuous states must override it: the default refuses to run such a block
    /// (Drake's rule) rather than give its states zero derivatives.
    fn derivatives(&self, _ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        if dx.is_empty() {
            Ok(())
        } else {
            Err(Fault::new(format!(
                "the block declares {} continuous state(s) but computes no derivatives (its type does not implement `Block::derivatives`)",
                dx.len()
            )))
        }
    }

    /// Computes the outputs and the derivatives in one call: what [`Block::outputs`] then
    /// [`Block::derivatives`] compute, with the same `ctx`. The engine calls it instead of the
    /// two when the block's inputs are all final by the time its (last) outputs are evaluated;
    /// a block whose two functions share work (the chassis's kinematics) overrides it to do
    /// that work once.
    fn outputs_and_derivatives(
        &self,
        ctx: &Context,
        y: &mut Outputs,
        dx: &mut [f64],
    ) -> Result<(), Fault> {
        self.outputs(ctx, y)?;
        self.derivatives(ctx, dx)
    }

    /// Computes the next discrete state from the current one (`xd` holds it on entry); called
    /// once per major step, after the outputs at that step were logged.
    fn update(&self, _ctx: &Context, _xd: &mut [f64]) {}

    /// Whether [`Block::update`] only latches the block's one input port (`xd = in`, a
    /// `memory`): then the engine copies it without calling the block.
    fn latches_its_input(&self) -> bool {
        false
    }

    /// Whether the block keeps something of a run inside itself (an FMU's instance), so that
    /// two runs cannot share one built block (a sweep's cases share the others).
    fn holds_run_state(&self) -> bool {
        false
    }

    /// The sample period and offset (s) of a discrete block with sample hits (`zoh`,
    /// `unit_delay`): a fixed step must divide both.
    fn sample_time(&self) -> Option<(f64, f64)> {
        None
    }

    /// How many zero-crossing functions the block has, given its inputs' widths: functions of
    /// its states and inputs whose sign changes are events (a reset trigger, a stop
    /// condition) or mark a kink of its output (a saturation limit, a tire leaving the
    /// ground). The engine locates their crossings under a variable-step method, or a fixed
    /// step with `zero_crossing: true`; a fixed step without it still acts on the ones that
    /// act, at the step that sees them.
    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        0
    }

    /// The values of its zero-crossing functions at the context's point, into `z`.
    fn zero_crossing_values(&self, _ctx: &Context, _z: &mut [f64]) {}

    /// What function `k` is: its name in event records, which sign changes count, and
    /// whether its event acts ([`Block::on_event`]) or only ends a step there.
    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::kink("zero_crossing")
    }

    /// What happens at an event of function `k`, at the context's point (just before the
    /// event): the block may set its continuous states `x` (a reset), or end the run.
    fn on_event(&self, _k: usize, _ctx: &Context, _x: &mut [f64]) -> EventAction {
        EventAction::Continue
    }

    /// The first time after `t` at which the block's output changes piece (a step's switching
    /// time): a variable-step method ends a step exactly there, so that the next step starts
    /// on the new piece (the left-limit rule). `None`: no breakpoint ahead.
    fn next_breakpoint(&self, _t: f64) -> Option<f64> {
        None
    }

    /// The outputs as an [`Inline`] form, when the block has one: the engine then evaluates
    /// them itself (no call) whenever the ports' widths fit the form, and still calls
    /// [`Block::outputs`] for its exact fault message when something goes wrong. A block that
    /// offers a form must compute exactly that in [`Block::outputs`].
    fn inline(&self) -> Option<Inline<'_>> {
        None
    }

    /// The outputs as arithmetic ([`emit`]), when the block can write them so: `x` are its
    /// continuous states, `inputs` the elements of its input ports, port after port; the
    /// answer is the elements of its output ports, port after port. An accelerated model
    /// compiles them in place of a call, keeping the outputs a task writes (an output that
    /// reads no input is computed before the inputs are: it must not use them). A block that
    /// emits must emit exactly what [`Block::outputs`] computes, for every output, without
    /// modes; its only fault may be a non-finite output.
    fn emit(
        &self,
        _e: &mut dyn emit::Emitter,
        _x: &[emit::Num],
        _inputs: &[emit::Num],
    ) -> Option<Vec<emit::Num>> {
        None
    }

    /// The derivatives as arithmetic ([`emit`]), when the block can write them so: `x` are
    /// its continuous states, `inputs` the elements of its input ports; the answer is one
    /// derivative per state. An accelerated model compiles them in place of a call. A block
    /// that emits them must emit exactly what [`Block::derivatives`] computes, with no mode
    /// held; its only fault may be a non-finite derivative.
    fn emit_derivatives(
        &self,
        _e: &mut dyn emit::Emitter,
        _x: &[emit::Num],
        _inputs: &[emit::Num],
    ) -> Option<Vec<emit::Num>> {
        None
    }

    /// Whether the engine should record this block's inputs for [`Block::report`].
    fn reports(&self) -> bool {
        false
    }

    /// A summary computed from the block's input history at the end of a run (a track check, a
    /// statistic), placed in `summary.json`. Called only when [`Block::reports`] is true.
    fn report(&self, _history: &History) -> Option<serde_json::Value> {
        None
    }

    /// The course a reporting block stands for, drawn on the x–y figures that name it
    /// (`cones: BLOCK`). Called only when [`Block::reports`] is true.
    fn course_drawing(&self, _history: &History) -> Option<CourseDrawing> {
        None
    }
}

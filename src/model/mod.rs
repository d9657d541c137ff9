//! The compiled model: plain arrays that a solver steps without allocating.
//!
//! Every block output owns a contiguous range of one flat signal buffer; every input reads the
//! range of its driver (an element pick is a range of one; an unconnected optional input reads a
//! constant slot). Continuous and discrete states are two flat vectors with a range per block.
//! Evaluating the model is: block outputs in schedule order, then derivatives of the stateful
//! blocks ([`Model::outputs`] at major times, [`Model::rhs`] at solver stages); discrete states
//! change only in [`Model::update`], once per major step. The model itself is immutable: everything that
//! changes lives in a [`Workspace`] and the state vectors, so one model can run on many threads.
//!
//! # How an evaluation is made fast
//!
//! The schedule is compiled into tasks that carry every range a block call needs. A task
//! whose inputs do not overlap its own outputs writes them straight into the signal buffer
//! (the others, and the two halves of a split block, go through a scratch buffer). The small
//! blocks that offer an inline form ([`Block::inline`]: sums, gains, constants, mux, demux,
//! memories) are not called at all: their task is a kernel on buffer indices. A block whose
//! inputs are all final when its last outputs are computed gets its derivatives in the same
//! call ([`Block::outputs_and_derivatives`]: the chassis computes its kinematics once for both).
//! At a major time without discrete states, the derivatives are computed with the outputs and
//! serve the next step's first stage; after a discrete update, that stage re-evaluates only the
//! tasks downstream of the discrete blocks.
//!
//! Checks are deferred: the fast path evaluates every task, then scans the signal buffer (and
//! the derivatives) once for a non-finite value. When anything is wrong (a block fault or a
//! non-finite value), the evaluation is run again as the reference: block by block in schedule
//! order, checking each block's outputs as it goes, then the derivatives block by block. Every
//! evaluation is a pure function of (t, t_step, x, xd), so the reference finds the same problem
//! and reports it exactly as an unoptimised engine would: the first block, signal and time.

mod accelerated;
mod emitted;
mod shared_block;

pub use accelerated::{MAX_PROGRAM_OPS, Rk4Steps, Rk4Taken, StepBuffers};
pub use emitted::EmittedForms;

use std::ops::Range;

use crate::accel::program::Latch;
use crate::blocks::{Block, Context, Fault, FoldOp, Inline, Inputs, Outputs, Slot, Wanted};
use crate::diagram::endpoint::parse_signal;
use crate::diagram::{DiagramInfo, FlatDiagram};
use crate::graph::{Driver, Step, Wiring};

/// One block of the compiled model.
#[derive(Debug)]
pub struct CompiledBlock {
    /// Flattened path.
    pub path: String,
    /// Block type name.
    pub type_name: &'static str,
    block: shared_block::SharedBlock,
    inputs: Range<usize>,
    outputs: Range<usize>,
    out_start: usize,
    out_len: usize,
    state_only_ports: Range<usize>,
    dependent_ports: Range<usize>,
    /// Its continuous states in the state vector.
    pub x: Range<usize>,
    /// Its discrete states in the discrete state vector.
    pub xd: Range<usize>,
    /// Its zero-crossing functions among the model's.
    pub zc: Range<usize>,
}

impl CompiledBlock {
    /// The block itself.
    pub fn block(&self) -> &dyn Block {
        &*self.block
    }
}

/// One output port of the model: a named range of the signal buffer.
#[derive(Debug, Clone)]
pub struct SignalInfo {
    /// `block.path.port`.
    pub name: String,
    /// Owning block.
    pub block: usize,
    /// Output port index.
    pub port: usize,
    /// Where its elements are.
    pub slot: Slot,
    /// SI unit.
    pub unit: &'static str,
    /// What it is.
    pub doc: &'static str,
}

/// One scalar column of a signal: a name (`chassis.euler[0]`) and a buffer index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Column name; vector elements are `name[i]`.
    pub name: String,
    /// Index into the signal buffer.
    pub index: usize,
}

pub use crate::fault::ModelFault;

/// Models with more continuous states than this get dense Jacobians (the dependency bit sets
/// would cost `signals × states` bits).
pub const MAX_PATTERN_STATES: usize = 2048;

/// The evaluations of a model's outputs and derivatives that its runs ask for (each one
/// function of the compiled code, [`accelerated`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Evaluation {
    /// The outputs at a major time or inside a step, left in the signal buffer.
    Outputs,
    /// The outputs at a major time with the derivatives there (a model without discrete
    /// states: they are the next step's first stage, [`Held::Major`]).
    OutputsAndDerivatives,
    /// A solver stage: the derivatives, all outputs computed and checked on the way. What it
    /// leaves in the signal buffer is not read (the next major evaluation writes it all).
    Stage,
    /// The first stage after a discrete update: the after-update plan's tasks and the
    /// derivatives (the other outputs held from the major time), as [`Evaluation::Stage`].
    StageAfterUpdate,
}

/// What the signal buffer holds, as far as the next stage's first evaluation is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Held {
    /// Outputs of some solver stage.
    Stage,
    /// The outputs at a major time; with the derivatives there (in [`Workspace::dx`]) when they
    /// could be computed with them.
    Major { derivatives: bool },
    /// The outputs at a major time, and in [`Workspace::dx`] the derivatives after the
    /// discrete update that follows (computed with them: a compiled step of a model whose
    /// discrete blocks only latch their inputs, [`Model::rk4_steps`]).
    MajorBeforeUpdate,
    /// The outputs at a major time, then a discrete update; with the derivatives after it
    /// (in [`Workspace::dx`]) when they were computed in advance.
    Updated { derivatives: bool },
}

/// Mutable per-run data: the signal buffer and scratch space.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Every output's current value.
    pub signals: Vec<f64>,
    scratch: Vec<f64>,
    xd_scratch: Vec<f64>,
    dx: Vec<f64>,
    held: Held,
    /// The time and state of the last [`Model::outputs`] call: a stage at exactly this point
    /// reuses what it computed.
    major_t: f64,
    major_x: Vec<f64>,
    /// The side held for the current step by each zero-crossing function (`+1`, `−1`, or `0`:
    /// not held): [`Context::modes`]. All zero unless the run holds modes
    /// ([`Workspace::modes_mut`]).
    modes: Vec<f64>,
}

impl Workspace {
    /// The modes held over the next step, one per zero-crossing function (`+1`: the side
    /// above zero, `−1`: below, `0`: not held, evaluated freely): the run loop sets them at
    /// each major time when it locates events; a block reads its own in [`Context::modes`].
    pub fn modes_mut(&mut self) -> &mut [f64] {
        &mut self.modes
    }
}

/// Where the model is evaluated: stage time, the step's start, the states, the held modes.
struct Point<'a> {
    t: f64,
    t_step: f64,
    x: &'a [f64],
    xd: &'a [f64],
    modes: &'a [f64],
}

impl<'a> Point<'a> {
    fn new(t: f64, t_step: f64, x: &'a [f64], xd: &'a [f64], modes: &'a [f64]) -> Self {
        Self {
            t,
            t_step,
            x,
            xd,
            modes,
        }
    }

    /// The held modes of the functions `range`.
    #[inline(always)]
    fn modes(&self, range: &Range<usize>) -> &'a [f64] {
        &self.modes[range.clone()]
    }
}

/// One entry of an evaluation order, with every range its block call needs.
#[derive(Debug, Clone)]
struct Task {
    block: usize,
    wanted: Wanted,
    /// Its input slots in `Model::input_slots`.
    inputs: Range<usize>,
    /// Its output slots (relative to `out_start`) in `Model::output_slots`.
    outputs: Range<usize>,
    out_start: usize,
    out_len: usize,
    /// The output ports this task writes, in `Model::group_ports`.
    ports: Range<usize>,
    x: Range<usize>,
    xd: Range<usize>,
    /// Its zero-crossing functions (and held modes).
    zc: Range<usize>,
    /// Writes straight into the signal buffer: all its ports, none of them read by its inputs.
    in_place: bool,
    /// Computes the block's derivatives in the same call (its inputs are all final here).
    derivatives: bool,
    /// How the fast path evaluates it.
    kernel: Kernel,
}

/// What the fast path does for a task: call the block, or evaluate its [`Inline`] form on
/// signal buffer indices (the reference evaluation always calls the block).
#[derive(Debug, Clone, PartialEq)]
enum Kernel {
    /// [`Block::outputs`] (or [`Block::outputs_and_derivatives`]).
    Call,
    /// `signals[out] = fold(init, terms)`, the terms `(op, index)` in `Model::fold_terms`.
    Fold {
        init: f64,
        terms: Range<usize>,
        out: usize,
    },
    /// `signals[to + k] = gain · signals[from + k]` for `k < len`.
    Scale {
        gain: f64,
        from: usize,
        to: usize,
        len: usize,
    },
    /// The copies `(from, to, len)` in `Model::copies`, within the signal buffer.
    Copy { pieces: Range<usize> },
    /// `signals[to..to + len] = constants[from..from + len]` (`Model::constants`).
    Values { from: usize, to: usize, len: usize },
    /// `signals[to..to + len] = xd[from..from + len]`.
    Discrete { from: usize, to: usize, len: usize },
}

/// The index tables of the inline kernels.
#[derive(Debug, Clone, Default)]
struct KernelTables {
    fold_terms: Vec<(FoldOp, usize)>,
    copies: Vec<(usize, usize, usize)>,
    constants: Vec<f64>,
}

/// An evaluation order and the stateful blocks whose derivatives it leaves to a separate pass.
#[derive(Debug, Clone, Default)]
struct Plan {
    tasks: Vec<Task>,
    derivatives: Vec<usize>,
}

/// The compiled model.
#[derive(Debug)]
pub struct Model {
    /// Blocks, in diagram order.
    pub blocks: Vec<CompiledBlock>,
    /// Output evaluation order.
    pub schedule: Vec<Step>,
    /// Every output port, in block order.
    pub signals: Vec<SignalInfo>,
    /// Subsystem boundary names and the signal column behind each (`susp_fl.f`).
    pub aliases: Vec<(String, usize, Option<usize>)>,
    input_slots: Vec<Slot>,
    output_slots: Vec<Slot>,
    group_ports: Vec<usize>,
    defaults: Vec<(usize, f64)>,
    stateful: Vec<usize>,
    discrete: Vec<usize>,
    /// When every discrete block only latches its input ([`Block::latches_its_input`]):
    /// the signals each copies into its discrete states.
    latches: Option<Vec<Latch>>,
    /// Blocks with zero-crossing functions: (block, first function's index, count).
    crossing_blocks: Vec<(usize, usize, usize)>,
    /// Every zero-crossing function: its block, its index within the block, what it is.
    crossing_table: Vec<(usize, usize, crate::blocks::Crossing)>,
    /// Whether each function is worth locating: it acts, or its block's outputs reach a state
    /// derivative or an acting function ([`drives_dynamics`]); a kink of a block that only
    /// feeds the log is left alone, its mode never held.
    crossing_matters: Vec<bool>,
    /// Every task, the whole schedule.
    full: Plan,
    /// The tasks a discrete update can change: the discrete blocks and their feedthrough
    /// descendants.
    after_update: Plan,
    /// For each continuous state, the states whose derivatives may depend on it (through the
    /// schedule's direct-feedthrough paths); `None` when the model has too many states to
    /// track (then a Jacobian is dense).
    jacobian_pattern: Option<Vec<Vec<usize>>>,
    /// The index tables of the tasks' inline kernels.
    kernels: KernelTables,
    n_signals: usize,
    n_states: usize,
    n_discrete: usize,
    scratch_len: usize,
    xd_scratch_len: usize,
    /// The compiled evaluations, once [`Model::accelerate`] made them.
    accelerated: Option<accelerated::Accelerated>,
}

impl Model {
    /// Compiles a wired, scheduled diagram, taking ownership of its built blocks; returns the
    /// model and what remains of the diagram (its [`DiagramInfo`]).
    pub fn compile(
        flat: FlatDiagram,
        wiring: &Wiring,
        schedule: Vec<Step>,
    ) -> (Model, DiagramInfo) {
        let mut signals = Vec::new();
        let mut offset = 0usize;
        let mut out_starts = Vec::with_capacity(flat.blocks.len());
        for (b, spec) in wiring.specs.iter().enumerate() {
            out_starts.push(offset);
            for (o, port) in spec.outputs.iter().enumerate() {
                let len = wiring.output_widths[b][o];
                signals.push(SignalInfo {
                    name: format!("{}.{}", flat.blocks[b].path, port.name),
                    block: b,
                    port: o,
                    slot: Slot { start: offset, len },
                    unit: port.unit,
                    doc: port.doc,
                });
                offset += len;
            }
        }
        let signal_of = |block: usize, port: usize| {
            signals
                .iter()
                .position(|s| s.block == block && s.port == port)
                .expect("every output has a signal")
        };
        let mut defaults = Vec::new();
        let mut input_slots = Vec::new();
        let mut output_slots = Vec::new();
        let mut group_ports = Vec::new();
        let mut blocks = Vec::with_capacity(flat.blocks.len());
        let (mut nx, mut nxd, mut scratch_len, mut xd_scratch_len) = (0, 0, 0, 0);
        let mut stateful = Vec::new();
        let mut discrete = Vec::new();
        let aliases = flat
            .aliases
            .iter()
            .filter_map(|(name, r)| {
                let port = wiring.specs[r.block].output_index(&r.port)?;
                Some((name.clone(), signal_of(r.block, port), r.index))
            })
            .collect();
        for (b, fb) in flat.blocks.into_iter().enumerate() {
            let spec = &wiring.specs[b];
            let in_start = input_slots.len();
            for (i, driver) in wiring.drivers[b].iter().enumerate() {
                let slot = match *driver {
                    Driver::Output { block, port, index } => {
                        let s = signals[signal_of(block, port)].slot;
                        match index {
                            Some(k) => Slot {
                                start: s.start + k,
                                len: 1,
                            },
                            None => s,
                        }
                    }
                    Driver::Default(value) => {
                        let width = wiring.input_widths[b][i];
                        let slot = Slot {
                            start: offset,
                            len: width,
                        };
                        for k in 0..width {
                            defaults.push((offset + k, value));
                        }
                        offset += width;
                        slot
                    }
                };
                input_slots.push(slot);
            }
            let out_rel_start = output_slots.len();
            let mut rel = 0;
            for o in 0..spec.outputs.len() {
                let len = wiring.output_widths[b][o];
                output_slots.push(Slot { start: rel, len });
                rel += len;
            }
            let n_in = spec.inputs.len();
            let only_start = group_ports.len();
            group_ports.extend(
                (0..spec.outputs.len())
                    .filter(|o| !spec.feedthrough.output_has_feedthrough(*o, n_in)),
            );
            let dep_start = group_ports.len();
            group_ports.extend(
                (0..spec.outputs.len())
                    .filter(|o| spec.feedthrough.output_has_feedthrough(*o, n_in)),
            );
            scratch_len = scratch_len.max(rel);
            xd_scratch_len = xd_scratch_len.max(spec.n_discrete);
            if spec.n_states > 0 {
                stateful.push(b);
            }
            if spec.n_discrete > 0 {
                discrete.push(b);
            }
            blocks.push(CompiledBlock {
                path: fb.path,
                type_name: fb.block_type.name,
                block: shared_block::SharedBlock::new(fb.block),
                inputs: in_start..input_slots.len(),
                outputs: out_rel_start..output_slots.len(),
                out_start: out_starts[b],
                out_len: rel,
                state_only_ports: only_start..dep_start,
                dependent_ports: dep_start..group_ports.len(),
                x: nx..nx + spec.n_states,
                xd: nxd..nxd + spec.n_discrete,
                zc: 0..0,
            });
            nx += spec.n_states;
            nxd += spec.n_discrete;
        }
        let mut crossing_blocks = Vec::new();
        let mut crossing_table = Vec::new();
        for (b, cb) in blocks.iter_mut().enumerate() {
            let widths: Vec<usize> = input_slots[cb.inputs.clone()]
                .iter()
                .map(|slot| slot.len)
                .collect();
            let k = cb.block.zero_crossings(&widths);
            cb.zc = crossing_table.len()..crossing_table.len() + k;
            if k > 0 {
                crossing_blocks.push((b, crossing_table.len(), k));
                crossing_table.extend((0..k).map(|j| (b, j, cb.block.zero_crossing(j))));
            }
        }
        let drives = drives_dynamics(wiring, &schedule, &crossing_table);
        let crossing_matters = crossing_table
            .iter()
            .map(|&(b, _, crossing)| crossing.always || drives[b])
            .collect();
        let latches = discrete
            .iter()
            .map(|&b| {
                let cb = &blocks[b];
                match &input_slots[cb.inputs.clone()] {
                    [slot] if cb.block.latches_its_input() && slot.len == cb.xd.len() => {
                        Some(Latch {
                            from: slot.start,
                            to: cb.xd.start,
                            len: slot.len,
                        })
                    }
                    _ => None,
                }
            })
            .collect();
        let model = Model {
            latches,
            crossing_blocks,
            crossing_table,
            crossing_matters,
            blocks,
            schedule,
            signals,
            aliases,
            input_slots,
            output_slots,
            group_ports,
            defaults,
            stateful,
            discrete,
            full: Plan::default(),
            after_update: Plan::default(),
            jacobian_pattern: None,
            kernels: KernelTables::default(),
            n_signals: offset,
            n_states: nx,
            n_discrete: nxd,
            scratch_len,
            xd_scratch_len,
            accelerated: None,
        };
        let model = model.with_plans(wiring);
        (model, flat.info)
    }

    /// The model with its evaluation plans: the whole schedule, and the part of it that a
    /// discrete update can change.
    fn with_plans(mut self, wiring: &Wiring) -> Self {
        let mut kernels = KernelTables::default();
        let tasks: Vec<Task> = self
            .schedule
            .iter()
            .map(|s| self.task(s, &mut kernels))
            .collect();
        self.kernels = kernels;
        // Where in the schedule each signal is written (defaults never are).
        let mut written_at = vec![None; self.n_signals];
        for (pos, task) in tasks.iter().enumerate() {
            for range in self.port_ranges(task) {
                written_at[range].fill(Some(pos));
            }
        }
        let mut affected = vec![false; self.n_signals];
        let mut after_update = Vec::new();
        for (pos, task) in tasks.iter().enumerate() {
            let feedthrough = &wiring.specs[task.block].feedthrough;
            let inputs = &self.input_slots[task.inputs.clone()];
            let changes = !task.xd.is_empty()
                || self.group_ports[task.ports.clone()].iter().any(|&port| {
                    inputs.iter().enumerate().any(|(i, slot)| {
                        feedthrough.depends(port, i) && affected[slot.range()].contains(&true)
                    })
                });
            if changes {
                for range in self.port_ranges(task) {
                    affected[range].fill(true);
                }
                after_update.push((pos, task.clone()));
            }
        }
        for task in &tasks {
            self.check_bounds(task);
        }
        self.jacobian_pattern = self.dependencies(&tasks, wiring);
        self.full = self.plan(tasks.into_iter().enumerate().collect(), &written_at);
        self.after_update = self.plan(after_update, &written_at);
        self
    }

    /// For each state, the states whose derivatives may read it: every output depends on its
    /// block's own states and on the inputs it reads directly, propagated in schedule order as
    /// bit sets; a block's derivatives read its states and all its inputs. `None` above
    /// [`MAX_PATTERN_STATES`] states.
    fn dependencies(&self, tasks: &[Task], wiring: &Wiring) -> Option<Vec<Vec<usize>>> {
        let n = self.n_states;
        if n > MAX_PATTERN_STATES {
            return None;
        }
        let words = n.div_ceil(64).max(1);
        let mut of_signal = vec![0u64; self.n_signals * words];
        let set_of = |bits: &mut [u64], range: &std::ops::Range<usize>| {
            for i in range.clone() {
                bits[i / 64] |= 1 << (i % 64);
            }
        };
        let mut merged = vec![0u64; words];
        for task in tasks {
            let feedthrough = &wiring.specs[task.block].feedthrough;
            let inputs = &self.input_slots[task.inputs.clone()];
            let own = &self.blocks[task.block].x;
            for &port in &self.group_ports[task.ports.clone()] {
                merged.fill(0);
                set_of(&mut merged, own);
                for (i, slot) in inputs.iter().enumerate() {
                    if feedthrough.depends(port, i) {
                        for sig in slot.range() {
                            for w in 0..words {
                                merged[w] |= of_signal[sig * words + w];
                            }
                        }
                    }
                }
                let rel = self.output_slots[task.outputs.start + port];
                for sig in task.out_start + rel.start..task.out_start + rel.start + rel.len {
                    of_signal[sig * words..(sig + 1) * words].copy_from_slice(&merged);
                }
            }
        }
        let mut rows = vec![Vec::new(); n];
        for &b in &self.stateful {
            let block = &self.blocks[b];
            merged.fill(0);
            set_of(&mut merged, &block.x);
            for slot in &self.input_slots[block.inputs.clone()] {
                for sig in slot.range() {
                    for w in 0..words {
                        merged[w] |= of_signal[sig * words + w];
                    }
                }
            }
            for (j, col) in rows.iter_mut().enumerate() {
                if merged[j / 64] & (1 << (j % 64)) != 0 {
                    col.extend(block.x.clone());
                }
            }
        }
        Some(rows)
    }

    /// The Jacobian's sparsity: for each state, the states whose derivatives may depend on it
    /// (`None`: treat as dense).
    pub fn jacobian_pattern(&self) -> Option<Vec<Vec<usize>>> {
        self.jacobian_pattern.clone()
    }

    /// Asserts that every index `task` gives the evaluation lies in the model's vectors and
    /// buffers, and that an in-place task reads no signal it writes: what the unchecked
    /// indexing and the raw output slice of [`Model::run_task`] and [`Model::run_kernel`]
    /// rely on.
    fn check_bounds(&self, task: &Task) {
        let within = |start: usize, len: usize, size: usize| {
            start.checked_add(len).is_some_and(|end| end <= size)
        };
        let range_in = |r: &Range<usize>, size: usize| r.start <= r.end && r.end <= size;
        let kernel_fits = match &task.kernel {
            Kernel::Call => true,
            Kernel::Fold { terms, out, .. } => {
                range_in(terms, self.kernels.fold_terms.len())
                    && self.kernels.fold_terms[terms.clone()]
                        .iter()
                        .all(|&(_, i)| i < self.n_signals)
                    && *out < self.n_signals
            }
            Kernel::Scale { from, to, len, .. } => {
                within(*from, *len, self.n_signals) && within(*to, *len, self.n_signals)
            }
            Kernel::Copy { pieces } => {
                range_in(pieces, self.kernels.copies.len())
                    && self.kernels.copies[pieces.clone()]
                        .iter()
                        .all(|&(from, to, len)| {
                            within(from, len, self.n_signals) && within(to, len, self.n_signals)
                        })
            }
            Kernel::Values { from, to, len } => {
                within(*from, *len, self.kernels.constants.len())
                    && within(*to, *len, self.n_signals)
            }
            Kernel::Discrete { from, to, len } => {
                within(*from, *len, self.n_discrete) && within(*to, *len, self.n_signals)
            }
        };
        assert!(
            task.block < self.blocks.len()
                && range_in(&task.x, self.n_states)
                && range_in(&task.xd, self.n_discrete)
                && range_in(&task.inputs, self.input_slots.len())
                && self.input_slots[task.inputs.clone()].iter().all(|s| within(
                    s.start,
                    s.len,
                    self.n_signals
                ))
                && range_in(&task.outputs, self.output_slots.len())
                && self.output_slots[task.outputs.clone()]
                    .iter()
                    .all(|s| within(s.start, s.len, task.out_len))
                && within(task.out_start, task.out_len, self.n_signals)
                && task.out_len <= self.scratch_len
                && kernel_fits,
            "task of block {} out of the model's bounds",
            task.block
        );
        // what an in-place task (or its kernel) reads and what it writes are disjoint: the
        // unchecked evaluation hands the block both at once
        let disjoint =
            |a: usize, a_len: usize, b: usize, b_len: usize| a + a_len <= b || b + b_len <= a;
        let out = (task.out_start, task.out_len);
        let reads_apart = self.input_slots[task.inputs.clone()]
            .iter()
            .all(|s| disjoint(s.start, s.len, out.0, out.1));
        let copies_apart = match &task.kernel {
            Kernel::Copy { pieces } => self.kernels.copies[pieces.clone()]
                .iter()
                .all(|&(from, _, len)| disjoint(from, len, out.0, out.1)),
            Kernel::Scale { from, len, .. } => disjoint(*from, *len, out.0, out.1),
            _ => true,
        };
        assert!(
            !task.in_place || (reads_apart && copies_apart),
            "in-place task of block {} reads its own outputs",
            task.block
        );
    }

    /// The task that evaluates schedule step `step`, its kernel's tables added to `kernels`.
    fn task(&self, step: &Step, kernels: &mut KernelTables) -> Task {
        let cb = &self.blocks[step.block];
        let ports = match step.wanted {
            Wanted::All => cb.state_only_ports.start..cb.dependent_ports.end,
            Wanted::StateOnly => cb.state_only_ports.clone(),
            Wanted::InputDependent => cb.dependent_ports.clone(),
        };
        let out = cb.out_start..cb.out_start + cb.out_len;
        let reads_own_outputs = self.input_slots[cb.inputs.clone()]
            .iter()
            .any(|s| s.start < out.end && out.start < s.start + s.len);
        let in_place = step.wanted == Wanted::All && !reads_own_outputs;
        let kernel = match cb.block.inline() {
            // a block that may hold a mode (a zero-crossing function worth locating) is called
            Some(form)
                if in_place
                    && cb.x.is_empty()
                    && !cb.zc.clone().any(|k| self.crossing_matters[k]) =>
            {
                self.kernel(cb, form, kernels)
            }
            _ => Kernel::Call,
        };
        Task {
            block: step.block,
            wanted: step.wanted,
            inputs: cb.inputs.clone(),
            outputs: cb.outputs.clone(),
            out_start: cb.out_start,
            out_len: cb.out_len,
            ports,
            x: cb.x.clone(),
            xd: cb.xd.clone(),
            zc: cb.zc.clone(),
            in_place,
            derivatives: false,
            kernel,
        }
    }

    /// The kernel of block `cb`'s inline `form`, or [`Kernel::Call`] when its ports' widths do
    /// not fit the form.
    fn kernel(&self, cb: &CompiledBlock, form: Inline, kernels: &mut KernelTables) -> Kernel {
        let inputs = &self.input_slots[cb.inputs.clone()];
        let (to, len) = (cb.out_start, cb.out_len);
        match form {
            Inline::Fold { init, ops }
                if len == 1 && ops.len() == inputs.len() && inputs.iter().all(|s| s.len == 1) =>
            {
                let start = kernels.fold_terms.len();
                kernels
                    .fold_terms
                    .extend(ops.iter().zip(inputs).map(|(op, s)| (*op, s.start)));
                Kernel::Fold {
                    init,
                    terms: start..kernels.fold_terms.len(),
                    out: to,
                }
            }
            Inline::Scale(gain) if matches!(inputs, [s] if s.len == len) => Kernel::Scale {
                gain,
                from: inputs[0].start,
                to,
                len,
            },
            Inline::Concat if inputs.iter().map(|s| s.len).sum::<usize>() == len => {
                let start = kernels.copies.len();
                let mut next = to;
                for s in inputs {
                    kernels.copies.push((s.start, next, s.len));
                    next += s.len;
                }
                Kernel::Copy {
                    pieces: start..kernels.copies.len(),
                }
            }
            Inline::Values(values) if values.len() == len => {
                let from = kernels.constants.len();
                kernels.constants.extend_from_slice(values);
                Kernel::Values { from, to, len }
            }
            Inline::DiscreteState if cb.xd.len() == len => Kernel::Discrete {
                from: cb.xd.start,
                to,
                len,
            },
            _ => Kernel::Call,
        }
    }

    /// The signal buffer ranges that `task` writes.
    fn port_ranges<'a>(&'a self, task: &'a Task) -> impl Iterator<Item = Range<usize>> + 'a {
        self.group_ports[task.ports.clone()].iter().map(|&port| {
            let rel = self.output_slots[task.outputs.start + port];
            task.out_start + rel.start..task.out_start + rel.start + rel.len
        })
    }

    /// A plan of `tasks` (each with its position in the schedule): a stateful block's last task
    /// computes its derivatives when every signal its inputs read is written before that
    /// position; the other stateful blocks are left to the separate pass.
    fn plan(&self, mut tasks: Vec<(usize, Task)>, written_at: &[Option<usize>]) -> Plan {
        let mut derivatives = Vec::new();
        for &b in &self.stateful {
            let last = tasks.iter().rposition(|(_, task)| task.block == b);
            let ready = |pos: usize| {
                self.input_slots[self.blocks[b].inputs.clone()]
                    .iter()
                    .all(|slot| {
                        written_at[slot.range()]
                            .iter()
                            .all(|w| w.is_none_or(|w| w < pos))
                    })
            };
            match last {
                Some(i) if ready(tasks[i].0) => tasks[i].1.derivatives = true,
                _ => derivatives.push(b),
            }
        }
        Plan {
            tasks: tasks.into_iter().map(|(_, task)| task).collect(),
            derivatives,
        }
    }

    /// Number of continuous states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of discrete states.
    pub fn n_discrete(&self) -> usize {
        self.n_discrete
    }

    /// A fresh workspace (the only allocation a run needs besides its logs).
    pub fn workspace(&self) -> Workspace {
        let mut signals = vec![0.0; self.n_signals];
        for &(i, v) in &self.defaults {
            signals[i] = v;
        }
        Workspace {
            signals,
            scratch: vec![0.0; self.scratch_len],
            xd_scratch: vec![0.0; self.xd_scratch_len],
            dx: vec![0.0; self.n_states],
            held: Held::Stage,
            major_t: f64::NAN,
            major_x: vec![0.0; self.n_states],
            modes: vec![0.0; self.crossing_table.len()],
        }
    }

    /// The initial continuous and discrete states.
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        let mut x = vec![0.0; self.n_states];
        let mut xd = vec![0.0; self.n_discrete];
        for b in &self.blocks {
            b.block
                .initial_state(&mut x[b.x.clone()], &mut xd[b.xd.clone()]);
        }
        (x, xd)
    }

    /// The inputs of block `b` in the workspace `signals`.
    pub fn inputs<'a>(&'a self, b: usize, signals: &'a [f64]) -> Inputs<'a> {
        Inputs::new(signals, &self.input_slots[self.blocks[b].inputs.clone()])
    }

    /// Evaluates every block output at the major time `t` (the step that starts there). Without
    /// discrete states, the derivatives at this point are computed too and kept for the next
    /// step's first stage (which [`Model::rhs`] recognises by its time and state); a fault in
    /// them is left for that stage to report.
    pub fn outputs(
        &self,
        t: f64,
        x: &[f64],
        xd: &[f64],
        ws: &mut Workspace,
    ) -> Result<(), ModelFault> {
        self.check_lengths(x, xd, ws);
        ws.held = Held::Stage;
        ws.major_t = t;
        ws.major_x.copy_from_slice(x);
        let with_derivatives = self.n_discrete == 0;
        let Workspace {
            signals,
            scratch,
            dx,
            modes,
            ..
        } = ws;
        let p = Point::new(t, t, x, xd, modes);
        let (evaluation, dx_there) = if with_derivatives {
            (Evaluation::OutputsAndDerivatives, Some(&mut dx[..]))
        } else {
            (Evaluation::Outputs, None)
        };
        let derivatives = if self.fast_path(evaluation, &p, signals, scratch, dx_there) {
            with_derivatives
        } else {
            self.checked_outputs(&p, signals, scratch)?;
            with_derivatives && self.fast_derivatives(&self.stateful, &p, signals, dx)
        };
        ws.held = Held::Major { derivatives };
        Ok(())
    }

    /// The derivatives `dx = f(t, x)` at a solver stage of the step that starts at `t_step`.
    /// When the workspace still holds the outputs that [`Model::outputs`] evaluated at exactly
    /// this `(t, x)` (possibly followed by [`Model::update`]), only what is missing is computed:
    /// the model keeps this cache itself, so a solver never needs to know about it.
    pub fn rhs(
        &self,
        t: f64,
        t_step: f64,
        x: &[f64],
        xd: &[f64],
        ws: &mut Workspace,
        dx: &mut [f64],
    ) -> Result<(), ModelFault> {
        self.check_lengths(x, xd, ws);
        assert_eq!(
            dx.len(),
            self.n_states,
            "derivative buffer of the wrong length"
        );
        let fresh = t_step == t && t == ws.major_t && x == &ws.major_x[..];
        let held = if fresh { ws.held } else { Held::Stage };
        ws.held = Held::Stage;
        let Workspace {
            signals,
            scratch,
            dx: major,
            modes,
            ..
        } = ws;
        let p = Point::new(t, t_step, x, xd, modes);
        let done = match held {
            Held::Major { derivatives: true } | Held::Updated { derivatives: true } => {
                dx.copy_from_slice(major);
                true
            }
            Held::Major { derivatives: false } | Held::MajorBeforeUpdate => {
                self.fast_derivatives(&self.stateful, &p, signals, dx)
            }
            Held::Updated { derivatives: false } => {
                self.fast_path(Evaluation::StageAfterUpdate, &p, signals, scratch, Some(dx))
            }
            Held::Stage => self.fast_path(Evaluation::Stage, &p, signals, scratch, Some(dx)),
        };
        if done {
            return Ok(());
        }
        if !matches!(held, Held::Major { .. } | Held::MajorBeforeUpdate) {
            self.checked_outputs(&p, signals, scratch)?;
        }
        self.checked_derivatives(&p, signals, dx)
    }

    /// Panics when a caller's buffers do not fit the model (the evaluation relies on it).
    fn check_lengths(&self, x: &[f64], xd: &[f64], ws: &Workspace) {
        assert!(
            x.len() == self.n_states
                && xd.len() == self.n_discrete
                && ws.signals.len() == self.n_signals
                && ws.scratch.len() == self.scratch_len
                && ws.modes.len() == self.crossing_table.len(),
            "state or workspace of the wrong size for this model"
        );
    }

    /// The fast path of an evaluation (with the derivatives when `dx` is given): the compiled
    /// code when the model is accelerated, else [`Model::fast`] of its plan.
    #[inline(always)]
    fn fast_path(
        &self,
        evaluation: Evaluation,
        p: &Point,
        signals: &mut [f64],
        scratch: &mut [f64],
        dx: Option<&mut [f64]>,
    ) -> bool {
        match &self.accelerated {
            Some(accelerated) => {
                self.fast_compiled(accelerated, evaluation, p, signals, scratch, dx)
            }
            None => self.fast(self.plan_of(evaluation), p, signals, scratch, dx),
        }
    }

    /// The plan whose tasks `evaluation` runs.
    fn plan_of(&self, evaluation: Evaluation) -> &Plan {
        match evaluation {
            Evaluation::StageAfterUpdate => &self.after_update,
            _ => &self.full,
        }
    }

    /// Runs `plan`'s tasks, then the derivatives it leaves (when `dx` is given), with checks
    /// deferred to one scan at the end. Returns whether everything was fine; if not, nothing
    /// is reported: the caller runs the reference evaluation.
    fn fast(
        &self,
        plan: &Plan,
        p: &Point,
        signals: &mut [f64],
        scratch: &mut [f64],
        mut dx: Option<&mut [f64]>,
    ) -> bool {
        let base = signals.as_mut_ptr();
        for task in &plan.tasks {
            // SAFETY: the buffers have the model's sizes (`check_lengths`), every slot and
            // kernel index lies in the signal buffer (`compile`), and `signals` itself is not
            // used until the loop ends: only `base` reaches it.
            let fine = match task.kernel {
                Kernel::Call => {
                    unsafe { self.run_task(task, p, base, scratch, dx.as_deref_mut()) }.is_ok()
                }
                ref kernel => unsafe { self.run_kernel(kernel, p.xd, base) },
            };
            if !fine {
                return false;
            }
        }
        match dx {
            None => all_finite(signals),
            Some(dx) => {
                all_finite(signals) && self.fast_derivatives(&plan.derivatives, p, signals, dx)
            }
        }
    }

    /// The derivatives of `blocks`, then one scan of `dx`; whether all went well.
    fn fast_derivatives(
        &self,
        blocks: &[usize],
        p: &Point,
        signals: &[f64],
        dx: &mut [f64],
    ) -> bool {
        blocks
            .iter()
            .all(|&b| self.block_derivatives(b, p, signals, dx).is_ok())
            && all_finite(dx)
    }

    /// The reference evaluation of the outputs: every task of the schedule in order, each
    /// block's fault or first non-finite output reported as soon as it appears.
    fn checked_outputs(
        &self,
        p: &Point,
        signals: &mut [f64],
        scratch: &mut [f64],
    ) -> Result<(), ModelFault> {
        let t = p.t;
        for task in &self.full.tasks {
            // SAFETY: as in `fast`; `signals` is read only between task calls.
            unsafe { self.run_task(task, p, signals.as_mut_ptr(), scratch, None) }
                .map_err(|f| self.fault(task.block, None, f.message, t))?;
            for &port in &self.group_ports[task.ports.clone()] {
                let rel = self.output_slots[task.outputs.start + port];
                let start = task.out_start + rel.start;
                if let Some(k) = signals[start..start + rel.len]
                    .iter()
                    .position(|v| !v.is_finite())
                {
                    return Err(self.non_finite_output(task.block, port, k, signals[start + k], t));
                }
            }
        }
        Ok(())
    }

    /// The reference evaluation of the derivatives: block by block, each fault or first
    /// non-finite derivative reported as soon as it appears.
    fn checked_derivatives(
        &self,
        p: &Point,
        signals: &[f64],
        dx: &mut [f64],
    ) -> Result<(), ModelFault> {
        let t = p.t;
        for &b in &self.stateful {
            let cb = &self.blocks[b];
            self.block_derivatives(b, p, signals, dx)
                .map_err(|f| self.fault(b, None, f.message, t))?;
            let d = &dx[cb.x.clone()];
            if let Some(k) = d.iter().position(|v| !v.is_finite()) {
                return Err(self.fault(
                    b,
                    Some(format!("{} state {k}", cb.path)),
                    format!("the derivative of state {k} is {}", d[k]),
                    t,
                ));
            }
        }
        Ok(())
    }

    /// Evaluates one task: the block's outputs (and its derivatives into `dx` when the task
    /// computes them and `dx` is given), written into the signal buffer at `base`.
    ///
    /// # Safety
    /// `base` points to a signal buffer of `n_signals` values that nothing else accesses during
    /// the call; `x`, `xd`, `scratch` and `dx` have the model's sizes (`check_lengths`).
    #[inline(always)]
    unsafe fn run_task(
        &self,
        task: &Task,
        p: &Point,
        base: *mut f64,
        scratch: &mut [f64],
        dx: Option<&mut [f64]>,
    ) -> Result<(), Fault> {
        // SAFETY: `compile` built every range of a task within the model's vectors, states and
        // zero-crossing functions, and the caller's buffers (the held modes too) have the
        // model's sizes, so no index below is out of bounds.
        // The input slots lie in the signal buffer; an in-place task's inputs do not overlap
        // its outputs (`task`), so what the block reads and what it writes are disjoint.
        let (block, ctx, slots) = unsafe {
            (
                &*self.blocks.get_unchecked(task.block).block,
                Context {
                    t: p.t,
                    t_step: p.t_step,
                    x: p.x.get_unchecked(task.x.clone()),
                    xd: p.xd.get_unchecked(task.xd.clone()),
                    u: Inputs::from_raw(base, self.input_slots.get_unchecked(task.inputs.clone())),
                    modes: p.modes.get_unchecked(task.zc.clone()),
                },
                self.output_slots.get_unchecked(task.outputs.clone()),
            )
        };
        let dx = match dx {
            Some(dx) if task.derivatives => Some(unsafe { dx.get_unchecked_mut(task.x.clone()) }),
            _ => None,
        };
        if !task.in_place {
            return unsafe { self.run_through_scratch(task, &ctx, base, scratch, dx) };
        }
        // SAFETY: the block's output range lies in the buffer.
        let out = unsafe { std::slice::from_raw_parts_mut(base.add(task.out_start), task.out_len) };
        let mut y = Outputs::new(out, slots, task.wanted);
        match dx {
            Some(dx) => block.outputs_and_derivatives(&ctx, &mut y, dx),
            None => block.outputs(&ctx, &mut y),
        }
    }

    /// Evaluates an inline kernel on the signal buffer at `base`; false when a fold step
    /// refuses its input (the reference evaluation then reports it).
    ///
    /// # Safety
    /// `base` points to a signal buffer of `n_signals` values that nothing else accesses during
    /// the call, and `xd` has the model's size; the kernel's indices are in bounds (`compile`).
    #[inline(always)]
    unsafe fn run_kernel(&self, kernel: &Kernel, xd: &[f64], base: *mut f64) -> bool {
        // SAFETY: every index is within the buffer or the tables (`kernel`); the inputs a
        // kernel reads are never its outputs (it is in place), and a copy's pieces come from
        // other blocks' outputs.
        unsafe {
            let copy = |from: *const f64, to: *mut f64, len: usize| {
                if len == 1 {
                    *to = *from;
                } else {
                    std::ptr::copy_nonoverlapping(from, to, len);
                }
            };
            match *kernel {
                Kernel::Call => unreachable!("a call is not a kernel"),
                Kernel::Fold {
                    init,
                    ref terms,
                    out,
                } => {
                    let mut acc = init;
                    for &(op, i) in self.kernels.fold_terms.get_unchecked(terms.clone()) {
                        match op.apply(acc, *base.add(i)) {
                            Ok(next) => acc = next,
                            Err(_) => return false,
                        }
                    }
                    *base.add(out) = acc;
                }
                Kernel::Scale {
                    gain,
                    from,
                    to,
                    len: 1,
                } => *base.add(to) = gain * *base.add(from),
                Kernel::Scale {
                    gain,
                    from,
                    to,
                    len,
                } => {
                    for k in 0..len {
                        *base.add(to + k) = gain * *base.add(from + k);
                    }
                }
                Kernel::Copy { ref pieces } => {
                    for &(from, to, len) in self.kernels.copies.get_unchecked(pieces.clone()) {
                        copy(base.add(from), base.add(to), len);
                    }
                }
                Kernel::Values { from, to, len } => {
                    copy(self.kernels.constants.as_ptr().add(from), base.add(to), len)
                }
                Kernel::Discrete { from, to, len } => {
                    copy(xd.as_ptr().add(from), base.add(to), len)
                }
            }
        }
        true
    }

    /// [`Model::run_task`] for a task that cannot write in place: the block writes into the
    /// scratch buffer, and the ports the task computes are copied into the signal buffer.
    ///
    /// # Safety
    /// As for [`Model::run_task`].
    #[inline(never)]
    unsafe fn run_through_scratch(
        &self,
        task: &Task,
        ctx: &Context,
        base: *mut f64,
        scratch: &mut [f64],
        dx: Option<&mut [f64]>,
    ) -> Result<(), Fault> {
        let block = &*self.blocks[task.block].block;
        let slots = &self.output_slots[task.outputs.clone()];
        let buffer = &mut scratch[..task.out_len];
        let mut y = Outputs::new(buffer, slots, task.wanted);
        match dx {
            Some(dx) => block.outputs_and_derivatives(ctx, &mut y, dx)?,
            None => block.outputs(ctx, &mut y)?,
        }
        for &port in &self.group_ports[task.ports.clone()] {
            let rel = slots[port];
            // SAFETY: the port lies in the block's output range, in the buffer; `buffer` is a
            // different allocation.
            unsafe {
                std::ptr::copy_nonoverlapping(
                    buffer.as_ptr().add(rel.start),
                    base.add(task.out_start + rel.start),
                    rel.len,
                );
            }
        }
        Ok(())
    }

    /// Block `b`'s derivatives from the current signals, into its range of `dx`.
    fn block_derivatives(
        &self,
        b: usize,
        p: &Point,
        signals: &[f64],
        dx: &mut [f64],
    ) -> Result<(), Fault> {
        let cb = &self.blocks[b];
        let ctx = Context {
            t: p.t,
            t_step: p.t_step,
            x: &p.x[cb.x.clone()],
            xd: &p.xd[cb.xd.clone()],
            u: Inputs::new(signals, &self.input_slots[cb.inputs.clone()]),
            modes: p.modes(&cb.zc),
        };
        cb.block.derivatives(&ctx, &mut dx[cb.x.clone()])
    }

    /// Checks that the continuous state is finite, naming the first block whose state is not.
    pub fn check_states(&self, x: &[f64], t: f64) -> Result<(), ModelFault> {
        if all_finite(x) {
            return Ok(());
        }
        match x.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => {
                let (b, k) = self.state_owner(i);
                Err(self.fault(
                    b,
                    Some(self.state_name(i)),
                    format!("state {k} became {} during the step ending here", x[i]),
                    t,
                ))
            }
        }
    }

    /// The number of zero-crossing functions of all blocks.
    pub fn n_crossings(&self) -> usize {
        self.crossing_table.len()
    }

    /// The zero-crossing functions' values from the states and the signals in `ws` (the outputs
    /// must have been evaluated at this point).
    pub fn crossings(
        &self,
        t: f64,
        t_step: f64,
        x: &[f64],
        xd: &[f64],
        ws: &Workspace,
        z: &mut [f64],
    ) {
        for &(b, first, k) in &self.crossing_blocks {
            let cb = &self.blocks[b];
            let ctx = Context {
                t,
                t_step,
                x: &x[cb.x.clone()],
                xd: &xd[cb.xd.clone()],
                u: Inputs::new(&ws.signals, &self.input_slots[cb.inputs.clone()]),
                modes: &ws.modes[cb.zc.clone()],
            };
            cb.block
                .zero_crossing_values(&ctx, &mut z[first..first + k]);
        }
    }

    /// Whether zero-crossing function `k` is worth locating (see [`Model::compile`]): it acts,
    /// or its block's outputs reach a state derivative or an acting function.
    pub fn crossing_matters(&self, k: usize) -> bool {
        self.crossing_matters[k]
    }

    /// Zero-crossing function `k`: its block and what it is.
    pub fn crossing(&self, k: usize) -> (usize, crate::blocks::Crossing) {
        let (b, _, crossing) = self.crossing_table[k];
        (b, crossing)
    }

    /// Applies the event of zero-crossing function `k` at `(t, x)` (outputs evaluated there):
    /// its block may reset its states.
    pub fn apply_event(
        &self,
        k: usize,
        t: f64,
        x: &mut [f64],
        xd: &[f64],
        ws: &Workspace,
    ) -> crate::blocks::EventAction {
        let (b, j, _) = self.crossing_table[k];
        let cb = &self.blocks[b];
        let before = x[cb.x.clone()].to_vec();
        let ctx = Context {
            t,
            t_step: t,
            x: &before,
            xd: &xd[cb.xd.clone()],
            u: Inputs::new(&ws.signals, &self.input_slots[cb.inputs.clone()]),
            modes: &ws.modes[cb.zc.clone()],
        };
        cb.block.on_event(j, &ctx, &mut x[cb.x.clone()])
    }

    /// Evaluates every output at stage time `t` of the step that starts at `t_step` (the
    /// sources' pieces of the step held): for locating an event inside a step.
    pub fn outputs_within(
        &self,
        t: f64,
        t_step: f64,
        x: &[f64],
        xd: &[f64],
        ws: &mut Workspace,
    ) -> Result<(), ModelFault> {
        self.check_lengths(x, xd, ws);
        ws.held = Held::Stage;
        let Workspace {
            signals,
            scratch,
            dx,
            modes,
            ..
        } = ws;
        let p = Point::new(t, t_step, x, xd, modes);
        // a compiled model may have its outputs only with its derivatives: those go to the
        // workspace's, no longer held
        let fast = if self.evaluates(Evaluation::Outputs) {
            self.fast_path(Evaluation::Outputs, &p, signals, scratch, None)
        } else {
            self.fast_path(
                Evaluation::OutputsAndDerivatives,
                &p,
                signals,
                scratch,
                Some(&mut dx[..]),
            )
        };
        if fast {
            return Ok(());
        }
        self.checked_outputs(&p, signals, scratch)
    }

    /// The first breakpoint of any block after `t` (`+∞` when none): where a variable-step
    /// method must end a step.
    pub fn next_breakpoint(&self, t: f64) -> f64 {
        self.blocks
            .iter()
            .filter_map(|b| b.block.next_breakpoint(t))
            .fold(f64::INFINITY, f64::min)
    }

    /// The block that owns continuous state `i`, and the state's index within the block.
    pub fn state_owner(&self, i: usize) -> (usize, usize) {
        let b = self
            .stateful
            .iter()
            .copied()
            .find(|b| self.blocks[*b].x.contains(&i))
            .unwrap_or(0);
        (b, i - self.blocks[b].x.start)
    }

    /// Continuous state `i` by name: `chassis state 3`.
    pub fn state_name(&self, i: usize) -> String {
        let (b, k) = self.state_owner(i);
        format!("{} state {k}", self.blocks[b].path)
    }

    /// Advances the discrete states by one major step, from the signals at time `t`.
    pub fn update(&self, t: f64, x: &[f64], xd: &mut [f64], ws: &mut Workspace) {
        let Workspace {
            signals,
            xd_scratch,
            held,
            modes,
            ..
        } = ws;
        *held = match *held {
            Held::Major { .. } => Held::Updated { derivatives: false },
            // computed for exactly this update: the latches below
            Held::MajorBeforeUpdate if self.latches.is_some() => {
                Held::Updated { derivatives: true }
            }
            _ => Held::Stage,
        };
        if let Some(latches) = &self.latches {
            for &Latch { from, to, len } in latches {
                // a memory of one value (the MR car's) copies it, without calling memcpy
                if len == 1 {
                    xd[to] = signals[from];
                } else {
                    xd[to..to + len].copy_from_slice(&signals[from..from + len]);
                }
            }
            return;
        }
        for &b in &self.discrete {
            let cb = &self.blocks[b];
            let n = cb.xd.len();
            xd_scratch[..n].copy_from_slice(&xd[cb.xd.clone()]);
            let ctx = Context {
                t,
                t_step: t,
                x: &x[cb.x.clone()],
                xd: &xd_scratch[..n],
                u: Inputs::new(signals, &self.input_slots[cb.inputs.clone()]),
                modes: &modes[cb.zc.clone()],
            };
            cb.block.update(&ctx, &mut xd[cb.xd.clone()]);
        }
    }

    fn fault(&self, block: usize, signal: Option<String>, message: String, t: f64) -> ModelFault {
        ModelFault {
            block,
            signal,
            message,
            t,
        }
    }

    fn non_finite_output(&self, b: usize, port: usize, k: usize, value: f64, t: f64) -> ModelFault {
        let info = self
            .signals
            .iter()
            .find(|s| s.block == b && s.port == port)
            .expect("every output has a signal");
        let name = if info.slot.len == 1 {
            info.name.clone()
        } else {
            format!("{}[{k}]", info.name)
        };
        self.fault(
            b,
            Some(name.clone()),
            format!("output `{name}` is {value}"),
            t,
        )
    }

    /// The signal buffer columns behind a signal name: a whole port (`chassis.euler` → three
    /// columns), one element (`chassis.euler[0]`), or a subsystem alias (`susp_fl.f`).
    pub fn columns(&self, name: &str) -> Result<Vec<Column>, String> {
        let endpoint = parse_signal(name)?;
        let base = format!("{}.{}", endpoint.block, endpoint.port);
        let (signal, fixed) = if let Some(i) = self.signals.iter().position(|s| s.name == base) {
            (i, None)
        } else if let Some((_, i, k)) = self.aliases.iter().find(|(a, _, _)| *a == base) {
            (*i, *k)
        } else {
            let names = self
                .signals
                .iter()
                .map(|s| s.name.as_str())
                .chain(self.aliases.iter().map(|a| a.0.as_str()));
            return Err(format!(
                "unknown signal `{name}`{}",
                crate::suggest::did_you_mean(&base, names)
            ));
        };
        let slot = self.signals[signal].slot;
        let columns = |ks: Vec<usize>, whole: bool| -> Vec<Column> {
            ks.into_iter()
                .map(|k| Column {
                    name: if whole && slot.len == 1 {
                        base.clone()
                    } else {
                        format!("{base}[{k}]")
                    },
                    index: slot.start + k,
                })
                .collect()
        };
        match (fixed, endpoint.index) {
            (Some(k), None) | (Some(k), Some(0)) => Ok(vec![Column {
                name: base.clone(),
                index: slot.start + k,
            }]),
            (Some(_), Some(j)) => Err(format!(
                "`{name}`: `{base}` is a single element; [{j}] is out of range"
            )),
            (None, Some(k)) if k < slot.len => Ok(columns(vec![k], false)),
            (None, Some(k)) => Err(format!(
                "`{name}`: `{base}` has width {} (elements 0 to {}); [{k}] is out of range",
                slot.len,
                slot.len - 1
            )),
            (None, None) => Ok(columns((0..slot.len).collect(), true)),
        }
    }

    /// Every scalar column of every output, in block order.
    pub fn all_columns(&self) -> Vec<Column> {
        self.signals
            .iter()
            .flat_map(|s| {
                (0..s.slot.len).map(move |k| Column {
                    name: if s.slot.len == 1 {
                        s.name.clone()
                    } else {
                        format!("{}[{k}]", s.name)
                    },
                    index: s.slot.start + k,
                })
            })
            .collect()
    }

    /// The column at signal buffer index `index`, named after the output it belongs to.
    pub fn column_at(&self, index: usize) -> Option<Column> {
        let s = self
            .signals
            .iter()
            .find(|s| s.slot.range().contains(&index))?;
        let k = index - s.slot.start;
        Some(Column {
            name: if s.slot.len == 1 {
                s.name.clone()
            } else {
                format!("{}[{k}]", s.name)
            },
            index,
        })
    }

    /// Blocks that want their input history for an end-of-run report.
    pub fn reporters(&self) -> Vec<usize> {
        (0..self.blocks.len())
            .filter(|b| self.blocks[*b].block.reports())
            .collect()
    }

    /// The signal buffer ranges read by block `b`'s inputs.
    pub fn input_slots(&self, b: usize) -> &[Slot] {
        &self.input_slots[self.blocks[b].inputs.clone()]
    }
}

/// Whether every value is finite, in one pass that vectorises: `v · 0` is 0 for a finite `v`
/// and NaN for an infinite or NaN one, and NaN survives any sum.
/// Per block, whether its outputs reach, through direct feedthrough, a block with states (a
/// derivative) or with an acting zero-crossing function (a reset, a stop); a block with states
/// drives them itself. Blocks are visited in reverse schedule order, so every feedthrough
/// consumer is known before its drivers.
fn drives_dynamics(
    wiring: &Wiring,
    schedule: &[Step],
    crossings: &[(usize, usize, crate::blocks::Crossing)],
) -> Vec<bool> {
    let n = wiring.specs.len();
    let mut acting = vec![false; n];
    for &(b, _, crossing) in crossings {
        acting[b] |= crossing.always;
    }
    // consumers[b][o]: the (block, input) pairs that output o of block b drives
    let mut consumers: Vec<Vec<Vec<(usize, usize)>>> = wiring
        .specs
        .iter()
        .map(|s| vec![Vec::new(); s.outputs.len()])
        .collect();
    for (c, drivers) in wiring.drivers.iter().enumerate() {
        for (i, driver) in drivers.iter().enumerate() {
            if let Driver::Output { block, port, .. } = *driver {
                consumers[block][port].push((c, i));
            }
        }
    }
    let sink = |c: usize| wiring.specs[c].n_states > 0 || acting[c];
    let mut port_drives: Vec<Vec<bool>> = consumers.iter().map(|p| vec![false; p.len()]).collect();
    let mut seen = vec![false; n];
    for step in schedule.iter().rev() {
        let b = step.block;
        if std::mem::replace(&mut seen[b], true) {
            continue;
        }
        for o in 0..consumers[b].len() {
            port_drives[b][o] = consumers[b][o].iter().any(|&(c, i)| {
                sink(c)
                    || (0..port_drives[c].len())
                        .any(|o2| wiring.specs[c].feedthrough.depends(o2, i) && port_drives[c][o2])
            });
        }
    }
    (0..n)
        .map(|b| sink(b) || port_drives[b].iter().any(|&d| d))
        .collect()
}

fn all_finite(values: &[f64]) -> bool {
    const LANES: usize = 8;
    let mut lanes = [0.0; LANES];
    let chunks = values.chunks_exact(LANES);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, v) in lanes.iter_mut().zip(chunk) {
            *lane += v * 0.0;
        }
    }
    lanes.iter().sum::<f64>() == 0.0 && rest.iter().all(|v| v.is_finite())
}

//! The compiled model: plain arrays that a solver steps without allocating.
//!
//! Every block output owns a contiguous range of one flat signal buffer; every input reads the
//! range of its driver (an element pick is a range of one; an unconnected optional input reads a
//! constant slot). Continuous and discrete states are two flat vectors with a range per block.
//! Evaluating the model is: block outputs in schedule order ([`Model::outputs`]), then
//! derivatives of the stateful blocks ([`Model::derivatives`]); discrete states change only in
//! [`Model::update`], once per major step. The model itself is immutable: everything that
//! changes lives in a [`Workspace`] and the state vectors, so one model can run on many threads.

use std::ops::Range;

use crate::blocks::{Block, Context, Inputs, Outputs, Slot, Wanted};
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
    block: Box<dyn Block>,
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
}

impl CompiledBlock {
    /// The block itself.
    pub fn block(&self) -> &dyn Block {
        self.block.as_ref()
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

/// A block's refusal, or a non-finite value, found while evaluating the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFault {
    /// The block at fault.
    pub block: usize,
    /// The signal or state that went bad (`chassis.velocity[2]`), when one did.
    pub signal: Option<String>,
    /// What happened.
    pub message: String,
    /// Stage time (s).
    pub t: f64,
}

/// Mutable per-run data: the signal buffer and scratch space.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Every output's current value.
    pub signals: Vec<f64>,
    scratch: Vec<f64>,
    xd_scratch: Vec<f64>,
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
    n_signals: usize,
    n_states: usize,
    n_discrete: usize,
    scratch_len: usize,
    xd_scratch_len: usize,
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
                block: fb.block,
                inputs: in_start..input_slots.len(),
                outputs: out_rel_start..output_slots.len(),
                out_start: out_starts[b],
                out_len: rel,
                state_only_ports: only_start..dep_start,
                dependent_ports: dep_start..group_ports.len(),
                x: nx..nx + spec.n_states,
                xd: nxd..nxd + spec.n_discrete,
            });
            nx += spec.n_states;
            nxd += spec.n_discrete;
        }
        let model = Model {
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
            n_signals: offset,
            n_states: nx,
            n_discrete: nxd,
            scratch_len,
            xd_scratch_len,
        };
        (model, flat.info)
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

    /// Evaluates every block output at stage time `t` of the step that starts at `t_step`.
    pub fn outputs(
        &self,
        t: f64,
        t_step: f64,
        x: &[f64],
        xd: &[f64],
        ws: &mut Workspace,
    ) -> Result<(), ModelFault> {
        let Workspace {
            signals, scratch, ..
        } = ws;
        for step in &self.schedule {
            let cb = &self.blocks[step.block];
            let ctx = Context {
                t,
                t_step,
                x: &x[cb.x.clone()],
                xd: &xd[cb.xd.clone()],
                u: Inputs::new(signals, &self.input_slots[cb.inputs.clone()]),
            };
            let slots = &self.output_slots[cb.outputs.clone()];
            let mut y = Outputs::new(&mut scratch[..cb.out_len], slots, step.wanted);
            cb.block
                .outputs(&ctx, &mut y)
                .map_err(|f| self.fault(step.block, None, f.message, t))?;
            let ports = match step.wanted {
                Wanted::All => {
                    let out = &mut signals[cb.out_start..cb.out_start + cb.out_len];
                    out.copy_from_slice(&scratch[..cb.out_len]);
                    if out.iter().all(|v| v.is_finite()) {
                        continue;
                    }
                    &self.group_ports[cb.state_only_ports.start..cb.dependent_ports.end]
                }
                Wanted::StateOnly => &self.group_ports[cb.state_only_ports.clone()],
                Wanted::InputDependent => &self.group_ports[cb.dependent_ports.clone()],
            };
            for &port in ports {
                let rel = slots[port];
                let start = cb.out_start + rel.start;
                signals[start..start + rel.len].copy_from_slice(&scratch[rel.range()]);
                if let Some(k) = signals[start..start + rel.len]
                    .iter()
                    .position(|v| !v.is_finite())
                {
                    return Err(self.non_finite_output(step.block, port, k, signals[start + k], t));
                }
            }
        }
        Ok(())
    }

    /// Computes the derivatives of every stateful block from the current signals.
    pub fn derivatives(
        &self,
        t: f64,
        t_step: f64,
        x: &[f64],
        xd: &[f64],
        ws: &Workspace,
        dx: &mut [f64],
    ) -> Result<(), ModelFault> {
        for &b in &self.stateful {
            let cb = &self.blocks[b];
            let ctx = Context {
                t,
                t_step,
                x: &x[cb.x.clone()],
                xd: &xd[cb.xd.clone()],
                u: Inputs::new(&ws.signals, &self.input_slots[cb.inputs.clone()]),
            };
            let d = &mut dx[cb.x.clone()];
            cb.block
                .derivatives(&ctx, d)
                .map_err(|f| self.fault(b, None, f.message, t))?;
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

    /// Checks that the continuous state is finite, naming the first block whose state is not.
    pub fn check_states(&self, x: &[f64], t: f64) -> Result<(), ModelFault> {
        match x.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => {
                let b = self
                    .stateful
                    .iter()
                    .copied()
                    .find(|b| self.blocks[*b].x.contains(&i))
                    .unwrap_or(0);
                let k = i - self.blocks[b].x.start;
                Err(self.fault(
                    b,
                    Some(format!("{} state {k}", self.blocks[b].path)),
                    format!("state {k} became {} during the step ending here", x[i]),
                    t,
                ))
            }
        }
    }

    /// Advances the discrete states by one major step, from the signals at time `t`.
    pub fn update(&self, t: f64, x: &[f64], xd: &mut [f64], ws: &mut Workspace) {
        let Workspace {
            signals,
            xd_scratch,
            ..
        } = ws;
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

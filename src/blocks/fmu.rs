//! `fmu`: a co-simulation FMU (FMI 2.0 or 3.0) as a discrete block, stepped at its
//! `sample_time` (the communication step) with its inputs held over each step.

use std::path::PathBuf;
use std::sync::Mutex;

use indexmap::IndexMap;

use super::params::tree::Numeric;
use super::params::typed::{DataFile, Tree};
use super::params::{BuildError, Params};
use super::sampled::{ClockParams, SampleClock};
use super::{Block, BlockSpec, BlockType, Context, Family, Fault, Feedthrough, Outputs, PortSpec};
use crate::fmi::import::{self, ModelDescription};

/// The FMU block type.
pub const TYPES: &[BlockType] = &[FMU];

crate::block_params! {
    /// The parameters of `fmu`.
    struct FmuParams {
        file: DataFile, example_yaml "tests/fmu/lag.fmu", "", "the FMU (.fmu), relative to the diagram's folder";
        parameters: Option<Tree<IndexMap<String, Numeric>>>, "", "start values of the FMU's parameters (and inputs), by variable name: numbers or expressions";
        ..clock: ClockParams;
    }
}

/// `fmu`: an imported co-simulation FMU.
pub const FMU: BlockType = BlockType {
    name: "fmu",
    family: Family::Discrete,
    summary: "A co-simulation FMU (FMI 2.0 or 3.0), stepped every `sample_time`",
    doc: "Unpacks `file` once into a cache (keyed by its content), reads its \
          modelDescription.xml and loads its binary for x86_64 Linux. It has one input per \
          Real / Float64 input variable and one output per output variable, named like them \
          (characters other than letters, digits and `_` become `_`). At the first hit (t = \
          offset) the FMU is instantiated, its `parameters` set, and initialised from t = \
          offset; at each hit t_k it gets the inputs at t_k, steps to t_k + sample_time and \
          its outputs at t_k hold until the next hit (co-simulation's zero-order hold: no \
          direct feedthrough). A missing file, a file that is not a zip, a missing \
          modelDescription.xml or binary for this platform, or a used variable of another type \
          is an error naming the file and the variable; an FMU that fails a call stops the \
          run with what it logged.\n\
          Simulink: FMU Import (co-simulation); bdsim: —; PathSim: CoSimulationFMU.",
    params: FmuParams::SPECS,
    build: build_fmu,
};

/// A variable behind a port.
#[derive(Debug, Clone)]
struct Port {
    name: String,
    vr: u32,
    unit: &'static str,
}

/// The FMU's live instance, or why it has none.
enum Live {
    Ready(import::Instance),
    Failed(String),
}

#[derive(Debug)]
struct FmuBlock {
    fmu: PathBuf,
    dir: PathBuf,
    md: ModelDescription,
    clock: SampleClock,
    inputs: Vec<Port>,
    outputs: Vec<Port>,
    input_vrs: Vec<u32>,
    output_vrs: Vec<u32>,
    starts: Vec<(u32, f64)>,
    live: Mutex<Option<Live>>,
    /// The inputs gathered for a call (no allocation in the step loop).
    scratch: Mutex<Vec<f64>>,
}

impl std::fmt::Debug for Live {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Live::Ready(_) => f.write_str("Ready"),
            Live::Failed(m) => write!(f, "Failed({m})"),
        }
    }
}

/// A port name from a variable name: letters, digits and `_`.
fn port_name(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

/// A unit as the `'static` text a port needs (each distinct unit kept once).
fn static_unit(unit: &str) -> &'static str {
    static UNITS: Mutex<Vec<&'static str>> = Mutex::new(Vec::new());
    let mut units = UNITS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(u) = units.iter().find(|u| **u == unit) {
        return u;
    }
    let leaked: &'static str = Box::leak(unit.to_string().into_boxed_str());
    units.push(leaked);
    leaked
}

fn build_fmu(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let q = FmuParams::read(p)?;
    let fmu = q.file.0;
    let err = |m: String| BuildError::param("file", m);
    let dir = crate::fmi::package::unpack(&fmu).map_err(err)?;
    let md = import::read_description(&dir, &fmu).map_err(err)?;
    import::binary_path(&dir, &md, &fmu).map_err(err)?;
    let ports = |causality: &str| -> Vec<Port> {
        md.variables
            .iter()
            .filter(|v| v.causality == causality)
            .map(|v| Port {
                name: port_name(&v.name),
                vr: v.vr,
                unit: static_unit(&v.unit),
            })
            .collect()
    };
    let (inputs, outputs) = (ports("input"), ports("output"));
    let mut names: Vec<&str> = inputs
        .iter()
        .chain(&outputs)
        .map(|p| p.name.as_str())
        .collect();
    names.sort_unstable();
    if let Some(pair) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(err(format!(
            "`{}`: two of its inputs and outputs become port `{}`",
            fmu.display(),
            pair[0]
        )));
    }
    if outputs.is_empty() {
        return Err(err(format!(
            "`{}` has no output variables: the block would compute nothing",
            fmu.display()
        )));
    }
    let mut starts = Vec::new();
    for (name, value) in q.parameters.map(|t| t.0).unwrap_or_default() {
        let variable = md
            .variables
            .iter()
            .find(|v| v.name == name && matches!(v.causality.as_str(), "parameter" | "input"))
            .ok_or_else(|| {
                let names = md
                    .variables
                    .iter()
                    .filter(|v| v.causality == "parameter")
                    .map(|v| v.name.as_str());
                BuildError::param(
                    "parameters",
                    format!(
                        "`{}` has no parameter `{name}`{}",
                        fmu.display(),
                        crate::suggest::did_you_mean(&name, names)
                    ),
                )
            })?;
        let v = value
            .value(p, &format!("parameters.{name}"))
            .map_err(|m| BuildError::param("parameters", m))?;
        starts.push((variable.vr, v));
    }
    let input_vrs = inputs.iter().map(|p| p.vr).collect();
    let output_vrs = outputs.iter().map(|p| p.vr).collect();
    let n_in = inputs.len();
    Ok(Box::new(FmuBlock {
        fmu,
        dir,
        md,
        clock: SampleClock::from(q.clock),
        inputs,
        outputs,
        input_vrs,
        output_vrs,
        starts,
        live: Mutex::new(None),
        scratch: Mutex::new(vec![0.0; n_in]),
    }))
}

impl FmuBlock {
    /// The held outputs now, the outputs at the next hit, and the next hit time.
    fn split(xd: &[f64], n: usize) -> (&[f64], &[f64], f64) {
        (&xd[..n], &xd[n..2 * n], xd[2 * n])
    }

    /// A new instance initialised at the first hit, and its outputs there.
    fn start(&self, y0: &mut [f64]) -> Result<import::Instance, String> {
        let name = self
            .fmu
            .file_stem()
            .map_or("fmu".into(), |s| s.to_string_lossy().into_owned());
        let instance = import::Instance::new(&self.dir, &self.md, &self.fmu, &name)?;
        instance.initialize(self.clock.offset, &self.starts)?;
        instance.get(&self.output_vrs, y0)?;
        Ok(instance)
    }
}

impl Block for FmuBlock {
    /// Its FMU instance is one run's.
    fn holds_run_state(&self) -> bool {
        true
    }

    fn spec(&self) -> BlockSpec {
        let port =
            |p: &Port| PortSpec::new(p.name.clone(), 1, p.unit, "the FMU variable of this name");
        BlockSpec {
            inputs: self.inputs.iter().map(port).collect(),
            outputs: self.outputs.iter().map(port).collect(),
            n_states: 0,
            n_discrete: 2 * self.outputs.len() + 1,
            feedthrough: Feedthrough::None,
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        let n = self.outputs.len();
        let (now, rest) = xd0.split_at_mut(n);
        let (next, hit) = rest.split_at_mut(n);
        let live = match self.start(now) {
            Ok(instance) => Live::Ready(instance),
            Err(e) => {
                now.fill(f64::NAN);
                Live::Failed(e)
            }
        };
        next.copy_from_slice(now);
        hit[0] = self.clock.offset;
        *self.live.lock().unwrap_or_else(|e| e.into_inner()) = Some(live);
    }

    fn sample_time(&self) -> Option<(f64, f64)> {
        Some((self.clock.ts, self.clock.offset))
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        Some(self.clock.hit_after(t))
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        if let Some(Live::Failed(e)) = &*self.live.lock().unwrap_or_else(|e| e.into_inner()) {
            return Err(Fault::new(e.clone()));
        }
        let n = self.outputs.len();
        let (now, next, hit) = Self::split(ctx.xd, n);
        let held = if ctx.t == ctx.t_step && self.clock.is_hit(ctx.t, hit) {
            next
        } else {
            now
        };
        for (k, v) in held.iter().enumerate() {
            y.port(k)[0] = *v;
        }
        Ok(())
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        let n = self.outputs.len();
        if !self.clock.is_hit(ctx.t, xd[2 * n]) {
            return;
        }
        let (now, rest) = xd.split_at_mut(n);
        let (next, hit) = rest.split_at_mut(n);
        now.copy_from_slice(next);
        hit[0] = self.clock.hit_after(ctx.t);
        let mut live = self.live.lock().unwrap_or_else(|e| e.into_inner());
        let Some(Live::Ready(instance)) = &*live else {
            return;
        };
        let mut u = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        for (k, value) in u.iter_mut().enumerate() {
            *value = ctx.u.port(k)[0];
        }
        let stepped = instance
            .set_inputs(&self.input_vrs, &u)
            .and_then(|()| instance.do_step(ctx.t, self.clock.ts))
            .and_then(|()| instance.get(&self.output_vrs, next));
        if let Err(e) = stepped {
            next.fill(f64::NAN);
            *live = Some(Live::Failed(format!("at t = {} s: {e}", ctx.t)));
        }
    }
}

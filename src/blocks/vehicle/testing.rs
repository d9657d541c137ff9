//! Test rig: drives one block through its public API (`spec`, `initial_state`, `outputs`,
//! `derivatives`) over local buffers, the way the engine does, so the block tests exercise the
//! same calls a diagram makes.

use crate::blocks::params::{BuildError, ParamValue};
use crate::blocks::{Block, BlockType, Context, Fault, Inputs, Outputs, Slot, Wanted, Width};

/// A block of type `ty` with the `given` parameters (defaults for the rest); panics on refusal.
pub(crate) fn build(ty: &BlockType, given: Vec<(&str, ParamValue)>) -> Box<dyn Block> {
    ty.instantiate(given)
        .unwrap_or_else(|e| panic!("{} refused its parameters: {e}", ty.name))
}

/// The refusal of `ty` with the `given` parameters; panics if the block builds.
pub(crate) fn build_error(ty: &BlockType, given: Vec<(&str, ParamValue)>) -> BuildError {
    match ty.instantiate(given) {
        Ok(block) => panic!("{} accepted bad parameters: {block:?}", ty.name),
        Err(e) => e,
    }
}

fn fixed(width: Width) -> usize {
    match width {
        Width::Fixed(n) => n,
        Width::Inherit => panic!("the rig needs fixed-width ports"),
    }
}

fn slots(widths: impl Iterator<Item = usize>) -> Vec<Slot> {
    let mut start = 0;
    widths
        .map(|len| {
            let slot = Slot { start, len };
            start += len;
            slot
        })
        .collect()
}

/// The inputs `u` (one slice per port, checked against the spec) packed into one buffer.
fn pack(block: &dyn Block, u: &[&[f64]]) -> (Vec<f64>, Vec<Slot>) {
    let spec = block.spec();
    assert_eq!(u.len(), spec.inputs.len(), "wrong number of inputs");
    for (port, values) in spec.inputs.iter().zip(u) {
        assert_eq!(
            fixed(port.width),
            values.len(),
            "width of input `{}`",
            port.name
        );
    }
    (u.concat(), slots(u.iter().map(|v| v.len())))
}

/// The block's outputs at stage time `t` in the step starting at `t_step`, states `x`, inputs
/// `u`; outputs the call skips stay NaN.
pub(crate) fn outputs_at(
    block: &dyn Block,
    t: f64,
    t_step: f64,
    x: &[f64],
    u: &[&[f64]],
    wanted: Wanted,
) -> Result<Vec<Vec<f64>>, Fault> {
    let (signals, in_slots) = pack(block, u);
    let out_slots = slots(block.spec().outputs.iter().map(|p| fixed(p.width)));
    let mut buffer = vec![f64::NAN; out_slots.iter().map(|s| s.len).sum()];
    let ctx = Context {
        t,
        t_step,
        x,
        xd: &[],
        u: Inputs::new(&signals, &in_slots),
        modes: &[],
    };
    block.outputs(&ctx, &mut Outputs::new(&mut buffer, &out_slots, wanted))?;
    Ok(out_slots
        .iter()
        .map(|s| buffer[s.range()].to_vec())
        .collect())
}

/// All outputs of a stateless block at t = 0; panics on a fault.
pub(crate) fn outputs(block: &dyn Block, u: &[&[f64]]) -> Vec<Vec<f64>> {
    outputs_at(block, 0.0, 0.0, &[], u, Wanted::All).expect("fault")
}

/// The state derivatives at time `t`.
pub(crate) fn derivatives(
    block: &dyn Block,
    t: f64,
    x: &[f64],
    u: &[&[f64]],
) -> Result<Vec<f64>, Fault> {
    let (signals, in_slots) = pack(block, u);
    let mut dx = vec![f64::NAN; block.spec().n_states];
    let ctx = Context {
        t,
        t_step: t,
        x,
        xd: &[],
        u: Inputs::new(&signals, &in_slots),
        modes: &[],
    };
    block.derivatives(&ctx, &mut dx)?;
    Ok(dx)
}

/// The block's initial continuous state.
pub(crate) fn initial_state(block: &dyn Block) -> Vec<f64> {
    let spec = block.spec();
    let mut x0 = vec![0.0; spec.n_states];
    let mut xd0 = vec![0.0; spec.n_discrete];
    block.initial_state(&mut x0, &mut xd0);
    x0
}

/// One classical RK4 step of length `h` from `t`, inputs held constant.
pub(crate) fn rk4_step(
    block: &dyn Block,
    t: f64,
    x: &mut [f64],
    u: &[&[f64]],
    h: f64,
) -> Result<(), Fault> {
    let shifted =
        |k: &[f64], c: f64| -> Vec<f64> { x.iter().zip(k).map(|(xi, ki)| xi + c * ki).collect() };
    let k1 = derivatives(block, t, x, u)?;
    let k2 = derivatives(block, t + h / 2.0, &shifted(&k1, h / 2.0), u)?;
    let k3 = derivatives(block, t + h / 2.0, &shifted(&k2, h / 2.0), u)?;
    let k4 = derivatives(block, t + h, &shifted(&k3, h), u)?;
    for i in 0..x.len() {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    Ok(())
}

/// A tiny deterministic generator (SplitMix64) for randomised property tests.
pub(crate) struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// A uniform number in `[lo, hi)`.
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

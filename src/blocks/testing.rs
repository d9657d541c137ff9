//! Test rig: drives one block through its public API (`spec`, `initial_state`, `outputs`,
//! `derivatives`, `update`, the zero-crossing functions) over local buffers, the way the engine
//! does, so the block tests exercise the same calls a diagram makes.
//!
//! Inputs are given as one slice per input port; the rig packs them into one signal buffer with
//! their slots, checks them and the states against the block's spec, sizes the outputs from the
//! spec (an inherited width is the widest inherited input) and hands back one vector per output
//! port. Outputs a call does not write stay NaN.

use crate::blocks::params::{BuildError, ParamValue, list};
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

/// Asserts that `ty` refuses `given`, blaming `param`, with a message containing `words`.
pub(crate) fn refuses(ty: &BlockType, given: Vec<(&str, ParamValue)>, param: &str, words: &str) {
    let err = build_error(ty, given);
    assert_eq!(err.param.as_deref(), Some(param), "{}", err.message);
    assert!(
        err.message.contains(words),
        "`{words}` not in: {}",
        err.message
    );
}

/// A matrix parameter from rows.
pub(crate) fn rows(rows: &[&[f64]]) -> ParamValue {
    ParamValue::List(rows.iter().map(|r| list(r)).collect())
}

/// The block's initial continuous and discrete states.
pub(crate) fn initial(block: &dyn Block) -> (Vec<f64>, Vec<f64>) {
    let spec = block.spec();
    let (mut x, mut xd) = (vec![0.0; spec.n_states], vec![0.0; spec.n_discrete]);
    block.initial_state(&mut x, &mut xd);
    (x, xd)
}

/// Consecutive slots of the given widths.
fn slots(widths: impl IntoIterator<Item = usize>) -> Vec<Slot> {
    let mut start = 0;
    widths
        .into_iter()
        .map(|len| {
            let slot = Slot { start, len };
            start += len;
            slot
        })
        .collect()
}

/// Runs `f` on a context over the inputs `u`, the states and the held modes, after checking
/// the number and fixed widths of the inputs and the sizes of the states against the spec.
fn with_context<R>(
    block: &dyn Block,
    u: &[&[f64]],
    (t, t_step): (f64, f64),
    (x, xd): (&[f64], &[f64]),
    modes: &[f64],
    f: impl FnOnce(&Context) -> R,
) -> R {
    let spec = block.spec();
    assert_eq!(u.len(), spec.inputs.len(), "number of inputs");
    for (port, given) in spec.inputs.iter().zip(u) {
        if let Width::Fixed(n) = port.width {
            assert_eq!(given.len(), n, "width of input `{}`", port.name);
        }
    }
    assert_eq!(
        (x.len(), xd.len()),
        (spec.n_states, spec.n_discrete),
        "state sizes"
    );
    let signals = u.concat();
    let in_slots = slots(u.iter().map(|p| p.len()));
    let ctx = Context {
        t,
        t_step,
        x,
        xd,
        u: Inputs::new(&signals, &in_slots),
        modes,
    };
    f(&ctx)
}

/// The `wanted` outputs with the `modes` held; the body of [`outputs_at`] and [`held_outputs`].
fn evaluate(
    block: &dyn Block,
    u: &[&[f64]],
    times: (f64, f64),
    states: (&[f64], &[f64]),
    modes: &[f64],
    wanted: Wanted,
) -> Result<Vec<Vec<f64>>, Fault> {
    let spec = block.spec();
    let inherited = spec
        .inputs
        .iter()
        .zip(u)
        .filter(|(p, _)| p.width == Width::Inherit)
        .map(|(_, given)| given.len())
        .max()
        .unwrap_or(1);
    let widths = spec.outputs.iter().map(|p| match p.width {
        Width::Fixed(n) => n,
        Width::Inherit => inherited,
    });
    let out_slots = slots(widths);
    let mut buffer = vec![f64::NAN; out_slots.iter().map(|s| s.len).sum()];
    with_context(block, u, times, states, modes, |ctx| {
        block.outputs(ctx, &mut Outputs::new(&mut buffer, &out_slots, wanted))
    })?;
    Ok(out_slots
        .iter()
        .map(|s| buffer[s.range()].to_vec())
        .collect())
}

/// The `wanted` outputs (one vector per port) at stage time `t` of the step starting at
/// `t_step`, with inputs `u` and states `x`, `xd`.
pub(crate) fn outputs_at(
    block: &dyn Block,
    u: &[&[f64]],
    (t, t_step): (f64, f64),
    x: &[f64],
    xd: &[f64],
    wanted: Wanted,
) -> Result<Vec<Vec<f64>>, Fault> {
    evaluate(block, u, (t, t_step), (x, xd), &[], wanted)
}

/// All outputs at `(t, t_step)` from the initial states; panics on a fault.
pub(crate) fn outputs(block: &dyn Block, u: &[&[f64]], (t, t_step): (f64, f64)) -> Vec<Vec<f64>> {
    let (x, xd) = initial(block);
    outputs_at(block, u, (t, t_step), &x, &xd, Wanted::All)
        .unwrap_or_else(|e| panic!("fault: {}", e.message))
}

/// The fault message of evaluating the outputs at t = 0 from the initial states.
pub(crate) fn fault(block: &dyn Block, u: &[&[f64]]) -> String {
    let (x, xd) = initial(block);
    outputs_at(block, u, (0.0, 0.0), &x, &xd, Wanted::All)
        .expect_err("should fault")
        .message
}

/// The state derivatives at t = t_step = `t`.
pub(crate) fn derivatives(
    block: &dyn Block,
    u: &[&[f64]],
    t: f64,
    x: &[f64],
    xd: &[f64],
) -> Result<Vec<f64>, Fault> {
    let mut dx = vec![f64::NAN; x.len()];
    with_context(block, u, (t, t), (x, xd), &[], |ctx| {
        block.derivatives(ctx, &mut dx)
    })?;
    Ok(dx)
}

/// The discrete states after the update at major time `t`.
pub(crate) fn update(block: &dyn Block, u: &[&[f64]], t: f64, x: &[f64], xd: &[f64]) -> Vec<f64> {
    let mut next = xd.to_vec();
    with_context(block, u, (t, t), (x, xd), &[], |ctx| {
        block.update(ctx, &mut next)
    });
    next
}

/// Drives a block without continuous states as the engine does at the major times `k·dt`:
/// output port 0 (logged), then the discrete update; `u(t)` gives one vector per input port.
pub(crate) fn drive(
    block: &dyn Block,
    dt: f64,
    steps: usize,
    u: impl Fn(f64) -> Vec<Vec<f64>>,
) -> Vec<Vec<f64>> {
    let (x, mut xd) = initial(block);
    (0..steps)
        .map(|k| {
            let t = k as f64 * dt;
            let inputs = u(t);
            let ports: Vec<&[f64]> = inputs.iter().map(Vec::as_slice).collect();
            let logged = outputs_at(block, &ports, (t, t), &x, &xd, Wanted::All).unwrap();
            xd = update(block, &ports, t, &x, &xd);
            logged[0].clone()
        })
        .collect()
}

/// One classical RK4 step of length `h` from `t` of a block without discrete states, inputs
/// held constant.
pub(crate) fn rk4_step(
    block: &dyn Block,
    u: &[&[f64]],
    t: f64,
    x: &mut [f64],
    h: f64,
) -> Result<(), Fault> {
    let shifted =
        |k: &[f64], c: f64| -> Vec<f64> { x.iter().zip(k).map(|(xi, ki)| xi + c * ki).collect() };
    let k1 = derivatives(block, u, t, x, &[])?;
    let k2 = derivatives(block, u, t + h / 2.0, &shifted(&k1, h / 2.0), &[])?;
    let k3 = derivatives(block, u, t + h / 2.0, &shifted(&k2, h / 2.0), &[])?;
    let k4 = derivatives(block, u, t + h, &shifted(&k3, h), &[])?;
    for i in 0..x.len() {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    Ok(())
}

/// All outputs at t = 0 with continuous states `x`, the initial discrete states and the `modes`
/// held (one per zero-crossing function); panics on a fault.
pub(crate) fn held_outputs(
    block: &dyn Block,
    u: &[&[f64]],
    x: &[f64],
    modes: &[f64],
) -> Vec<Vec<f64>> {
    let (_, xd) = initial(block);
    evaluate(block, u, (0.0, 0.0), (x, &xd), modes, Wanted::All)
        .unwrap_or_else(|e| panic!("fault: {}", e.message))
}

/// The state derivatives at t = 0 with the initial discrete states and the `modes` held;
/// panics on a fault.
pub(crate) fn held_derivatives(
    block: &dyn Block,
    u: &[&[f64]],
    x: &[f64],
    modes: &[f64],
) -> Vec<f64> {
    let (_, xd) = initial(block);
    let mut dx = vec![f64::NAN; x.len()];
    with_context(block, u, (0.0, 0.0), (x, &xd), modes, |ctx| {
        block.derivatives(ctx, &mut dx)
    })
    .unwrap_or_else(|e| panic!("fault: {}", e.message));
    dx
}

/// The zero-crossing functions' values (their number from the inputs' widths) at t = 0 with the
/// initial discrete states and the `modes` held.
pub(crate) fn crossing_values(
    block: &dyn Block,
    u: &[&[f64]],
    x: &[f64],
    modes: &[f64],
) -> Vec<f64> {
    let (_, xd) = initial(block);
    let widths: Vec<usize> = u.iter().map(|p| p.len()).collect();
    let mut z = vec![f64::NAN; block.zero_crossings(&widths)];
    with_context(block, u, (0.0, 0.0), (x, &xd), modes, |ctx| {
        block.zero_crossing_values(ctx, &mut z)
    });
    z
}

/// Asserts element-wise closeness (absolute and relative 1e-12).
pub(crate) fn assert_near(actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len(), "{actual:?} vs {expected:?}");
    for (a, e) in actual.iter().zip(expected) {
        assert!(
            (a - e).abs() <= 1e-12 * (1.0 + e.abs()),
            "{actual:?} vs {expected:?}"
        );
    }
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

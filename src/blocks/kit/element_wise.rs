//! Element-wise blocks: a [`ScalarFn`] applied to every element of one input with inherited
//! widths ([`ElementWise`]), its kinks zero crossings with held pieces.

use std::fmt;

use crate::blocks::params::BuildError;
use crate::blocks::{Block, BlockSpec, Context, Crossing, Fault, Inline, Outputs, PortSpec};

/// How a fault names element `k` of input `port` of width `width`: `` `in` `` or `` `in[2]` ``.
pub(crate) fn element(port: &str, k: usize, width: usize) -> String {
    if width == 1 {
        format!("`{port}`")
    } else {
        format!("`{port}[{k}]`")
    }
}

/// A function of one number, applied to every element by [`ElementWise`].
pub(crate) trait ScalarFn: fmt::Debug + Send + Sync + 'static {
    /// The value at `u`, or, when `u` is outside the domain, what the function needs
    /// ("sqrt needs a value ≥ 0").
    fn apply(&self, u: f64) -> Result<f64, &'static str>;

    /// `Some(k)` when the function is `u ↦ k·u`.
    fn gain(&self) -> Option<f64> {
        None
    }

    /// The inputs where the function is not smooth (a limit, a corner), in increasing order:
    /// each is a zero crossing that ends a variable step there.
    fn kinks(&self) -> &[f64] {
        &[]
    }

    /// The formula of piece `piece` (the number of kinks below it) at `u`, extended past its
    /// kinks: what a held mode evaluates. Only called for a function with kinks.
    fn on_piece(&self, _piece: usize, u: f64) -> f64 {
        self.apply(u).unwrap_or(f64::NAN)
    }
}

/// Unit and one-line doc of a port.
pub(crate) type PortDoc = (&'static str, &'static str);

/// A block `out[k] = f(in[k])` with inherited widths.
#[derive(Debug)]
pub(crate) struct ElementWise<F> {
    f: F,
    input: PortDoc,
    output: PortDoc,
}

impl<F: ScalarFn> ElementWise<F> {
    /// The block applying `f`, its ports documented by `input` and `output`.
    pub(crate) fn boxed(
        f: F,
        input: PortDoc,
        output: PortDoc,
    ) -> Result<Box<dyn Block>, BuildError> {
        Ok(Box::new(Self { f, input, output }))
    }
}

impl<F: ScalarFn> Block for ElementWise<F> {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::inherit("in", self.input.0, self.input.1)],
            vec![PortSpec::inherit("out", self.output.0, self.output.1)],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let width = ctx.u.port(0).len();
        let kinks = self.f.kinks().len();
        for (k, out) in y.port(0).iter_mut().enumerate() {
            let u = ctx.u.elem(0, k);
            let held = (kinks > 0)
                .then(|| ctx.held_piece(k * kinks, kinks))
                .flatten();
            *out = match held {
                Some(piece) => self.f.on_piece(piece, u),
                None => self.f.apply(u).map_err(|need| {
                    Fault::new(format!("input {} is {u}: {need}", element("in", k, width)))
                })?,
            };
        }
        Ok(())
    }

    fn inline(&self) -> Option<Inline<'_>> {
        self.f.gain().map(Inline::Scale)
    }

    fn zero_crossings(&self, input_widths: &[usize]) -> usize {
        input_widths.first().copied().unwrap_or(1) * self.f.kinks().len()
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        let kinks = self.f.kinks();
        for (i, &u) in ctx.u.port(0).iter().enumerate() {
            for (j, &kink) in kinks.iter().enumerate() {
                z[i * kinks.len() + j] = u - kink;
            }
        }
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::kink("kink")
    }
}

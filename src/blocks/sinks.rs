//! Primitive blocks: sinks, signal ends with no outputs. The engine logs what is wired to a
//! `scope` (it recognises the type name); the blocks themselves compute nothing.

use super::kit::numbered;
use super::params::typed::Count;
use super::{
    Block, BlockSpec, BlockType, Context, Crossing, Direction, EventAction, Family, Fault, Outputs,
    PortSpec,
};

/// The sinks block types.
pub const TYPES: &[BlockType] = &[SCOPE, TERMINATOR, STOP, ASSERT];

crate::block_params! {
    /// The parameters of `stop`.
    struct StopParams {
        message: String = "stopped by the diagram", "", "why the run ended, for summary.json";
    }
}

crate::block_params! {
    /// The parameters of `assert`.
    struct AssertParams {
        message: String = "assertion failed", "", "what the assertion checks, for the error";
    }
}

crate::block_params! {
    /// The parameters of `scope`.
    struct ScopeParams {
        inputs: Count<1> = 1, "1", "number of inputs in1..inN (≥ 1)";
    }
}

/// `stop`: ends the run when its input becomes non-zero.
pub const STOP: BlockType = BlockType {
    name: "stop",
    family: Family::Sinks,
    summary: "Ends the run (status stopped, exit 0) when its input becomes non-zero",
    doc: "The moment `in` turns non-zero is an event (located in time under a variable-step \
          method or `zero_crossing: true`, else at the step that sees it): the run ends there \
          with status `stopped` and `message`.\n\
          Simulink: Stop Simulation.",
    params: StopParams::SPECS,
    build: |p| {
        Ok(Box::new(Condition {
            message: StopParams::read(p)?.message,
            fires_when_zero: false,
        }))
    },
};

/// `assert`: fails the run when its input becomes zero.
pub const ASSERT: BlockType = BlockType {
    name: "assert",
    family: Family::Sinks,
    summary: "Fails the run (status failed, exit 3) when its input becomes zero",
    doc: "The moment `in` turns zero is an event (located like `stop`'s): the run ends there \
          with status `failed` and `message`; the rows so far are kept.\n\
          Simulink: Assertion.",
    params: AssertParams::SPECS,
    build: |p| {
        Ok(Box::new(Condition {
            message: AssertParams::read(p)?.message,
            fires_when_zero: true,
        }))
    },
};

/// `stop` and `assert`: a zero-crossing function that is +1 while the condition holds and −1
/// once it fails, so its falling crossing is the event (located by bisection on the switch).
#[derive(Debug)]
struct Condition {
    message: String,
    /// `assert`: the event is the input becoming zero; `stop`: becoming non-zero.
    fires_when_zero: bool,
}

impl Block for Condition {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::scalar("in", "-", "the condition")],
            Vec::new(),
        )
    }

    fn outputs(&self, _ctx: &Context, _y: &mut Outputs) -> Result<(), Fault> {
        Ok(())
    }

    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        1
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        let zero = ctx.u.port(0)[0] == 0.0;
        z[0] = if zero == self.fires_when_zero {
            -1.0
        } else {
            1.0
        };
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::acting("in", Direction::Falling)
    }

    fn on_event(&self, _k: usize, _ctx: &Context, _x: &mut [f64]) -> EventAction {
        if self.fires_when_zero {
            EventAction::Fail(self.message.clone())
        } else {
            EventAction::Stop(self.message.clone())
        }
    }
}

/// `scope`: logs in1..inN.
pub const SCOPE: BlockType = BlockType {
    name: "scope",
    family: Family::Sinks,
    summary: "Logs the signals wired to it",
    doc: "The engine records in1..inN (any widths) in the run's signals; nothing is computed.\n\
          Simulink: Scope; bdsim: Scope.",
    params: ScopeParams::SPECS,
    build: |p| {
        let Count(n) = ScopeParams::read(p)?.inputs;
        Ok(Box::new(Sink {
            inputs: (0..n).map(|i| numbered("in", i)).collect(),
            doc: "signal to log",
        }))
    },
};

/// `terminator`: swallows an unused output.
pub const TERMINATOR: BlockType = BlockType {
    name: "terminator",
    family: Family::Sinks,
    summary: "Ends an unused signal",
    doc: "Accepts a signal of any width and does nothing with it, marking the output that \
          drives it as deliberately unused.\n\
          Simulink: Terminator; bdsim: Null.",
    params: &[],
    build: |_| {
        Ok(Box::new(Sink {
            inputs: vec!["in".to_string()],
            doc: "signal to discard",
        }))
    },
};

/// A block with inherited-width inputs and no outputs.
#[derive(Debug)]
struct Sink {
    inputs: Vec<String>,
    doc: &'static str,
}

impl Block for Sink {
    fn spec(&self) -> BlockSpec {
        let inputs = self
            .inputs
            .iter()
            .map(|name| PortSpec::inherit(name.clone(), "-", self.doc))
            .collect();
        BlockSpec::function(inputs, Vec::new())
    }

    fn outputs(&self, _ctx: &Context, _y: &mut Outputs) -> Result<(), Fault> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::Width;
    use crate::blocks::params::num;
    use crate::blocks::testing::{build, outputs_at, refuses};

    #[test]
    fn scope_takes_numbered_inputs_of_any_width() {
        let b = build(&SCOPE, vec![("inputs", num(3.0))]);
        let spec = b.spec();
        let names: Vec<&str> = spec.inputs.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["in1", "in2", "in3"]);
        assert!(spec.inputs.iter().all(|p| p.width == Width::Inherit));
        assert!(spec.outputs.is_empty());
        let y = outputs_at(
            &*b,
            &[&[1.0], &[2.0, 3.0], &[4.0]],
            (0.0, 0.0),
            &[],
            &[],
            Wanted::All,
        )
        .unwrap();
        assert!(y.is_empty());
        assert_eq!(build(&SCOPE, vec![]).spec().inputs[0].name, "in1");
        refuses(&SCOPE, vec![("inputs", num(0.0))], "inputs", "≥ 1");
    }

    #[test]
    fn terminator_has_one_input_and_no_outputs() {
        let spec = build(&TERMINATOR, vec![]).spec();
        assert_eq!((spec.inputs.len(), spec.inputs[0].name.as_str()), (1, "in"));
        assert_eq!(spec.inputs[0].width, Width::Inherit);
        assert!(spec.outputs.is_empty());
    }
}

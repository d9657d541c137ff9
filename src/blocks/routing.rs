//! Primitive blocks: routing, vector plumbing (concatenate, split, pick elements). Direct
//! feedthrough, no state; the values pass through unchanged.

use super::kit::numbered;
use super::params::typed::ParamType;
use super::params::{BuildError, ParamKind, Params};
use super::{Block, BlockSpec, BlockType, Context, Family, Fault, Inline, Outputs, PortSpec};

/// The routing block types.
pub const TYPES: &[BlockType] = &[MUX, DEMUX, SELECTOR];

/// A non-empty list of whole numbers, each at least `MIN` (widths, indices).
#[derive(Debug, Clone, PartialEq)]
struct WholeNumbers<const MIN: usize>(Vec<usize>);

impl<const MIN: usize> ParamType for WholeNumbers<MIN> {
    const KIND: ParamKind = ParamKind::Vector;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        whole_numbers(p, name, MIN).map(WholeNumbers)
    }
}

crate::block_params! {
    /// The parameters of `mux` and `demux`.
    struct WidthsParams {
        widths: WholeNumbers<1> = [1, 1], "1", "width of each part, in order (positive whole numbers)";
    }
}

crate::block_params! {
    /// The parameters of `selector`.
    struct SelectorParams {
        indices: WholeNumbers<0>, example [0], "1", "0-based indices of the elements to pick, in output order";
    }
}

/// A list parameter of whole numbers, each at least `min`, non-empty.
fn whole_numbers(p: &Params, name: &str, min: usize) -> Result<Vec<usize>, BuildError> {
    let values = p.vector(name)?;
    if values.is_empty() {
        return Err(BuildError::param(
            name,
            format!("`{name}` is empty; give at least one entry"),
        ));
    }
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if v.fract() == 0.0 && v >= min as f64 && v <= 1e9 {
                Ok(v as usize)
            } else {
                Err(BuildError::param(
                    name,
                    format!("`{name}[{i}]` must be a whole number ≥ {min}, found {v}"),
                ))
            }
        })
        .collect()
}

/// `mux`: concatenates in1..inN.
pub const MUX: BlockType = BlockType {
    name: "mux",
    family: Family::Routing,
    summary: "Concatenates its inputs into one vector",
    doc: "out = [in1, in2, …, inN], input i of width widths[i]; the output width is their sum.\n\
          Simulink: Mux; bdsim: Mux.",
    params: WidthsParams::SPECS,
    build: |p| {
        Ok(Box::new(Mux {
            widths: WidthsParams::read(p)?.widths.0,
        }))
    },
};

#[derive(Debug)]
struct Mux {
    widths: Vec<usize>,
}

impl Block for Mux {
    fn spec(&self) -> BlockSpec {
        let inputs = self
            .widths
            .iter()
            .enumerate()
            .map(|(i, &w)| PortSpec::new(numbered("in", i), w, "-", "next part of the vector"))
            .collect();
        let total = self.widths.iter().sum();
        BlockSpec::function(
            inputs,
            vec![PortSpec::new("out", total, "-", "the inputs, concatenated")],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let mut rest = y.port(0);
        for i in 0..ctx.u.len() {
            let part = ctx.u.port(i);
            let n = part.len().min(rest.len());
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(n);
            head.copy_from_slice(&part[..head.len()]);
            rest = tail;
        }
        Ok(())
    }

    fn inline(&self) -> Option<Inline<'_>> {
        Some(Inline::Concat)
    }
}

/// `demux`: splits a vector into out1..outN.
pub const DEMUX: BlockType = BlockType {
    name: "demux",
    family: Family::Routing,
    summary: "Splits a vector into consecutive parts",
    doc: "[out1, out2, …, outN] = in, output i of width widths[i]; the input width is their sum.\n\
          Simulink: Demux; bdsim: DeMux.",
    params: WidthsParams::SPECS,
    build: |p| {
        Ok(Box::new(Demux {
            widths: WidthsParams::read(p)?.widths.0,
        }))
    },
};

#[derive(Debug)]
struct Demux {
    widths: Vec<usize>,
}

impl Block for Demux {
    fn spec(&self) -> BlockSpec {
        let total = self.widths.iter().sum();
        let outputs = self
            .widths
            .iter()
            .enumerate()
            .map(|(i, &w)| PortSpec::new(numbered("out", i), w, "-", "next part of the vector"))
            .collect();
        BlockSpec::function(
            vec![PortSpec::new("in", total, "-", "the vector to split")],
            outputs,
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let mut rest = ctx.u.port(0);
        for i in 0..y.len() {
            let part = y.port(i);
            let (head, tail) = rest.split_at(part.len().min(rest.len()));
            part[..head.len()].copy_from_slice(head);
            rest = tail;
        }
        Ok(())
    }

    fn inline(&self) -> Option<Inline<'_>> {
        Some(Inline::Concat)
    }
}

/// `selector`: picks elements by index.
pub const SELECTOR: BlockType = BlockType {
    name: "selector",
    family: Family::Routing,
    summary: "Picks elements of a vector by 0-based index",
    doc: "out[j] = in[indices[j]] (0-based; an index may repeat). The input width is inherited \
          and must exceed every index.\n\
          Simulink: Selector (zero-based index); bdsim: Index.",
    params: SelectorParams::SPECS,
    build: |p| {
        Ok(Box::new(Selector {
            indices: SelectorParams::read(p)?.indices.0,
        }))
    },
};

#[derive(Debug)]
struct Selector {
    indices: Vec<usize>,
}

impl Block for Selector {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::inherit("in", "-", "vector to pick from")],
            vec![PortSpec::new(
                "out",
                self.indices.len(),
                "-",
                "the picked elements",
            )],
        )
    }

    fn check_widths(&self, input_widths: &[usize]) -> Result<(), String> {
        let width = input_widths.first().copied().unwrap_or(0);
        match self.indices.iter().enumerate().find(|(_, i)| **i >= width) {
            Some((j, i)) => Err(format!(
                "`indices[{j}]` = {i} is beyond `in`, which has width {width} (valid indices 0..{})",
                width.saturating_sub(1)
            )),
            None => Ok(()),
        }
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let u = ctx.u.port(0);
        for (out, &i) in y.port(0).iter_mut().zip(&self.indices) {
            *out = *u.get(i).ok_or_else(|| {
                Fault::new(format!(
                    "index {i} is beyond input `in` of width {}",
                    u.len()
                ))
            })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::Width;
    use crate::blocks::params::{list, num};
    use crate::blocks::testing::{build, outputs_at, refuses};

    #[test]
    fn mux_concatenates_its_inputs() {
        let b = build(&MUX, vec![("widths", list(&[2.0, 1.0, 3.0]))]);
        let spec = b.spec();
        assert_eq!(spec.inputs[2].name, "in3");
        assert_eq!(spec.inputs[2].width, Width::Fixed(3));
        assert_eq!(spec.outputs[0].width, Width::Fixed(6));
        let y = outputs_at(
            &*b,
            &[&[1.0, 2.0], &[3.0], &[4.0, 5.0, 6.0]],
            (0.0, 0.0),
            &[],
            &[],
            Wanted::All,
        );
        assert_eq!(y.unwrap(), [vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]]);
    }

    #[test]
    fn demux_splits_its_input() {
        let b = build(&DEMUX, vec![("widths", list(&[1.0, 2.0]))]);
        let spec = b.spec();
        assert_eq!(spec.inputs[0].width, Width::Fixed(3));
        assert_eq!(spec.outputs[1].name, "out2");
        let y = outputs_at(&*b, &[&[7.0, 8.0, 9.0]], (0.0, 0.0), &[], &[], Wanted::All).unwrap();
        assert_eq!(y, [vec![7.0], vec![8.0, 9.0]]);
        let default = build(&DEMUX, vec![]);
        let y = outputs_at(&*default, &[&[1.0, 2.0]], (0.0, 0.0), &[], &[], Wanted::All).unwrap();
        assert_eq!(y, [vec![1.0], vec![2.0]]);
    }

    #[test]
    fn widths_must_be_positive_whole_numbers() {
        refuses(
            &MUX,
            vec![("widths", list(&[1.0, 0.0]))],
            "widths",
            "`widths[1]` must be a whole number ≥ 1",
        );
        refuses(
            &DEMUX,
            vec![("widths", list(&[1.5]))],
            "widths",
            "found 1.5",
        );
        refuses(&MUX, vec![("widths", list(&[]))], "widths", "empty");
    }

    #[test]
    fn selector_picks_and_checks_indices() {
        let b = build(&SELECTOR, vec![("indices", list(&[2.0, 0.0, 2.0]))]);
        let y = outputs_at(
            &*b,
            &[&[10.0, 11.0, 12.0]],
            (0.0, 0.0),
            &[],
            &[],
            Wanted::All,
        )
        .unwrap();
        assert_eq!(y, [vec![12.0, 10.0, 12.0]]);
        assert!(b.check_widths(&[3]).is_ok());
        let err = b.check_widths(&[2]).unwrap_err();
        assert!(
            err.contains("`indices[0]` = 2") && err.contains("width 2"),
            "{err}"
        );
        let msg = outputs_at(&*b, &[&[1.0, 2.0]], (0.0, 0.0), &[], &[], Wanted::All)
            .unwrap_err()
            .message;
        assert!(msg.contains("index 2"), "{msg}");
        refuses(&SELECTOR, vec![("indices", num(-1.0))], "indices", "≥ 0");
        refuses(&SELECTOR, vec![], "indices", "needs parameter `indices`");
    }
}

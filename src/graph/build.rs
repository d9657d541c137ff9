//! Wiring: from a [`FlatDiagram`]'s named connections to port indices, with every wiring fault
//! found here: unknown ports, inputs left open or driven twice, element indices out of range,
//! widths that don't match (after inheriting widths along the wires).

use crate::blocks::{BlockSpec, Width};
use crate::diagram::{FlatConnection, FlatDiagram};
use crate::error::{DiagramError, Result};
use crate::suggest::did_you_mean;

/// What drives one input port.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Driver {
    /// Output `port` of block `block`, or one element of it.
    Output {
        /// Driving block.
        block: usize,
        /// Its output port.
        port: usize,
        /// The element picked, if any.
        index: Option<usize>,
    },
    /// Nothing: the input is optional and reads this value in every element.
    Default(f64),
}

/// The diagram's blocks with resolved ports and widths.
#[derive(Debug, Clone)]
pub struct Wiring {
    /// Each block's declared spec.
    pub specs: Vec<BlockSpec>,
    /// Per block, per input: its driver.
    pub drivers: Vec<Vec<Driver>>,
    /// Per block, per input: its width (after inheritance).
    pub input_widths: Vec<Vec<usize>>,
    /// Per block, per output: its width (after inheritance).
    pub output_widths: Vec<Vec<usize>>,
    /// Per block, per input: the connection that drives it (index into the diagram's), if any.
    pub input_connection: Vec<Vec<Option<usize>>>,
}

/// Resolves port names, checks the wiring and infers widths.
pub fn wire(flat: &FlatDiagram) -> Result<Wiring> {
    let specs: Vec<BlockSpec> = flat.blocks.iter().map(|b| b.block.spec()).collect();
    let mut drivers: Vec<Vec<Option<Driver>>> =
        specs.iter().map(|s| vec![None; s.inputs.len()]).collect();
    let mut input_connection: Vec<Vec<Option<usize>>> =
        specs.iter().map(|s| vec![None; s.inputs.len()]).collect();
    for (ci, conn) in flat.connections.iter().enumerate() {
        let from_spec = &specs[conn.from.block];
        let from_path = &flat.blocks[conn.from.block].path;
        let port = from_spec.output_index(&conn.from.port).ok_or_else(|| {
            unknown_port(
                flat,
                conn,
                conn.from.block,
                &conn.from.port,
                "output",
                from_spec,
            )
        })?;
        let to_spec = &specs[conn.to.block];
        let input = to_spec.input_index(&conn.to.port).ok_or_else(|| {
            unknown_port(flat, conn, conn.to.block, &conn.to.port, "input", to_spec)
        })?;
        if let Some(previous) = input_connection[conn.to.block][input] {
            let first = &flat.connections[previous];
            return Err(DiagramError::at(
                conn.loc.as_ref(),
                format!(
                    "input `{}.{}` is driven twice: by `{}` and by `{from_path}.{}`",
                    flat.blocks[conn.to.block].path,
                    conn.to.port,
                    first.text.split("->").next().unwrap_or("").trim(),
                    conn.from.port
                ),
            )
            .with_help(match &first.loc {
                Some(l) => format!("the first connection is at {l}; an input takes one wire (add the signals with a `sum` block)"),
                None => "an input takes one wire (add the signals with a `sum` block)".to_string(),
            }));
        }
        input_connection[conn.to.block][input] = Some(ci);
        drivers[conn.to.block][input] = Some(Driver::Output {
            block: conn.from.block,
            port,
            index: conn.from.index,
        });
    }
    let drivers = fill_defaults(flat, &specs, drivers)?;
    let (input_widths, output_widths) = infer_widths(flat, &specs, &drivers)?;
    let wiring = Wiring {
        specs,
        drivers,
        input_widths,
        output_widths,
        input_connection,
    };
    check_widths(flat, &wiring)?;
    Ok(wiring)
}

fn unknown_port(
    flat: &FlatDiagram,
    conn: &FlatConnection,
    block: usize,
    port: &str,
    what: &str,
    spec: &BlockSpec,
) -> DiagramError {
    let b = &flat.blocks[block];
    let ports = if what == "input" {
        &spec.inputs
    } else {
        &spec.outputs
    };
    let names: Vec<&str> = ports.iter().map(|p| p.name.as_str()).collect();
    DiagramError::at(
        conn.loc.as_ref(),
        format!(
            "unknown port `{}.{port}`: block `{}` (type `{}`) has no {what} `{port}`{}",
            b.path,
            b.path,
            b.block_type.name,
            did_you_mean(port, names.iter().copied())
        ),
    )
    .with_help(if names.is_empty() {
        format!("`{}` has no {what}s", b.block_type.name)
    } else {
        format!("its {what}s: {}", names.join(", "))
    })
}

fn fill_defaults(
    flat: &FlatDiagram,
    specs: &[BlockSpec],
    drivers: Vec<Vec<Option<Driver>>>,
) -> Result<Vec<Vec<Driver>>> {
    drivers
        .into_iter()
        .enumerate()
        .map(|(b, inputs)| {
            inputs
                .into_iter()
                .enumerate()
                .map(|(i, d)| match (d, specs[b].inputs[i].default) {
                    (Some(d), _) => Ok(d),
                    (None, Some(value)) => Ok(Driver::Default(value)),
                    (None, None) => {
                        let block = &flat.blocks[b];
                        let port = &specs[b].inputs[i].name;
                        Err(DiagramError::at(
                            block.loc.as_ref(),
                            format!(
                                "input `{}.{port}` is not connected",
                                block.path
                            ),
                        )
                        .with_help(format!(
                            "connect it (`- some_block.out -> {}.{port}` in the file that holds `{}`), or feed it a `constant` block",
                            block.path.rsplit('.').next().unwrap_or(&block.path),
                            block.path
                        )))
                    }
                })
                .collect()
        })
        .collect()
}

fn fixed(width: Width) -> Option<usize> {
    match width {
        Width::Fixed(n) => Some(n),
        Width::Inherit => None,
    }
}

/// Per block, per port: a width.
type PortWidths = Vec<Vec<usize>>;

/// Propagates widths along wires until every port has one.
fn infer_widths(
    flat: &FlatDiagram,
    specs: &[BlockSpec],
    drivers: &[Vec<Driver>],
) -> Result<(PortWidths, PortWidths)> {
    let mut outs: Vec<Vec<Option<usize>>> = specs
        .iter()
        .map(|s| s.outputs.iter().map(|p| fixed(p.width)).collect())
        .collect();
    let mut ins: Vec<Vec<Option<usize>>> = specs
        .iter()
        .map(|s| s.inputs.iter().map(|p| fixed(p.width)).collect())
        .collect();
    let driven_width = |outs: &[Vec<Option<usize>>], d: &Driver| match *d {
        Driver::Output { index: Some(_), .. } => Some(1),
        Driver::Output { block, port, .. } => outs[block][port],
        Driver::Default(_) => Some(1),
    };
    // Strict passes settle what is determined; when they stall (a loop of element-wise
    // blocks), one block whose inherited inputs are partly known takes the largest known width,
    // and strict passes resume. Inconsistent guesses are caught by the width checks.
    loop {
        let mut changed = false;
        for (b, spec) in specs.iter().enumerate() {
            changed |= settle_inputs(spec, &drivers[b], &outs, &mut ins[b], driven_width);
            changed |= settle_outputs(spec, &ins[b], &mut outs[b], false);
        }
        if changed {
            continue;
        }
        let relaxed =
            (0..specs.len()).find(|&b| settle_outputs(&specs[b], &ins[b], &mut outs[b], true));
        if relaxed.is_none() {
            break;
        }
    }
    if let Some((b, o)) = outs
        .iter()
        .enumerate()
        .find_map(|(b, ws)| ws.iter().position(Option::is_none).map(|o| (b, o)))
    {
        let block = &flat.blocks[b];
        return Err(DiagramError::at(
            block.loc.as_ref(),
            format!(
                "cannot infer the width of `{}.{}`: it is element-wise and everything that drives it inherits its width from it in turn",
                block.path, specs[b].outputs[o].name
            ),
        )
        .with_help("give one block on the loop an explicit width (an integrator's `x0: [0, 0]`, a `constant` of that width)"));
    }
    let unwrap = |v: Vec<Vec<Option<usize>>>| -> Vec<Vec<usize>> {
        v.into_iter()
            .map(|ws| ws.into_iter().map(|w| w.unwrap_or(1)).collect())
            .collect()
    };
    Ok((unwrap(ins), unwrap(outs)))
}

/// Gives each inherited input of a block the width of its driver, where known.
fn settle_inputs(
    spec: &BlockSpec,
    drivers: &[Driver],
    outs: &[Vec<Option<usize>>],
    ins: &mut [Option<usize>],
    driven_width: impl Fn(&[Vec<Option<usize>>], &Driver) -> Option<usize>,
) -> bool {
    let mut changed = false;
    for (i, port) in spec.inputs.iter().enumerate() {
        if port.width == Width::Inherit
            && ins[i].is_none()
            && let Some(w) = driven_width(outs, &drivers[i])
        {
            ins[i] = Some(w);
            changed = true;
        }
    }
    changed
}

/// Gives a block's inherited outputs the largest width of its inherited inputs: once all are
/// known, or (`relaxed`) once any is.
fn settle_outputs(
    spec: &BlockSpec,
    ins: &[Option<usize>],
    outs: &mut [Option<usize>],
    relaxed: bool,
) -> bool {
    let inherited: Vec<Option<usize>> = spec
        .inputs
        .iter()
        .zip(ins)
        .filter(|(p, _)| p.width == Width::Inherit)
        .map(|(_, w)| *w)
        .collect();
    let known = inherited.iter().flatten().count();
    let ready = if relaxed {
        known > 0
    } else {
        known == inherited.len()
    };
    if !ready {
        return false;
    }
    let w = inherited.iter().flatten().copied().max().unwrap_or(1);
    let mut changed = false;
    for (port, out) in spec.outputs.iter().zip(outs.iter_mut()) {
        if port.width == Width::Inherit && out.is_none() {
            *out = Some(w);
            changed = true;
        }
    }
    changed
}

/// Element indices in range, fixed widths matched, element-wise inputs broadcastable, and each
/// block's own width rules.
fn check_widths(flat: &FlatDiagram, w: &Wiring) -> Result<()> {
    for (b, spec) in w.specs.iter().enumerate() {
        let block = &flat.blocks[b];
        let broadcasts = spec.outputs.iter().any(|p| p.width == Width::Inherit);
        let group_width = spec
            .inputs
            .iter()
            .zip(&w.input_widths[b])
            .filter(|(p, _)| p.width == Width::Inherit)
            .map(|(_, w)| *w)
            .max()
            .unwrap_or(1);
        for (i, port) in spec.inputs.iter().enumerate() {
            let conn = w.input_connection[b][i].map(|c| &flat.connections[c]);
            let loc = conn.and_then(|c| c.loc.as_ref()).or(block.loc.as_ref());
            let Driver::Output {
                block: sb,
                port: sp,
                index,
            } = w.drivers[b][i]
            else {
                continue;
            };
            let source = format!("{}.{}", flat.blocks[sb].path, w.specs[sb].outputs[sp].name);
            let source_width = w.output_widths[sb][sp];
            if let Some(k) = index
                && k >= source_width
            {
                return Err(DiagramError::at(
                    loc,
                    format!(
                        "element index out of range: `{source}[{k}]`, but `{source}` has width {source_width} (elements 0 to {})",
                        source_width.saturating_sub(1)
                    ),
                ));
            }
            let width = if index.is_some() { 1 } else { source_width };
            let dest = format!("{}.{}", block.path, port.name);
            match port.width {
                Width::Fixed(n) if width != n => {
                    let given = if index.is_some() {
                        format!("`{source}[{}]`", index.unwrap_or(0))
                    } else {
                        format!("`{source}`")
                    };
                    return Err(DiagramError::at(
                        loc,
                        format!("width mismatch: {given} has width {width}, but `{dest}` takes width {n}"),
                    )
                    .with_help("pick elements with `[i]`, a `selector` or a `demux`; build vectors with a `mux`"));
                }
                Width::Inherit if broadcasts && width != 1 && width != group_width => {
                    return Err(DiagramError::at(
                        loc,
                        format!(
                            "width mismatch: `{source}` has width {width} but another input of `{}` has width {group_width}; element-wise inputs take equal widths or width 1",
                            block.path
                        ),
                    ));
                }
                _ => {}
            }
        }
        block.block.check_widths(&w.input_widths[b]).map_err(|m| {
            DiagramError::at(block.loc.as_ref(), format!("block `{}`: {m}", block.path))
        })?;
    }
    Ok(())
}

//! `report.html`: one self-contained, offline page to inspect a run or a sweep — the diagram
//! as a picture, a searchable signal tree, time plots with zoom, pan and a cursor read-out,
//! overlays across the cases of a sweep, x–y plots with the course's cones, the metrics table
//! and the run summary.
//!
//! This module gathers the data ([`ReportInput`]); [`render_html`] writes the page: the data
//! packed compactly (`report/encode.rs`), the vendored uPlot library and the inspector's script
//! (`assets/report/`), all inlined into one file that needs no network. `docs/inspector.md`
//! shows the page.

mod encode;
mod page;

pub use page::render_html;

use serde::Serialize;
use serde_json::Value;

use crate::blocks::find_block_type;
use crate::diagram::DiagramInfo;
use crate::graph::dot::family_colour;
use crate::model::Model;
use crate::output::plot::Figure;
use crate::sim::Outcome;

/// A block of the diagram picture.
#[derive(Debug, Clone, Serialize)]
pub struct PictureBlock {
    /// Flattened path (`corner_rr.tire`); the dots give the subsystem nesting.
    pub path: String,
    /// Block type.
    pub block_type: String,
    /// Family (`sources`, `math`, `vehicle`, …).
    pub family: String,
    /// Fill colour of the family (the palette of `blocksim graph`).
    pub colour: String,
    /// Input port names.
    pub inputs: Vec<String>,
    /// Output port names.
    pub outputs: Vec<String>,
}

/// A wire of the diagram picture, between primitive blocks.
#[derive(Debug, Clone, Serialize)]
pub struct PictureWire {
    /// Index of the driving block in [`DiagramPicture::blocks`].
    pub from_block: usize,
    /// Its output port.
    pub from_port: String,
    /// Index of the driven block.
    pub to_block: usize,
    /// Its input port.
    pub to_port: String,
    /// The signal name (`chassis.euler` or `chassis.euler[0]`).
    pub signal: String,
    /// Whether the driving output reads its block's inputs within the same instant; a state
    /// output (an integrator's, the chassis' pose) is where a feedback wire naturally starts.
    pub direct: bool,
}

/// A subsystem instance of the picture.
#[derive(Debug, Clone, Serialize)]
pub struct PictureSubsystem {
    /// Flattened path of the instance.
    pub path: String,
    /// The file it came from.
    pub file: String,
    /// The variant choice it stands for, if any.
    pub variant: Option<String>,
}

/// The flattened diagram, for drawing.
#[derive(Debug, Clone, Serialize)]
pub struct DiagramPicture {
    /// Primitive blocks.
    pub blocks: Vec<PictureBlock>,
    /// Wires.
    pub wires: Vec<PictureWire>,
    /// Subsystem instances.
    pub subsystems: Vec<PictureSubsystem>,
}

impl DiagramPicture {
    /// The picture of a compiled model.
    pub fn new(model: &Model, info: &DiagramInfo) -> Self {
        let specs: Vec<_> = model.blocks.iter().map(|b| b.block().spec()).collect();
        let blocks = model
            .blocks
            .iter()
            .zip(&specs)
            .map(|(b, spec)| {
                let family = find_block_type(b.type_name).map(|t| t.family);
                PictureBlock {
                    path: b.path.clone(),
                    block_type: b.type_name.to_string(),
                    family: family.map_or("", |f| f.name()).to_string(),
                    colour: family.map_or("#ffffff", family_colour).to_string(),
                    inputs: spec.inputs.iter().map(|p| p.name.clone()).collect(),
                    outputs: spec.outputs.iter().map(|p| p.name.clone()).collect(),
                }
            })
            .collect::<Vec<_>>();
        let mut wires = Vec::new();
        for (b, block) in blocks.iter().enumerate() {
            for (i, slot) in model.input_slots(b).iter().enumerate() {
                let Some(signal) = model
                    .signals
                    .iter()
                    .find(|s| s.slot.range().contains(&slot.start))
                else {
                    continue; // an unconnected optional input reads a constant
                };
                let whole = signal.slot == *slot;
                let source = &specs[signal.block];
                wires.push(PictureWire {
                    from_block: signal.block,
                    from_port: blocks[signal.block].outputs[signal.port].clone(),
                    to_block: b,
                    to_port: block.inputs[i].clone(),
                    signal: if whole {
                        signal.name.clone()
                    } else {
                        format!("{}[{}]", signal.name, slot.start - signal.slot.start)
                    },
                    direct: source
                        .feedthrough
                        .output_has_feedthrough(signal.port, source.inputs.len()),
                });
            }
        }
        let subsystems = info
            .subsystems
            .iter()
            .map(|s| PictureSubsystem {
                path: s.path.clone(),
                file: s.file.display().to_string(),
                variant: s.variant.clone(),
            })
            .collect();
        Self {
            blocks,
            wires,
            subsystems,
        }
    }
}

/// One recorded column of a run.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnData {
    /// Column name (`chassis.euler[0]`).
    pub name: String,
    /// SI unit.
    pub unit: String,
    /// Samples, one per time in [`RunData::t`].
    pub values: Vec<f64>,
}

/// One run (a case of a sweep, or the only run).
#[derive(Debug, Clone, Serialize)]
pub struct RunData {
    /// Case label (`speed_kmh=60 suspension=mr`), or the diagram name for a single run.
    pub label: String,
    /// Its `summary.json`.
    pub summary: Value,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// The logged columns.
    pub columns: Vec<ColumnData>,
    /// Its standard figures (the x–y ones carry the course's gates).
    pub figures: Vec<RunFigure>,
    /// Its dash pattern in a sweep's x–y overlays (its choice of the first `--variant`
    /// list, as in the SVG overlays); 0 (solid) for a single run.
    pub dash: u8,
}

/// A standard figure of a run, with its kind.
#[derive(Debug, Clone, Serialize)]
pub struct RunFigure {
    /// The figure.
    #[serde(flatten)]
    pub figure: Figure,
    /// Whether it is an x–y plot (its lines' x is a signal), not a time plot.
    pub xy: bool,
}

impl RunData {
    /// The report data of a finished run.
    pub fn new(
        label: String,
        summary: Value,
        model: &Model,
        outcome: &Outcome,
        figures: Vec<Figure>,
    ) -> Self {
        let log = &outcome.log;
        let columns = log
            .columns
            .iter()
            .enumerate()
            .map(|(c, col)| ColumnData {
                name: col.name.clone(),
                unit: model
                    .signals
                    .iter()
                    .find(|s| s.slot.range().contains(&col.index))
                    .map_or("-", |s| s.unit)
                    .to_string(),
                values: log.series(c).collect(),
            })
            .collect();
        // a time plot's lines all have the figure samples' times as x
        let figures = figures
            .into_iter()
            .map(|figure| RunFigure {
                xy: figure.lines.iter().any(|l| {
                    l.points.len() != outcome.probes.t.len()
                        || l.points
                            .iter()
                            .zip(&outcome.probes.t)
                            .any(|(p, t)| p.0 != *t)
                }),
                figure,
            })
            .collect();
        Self {
            label,
            summary,
            t: log.t.clone(),
            columns,
            figures,
            dash: 0,
        }
    }
}

/// Everything the page shows.
#[derive(Debug, Clone, Serialize)]
pub struct ReportInput {
    /// Page title.
    pub title: String,
    /// The diagram (of the first case, for a sweep: variants may differ between cases).
    pub diagram: DiagramPicture,
    /// The runs.
    pub runs: Vec<RunData>,
    /// For a sweep: the rows of `sweep.csv` (column → text), in case order.
    pub sweep: Option<Vec<indexmap::IndexMap<String, String>>>,
}

//! Static figures as SVG (plotters): the standard figures a diagram declares in `plots:`, the
//! ad-hoc time plots of `--plot SIGNAL,…`, and their overlays across the cases of a sweep.
//!
//! ```yaml
//! plots:
//!   roll:
//!     title: Roll angle
//!     ylabel: roll (deg)
//!     series: [{y: "chassis.euler[0]", scale: "180/pi", label: roll}]
//!   trajectory:                     # an x–y plot: every series gives x and y
//!     xlabel: x (m)
//!     ylabel: y (m)
//!     cones: track                  # draw the gates of this iso3888_track block
//!     series: [{x: "chassis.position[0]", y: "chassis.position[1]", label: CG}]
//! ```
//!
//! A time plot's x axis is `t` (s). Labels carry the units the diagram's author writes.

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::blocks::{ConeGate, CourseDrawing, ParamValue};
use crate::diagram::{DiagramInfo, RawEntry};
use crate::error::{DiagramError, Loc, Result};
use crate::expr::Expr;
use crate::model::{Column, Model};
use crate::sim::Outcome;

/// One curve of a figure.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Line {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn (not part of the report's data).
    #[serde(skip)]
    pub look: Look,
}

/// How a line is drawn: its colour by its place in the figure, or by its case when a sweep
/// overlays cases (one colour per case), and a dash pattern (a sweep's first `--variant`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Look {
    /// The case `(index, of)` whose colour the line takes.
    pub case: Option<(usize, usize)>,
    /// 0 solid, 1 dashed, 2 dotted, 3 dash-dot.
    pub dash: u8,
}

/// A figure ready to draw.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Figure {
    /// File stem (`roll` → `roll.svg`).
    pub name: String,
    /// Caption.
    pub title: String,
    /// x-axis label with unit.
    pub xlabel: String,
    /// y-axis label with unit.
    pub ylabel: String,
    /// Curves.
    pub lines: Vec<Line>,
    /// Cone lines to draw.
    pub gates: Vec<ConeGate>,
    /// The vehicle's footprint along the run, on a course figure.
    pub footprints: Option<Footprints>,
}

/// The footprint outlines of one run on a course figure.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Footprints {
    /// Legend text.
    pub label: String,
    /// The outlines, four corners each (x, y).
    pub corners: Vec<[[f64; 2]; 4]>,
    /// The run's least clearance to the cones (m): the smallest marks a sweep's worst case,
    /// whose footprints its overlay draws.
    pub clearance_m: Option<f64>,
}

#[derive(Debug, Clone)]
struct SeriesSpec {
    x: Option<Column>,
    y: Column,
    scale: f64,
    label: String,
}

#[derive(Debug, Clone)]
struct PlotSpec {
    name: String,
    title: String,
    xlabel: String,
    ylabel: String,
    series: Vec<SeriesSpec>,
    cones: Option<usize>,
}

/// The figures of a run, checked against the model.
#[derive(Debug, Clone, Default)]
pub struct PlotSet {
    specs: Vec<PlotSpec>,
    /// The columns the figures read (record them at every step).
    pub probes: Vec<Column>,
}

impl PlotSet {
    /// The diagram's `plots:` plus one time plot per `--plot` entry (comma-separated signals).
    pub fn new(info: &DiagramInfo, model: &Model, extra: &[String]) -> Result<Self> {
        let mut set = PlotSet::default();
        for (name, entry) in &info.plots {
            let spec = set.parse(name, entry, info, model)?;
            set.specs.push(spec);
        }
        for (k, arg) in extra.iter().enumerate() {
            let mut series = Vec::new();
            for name in arg.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                let columns = model
                    .columns(name)
                    .map_err(|m| DiagramError::general(format!("--plot {arg}: {m}")))?;
                for c in columns {
                    set.probe(&c);
                    series.push(SeriesSpec {
                        x: None,
                        label: c.name.clone(),
                        y: c,
                        scale: 1.0,
                    });
                }
            }
            let unit = arg
                .split(',')
                .next()
                .and_then(|n| model.columns(n.trim()).ok())
                .and_then(|c| {
                    c.first().and_then(|c| {
                        model
                            .signals
                            .iter()
                            .find(|s| s.slot.range().contains(&c.index))
                    })
                })
                .map_or("-", |s| s.unit);
            set.specs.push(PlotSpec {
                name: format!("plot{}", k + 1),
                title: arg.clone(),
                xlabel: "t (s)".into(),
                ylabel: format!("value ({unit})"),
                series,
                cones: None,
            });
        }
        Ok(set)
    }

    fn probe(&mut self, c: &Column) {
        if !self.probes.contains(c) {
            self.probes.push(c.clone());
        }
    }

    fn parse(
        &mut self,
        name: &str,
        entry: &RawEntry,
        info: &DiagramInfo,
        model: &Model,
    ) -> Result<PlotSpec> {
        let loc = entry.loc.as_ref();
        let err = |m: String| DiagramError::at(loc, format!("plot `{name}`: {m}"));
        let ParamValue::Map(map) = &entry.value else {
            return Err(err("must be a map with `series:`".into()));
        };
        const KEYS: &[&str] = &["title", "xlabel", "ylabel", "series", "cones", "doc"];
        if let Some(k) = map.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(err(format!(
                "unknown key `{k}`{}; keys: {}",
                crate::suggest::did_you_mean(k, KEYS.iter().copied()),
                KEYS.join(", ")
            )));
        }
        let text = |key: &str, default: &str| {
            map.get(key)
                .and_then(ParamValue::as_text)
                .unwrap_or(default)
                .to_string()
        };
        let Some(ParamValue::List(items)) = map.get("series") else {
            return Err(err(
                "`series` must be a list of {y: SIGNAL} (time plots) or {x: SIGNAL, y: SIGNAL}"
                    .into(),
            ));
        };
        let mut series = Vec::new();
        for item in items {
            series.push(self.parse_series(item, loc, name, info, model)?);
        }
        if series.is_empty() {
            return Err(err("`series` is empty".into()));
        }
        let xy = series[0].x.is_some();
        if series.iter().any(|s| s.x.is_some() != xy) {
            return Err(err(
                "either every series has an `x` (an x–y plot) or none has (a time plot)".into(),
            ));
        }
        let cones = match map.get("cones") {
            None => None,
            Some(v) => {
                let path = v
                    .as_text()
                    .ok_or_else(|| err("`cones` names an iso3888_track block".into()))?;
                let b = model
                    .blocks
                    .iter()
                    .position(|b| b.path == path && b.block().reports())
                    .ok_or_else(|| err(format!("`cones`: no reporting block `{path}`")))?;
                Some(b)
            }
        };
        Ok(PlotSpec {
            name: name.to_string(),
            title: text("title", name),
            xlabel: text("xlabel", if xy { "x" } else { "t (s)" }),
            ylabel: text("ylabel", ""),
            series,
            cones,
        })
    }

    fn parse_series(
        &mut self,
        item: &ParamValue,
        loc: Option<&Loc>,
        plot: &str,
        info: &DiagramInfo,
        model: &Model,
    ) -> Result<SeriesSpec> {
        let err = |m: String| DiagramError::at(loc, format!("plot `{plot}`: {m}"));
        let ParamValue::Map(map) = item else {
            return Err(err("each series is a map {y: SIGNAL, …}".into()));
        };
        let column = |key: &str| -> Result<Option<Column>> {
            let Some(v) = map.get(key) else {
                return Ok(None);
            };
            let name = v
                .as_text()
                .ok_or_else(|| err(format!("`{key}` names a signal")))?;
            let cols = model.columns(name).map_err(&err)?;
            match cols.as_slice() {
                [c] => Ok(Some(c.clone())),
                _ => Err(err(format!(
                    "`{name}` has {} elements; pick one with `[i]`",
                    cols.len()
                ))),
            }
        };
        let y = column("y")?.ok_or_else(|| err("a series needs `y`".into()))?;
        let x = column("x")?;
        let scale = match map.get("scale") {
            None => 1.0,
            Some(ParamValue::Number(v)) => *v,
            Some(ParamValue::Text(src)) => {
                let names: Vec<&str> = info.parameters.keys().map(String::as_str).collect();
                let values: Vec<f64> = info.parameters.values().copied().collect();
                Expr::evaluate(src, &names, &values).map_err(|e| err(format!("`scale`: {e}")))?
            }
            Some(other) => {
                return Err(err(format!(
                    "`scale` must be a number, found {}",
                    other.shape()
                )));
            }
        };
        let label = map
            .get("label")
            .and_then(ParamValue::as_text)
            .map_or_else(|| y.name.clone(), str::to_string);
        self.probe(&y);
        if let Some(x) = &x {
            self.probe(x);
        }
        Ok(SeriesSpec { x, y, scale, label })
    }

    /// The figures of one run.
    pub fn figures(&self, outcome: &Outcome, model: &Model) -> Vec<Figure> {
        let probes = &outcome.probes;
        self.specs
            .iter()
            .map(|spec| {
                let lines = spec
                    .series
                    .iter()
                    .filter_map(|s| {
                        let y: Vec<f64> =
                            probes.series_of(s.y.index)?.map(|v| v * s.scale).collect();
                        let x: Vec<f64> = match &s.x {
                            Some(c) => probes.series_of(c.index)?.collect(),
                            None => probes.t.clone(),
                        };
                        Some(Line {
                            label: s.label.clone(),
                            points: x.into_iter().zip(y).collect(),
                            look: Look::default(),
                        })
                    })
                    .collect();
                let (gates, footprints) =
                    match spec.cones.and_then(|b| course_of(outcome, model, b)) {
                        Some(CourseDrawing {
                            gates,
                            outlines,
                            clearance_m,
                        }) => {
                            let footprints = Footprints {
                                label: format!("footprint:\n{}", clearance_text(clearance_m)),
                                corners: outlines,
                                clearance_m,
                            };
                            (gates, Some(footprints))
                        }
                        None => (Vec::new(), None),
                    };
                let figure = Figure {
                    name: spec.name.clone(),
                    title: spec.title.clone(),
                    xlabel: spec.xlabel.clone(),
                    ylabel: spec.ylabel.clone(),
                    lines,
                    gates,
                    footprints,
                };
                in_course_coordinates(figure)
            })
            .collect()
    }
}

/// A figure with cones drawn in course coordinates: x from the track's entry, so that the
/// runs of a sweep at different speeds (each with its course placed elsewhere along x) share
/// one set of cones.
fn in_course_coordinates(mut figure: Figure) -> Figure {
    let Some(entry) = figure.gates.first().map(|g| g.x_start) else {
        return figure;
    };
    for line in &mut figure.lines {
        for p in &mut line.points {
            p.0 -= entry;
        }
    }
    for g in &mut figure.gates {
        g.x_start -= entry;
        g.x_end -= entry;
    }
    if let Some(footprints) = &mut figure.footprints {
        for corner in footprints.corners.iter_mut().flatten() {
            corner[0] -= entry;
        }
    }
    figure.xlabel = "x from the track entry (m)".into();
    figure
}

/// A run's figures: drawn, or what they are drawn from until a caller asks for them (a sweep
/// draws only the cases its overlays show).
#[derive(Debug)]
pub enum RunFigures {
    /// Drawn.
    Drawn(Vec<Figure>),
    /// Not drawn yet: the run's plots, its outcome and its model.
    Undrawn(Box<(PlotSet, Outcome, Model)>),
}

impl RunFigures {
    /// The figures, drawn now if they were not.
    pub fn draw(self) -> Vec<Figure> {
        match self {
            RunFigures::Drawn(figures) => figures,
            RunFigures::Undrawn(run) => {
                let (plots, outcome, model) = *run;
                plots.figures(&outcome, &model)
            }
        }
    }

    /// What [`course_clearance`] finds in the figures, without drawing them.
    pub fn course_clearance(&self) -> Option<f64> {
        match self {
            RunFigures::Drawn(figures) => course_clearance(figures),
            RunFigures::Undrawn(run) => {
                let (plots, outcome, model) = &**run;
                plots
                    .specs
                    .iter()
                    .filter_map(|spec| spec.cones)
                    .find_map(|b| course_of(outcome, model, b))
                    .map(|c| c.clearance_m.unwrap_or(f64::NEG_INFINITY))
            }
        }
    }
}

fn course_of(outcome: &Outcome, model: &Model, block: usize) -> Option<CourseDrawing> {
    let (_, history) = outcome.histories.iter().find(|(b, _)| *b == block)?;
    model.blocks[block].block().course_drawing(history)
}

/// One case of a sweep for [`overlay`]: its label, its dash pattern and its figures.
pub type OverlaidCase = (String, u8, Vec<Figure>);

/// The cases of a sweep of `n` whose figures its overlays draw, by position: all of them up to
/// [`MAX_OVERLAID`], else that many evenly spread (the first and the last among them). The
/// worst course case ([`course_clearance`]) is drawn too, wherever it is.
pub fn overlaid_spread(n: usize) -> Vec<usize> {
    if n <= MAX_OVERLAID {
        (0..n).collect()
    } else {
        (0..MAX_OVERLAID)
            .map(|i| i * (n - 1) / (MAX_OVERLAID - 1))
            .collect()
    }
}

/// How bad a case's course went, for choosing the worst one to outline: its least clearance
/// to the cones (a run that never reached a gate is the worst of all); `None` without a course
/// figure. The smallest is the worst; an equal one at a later position is not worse.
pub fn course_clearance(figures: &[Figure]) -> Option<f64> {
    figures
        .iter()
        .find_map(|f| f.footprints.as_ref())
        .map(|f| f.clearance_m.unwrap_or(f64::NEG_INFINITY))
}

/// Overlays the same-named figures of the cases of a sweep of `total`, given by position (a
/// sweep passes only those [`overlaid_spread`] picks and the worst course case; any others are
/// left out). Each line is labelled with its case and drawn in its case's colour with its
/// dash. A figure with cones (a course) keeps its first series per case (the CG) and the
/// footprints of the worst case.
pub fn overlay(cases: &[(usize, OverlaidCase)], total: usize) -> Vec<Figure> {
    let mut merged: Vec<Figure> = Vec::new();
    let spread = overlaid_spread(total);
    let worst = cases
        .iter()
        .filter_map(|(at, (_, _, figures))| Some((course_clearance(figures)?, *at)))
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        .map(|(_, at)| at);
    let mut shown: Vec<&(usize, OverlaidCase)> = cases
        .iter()
        .filter(|(at, _)| spread.binary_search(at).is_ok() || worst == Some(*at))
        .collect();
    shown.sort_by_key(|(at, _)| *at);
    // past MAX_OVERLAID cases a figure is unreadable and costly to draw: it says so
    let note = (shown.len() < total).then(|| format!(" ({} of {total} cases shown)", shown.len()));
    for (k, (at, (case, dash, figures))) in shown.iter().map(|c| (c.0, &c.1)).enumerate() {
        for fig in figures {
            let kept = if fig.gates.is_empty() {
                fig.lines.len()
            } else {
                1
            };
            let lines = fig.lines.iter().take(kept).map(|l| Line {
                label: if kept == 1 {
                    case.clone()
                } else {
                    format!("{case}: {}", l.label)
                },
                points: l.points.clone(),
                look: Look {
                    case: Some((k, shown.len())),
                    dash: *dash,
                },
            });
            let footprints = fig
                .footprints
                .as_ref()
                .filter(|_| worst == Some(at))
                .map(|f| Footprints {
                    label: format!(
                        "footprint of the worst case:\n{case}\n{}",
                        clearance_text(f.clearance_m)
                    ),
                    ..f.clone()
                });
            match merged.iter_mut().find(|m| m.name == fig.name) {
                Some(m) => {
                    m.lines.extend(lines);
                    if footprints.is_some() {
                        m.footprints = footprints;
                    }
                }
                None => merged.push(Figure {
                    lines: lines.collect(),
                    title: match (kept < fig.lines.len(), fig.lines.first()) {
                        (true, Some(first)) => format!(
                            "{}: the {} of each case{}",
                            fig.title,
                            first.label,
                            note.as_deref().unwrap_or("")
                        ),
                        _ => format!("{}{}", fig.title, note.as_deref().unwrap_or("")),
                    },
                    footprints,
                    ..fig.clone()
                }),
            }
        }
    }
    merged
}

/// The legend's note of a run's clearance: `least clearance 0.18 m`, or that it crossed.
fn clearance_text(clearance_m: Option<f64>) -> String {
    match clearance_m {
        Some(m) if m < 0.0 => format!("crossed a cone line by {:.2} m", -m),
        Some(m) => format!("least clearance {m:.2} m"),
        None => "never reached a gate".into(),
    }
}

/// The most cases a sweep's overlaid figure draws.
pub const MAX_OVERLAID: usize = 50;

/// The colour of case `k` of `n`: the palette for up to ten, else evenly along a blue–green–
/// yellow–red scale, so that every case has its own.
pub fn case_colour(k: usize, n: usize) -> RGBColor {
    if n <= 10 {
        return colour(k);
    }
    const STOPS: [(f64, f64, f64); 5] = [
        (48.0, 18.0, 59.0),
        (40.0, 130.0, 230.0),
        (60.0, 200.0, 110.0),
        (240.0, 200.0, 30.0),
        (200.0, 30.0, 20.0),
    ];
    let f = k as f64 / (n - 1) as f64 * (STOPS.len() - 1) as f64;
    let i = (f.floor() as usize).min(STOPS.len() - 2);
    let u = f - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * u).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A colour per line, distinct for the first ten.
fn colour(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    PALETTE[i % PALETTE.len()]
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-9)
    };
    (lo - pad, hi + pad)
}

/// The points of a line drawn through whole pixels (`pixel` of a point) that the drawing
/// needs: each `apart` pixels or more (along either axis) from the one kept before, and the
/// last.
fn thinned(
    points: &[(f64, f64)],
    pixel: impl Fn(&(f64, f64)) -> (i32, i32),
    apart: i32,
) -> Vec<(f64, f64)> {
    let mut kept = Vec::with_capacity(points.len());
    let mut last: Option<(i32, i32)> = None;
    for (k, p) in points.iter().enumerate() {
        let (px, py) = pixel(p);
        let far = last.is_none_or(|(lx, ly)| (px - lx).abs().max((py - ly).abs()) >= apart);
        if far || k + 1 == points.len() {
            kept.push(*p);
            last = Some((px, py));
        }
    }
    kept
}

/// The figure as SVG text.
pub fn render_svg(fig: &Figure) -> std::result::Result<String, String> {
    ensure_font()?;
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, SIZE).into_drawing_area(),
        fig,
    )?;
    Ok(svg)
}

/// Writes the figure as a PNG file (text drawn with the bundled DejaVu Sans, so no system
/// font is needed).
pub fn render_png(fig: &Figure, path: &std::path::Path) -> std::result::Result<(), String> {
    ensure_font()?;
    draw(BitMapBackend::new(path, SIZE).into_drawing_area(), fig)
}

/// Registers the bundled DejaVu Sans (`assets/fonts/`, Bitstream Vera licence) as plotters'
/// sans-serif font, once: both backends measure text with it.
fn ensure_font() -> std::result::Result<(), String> {
    static FONT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let registered = *FONT.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/fonts/DejaVuSans.ttf"),
        )
        .is_ok()
    });
    if registered {
        Ok(())
    } else {
        Err("the bundled font does not load".into())
    }
}

/// The colour of footprint outlines.
const FOOTPRINT: RGBColor = RGBColor(70, 70, 70);

/// The (dash, gap) lengths in pixels of dash pattern `dash` (0 solid, 1 dashed, 2 dotted,
/// 3 long dashes), or `None` for solid.
fn dash_pattern(dash: u8) -> Option<(u32, u32)> {
    match dash % 4 {
        0 => None,
        1 => Some((8, 5)),
        2 => Some((2, 4)),
        _ => Some((12, 3)),
    }
}

/// A legend's sample of a line: 24 pixels from `at`, dashed like the line (a solid line is one
/// dash as long as the sample).
fn legend_sample(
    at: (i32, i32),
    style: ShapeStyle,
    dash: u8,
) -> DashedPathElement<std::array::IntoIter<(i32, i32), 2>, u32> {
    let (on, off) = dash_pattern(dash).unwrap_or((24, 1));
    DashedPathElement::new([at, (at.0 + 24, at.1)], on, off, style)
}

/// How far a course figure reaches before the first gate and past the last (m).
pub const COURSE_MARGIN_M: (f64, f64) = (25.0, 40.0);

/// Figure size in pixels.
const SIZE: (u32, u32) = (960, 540);

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    fig: &Figure,
) -> std::result::Result<(), String> {
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        // the caption spans the figure, legend included, in a smaller font when it is long
        let caption = if fig.title.chars().count() > 80 {
            14
        } else {
            18
        };
        let root = root
            .titled(&fig.title, ("sans-serif", caption))
            .map_err(|e| e.to_string())?;
        let xs = fig.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0));
        let gate_x = fig.gates.iter().flat_map(|g| [g.x_start, g.x_end]);
        let gate_y = fig.gates.iter().flat_map(|g| [g.y_left, g.y_right]);
        let corners = fig
            .footprints
            .iter()
            .flat_map(|f| f.corners.iter().flatten());
        let (mut x0, mut x1) = range(xs.chain(gate_x).chain(corners.clone().map(|c| c[0])));
        // a course figure shows the course and a little either side, not the whole run-up
        if let (Some(first), Some(last)) = (fig.gates.first(), fig.gates.last()) {
            x0 = x0.max(first.x_start - COURSE_MARGIN_M.0);
            x1 = x1.min(last.x_end + COURSE_MARGIN_M.1);
        }
        let inside = |p: &(f64, f64)| (x0..=x1).contains(&p.0);
        let ys = fig
            .lines
            .iter()
            .flat_map(|l| l.points.iter().filter(|p| inside(p)).map(|p| p.1));
        let (y0, y1) = range(ys.chain(gate_y).chain(corners.map(|c| c[1])));
        // a legend of many lines, or of a course, goes beside the plot, not over it
        let outside = fig.lines.len() > 6 || !fig.gates.is_empty();
        let (plot, legend) = if outside && !fig.lines.is_empty() {
            let (plot, legend) = root.split_horizontally(SIZE.0 * 3 / 4);
            (plot, Some(legend))
        } else {
            (root.clone(), None)
        };
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(&fig.xlabel)
            .y_desc(&fig.ylabel)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        let cone = RGBColor(230, 110, 0);
        for g in &fig.gates {
            for y in [g.y_left, g.y_right] {
                chart
                    .draw_series(LineSeries::new(
                        [(g.x_start, y), (g.x_end, y)],
                        cone.stroke_width(2),
                    ))
                    .map_err(|e| e.to_string())?;
                let n = ((g.x_end - g.x_start) / 2.5).round().max(1.0) as usize;
                let cones =
                    (0..=n).map(|k| (g.x_start + (g.x_end - g.x_start) * k as f64 / n as f64, y));
                chart
                    .draw_series(cones.map(|p| TriangleMarker::new(p, 4, cone.filled())))
                    .map_err(|e| e.to_string())?;
            }
        }
        if let Some(f) = &fig.footprints {
            let outline = FOOTPRINT.stroke_width(1);
            // (a figure with footprints has cones, so its legend is beside the plot)
            for quad in &f.corners {
                let closed = quad.iter().chain(&quad[..1]).map(|c| (c[0], c[1]));
                chart
                    .draw_series(LineSeries::new(closed, outline))
                    .map_err(|e| e.to_string())?;
            }
        }
        let style_of = |i: usize, line: &Line| {
            let c = match line.look.case {
                Some((k, n)) => case_colour(k, n),
                None => colour(i),
            };
            c.stroke_width(2)
        };
        for (i, line) in fig.lines.iter().enumerate() {
            let style = style_of(i, line);
            let pixel = |p: &(f64, f64)| chart.backend_coord(p);
            let series = match dash_pattern(line.look.dash) {
                // a point on the pixel of the one before draws nothing more
                None => chart.draw_series(LineSeries::new(thinned(&line.points, pixel, 1), style)),
                // a dash is drawn through whole pixels: points closer than that would round
                // into a jagged line, so the line keeps those two pixels apart
                Some((on, off)) => chart.draw_series(DashedLineSeries::new(
                    thinned(&line.points, pixel, 2),
                    on,
                    off,
                    style,
                )),
            }
            .map_err(|e| e.to_string())?;
            if legend.is_none() {
                let dash = line.look.dash;
                series
                    .label(&line.label)
                    .legend(move |(x, y)| legend_sample((x - 3, y), style, dash));
            }
        }
        if let Some(area) = &legend {
            // one row per line, as many as fit with the rows of the footprints' label and of
            // the count of lines left out
            let height = area.dim_in_pixel().1 as usize;
            let reserved = fig
                .footprints
                .as_ref()
                .map_or(0, |f| f.label.lines().count());
            let fit = (height.saturating_sub(40) / 15)
                .saturating_sub(reserved)
                .max(1);
            let rows = if fig.lines.len() > fit { fit - 1 } else { fit }.max(1);
            for (i, line) in fig.lines.iter().take(rows).enumerate() {
                let y = 40 + 15 * i as i32;
                let style = style_of(i, line);
                area.draw(&legend_sample((6, y), style, line.look.dash))
                    .map_err(|e| e.to_string())?;
                area.draw(&Text::new(
                    line.label.clone(),
                    (36, y - 6),
                    ("sans-serif", 12),
                ))
                .map_err(|e| e.to_string())?;
            }
            let mut y = 40 + 15 * fig.lines.len().min(rows) as i32;
            if fig.lines.len() > rows {
                let more = format!("… and {} more", fig.lines.len() - rows);
                area.draw(&Text::new(more, (36, y - 6), ("sans-serif", 12)))
                    .map_err(|e| e.to_string())?;
                y += 15;
            }
            if let Some(f) = &fig.footprints {
                area.draw(&Rectangle::new(
                    [(6, y - 4), (30, y + 4)],
                    FOOTPRINT.stroke_width(1),
                ))
                .map_err(|e| e.to_string())?;
                for (row, text) in f.label.lines().enumerate() {
                    let at = (36, y - 6 + 15 * row as i32);
                    area.draw(&Text::new(text.to_string(), at, ("sans-serif", 12)))
                        .map_err(|e| e.to_string())?;
                }
            }
        } else if !fig.lines.is_empty() {
            // x–y plots of a course leave the lower right free; time plots the upper right
            let corner = if fig.gates.is_empty() {
                SeriesLabelPosition::UpperRight
            } else {
                SeriesLabelPosition::LowerRight
            };
            chart
                .configure_series_labels()
                .position(corner)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Writes every figure as `<dir>/<name>.svg` and `<dir>/<name>.png`; returns the names written.
pub fn write_figures(dir: &std::path::Path, figures: &[Figure]) -> std::io::Result<Vec<String>> {
    use rayon::prelude::*;
    // the figures are independent: drawn in parallel (a sweep's overlays are its serial tail)
    let written: Vec<std::io::Result<[String; 2]>> = figures
        .par_iter()
        .map(|fig| {
            let svg = render_svg(fig).map_err(std::io::Error::other)?;
            let name = format!("{}.svg", fig.name);
            std::fs::write(dir.join(&name), svg)?;
            let png = format!("{}.png", fig.name);
            render_png(fig, &dir.join(&png)).map_err(std::io::Error::other)?;
            Ok([name, png])
        })
        .collect();
    let mut names = Vec::with_capacity(2 * figures.len());
    for pair in written {
        names.extend(pair?);
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn course_figures_share_their_cones_and_overlay_one_line_per_case() {
        let gate = |x: f64| ConeGate {
            x_start: x,
            x_end: x + 15.0,
            y_left: 1.0,
            y_right: -1.0,
        };
        let line = |label: &str, x0: f64| Line {
            label: label.into(),
            points: vec![(x0, 0.0), (x0 + 10.0, 0.5)],
            look: Look::default(),
        };
        // two runs whose courses start at different inertial x
        let run = |entry: f64| {
            in_course_coordinates(Figure {
                name: "trajectory".into(),
                title: "Trajectory".into(),
                xlabel: "x (m)".into(),
                ylabel: "y (m)".into(),
                lines: vec![line("CG", entry - 5.0), line("FL", entry - 4.0)],
                gates: vec![gate(entry)],
                footprints: Some(Footprints {
                    label: "footprint".into(),
                    corners: vec![[[entry + 1.0, 0.5]; 4]],
                    clearance_m: Some(entry / 100.0),
                }),
            })
        };
        let (slow, fast) = (run(60.0), run(90.0));
        assert_eq!(slow.gates, fast.gates);
        assert_eq!(slow.gates[0].x_start, 0.0);
        assert_eq!(slow.lines[0].points[0].0, -5.0);
        assert_eq!(slow.xlabel, "x from the track entry (m)");
        let outline = |f: &Figure| f.footprints.as_ref().unwrap().corners[0][0];
        assert_eq!(
            outline(&slow),
            [1.0, 0.5],
            "footprints in course coordinates too"
        );
        let merged = overlay(
            &[
                (0, ("40".into(), 0, vec![slow])),
                (1, ("60".into(), 1, vec![fast])),
            ],
            2,
        );
        let lines = &merged[0].lines;
        assert_eq!(lines.len(), 2, "the CG of each case only");
        assert_eq!(lines[1].label, "60");
        assert_eq!(
            lines[1].look,
            Look {
                case: Some((1, 2)),
                dash: 1
            }
        );
        assert_eq!(merged[0].title, "Trajectory: the CG of each case");
        let footprints = merged[0].footprints.as_ref().unwrap();
        assert_eq!(
            (footprints.label.as_str(), footprints.clearance_m),
            (
                "footprint of the worst case:\n40\nleast clearance 0.60 m",
                Some(0.6)
            ),
            "the least clearance is the worst case"
        );
    }

    #[test]
    fn the_worst_case_is_the_least_clearance_and_is_always_shown() {
        let course = |clearance_m: Option<f64>| Figure {
            name: "trajectory".into(),
            title: String::new(),
            xlabel: String::new(),
            ylabel: String::new(),
            lines: vec![Line {
                label: "CG".into(),
                points: vec![(0.0, 0.0)],
                look: Look::default(),
            }],
            gates: vec![ConeGate {
                x_start: 0.0,
                x_end: 1.0,
                y_left: 1.0,
                y_right: -1.0,
            }],
            footprints: Some(Footprints {
                label: String::new(),
                corners: Vec::new(),
                clearance_m,
            }),
        };
        let case = |i: usize, clearance_m| (i, (format!("{i}"), 0, vec![course(clearance_m)]));
        let mut cases: Vec<(usize, OverlaidCase)> =
            (0..200).map(|i| case(i, Some(1.0 + i as f64))).collect();
        cases[7] = case(7, Some(-0.25));
        assert_eq!(course_clearance(&cases[7].1.2), Some(-0.25));
        let merged = overlay(&cases, 200);
        let label = &merged[0].footprints.as_ref().unwrap().label;
        assert_eq!(
            label,
            "footprint of the worst case:\n7\ncrossed a cone line by 0.25 m"
        );
        let shown: Vec<&str> = merged[0].lines.iter().map(|l| l.label.as_str()).collect();
        assert_eq!(
            shown.len(),
            MAX_OVERLAID + 1,
            "the even spread and the worst"
        );
        assert!(shown.contains(&"7"), "{shown:?}");
        assert_eq!(merged[0].title, " (51 of 200 cases shown)");
        // a sweep passes only what it keeps: the spread and its worst case
        let spread = overlaid_spread(200);
        let kept: Vec<(usize, OverlaidCase)> = cases
            .iter()
            .filter(|(at, _)| spread.contains(at) || *at == 7)
            .cloned()
            .collect();
        assert_eq!(
            overlay(&kept, 200),
            merged,
            "the same figure from what a sweep keeps"
        );
        cases[150] = case(150, None);
        let worst = overlay(&cases, 200);
        assert!(
            worst[0]
                .footprints
                .as_ref()
                .unwrap()
                .label
                .contains("\n150\nnever reached a gate"),
            "never reaching a gate is worst"
        );
        assert_eq!(course_clearance(&[]), None);
    }

    #[test]
    fn an_overlay_of_many_cases_shows_an_even_spread_and_says_so() {
        let figure = || Figure {
            name: "roll".into(),
            title: "roll".into(),
            xlabel: String::new(),
            ylabel: String::new(),
            lines: vec![Line {
                label: String::new(),
                points: vec![(0.0, 1.0)],
                look: Look::default(),
            }],
            gates: Vec::new(),
            footprints: None,
        };
        let cases: Vec<(usize, OverlaidCase)> = (0..1000)
            .map(|i| (i, (format!("case {i}"), 0, vec![figure()])))
            .collect();
        let merged = overlay(&cases, 1000);
        assert_eq!(merged[0].lines.len(), MAX_OVERLAID);
        assert_eq!(merged[0].lines[0].label, "case 0");
        assert_eq!(merged[0].lines[MAX_OVERLAID - 1].label, "case 999");
        assert_eq!(merged[0].title, "roll (50 of 1000 cases shown)");
        let few = overlay(&cases[..3], 3);
        assert_eq!((few[0].lines.len(), few[0].title.as_str()), (3, "roll"));
    }
}

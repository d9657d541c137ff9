//! The page itself: `assets/report/report.html` with the styles, the data (as JSON that cannot
//! close its `<script>` element), uPlot and the inspector's script inlined.

use plotters::style::RGBColor;
use serde::Serialize;
use serde_json::Value;

use super::encode::{Blob, Blobs, Precision};
use super::{ColumnData, DiagramPicture, ReportInput, RunData};
use crate::blocks::ConeGate;
use crate::output::plot::{COURSE_MARGIN_M, Footprints, case_colour};

const TEMPLATE: &str = include_str!("../../../assets/report/report.html");
const STYLE: [&str; 2] = [
    include_str!("../../../assets/report/uPlot.min.css"),
    include_str!("../../../assets/report/report.css"),
];
const UPLOT: &str = include_str!("../../../assets/report/uPlot.iife.min.js");
const SCRIPT: &str = include_str!("../../../assets/report/report.js");

/// The most samples of a series the page keeps; a longer run is thinned to every k-th sample
/// (plus the last), which the page's summary states.
const MAX_SAMPLES: usize = 10_000;

/// What the page's script reads (`assets/report/report.js` documents the same shape).
#[derive(Serialize)]
struct Page<'a> {
    title: &'a str,
    diagram: &'a DiagramPicture,
    runs: Vec<PageRun<'a>>,
    sweep: Option<SweepTable>,
    blobs: Vec<Blob>,
    /// How far an x–y view of a course reaches before its first gate and past its last (m),
    /// as the SVG figures do.
    course_margin_m: (f64, f64),
}

#[derive(Serialize)]
struct PageRun<'a> {
    label: &'a str,
    summary: &'a Value,
    /// Samples recorded.
    samples: usize,
    /// Every `stride`-th sample is kept.
    stride: usize,
    /// The times' series.
    t: usize,
    columns: Vec<PageColumn<'a>>,
    figures: Vec<PageFigure<'a>>,
    /// The case's colour (`#rrggbb`, as in the SVG overlays) and dash pattern.
    colour: String,
    dash: u8,
}

#[derive(Serialize)]
struct PageColumn<'a> {
    name: &'a str,
    unit: &'a str,
    data: usize,
}

#[derive(Serialize)]
struct PageFigure<'a> {
    name: &'a str,
    title: &'a str,
    xlabel: &'a str,
    ylabel: &'a str,
    xy: bool,
    lines: Vec<PageLine<'a>>,
    gates: &'a [ConeGate],
    footprints: Option<&'a Footprints>,
}

#[derive(Serialize)]
struct PageLine<'a> {
    label: &'a str,
    x: usize,
    y: usize,
}

#[derive(Serialize)]
struct SweepTable {
    columns: Vec<String>,
    rows: Vec<Vec<String>>,
}

/// The page's HTML text: one self-contained file.
pub fn render_html(input: &ReportInput) -> String {
    let mut blobs = Blobs::default();
    let runs = input
        .runs
        .iter()
        .enumerate()
        .map(|(k, run)| page_run(run, (k, input.runs.len()), &mut blobs))
        .collect();
    let page = Page {
        title: &input.title,
        diagram: &input.diagram,
        runs,
        sweep: input.sweep.as_deref().map(sweep_table),
        blobs: blobs.into_list(),
        course_margin_m: COURSE_MARGIN_M,
    };
    let json = serde_json::to_string(&page)
        .unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() }).to_string());
    fill(TEMPLATE, |key| match key {
        "TITLE" => Some(html_escape(&input.title)),
        "STYLE" => Some(STYLE.concat()),
        "DATA" => Some(script_safe(&json)),
        "UPLOT" => Some(UPLOT.to_string()),
        "SCRIPT" => Some(SCRIPT.to_string()),
        _ => None,
    })
}

/// The page's data of run `case.0` of `case.1`.
fn page_run<'a>(run: &'a RunData, case: (usize, usize), blobs: &mut Blobs) -> PageRun<'a> {
    let every = stride(run.t.len());
    let columns = run
        .columns
        .iter()
        .map(|ColumnData { name, unit, values }| PageColumn {
            name,
            unit,
            data: blobs.add(&thin(values, every), Precision::Single),
        })
        .collect();
    let figures = run
        .figures
        .iter()
        .map(|f| {
            let x_precision = if f.xy {
                Precision::Single
            } else {
                Precision::Double
            };
            let lines = f
                .figure
                .lines
                .iter()
                .map(|line| {
                    let every = stride(line.points.len());
                    let (x, y): (Vec<f64>, Vec<f64>) = line.points.iter().copied().unzip();
                    PageLine {
                        label: &line.label,
                        x: blobs.add(&thin(&x, every), x_precision),
                        y: blobs.add(&thin(&y, every), Precision::Single),
                    }
                })
                .collect();
            PageFigure {
                name: &f.figure.name,
                title: &f.figure.title,
                xlabel: &f.figure.xlabel,
                ylabel: &f.figure.ylabel,
                xy: f.xy,
                lines,
                gates: &f.figure.gates,
                footprints: f.figure.footprints.as_ref(),
            }
        })
        .collect();
    PageRun {
        label: &run.label,
        summary: &run.summary,
        samples: run.t.len(),
        stride: every,
        t: blobs.add(&thin(&run.t, every), Precision::Double),
        columns,
        figures,
        colour: {
            let RGBColor(r, g, b) = case_colour(case.0, case.1);
            format!("#{r:02x}{g:02x}{b:02x}")
        },
        dash: run.dash,
    }
}

fn sweep_table(rows: &[indexmap::IndexMap<String, String>]) -> SweepTable {
    let mut columns: Vec<String> = Vec::new();
    for name in rows.iter().flat_map(|r| r.keys()) {
        if !columns.contains(name) {
            columns.push(name.clone());
        }
    }
    let rows = rows
        .iter()
        .map(|r| {
            columns
                .iter()
                .map(|c| r.get(c).cloned().unwrap_or_default())
                .collect()
        })
        .collect();
    SweepTable { columns, rows }
}

/// Keep every `stride`-th sample of a series of `len` samples.
fn stride(len: usize) -> usize {
    len.div_ceil(MAX_SAMPLES).max(1)
}

/// Every `stride`-th value, and the last.
fn thin(values: &[f64], stride: usize) -> Vec<f64> {
    let mut kept: Vec<f64> = values.iter().step_by(stride).copied().collect();
    if let Some(&last) = values.last()
        && !(values.len() - 1).is_multiple_of(stride)
    {
        kept.push(last);
    }
    kept
}

/// The template with each `{{KEY}}` replaced, in one pass (a replacement is not searched again).
fn fill(template: &str, value: impl Fn(&str) -> Option<String>) -> String {
    let mut out = String::with_capacity(template.len());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        let Some(len) = rest[start + 2..].find("}}") else {
            break;
        };
        let key = &rest[start + 2..start + 2 + len];
        out.push_str(&rest[..start]);
        match value(key) {
            Some(v) => out.push_str(&v),
            None => out.push_str(&rest[start..start + len + 4]),
        }
        rest = &rest[start + len + 4..];
    }
    out.push_str(rest);
    out
}

/// JSON that can sit inside `<script>`: `<`, `>` and `&` only occur in its strings, where the
/// `\u` escapes mean the same.
fn script_safe(json: &str) -> String {
    json.replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::plot::{Figure, Line};
    use crate::output::report::{PictureBlock, RunFigure};

    fn input(name: &str) -> ReportInput {
        let t: Vec<f64> = (0..25_001).map(|k| f64::from(k) * 1e-3).collect();
        ReportInput {
            title: format!("t {name}"),
            diagram: DiagramPicture {
                blocks: vec![PictureBlock {
                    path: name.into(),
                    block_type: "gain".into(),
                    family: "math".into(),
                    colour: "#dde6f5".into(),
                    inputs: vec!["in".into()],
                    outputs: vec!["out".into()],
                }],
                wires: Vec::new(),
                subsystems: Vec::new(),
            },
            runs: vec![RunData {
                label: name.into(),
                summary: serde_json::json!({ "status": "ok", "error": name }),
                columns: vec![ColumnData {
                    name: format!("{name}.out"),
                    unit: "m".into(),
                    values: t.iter().map(|t| t.sin()).collect(),
                }],
                figures: vec![RunFigure {
                    figure: Figure {
                        name: "xy".into(),
                        title: name.into(),
                        xlabel: "x (m)".into(),
                        ylabel: "y (m)".into(),
                        lines: vec![Line {
                            label: name.into(),
                            points: t.iter().map(|t| (t.cos(), t.sin())).collect(),
                            look: Default::default(),
                        }],
                        gates: Vec::new(),
                        footprints: None,
                    },
                    xy: true,
                }],
                t,
                dash: 0,
            }],
            sweep: Some(vec![indexmap::IndexMap::from([(
                "case".to_string(),
                name.to_string(),
            )])]),
        }
    }

    #[test]
    fn data_cannot_close_the_script_element() {
        let evil = "a</script><img src=x onerror=alert(1)>&{{SCRIPT}}";
        let html = render_html(&input(evil));
        assert_eq!(
            html.matches("</script>").count(),
            4,
            "only the page's own scripts close"
        );
        assert!(!html.contains("<img"));
        assert!(html.contains("<title>t a&lt;/script&gt;&lt;img"));
        // the marker inside the data is not expanded
        assert_eq!(html.matches(SCRIPT).count(), 1);
        let start = html.find("id=\"report-data\">").map(|i| i + 17);
        let data = start.and_then(|s| html[s..].find("</script>").map(|e| &html[s..s + e]));
        let page: Value = serde_json::from_str(data.unwrap_or("")).unwrap_or_default();
        assert_eq!(page["runs"][0]["columns"][0]["name"], format!("{evil}.out"));
    }

    #[test]
    fn the_assets_contain_no_script_end() {
        for asset in [UPLOT, SCRIPT, STYLE[0], STYLE[1]] {
            let lower = asset.to_ascii_lowercase();
            assert!(!lower.contains("</script") && !lower.contains("<!--"));
        }
    }

    #[test]
    fn long_runs_are_thinned_keeping_the_last_sample() {
        let html = render_html(&input("g"));
        let start = html.find("id=\"report-data\">").map_or(0, |i| i + 17);
        let end = html[start..].find("</script>").map_or(start, |e| start + e);
        let page: Value = serde_json::from_str(&html[start..end]).unwrap_or_default();
        let run = &page["runs"][0];
        assert_eq!(run["samples"], 25_001);
        assert_eq!(run["stride"], 3);
        let t = &page["blobs"][run["t"].as_u64().unwrap_or(0) as usize];
        // 8334 samples 0, 3, …, 24999 and the last, 25000: 8335 doubles
        assert_eq!(
            t["b"].as_str().map(str::len),
            Some((8335 * 8usize).div_ceil(3) * 4)
        );
    }

    #[test]
    fn fill_replaces_known_keys_once_and_keeps_the_rest() {
        let out = fill("a{{X}}b{{Y}}c{{", |k| {
            (k == "X").then(|| "{{Y}}".to_string())
        });
        assert_eq!(out, "a{{Y}}b{{Y}}c{{");
    }
}

//! Metrics: named results a diagram declares in its `metrics:` section, computed from the run
//! and written to `summary.json`. They are computed even under `--log none` (the engine records
//! the signals they read separately, at every step).
//!
//! ```yaml
//! metrics:
//!   roll_peak_deg: {signal: chassis.euler[0], reduce: max_abs, scale: "180/pi"}
//!   roll_settle_s: {signal: chassis.euler[0], reduce: settle_time, threshold: "rad(0.2)", from: t_steer_end}
//!   contact_loss_s:                       # a group: a map of metrics
//!     rr: {signal: corner_rr.tire.contact, reduce: time_below, threshold: 0.5}
//!   track: {report: track}                # the end-of-run report of a reporting block
//! ```
//!
//! Reductions ([`Reduce`]) work on the signal sampled at every major step; time-valued ones
//! treat each sample as holding until the next. `from`/`to` (s) restrict the window; `scale`
//! multiplies the result (unit conversions). Numbers may be expressions over the diagram's
//! top-level parameters.

use indexmap::IndexMap;
use serde_json::{Map, Value, json};

use crate::blocks::ParamValue;
use crate::diagram::{DiagramInfo, RawEntry};
use crate::error::{DiagramError, Loc, Result};
use crate::expr::Expr;
use crate::model::{Column, Model};
use crate::sim::Outcome;

/// How a metric reduces a time series to one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    /// Largest value.
    Max,
    /// Smallest value.
    Min,
    /// Largest absolute value.
    MaxAbs,
    /// Time of the largest absolute value (s).
    ArgMaxAbs,
    /// Root mean square over time.
    Rms,
    /// Time average.
    Mean,
    /// Value at the end of the window.
    Final,
    /// Integral over time (value·s).
    Integral,
    /// Total time the value is below `threshold` (s).
    TimeBelow,
    /// Total time the value is above `threshold` (s).
    TimeAbove,
    /// Time from `from` until |value| stays below `threshold` for good (s); null if it never
    /// settles within the run.
    SettleTime,
}

impl Reduce {
    const NAMES: &'static [&'static str] = &[
        "max",
        "min",
        "max_abs",
        "argmax_abs",
        "rms",
        "mean",
        "final",
        "integral",
        "time_below",
        "time_above",
        "settle_time",
    ];

    fn from_name(name: &str) -> Option<Self> {
        use Reduce::*;
        Some(match name {
            "max" => Max,
            "min" => Min,
            "max_abs" => MaxAbs,
            "argmax_abs" => ArgMaxAbs,
            "rms" => Rms,
            "mean" => Mean,
            "final" => Final,
            "integral" => Integral,
            "time_below" => TimeBelow,
            "time_above" => TimeAbove,
            "settle_time" => SettleTime,
            _ => return None,
        })
    }

    fn needs_threshold(self) -> bool {
        matches!(
            self,
            Reduce::TimeBelow | Reduce::TimeAbove | Reduce::SettleTime
        )
    }
}

/// One metric leaf.
#[derive(Debug, Clone)]
enum Metric {
    Signal {
        column: Column,
        reduce: Reduce,
        threshold: f64,
        from: f64,
        to: f64,
        scale: f64,
    },
    Report {
        block: usize,
    },
}

#[derive(Debug, Clone)]
enum Node {
    Leaf(Metric),
    Group(IndexMap<String, Node>),
}

/// The metrics of a diagram, checked against its model, ready to evaluate after a run.
#[derive(Debug, Clone, Default)]
pub struct MetricSet {
    nodes: IndexMap<String, Node>,
    /// The signal columns the metrics read (record these at every step, see
    /// [`crate::sim::Recording::probes`]).
    pub probes: Vec<Column>,
}

impl MetricSet {
    /// Parses and checks the `metrics:` section against the compiled model.
    pub fn new(info: &DiagramInfo, model: &Model) -> Result<Self> {
        let mut set = MetricSet::default();
        for (name, entry) in &info.metrics {
            let node = set.parse_node(name, &entry.value, entry, info, model)?;
            set.nodes.insert(name.clone(), node);
        }
        Ok(set)
    }

    fn parse_node(
        &mut self,
        name: &str,
        value: &ParamValue,
        entry: &RawEntry,
        info: &DiagramInfo,
        model: &Model,
    ) -> Result<Node> {
        let loc = entry.loc.as_ref();
        let ParamValue::Map(map) = value else {
            return Err(DiagramError::at(
                loc,
                format!(
                    "metric `{name}` must be a map (`{{signal: …, reduce: …}}`, `{{report: block}}`, or a group of metrics)"
                ),
            ));
        };
        if map.contains_key("signal") || map.contains_key("report") {
            return self.parse_leaf(name, map, loc, info, model).map(Node::Leaf);
        }
        let mut group = IndexMap::new();
        for (key, child) in map {
            let child_name = format!("{name}.{key}");
            group.insert(
                key.clone(),
                self.parse_node(&child_name, child, entry, info, model)?,
            );
        }
        Ok(Node::Group(group))
    }

    fn parse_leaf(
        &mut self,
        name: &str,
        map: &IndexMap<String, ParamValue>,
        loc: Option<&Loc>,
        info: &DiagramInfo,
        model: &Model,
    ) -> Result<Metric> {
        let err = |m: String| DiagramError::at(loc, format!("metric `{name}`: {m}"));
        const KEYS: &[&str] = &[
            "signal",
            "reduce",
            "threshold",
            "from",
            "to",
            "scale",
            "report",
            "doc",
            "unit",
        ];
        if let Some(k) = map.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(err(format!(
                "unknown key `{k}`{}; keys: {}",
                crate::suggest::did_you_mean(k, KEYS.iter().copied()),
                KEYS.join(", ")
            )));
        }
        if let Some(report) = map.get("report") {
            let path = report
                .as_text()
                .ok_or_else(|| err("`report` names a block".into()))?;
            let block = model
                .blocks
                .iter()
                .position(|b| b.path == path)
                .ok_or_else(|| err(format!("no block `{path}`")))?;
            if !model.blocks[block].block().reports() {
                return Err(err(format!(
                    "block `{path}` (type `{}`) makes no report",
                    model.blocks[block].type_name
                )));
            }
            return Ok(Metric::Report { block });
        }
        let signal = map
            .get("signal")
            .and_then(ParamValue::as_text)
            .ok_or_else(|| {
                err("`signal` must name one signal element, e.g. `chassis.euler[0]`".into())
            })?;
        let columns = model.columns(signal).map_err(err)?;
        let [column] = columns.as_slice() else {
            return Err(err(format!(
                "`{signal}` has {} elements; pick one with `[i]`",
                columns.len()
            )));
        };
        let reduce_name = map
            .get("reduce")
            .and_then(ParamValue::as_text)
            .ok_or_else(|| {
                err(format!(
                    "`reduce` is required: one of {}",
                    Reduce::NAMES.join(", ")
                ))
            })?;
        let reduce = Reduce::from_name(reduce_name).ok_or_else(|| {
            err(format!(
                "unknown reduction `{reduce_name}`{}; choose one of {}",
                crate::suggest::did_you_mean(reduce_name, Reduce::NAMES.iter().copied()),
                Reduce::NAMES.join(", ")
            ))
        })?;
        let number = |key: &str, default: f64| -> Result<f64> {
            match map.get(key) {
                None => Ok(default),
                Some(ParamValue::Number(x)) => Ok(*x),
                Some(ParamValue::Text(src)) => {
                    let names: Vec<&str> = info.parameters.keys().map(String::as_str).collect();
                    let values: Vec<f64> = info.parameters.values().copied().collect();
                    Expr::evaluate(src, &names, &values).map_err(|e| err(format!("`{key}`: {e}")))
                }
                Some(other) => Err(err(format!(
                    "`{key}` must be a number, found {}",
                    other.shape()
                ))),
            }
        };
        if reduce.needs_threshold() && !map.contains_key("threshold") {
            return Err(err(format!("`{reduce_name}` needs a `threshold`")));
        }
        if !self.probes.contains(column) {
            self.probes.push(column.clone());
        }
        Ok(Metric::Signal {
            column: column.clone(),
            reduce,
            threshold: number("threshold", 0.0)?,
            from: number("from", f64::NEG_INFINITY)?,
            to: number("to", f64::INFINITY)?,
            scale: number("scale", 1.0)?,
        })
    }

    /// The metrics of a finished (or stopped) run, as JSON.
    pub fn evaluate(&self, outcome: &Outcome, model: &Model) -> Value {
        let mut out = Map::new();
        for (name, node) in &self.nodes {
            out.insert(name.clone(), self.eval_node(node, outcome, model));
        }
        Value::Object(out)
    }

    fn eval_node(&self, node: &Node, outcome: &Outcome, model: &Model) -> Value {
        match node {
            Node::Group(children) => Value::Object(
                children
                    .iter()
                    .map(|(k, n)| (k.clone(), self.eval_node(n, outcome, model)))
                    .collect(),
            ),
            Node::Leaf(Metric::Report { block }) => outcome
                .histories
                .iter()
                .find(|(b, _)| b == block)
                .and_then(|(_, h)| model.blocks[*block].block().report(h))
                .unwrap_or(Value::Null),
            Node::Leaf(Metric::Signal {
                column,
                reduce,
                threshold,
                from,
                to,
                scale,
            }) => {
                let Some(values) = outcome.probes.series_of(column.index) else {
                    return Value::Null;
                };
                let values: Vec<f64> = values.collect();
                let t = &outcome.probes.t;
                match reduce_series(t, &values, *reduce, *threshold, *from, *to) {
                    Some(v) => json!(v * scale),
                    None => Value::Null,
                }
            }
        }
    }
}

/// Reduces the samples `(t[k], v[k])` inside `[from, to]`, `t` nondecreasing (a run's
/// recorded times: the window is one stretch of samples); `None` when the window is empty or
/// (for `settle_time`) the signal never settles.
pub fn reduce_series(
    t: &[f64],
    v: &[f64],
    reduce: Reduce,
    threshold: f64,
    from: f64,
    to: f64,
) -> Option<f64> {
    let n = t.len().min(v.len());
    let inside = |k: &f64| *k >= from && *k <= to;
    let first = t[..n].iter().position(inside)?;
    let last = t[..n].iter().rposition(inside)?;
    let (tw, vw) = (&t[first..=last], &v[first..=last]);
    // the time each sample holds: until the next sample (the last one holds for nothing)
    let hold = |k: usize| if k < last { t[k + 1] - t[k] } else { 0.0 };
    let span = t[last] - t[first];
    // `+ 0.0` turns an empty sum's −0.0 into 0.0
    Some(
        0.0 + match reduce {
            Reduce::Max => vw.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Reduce::Min => vw.iter().copied().fold(f64::INFINITY, f64::min),
            Reduce::MaxAbs => vw.iter().map(|x| x.abs()).fold(0.0, f64::max),
            Reduce::ArgMaxAbs => {
                let k = (first..=last).max_by(|a, b| v[*a].abs().total_cmp(&v[*b].abs()))?;
                t[k]
            }
            Reduce::Final => v[last],
            Reduce::Integral => trapezoid(tw, vw, |x| x),
            Reduce::Mean if span > 0.0 => trapezoid(tw, vw, |x| x) / span,
            Reduce::Mean => v[first],
            Reduce::Rms if span > 0.0 => (trapezoid(tw, vw, |x| x * x) / span).sqrt(),
            Reduce::Rms => v[first].abs(),
            Reduce::TimeBelow => (first..=last).filter(|&k| v[k] < threshold).map(hold).sum(),
            Reduce::TimeAbove => (first..=last).filter(|&k| v[k] > threshold).map(hold).sum(),
            Reduce::SettleTime => {
                if v[last].abs() >= threshold {
                    return None;
                }
                let start = if from.is_finite() { from } else { t[first] };
                match (first..=last).rev().find(|&k| v[k].abs() >= threshold) {
                    Some(k) => t[k + 1] - start,
                    None => 0.0,
                }
            }
        },
    )
}

/// The trapezoidal integral of `f` of the samples `v` at the times `t`.
fn trapezoid(t: &[f64], v: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    t.windows(2)
        .zip(v.windows(2))
        .map(|(t, v)| 0.5 * (f(v[0]) + f(v[1])) * (t[1] - t[0]))
        .sum()
}

/// Every leaf of nested metrics with its dotted name (`track.passed`, `contact_loss_s.rr`);
/// lists (geometry) are left out.
pub fn for_each_leaf(
    prefix: &str,
    value: &serde_json::Value,
    f: &mut impl FnMut(String, &serde_json::Value),
) {
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                for_each_leaf(&name, v, f);
            }
        }
        serde_json::Value::Array(_) => {}
        leaf => f(prefix.to_string(), leaf),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series() -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|&t| if t < 0.45 { -2.0 + t } else { 0.05 })
            .collect();
        (t, v)
    }

    #[test]
    fn reductions_by_hand() {
        let (t, v) = series();
        let r = |reduce, th| {
            reduce_series(&t, &v, reduce, th, f64::NEG_INFINITY, f64::INFINITY).unwrap()
        };
        assert_eq!(r(Reduce::Min, 0.0), -2.0);
        assert_eq!(r(Reduce::MaxAbs, 0.0), 2.0);
        assert_eq!(r(Reduce::ArgMaxAbs, 0.0), 0.0);
        assert_eq!(r(Reduce::Final, 0.0), 0.05);
        // samples at 0.0..0.4 (five of them) are below zero, each holding 0.1 s
        assert!((r(Reduce::TimeBelow, 0.0) - 0.5).abs() < 1e-12);
        // |v| ≥ 0.1 last at t = 0.4, so it settles at 0.5
        assert!((r(Reduce::SettleTime, 0.1) - 0.5).abs() < 1e-12);
        let windowed = reduce_series(&t, &v, Reduce::Max, 0.0, 0.0, 0.25).unwrap();
        assert!((windowed - (-1.8)).abs() < 1e-12);
    }

    #[test]
    fn rms_of_a_constant_is_its_magnitude_and_unsettled_is_none() {
        let t = [0.0, 1.0, 2.0];
        let v = [-3.0, -3.0, -3.0];
        let rms =
            reduce_series(&t, &v, Reduce::Rms, 0.0, f64::NEG_INFINITY, f64::INFINITY).unwrap();
        assert!((rms - 3.0).abs() < 1e-12);
        assert!(reduce_series(&t, &v, Reduce::SettleTime, 1.0, 0.0, f64::INFINITY).is_none());
        assert!(reduce_series(&t, &v, Reduce::Max, 0.0, 5.0, 6.0).is_none());
    }
}

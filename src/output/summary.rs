//! `summary.json`: how the run went, its settings, the final values of the logged signals and
//! the diagram's metrics.

use indexmap::IndexMap;
use serde::Serialize;
use serde_json::Value;

use crate::diagram::DiagramInfo;
use crate::sim::Outcome;

/// Where and why a failed run stopped.
#[derive(Debug, Clone, Serialize)]
pub struct FailureInfo {
    /// Block path.
    pub block: String,
    /// Block type.
    pub block_type: String,
    /// The signal or state that went bad.
    pub signal: Option<String>,
    /// Time of the fault (s).
    pub t: f64,
}

/// The content of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// `ok`, `failed`, `interrupted` or `stopped`.
    pub status: &'static str,
    /// The reason, when not ok.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The `stop` block's message, when one ended the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The failure's block, signal and time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<FailureInfo>,
    /// Diagram name.
    pub diagram: String,
    /// Diagram file.
    pub file: String,
    /// Solver method.
    pub solver: &'static str,
    /// Step (s).
    pub dt: f64,
    /// Start time (s).
    pub t0: f64,
    /// End time asked for (s).
    pub t_end: f64,
    /// Steps completed.
    pub steps: u64,
    /// Time reached (s).
    pub t_reached: f64,
    /// Seconds in the simulation loop (recording into memory included).
    pub wall_s: f64,
    /// Seconds spent writing the output files.
    pub write_s: f64,
    /// Top-level parameter values used.
    pub parameters: IndexMap<String, f64>,
    /// Variant choices made (block path → choice).
    pub variants: IndexMap<String, String>,
    /// Last recorded value of each logged column.
    #[serde(rename = "final")]
    pub final_values: IndexMap<String, f64>,
    /// The diagram's metrics.
    pub metrics: Value,
    /// The blocksim version that wrote this.
    pub blocksim_version: &'static str,
    /// The solver's work.
    pub stats: crate::solver::Stats,
    /// The located events: zero crossings, resets, stops.
    pub events: Vec<crate::events::EventRecord>,
    /// The accelerated mode, when asked for: `{"compiled": report}` or `{"interpreted":
    /// reason}`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accelerate: Option<Value>,
    /// The sweep case (`index` and every setting in full), when the run is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub case: Option<Value>,
}

impl Summary {
    /// The summary of a run.
    pub fn new(info: &DiagramInfo, outcome: &Outcome, metrics: Value) -> Self {
        let log = &outcome.log;
        let final_values = match log.len() {
            0 => IndexMap::new(),
            n => log
                .columns
                .iter()
                .zip(log.row(n - 1))
                .map(|(c, v)| (c.name.clone(), *v))
                .collect(),
        };
        let s = &info.solver;
        Self {
            status: outcome.status.as_str(),
            error: match (&outcome.failure, outcome.status) {
                (Some(f), _) => Some(f.to_string()),
                (None, crate::sim::Status::Interrupted) => Some(format!(
                    "interrupted at t = {} s",
                    crate::commands::run::seconds(outcome.t_reached)
                )),
                _ => None,
            },
            message: outcome.stop_message.clone(),
            failure: outcome.failure.as_ref().map(|f| FailureInfo {
                block: f.block.clone(),
                block_type: f.block_type.clone(),
                signal: f.signal.clone(),
                t: f.t,
            }),
            diagram: info.name.clone(),
            file: info.path.display().to_string(),
            solver: s.method.name(),
            dt: s.dt,
            t0: s.t0,
            t_end: s.t_end,
            steps: outcome.steps,
            t_reached: outcome.t_reached,
            wall_s: outcome.wall_s,
            write_s: 0.0,
            parameters: info.parameters.clone(),
            variants: info.variants.iter().cloned().collect(),
            final_values,
            metrics,
            blocksim_version: env!("CARGO_PKG_VERSION"),
            stats: outcome.stats,
            events: outcome.events.clone(),
            accelerate: info.acceleration.as_ref().map(|a| match a {
                Ok(report) => serde_json::json!({ "compiled": report }),
                Err(reason) => serde_json::json!({ "interpreted": reason }),
            }),
            case: None,
        }
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("{{\"status\": \"failed\", \"error\": \"{e}\"}}"))
    }
}

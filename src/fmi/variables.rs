//! The variables an FMU of a diagram exposes, numbered by value reference: the top-level
//! parameters, the interface's inputs and outputs element by element, and every logged signal
//! as a local. Export and the FMU's own library build the table with the same function from the
//! same diagram, so their value references agree.

use crate::commands::run::log_columns;
use crate::diagram::{DiagramInfo, Direction};
use crate::error::DiagramError;
use crate::model::Model;

/// What an FMU variable is, in FMI's terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// The independent variable, time.
    Independent,
    /// A top-level parameter: set before initialisation.
    Parameter,
    /// An element of a top-level input.
    Input,
    /// An element of a top-level output.
    Output,
    /// A logged signal.
    Local,
}

impl Causality {
    /// The `causality` attribute.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Independent => "independent",
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// Where a variable's value lives in a running diagram.
#[derive(Debug, Clone, PartialEq)]
pub enum Place {
    /// The run's time.
    Time,
    /// The top-level parameter of this name (an override of the next build).
    Parameter(String),
    /// Discrete state `index` of the model: an element of an input's `inport`.
    Discrete(usize),
    /// Column `index` of the signal buffer.
    Signal(usize),
}

/// One scalar variable of the FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name (`road`, `wheel.z`, `chassis.euler[0]`).
    pub name: String,
    /// Its value reference (its index in the table).
    pub vr: u32,
    /// What it is.
    pub causality: Causality,
    /// Where its value lives.
    pub place: Place,
    /// SI unit, or `-`.
    pub unit: String,
    /// Free text.
    pub description: String,
    /// Its start value: a parameter's value or an input's default.
    pub start: Option<f64>,
}

/// The variables of `model` built from `info`, in value-reference order.
pub fn variables(model: &Model, info: &DiagramInfo) -> Result<Vec<Variable>, DiagramError> {
    let mut table: Vec<Variable> = Vec::new();
    let mut push = |name: String, causality, place, unit: &str, description: &str, start| {
        let vr = table.len() as u32;
        table.push(Variable {
            name,
            vr,
            causality,
            place,
            unit: unit.to_string(),
            description: description.to_string(),
            start,
        });
    };
    push(
        "time".into(),
        Causality::Independent,
        Place::Time,
        "s",
        "simulation time",
        None,
    );
    for (name, value) in &info.parameters {
        let place = Place::Parameter(name.clone());
        let note = info.parameter_notes.get(name);
        let unit = note.and_then(|n| n.unit.as_deref()).unwrap_or("-");
        let doc = note.and_then(|n| n.doc.as_deref()).unwrap_or("");
        push(
            name.clone(),
            Causality::Parameter,
            place,
            unit,
            doc,
            Some(*value),
        );
    }
    for port in &info.interface {
        let element = |k: usize| {
            if port.width == 1 {
                port.name.clone()
            } else {
                format!("{}[{k}]", port.name)
            }
        };
        match port.direction {
            Direction::Input => {
                let block = model
                    .blocks
                    .iter()
                    .find(|b| b.path == port.name)
                    .expect("every top-level input has its inport");
                for (k, xd) in block.xd.clone().enumerate() {
                    let start = Some(port.default[k]);
                    let place = Place::Discrete(xd);
                    push(
                        element(k),
                        Causality::Input,
                        place,
                        &port.unit,
                        &port.doc,
                        start,
                    );
                }
            }
            Direction::Output => {
                let columns = model
                    .columns(&port.signal)
                    .map_err(|m| DiagramError::general(format!("output `{}`: {m}", port.name)))?;
                for (k, c) in columns.iter().enumerate() {
                    let place = Place::Signal(c.index);
                    push(
                        element(k),
                        Causality::Output,
                        place,
                        &port.unit,
                        &port.doc,
                        None,
                    );
                }
            }
        }
    }
    for column in log_columns(model, info, &[])? {
        let unit = model
            .signals
            .iter()
            .find(|s| s.slot.range().contains(&column.index))
            .map_or("-", |s| s.unit);
        let place = Place::Signal(column.index);
        push(column.name, Causality::Local, place, unit, "", None);
    }
    let mut names: Vec<&str> = table.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    if let Some(pair) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(DiagramError::general(format!(
            "two FMU variables would be named `{}` (a parameter, an input, an output or a logged signal): rename one",
            pair[0]
        )));
    }
    Ok(table)
}

//! `modelDescription.xml` for FMI 2.0 and FMI 3.0 co-simulation.

use std::fmt::Write;

use super::variables::{Causality, Variable};

/// Which FMI standard an FMU follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0.
    Two,
    /// FMI 3.0.
    Three,
}

impl FmiVersion {
    /// The version from `--fmi 2|3`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "2" | "2.0" => Ok(Self::Two),
            "3" | "3.0" => Ok(Self::Three),
            other => Err(format!("--fmi {other}: the FMI version is 2 or 3")),
        }
    }

    /// The folder of the x86_64 Linux binary inside the FMU.
    pub fn platform_folder(self) -> &'static str {
        match self {
            Self::Two => "linux64",
            Self::Three => "x86_64-linux",
        }
    }
}

/// What the description says besides the variables.
#[derive(Debug, Clone)]
pub struct Header {
    /// The model's name (the diagram's `name:`).
    pub model_name: String,
    /// The binary's name without extension, and the FMU's.
    pub model_identifier: String,
    /// The diagram's description.
    pub description: String,
    /// FMI 2's `guid` and FMI 3's `instantiationToken`.
    pub token: String,
    /// The default experiment: start, stop and communication step (s).
    pub experiment: (f64, f64, f64),
}

/// Text with XML's five special characters escaped, for attribute values.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A number as XML Schema's `xs:double`: Rust's shortest round-trip form.
fn number(v: f64) -> String {
    format!("{v:?}")
}

/// The variable's attributes shared by both versions (`causality`, `variability`, `initial`).
fn roles(v: &Variable) -> String {
    let (variability, initial) = match v.causality {
        Causality::Independent => ("continuous", None),
        Causality::Parameter => ("fixed", Some("exact")),
        Causality::Input => ("continuous", None),
        Causality::Output | Causality::Local => ("continuous", Some("calculated")),
    };
    let mut out = format!(
        r#"causality="{}" variability="{variability}""#,
        v.causality.as_str()
    );
    if let Some(initial) = initial {
        write!(out, r#" initial="{initial}""#).expect("write to a String");
    }
    out
}

/// The units the variables name, each once, in first-use order.
fn units(variables: &[Variable]) -> Vec<&str> {
    let mut units: Vec<&str> = Vec::new();
    for v in variables {
        if v.unit != "-" && !v.unit.is_empty() && !units.contains(&v.unit.as_str()) {
            units.push(&v.unit);
        }
    }
    units
}

/// The unit and description attributes, where there are any.
fn unit_and_description(v: &Variable) -> (String, String) {
    let unit = if v.unit == "-" || v.unit.is_empty() {
        String::new()
    } else {
        format!(r#" unit="{}""#, escape(&v.unit))
    };
    let description = if v.description.is_empty() {
        String::new()
    } else {
        format!(r#" description="{}""#, escape(&v.description))
    };
    (unit, description)
}

/// The whole `modelDescription.xml`.
pub fn model_description(version: FmiVersion, header: &Header, variables: &[Variable]) -> String {
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let h = header;
    let generation = format!("blocksim {}", env!("CARGO_PKG_VERSION"));
    let (start, stop, step) = h.experiment;
    let w = &mut xml;
    let line = |w: &mut String, text: String| {
        w.push_str(&text);
        w.push('\n');
    };
    match version {
        FmiVersion::Two => line(
            w,
            format!(
                r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="{generation}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
                escape(&h.model_name),
                escape(&h.token),
                escape(&h.description)
            ),
        ),
        FmiVersion::Three => line(
            w,
            format!(
                r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" generationTool="{generation}" variableNamingConvention="flat">"#,
                escape(&h.model_name),
                escape(&h.token),
                escape(&h.description)
            ),
        ),
    }
    let memory = match version {
        FmiVersion::Two => r#" canNotUseMemoryManagementFunctions="true""#,
        FmiVersion::Three => "",
    };
    line(
        w,
        format!(
            r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true"{memory}/>"#,
            escape(&h.model_identifier)
        ),
    );
    let units = units(variables);
    if !units.is_empty() {
        line(w, "  <UnitDefinitions>".into());
        for unit in units {
            line(w, format!(r#"    <Unit name="{}"/>"#, escape(unit)));
        }
        line(w, "  </UnitDefinitions>".into());
    }
    line(
        w,
        format!(
            r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
            number(start),
            number(stop),
            number(step)
        ),
    );
    line(w, "  <ModelVariables>".into());
    for v in variables {
        let (unit, description) = unit_and_description(v);
        let start = v
            .start
            .map(|s| format!(r#" start="{}""#, number(s)))
            .unwrap_or_default();
        let name = escape(&v.name);
        let roles = roles(v);
        match version {
            FmiVersion::Two => line(
                w,
                format!(
                    r#"    <ScalarVariable name="{name}" valueReference="{}"{description} {roles}><Real{start}{unit}/></ScalarVariable>"#,
                    v.vr
                ),
            ),
            FmiVersion::Three => line(
                w,
                format!(
                    r#"    <Float64 name="{name}" valueReference="{}"{description} {roles}{start}{unit}/>"#,
                    v.vr
                ),
            ),
        }
    }
    line(w, "  </ModelVariables>".into());
    line(w, "  <ModelStructure>".into());
    let outputs: Vec<&Variable> = variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    match version {
        // FMI 2 names variables by their 1-based place in ModelVariables (= vr + 1 here)
        FmiVersion::Two => {
            if !outputs.is_empty() {
                line(w, "    <Outputs>".into());
                for v in &outputs {
                    line(w, format!(r#"      <Unknown index="{}"/>"#, v.vr + 1));
                }
                line(w, "    </Outputs>".into());
                line(w, "    <InitialUnknowns>".into());
                for v in &outputs {
                    line(w, format!(r#"      <Unknown index="{}"/>"#, v.vr + 1));
                }
                line(w, "    </InitialUnknowns>".into());
            }
        }
        FmiVersion::Three => {
            for v in &outputs {
                line(w, format!(r#"    <Output valueReference="{}"/>"#, v.vr));
            }
            for v in &outputs {
                line(
                    w,
                    format!(r#"    <InitialUnknown valueReference="{}"/>"#, v.vr),
                );
            }
        }
    }
    line(w, "  </ModelStructure>".into());
    line(w, "</fmiModelDescription>".into());
    xml
}

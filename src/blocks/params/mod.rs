//! Block parameters: what a block type declares (name, kind, unit, default, description, as the
//! Modelica Standard Library does for every parameter) and the evaluated values a block is
//! built from.

use indexmap::IndexMap;

pub mod tree;
pub mod typed;

/// The most ports or elements one block may have (counted before anything is allocated):
/// a block with more is almost surely a typing error, and a real model that needs more splits
/// the signal over several blocks (`mux`).
pub const MAX_COUNT: usize = 10_000;

/// The message for a count over [`MAX_COUNT`].
pub fn too_many(name: &str, n: f64) -> String {
    format!(
        "`{name}` is {n}, more than the limit of {MAX_COUNT} ports or elements per block; split the signal over several blocks (joined with `mux`)"
    )
}
/// The shape of value a parameter accepts. Numbers may be given as expressions over the
/// diagram's parameters (`"1/m"`) wherever a number is expected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamKind {
    /// A real number.
    Number,
    /// A whole number (counts, indices, widths).
    Integer,
    /// `true` or `false`.
    Bool,
    /// Free text, taken literally.
    Text,
    /// One of the listed words.
    Choice(&'static [&'static str]),
    /// A list of numbers (a single number is a list of one).
    Vector,
    /// A list of rows of equal length (a number is 1×1, a flat list is one row).
    Matrix,
    /// Nested lists and maps (fuzzy rule tables and the like), read by the block into a typed
    /// structure: a number there may be an expression over the diagram's parameters exactly
    /// where the structure expects a number; text elsewhere stays text.
    Tree,
    /// A list of names (a single name is a list of one), taken literally: never evaluated,
    /// never replaced by a diagram parameter's value.
    Names,
    /// A formula or a list of them (a number is a constant formula), compiled by the block,
    /// which binds the diagram's parameters in its scope as variables of the formula (never by
    /// rewriting its text); a parameter named like an input of the same block is a clash.
    Formulas,
    /// A data file's path, relative to the diagram that names it; the resolver checks that it
    /// exists within the project and hands the block its canonical path.
    File,
}

impl ParamKind {
    /// A short description of the kind, for error messages and the catalogue.
    pub fn describe(&self) -> String {
        match self {
            ParamKind::Number => "number or expression".into(),
            ParamKind::Integer => "whole number".into(),
            ParamKind::Bool => "true or false".into(),
            ParamKind::Text => "text".into(),
            ParamKind::Choice(words) => format!("one of {}", words.join(", ")),
            ParamKind::Vector => "list of numbers".into(),
            ParamKind::Matrix => "matrix (list of rows)".into(),
            ParamKind::Tree => "nested lists/maps".into(),
            ParamKind::Names => "list of names".into(),
            ParamKind::Formulas => "expression or list of expressions".into(),
            ParamKind::File => "file path, relative to the diagram".into(),
        }
    }
}

/// A parameter's default, written as YAML text (`"0.0"`, `"[1, 0]"`, `"prod"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamDefault {
    /// The parameter must be given; `example` is a valid value, used by the catalogue.
    Required {
        /// A valid value as YAML text.
        example: &'static str,
    },
    /// Omitted, the parameter takes this value.
    Value(&'static str),
    /// Omitted, the parameter is absent and the block decides (an optional input layout).
    Absent,
}

/// One parameter a block type declares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Name as written under `params:`.
    pub name: &'static str,
    /// Accepted shape.
    pub kind: ParamKind,
    /// SI unit (`"1"` for dimensionless, `""` for non-numeric).
    pub unit: &'static str,
    /// Default or example.
    pub default: ParamDefault,
    /// One line: what it is and, for the vehicle blocks, its source (\[P\] paper, \[S\] cited
    /// source, \[A\] assumption).
    pub doc: &'static str,
}

impl ParamSpec {
    /// A parameter of the given kind that must be given; `example` shows a valid value.
    pub const fn required(
        name: &'static str,
        kind: ParamKind,
        unit: &'static str,
        example: &'static str,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            kind,
            unit,
            default: ParamDefault::Required { example },
            doc,
        }
    }

    /// A parameter with a default value (YAML text).
    pub const fn with_default(
        name: &'static str,
        kind: ParamKind,
        unit: &'static str,
        default: &'static str,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            kind,
            unit,
            default: ParamDefault::Value(default),
            doc,
        }
    }

    /// A number parameter with a default value.
    pub const fn number(
        name: &'static str,
        unit: &'static str,
        default: &'static str,
        doc: &'static str,
    ) -> Self {
        Self::with_default(name, ParamKind::Number, unit, default, doc)
    }

    /// A parameter that may be left out altogether.
    pub const fn optional(
        name: &'static str,
        kind: ParamKind,
        unit: &'static str,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            kind,
            unit,
            default: ParamDefault::Absent,
            doc,
        }
    }
}

/// An evaluated parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A number (expressions are already evaluated).
    Number(f64),
    /// `true`/`false`.
    Bool(bool),
    /// Text.
    Text(String),
    /// A list.
    List(Vec<ParamValue>),
    /// A map, in file order.
    Map(IndexMap<String, ParamValue>),
}

/// Whether two maps of values are the same to the bit (the sign of a zero counts) and in the
/// same order.
fn same_entries(a: &IndexMap<String, ParamValue>, b: &IndexMap<String, ParamValue>) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|((k, x), (j, y))| k == j && x.identical(y))
}

impl ParamValue {
    /// Whether `self` and `other` are the same to the bit (the sign of a zero, a NaN's
    /// payload) and, in maps, in the same order.
    pub fn identical(&self, other: &ParamValue) -> bool {
        match (self, other) {
            (ParamValue::Number(x), ParamValue::Number(y)) => x.to_bits() == y.to_bits(),
            (ParamValue::Bool(x), ParamValue::Bool(y)) => x == y,
            (ParamValue::Text(x), ParamValue::Text(y)) => x == y,
            (ParamValue::List(x), ParamValue::List(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(a, b)| a.identical(b))
            }
            (ParamValue::Map(x), ParamValue::Map(y)) => same_entries(x, y),
            _ => false,
        }
    }

    /// A short name of the value's shape, for messages.
    pub fn shape(&self) -> &'static str {
        match self {
            ParamValue::Number(_) => "a number",
            ParamValue::Bool(_) => "a boolean",
            ParamValue::Text(_) => "text",
            ParamValue::List(_) => "a list",
            ParamValue::Map(_) => "a map",
        }
    }

    /// The number, if this is one.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            ParamValue::Number(x) => Some(*x),
            _ => None,
        }
    }

    /// The text, if this is text.
    pub fn as_text(&self) -> Option<&str> {
        match self {
            ParamValue::Text(s) => Some(s),
            _ => None,
        }
    }
}

/// A block's refusal of its parameters, naming the parameter when one is to blame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct BuildError {
    /// The parameter at fault, if any (the error then points at its value in the file).
    pub param: Option<String>,
    /// What is wrong and what would be right.
    pub message: String,
}

impl BuildError {
    /// An error about parameter `param`.
    pub fn param(param: &str, message: impl Into<String>) -> Self {
        Self {
            param: Some(param.to_string()),
            message: message.into(),
        }
    }

    /// An error about the block as a whole.
    pub fn block(message: impl Into<String>) -> Self {
        Self {
            param: None,
            message: message.into(),
        }
    }
}

/// The evaluated parameters of one block instance, defaults filled in; kinds were checked
/// against the block type's [`ParamSpec`]s when the diagram was resolved.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params {
    /// Shared by the runs of a sweep that build the block alike.
    values: std::sync::Arc<IndexMap<String, ParamValue>>,
    /// The diagram parameters in the block's scope: the variables its formulas
    /// ([`ParamKind::Formulas`]) and the numbers inside its tables ([`ParamKind::Tree`]) may read.
    scope: std::sync::Arc<IndexMap<String, f64>>,
}

impl Params {
    /// Parameters from name–value pairs.
    pub fn new(values: IndexMap<String, ParamValue>) -> Self {
        Self {
            values: values.into(),
            scope: Default::default(),
        }
    }

    /// Parameters from literal pairs, for tests and for building blocks in code.
    pub fn from_pairs<'a>(pairs: impl IntoIterator<Item = (&'a str, ParamValue)>) -> Self {
        Self::new(pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
    }

    /// The same parameters with `scope` as the diagram parameters the block may read (shared
    /// by the blocks of one file instance).
    pub fn with_scope(self, scope: impl Into<std::sync::Arc<IndexMap<String, f64>>>) -> Self {
        Self {
            scope: scope.into(),
            ..self
        }
    }

    /// The diagram parameters in the block's scope, by name.
    pub fn scope(&self) -> &IndexMap<String, f64> {
        &self.scope
    }

    /// The raw value, if present.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name)
    }

    /// Whether a block of the type whose parameters are `specs` builds the same from `self`
    /// as from `other`: the same values, and the same scope unless no formula or table of
    /// theirs holds text that could read it (the scope is read only there, see `scope`).
    pub fn builds_alike(&self, other: &Params, specs: &[ParamSpec]) -> bool {
        (std::sync::Arc::ptr_eq(&self.values, &other.values)
            || same_entries(&self.values, &other.values))
            && (!self.reads_scope(specs) || self.scope_is(&other.scope))
    }

    /// Whether the scope is `scope`, name for name and to the bit.
    pub fn scope_is(&self, scope: &IndexMap<String, f64>) -> bool {
        std::ptr::eq(&*self.scope, scope)
            || self.scope.len() == scope.len()
                && self
                    .scope
                    .iter()
                    .zip(scope)
                    .all(|((a, x), (b, y))| a == b && x.to_bits() == y.to_bits())
    }

    /// Whether a formula or a table among the values holds text, which may name a diagram
    /// parameter of the scope.
    fn reads_scope(&self, specs: &[ParamSpec]) -> bool {
        fn has_text(v: &ParamValue) -> bool {
            match v {
                ParamValue::Text(_) => true,
                ParamValue::List(items) => items.iter().any(has_text),
                ParamValue::Map(entries) => entries.values().any(has_text),
                ParamValue::Number(_) | ParamValue::Bool(_) => false,
            }
        }
        specs
            .iter()
            .filter(|s| matches!(s.kind, ParamKind::Tree | ParamKind::Formulas))
            .any(|s| self.values.get(s.name).is_some_and(has_text))
    }

    /// All values, in declaration order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v))
    }

    fn require(&self, name: &str) -> Result<&ParamValue, BuildError> {
        self.values
            .get(name)
            .ok_or_else(|| BuildError::param(name, format!("parameter `{name}` is missing")))
    }

    /// A number parameter.
    pub fn number(&self, name: &str) -> Result<f64, BuildError> {
        match self.require(name)? {
            ParamValue::Number(x) => Ok(*x),
            other => Err(BuildError::param(
                name,
                format!("`{name}` must be a number, found {}", other.shape()),
            )),
        }
    }

    /// A number parameter that must be strictly positive (masses, stiffnesses, step sizes).
    pub fn positive(&self, name: &str) -> Result<f64, BuildError> {
        let x = self.number(name)?;
        if x > 0.0 && x.is_finite() {
            Ok(x)
        } else {
            Err(BuildError::param(
                name,
                format!("`{name}` must be a positive number, found {x}"),
            ))
        }
    }

    /// A number parameter that must not be negative.
    pub fn non_negative(&self, name: &str) -> Result<f64, BuildError> {
        let x = self.number(name)?;
        if x >= 0.0 && x.is_finite() {
            Ok(x)
        } else {
            Err(BuildError::param(
                name,
                format!("`{name}` must be zero or positive, found {x}"),
            ))
        }
    }

    /// A whole-number parameter (a count of ports or elements) from `min` to [`MAX_COUNT`].
    pub fn count(&self, name: &str, min: usize) -> Result<usize, BuildError> {
        let x = self.number(name)?;
        if x.fract() == 0.0 && x >= min as f64 && x <= MAX_COUNT as f64 {
            Ok(x as usize)
        } else if x.fract() == 0.0 && x > MAX_COUNT as f64 {
            Err(BuildError::param(name, too_many(name, x)))
        } else {
            Err(BuildError::param(
                name,
                format!("`{name}` must be a whole number ≥ {min}, found {x}"),
            ))
        }
    }

    /// A boolean parameter.
    pub fn flag(&self, name: &str) -> Result<bool, BuildError> {
        match self.require(name)? {
            ParamValue::Bool(b) => Ok(*b),
            other => Err(BuildError::param(
                name,
                format!("`{name}` must be true or false, found {}", other.shape()),
            )),
        }
    }

    /// A text parameter.
    pub fn text(&self, name: &str) -> Result<&str, BuildError> {
        match self.require(name)? {
            ParamValue::Text(s) => Ok(s),
            other => Err(BuildError::param(
                name,
                format!("`{name}` must be text, found {}", other.shape()),
            )),
        }
    }

    /// A list-of-numbers parameter.
    pub fn vector(&self, name: &str) -> Result<Vec<f64>, BuildError> {
        match self.require(name)? {
            ParamValue::Number(x) => Ok(vec![*x]),
            ParamValue::List(items) => items
                .iter()
                .enumerate()
                .map(|(i, v)| element(name, &format!("{name}[{i}]"), v))
                .collect(),
            other => Err(BuildError::param(
                name,
                format!(
                    "`{name}` must be a list of numbers, found {}",
                    other.shape()
                ),
            )),
        }
    }

    /// A matrix parameter as rows (all of equal length, at least one element).
    pub fn matrix(&self, name: &str) -> Result<Vec<Vec<f64>>, BuildError> {
        let value = self.require(name)?;
        let rows: Vec<Vec<f64>> = match value {
            ParamValue::Number(x) => vec![vec![*x]],
            ParamValue::List(items) if items.iter().all(|v| matches!(v, ParamValue::Number(_))) => {
                vec![items.iter().filter_map(ParamValue::as_number).collect()]
            }
            ParamValue::List(items) => items
                .iter()
                .enumerate()
                .map(|(r, row)| match row {
                    ParamValue::List(cells) => cells
                        .iter()
                        .enumerate()
                        .map(|(c, v)| element(name, &format!("{name}[{r}][{c}]"), v))
                        .collect(),
                    other => Err(BuildError::param(
                        name,
                        format!(
                            "row {r} of `{name}` must be a list, found {}",
                            other.shape()
                        ),
                    )),
                })
                .collect::<Result<_, _>>()?,
            other => Err(BuildError::param(
                name,
                format!(
                    "`{name}` must be a matrix (list of rows), found {}",
                    other.shape()
                ),
            ))?,
        };
        let cols = rows.first().map_or(0, Vec::len);
        if cols == 0 {
            return Err(BuildError::param(name, format!("`{name}` is empty")));
        }
        if let Some((r, row)) = rows.iter().enumerate().find(|(_, row)| row.len() != cols) {
            return Err(BuildError::param(
                name,
                format!(
                    "row {r} of `{name}` has {} elements, row 0 has {cols}; all rows must be equally long",
                    row.len()
                ),
            ));
        }
        Ok(rows)
    }
}

/// Brings a literal value into the shape `kind` asks for: numbers given as text are evaluated
/// with `eval` (an expression over the diagram's parameters), lists of such are evaluated element
/// by element, and anything of the wrong shape is refused with a message naming `name`.
pub fn coerce(
    name: &str,
    kind: ParamKind,
    value: ParamValue,
    eval: &dyn Fn(&str) -> Result<f64, crate::expr::ExprError>,
) -> Result<ParamValue, BuildError> {
    let wrong = |v: &ParamValue| {
        BuildError::param(
            name,
            format!("`{name}` must be {}, found {}", kind.describe(), v.shape()),
        )
    };
    let number = |v: ParamValue| -> Result<f64, BuildError> {
        match v {
            ParamValue::Number(x) => Ok(x),
            ParamValue::Text(src) => {
                let x =
                    eval(&src).map_err(|e| BuildError::param(name, format!("in `{name}`: {e}")))?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(BuildError::param(
                        name,
                        format!(
                            "`{name}` = `{src}` evaluates to {x} (division by zero or a value outside a function's domain?)"
                        ),
                    ))
                }
            }
            other => Err(wrong(&other)),
        }
    };
    let numbers = |items: Vec<ParamValue>| -> Result<Vec<ParamValue>, BuildError> {
        items
            .into_iter()
            .map(|v| number(v).map(ParamValue::Number))
            .collect()
    };
    match kind {
        ParamKind::Number => number(value).map(ParamValue::Number),
        ParamKind::Integer => {
            let x = number(value)?;
            if x.fract() == 0.0 {
                Ok(ParamValue::Number(x))
            } else {
                Err(BuildError::param(
                    name,
                    format!("`{name}` must be a whole number, found {x}"),
                ))
            }
        }
        ParamKind::Bool => match value {
            ParamValue::Bool(b) => Ok(ParamValue::Bool(b)),
            other => Err(wrong(&other)),
        },
        ParamKind::Text => match value {
            ParamValue::Text(s) => Ok(ParamValue::Text(s)),
            other => Err(wrong(&other)),
        },
        ParamKind::Choice(words) => match value {
            ParamValue::Text(s) if words.contains(&s.as_str()) => Ok(ParamValue::Text(s)),
            ParamValue::Text(s) => Err(BuildError::param(
                name,
                format!(
                    "`{name}` must be one of {}, found `{s}`{}",
                    words.join(", "),
                    crate::suggest::did_you_mean(&s, words.iter().copied())
                ),
            )),
            other => Err(wrong(&other)),
        },
        ParamKind::Vector => match value {
            ParamValue::List(items) => Ok(ParamValue::List(numbers(items)?)),
            scalar => Ok(ParamValue::List(vec![ParamValue::Number(number(scalar)?)])),
        },
        ParamKind::Matrix => match value {
            ParamValue::List(items) => items
                .into_iter()
                .map(|row| match row {
                    ParamValue::List(cells) => Ok(ParamValue::List(numbers(cells)?)),
                    cell => number(cell).map(ParamValue::Number),
                })
                .collect::<Result<_, _>>()
                .map(ParamValue::List),
            scalar => number(scalar).map(ParamValue::Number),
        },
        // the block reads its table itself: the numbers in it are evaluated where the table's
        // type says a number stands, against the scope (`Params::scope`), and nowhere else
        ParamKind::Tree => Ok(value),
        ParamKind::File => match value {
            ParamValue::Text(s) if !s.is_empty() => Ok(ParamValue::Text(s)),
            other => Err(wrong(&other)),
        },
        ParamKind::Names => {
            let items = match value {
                ParamValue::List(items) => items,
                one => vec![one],
            };
            items
                .into_iter()
                .map(|item| match item {
                    ParamValue::Text(s) => Ok(ParamValue::Text(s)),
                    other => Err(BuildError::param(
                        name,
                        format!("`{name}` must list names, found {}", other.shape()),
                    )),
                })
                .collect::<Result<_, _>>()
                .map(ParamValue::List)
        }
        ParamKind::Formulas => {
            let formula = |item: ParamValue| match item {
                ParamValue::Text(s) => Ok(ParamValue::Text(s)),
                ParamValue::Number(x) => Ok(ParamValue::Text(format!("{x:?}"))),
                other => Err(BuildError::param(
                    name,
                    format!(
                        "`{name}` must be an expression or a list of them, found {}",
                        other.shape()
                    ),
                )),
            };
            match value {
                ParamValue::List(items) if items.is_empty() => Err(BuildError::param(
                    name,
                    format!("`{name}` is an empty list; give at least one expression"),
                )),
                ParamValue::List(items) => items
                    .into_iter()
                    .map(formula)
                    .collect::<Result<_, _>>()
                    .map(ParamValue::List),
                one => Ok(ParamValue::List(vec![formula(one)?])),
            }
        }
    }
}

impl<'de> serde::Deserialize<'de> for ParamValue {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(ParamValueVisitor)
    }
}

struct ParamValueVisitor;

impl<'de> serde::de::Visitor<'de> for ParamValueVisitor {
    type Value = ParamValue;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number, text, true/false, a list or a map")
    }
    fn visit_bool<E>(self, v: bool) -> Result<ParamValue, E> {
        Ok(ParamValue::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<ParamValue, E> {
        Ok(ParamValue::Number(v as f64))
    }
    fn visit_u64<E>(self, v: u64) -> Result<ParamValue, E> {
        Ok(ParamValue::Number(v as f64))
    }
    fn visit_f64<E>(self, v: f64) -> Result<ParamValue, E> {
        Ok(ParamValue::Number(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<ParamValue, E> {
        Ok(ParamValue::Text(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<ParamValue, E> {
        Ok(ParamValue::Text(v))
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<ParamValue, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element()? {
            items.push(item);
        }
        Ok(ParamValue::List(items))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<ParamValue, A::Error> {
        let mut items = IndexMap::new();
        while let Some((k, v)) = map.next_entry::<String, ParamValue>()? {
            items.insert(k, v);
        }
        Ok(ParamValue::Map(items))
    }
}

/// Parses a literal YAML value (a default in a [`ParamSpec`], say) into a [`ParamValue`].
pub fn parse_literal(yaml: &str) -> Result<ParamValue, String> {
    if let Some(x) = plain_number(yaml) {
        return Ok(ParamValue::Number(x));
    }
    serde_saphyr::from_str::<ParamValue>(yaml).map_err(|e| e.without_snippet().to_string())
}

/// The number a plain decimal reads as (`30`, `-1.5`, `.5`, `2.5e-3`: digits with an
/// optional sign, point and exponent), found without the YAML parser and to the same bits:
/// a whole number as the parser's integer, anything else as its float. `None` for any
/// other text, which the parser reads.
fn plain_number(text: &str) -> Option<f64> {
    let digits = |s: &str| s.bytes().take_while(u8::is_ascii_digit).count();
    let unsigned = text.strip_prefix(['-', '+']).unwrap_or(text);
    let whole = digits(unsigned);
    let rest = &unsigned[whole..];
    let (fraction, rest) = match rest.strip_prefix('.') {
        Some(after) => (Some(digits(after)), &after[digits(after)..]),
        None => (None, rest),
    };
    let exponent = match rest.strip_prefix(['e', 'E']) {
        Some(after) => {
            let unsigned = after.strip_prefix(['-', '+']).unwrap_or(after);
            if unsigned.is_empty() || digits(unsigned) != unsigned.len() {
                return None;
            }
            true
        }
        None if rest.is_empty() => false,
        None => return None,
    };
    if whole + fraction.unwrap_or(0) == 0 || whole > 15 {
        return None;
    }
    match (fraction, exponent) {
        (None, false) => text.parse::<i64>().ok().map(|v| v as f64),
        _ => text.parse::<f64>().ok(),
    }
}

/// The number of one element (`label`, e.g. `A[1][0]`) of parameter `name`.
fn element(name: &str, label: &str, v: &ParamValue) -> Result<f64, BuildError> {
    v.as_number().ok_or_else(|| {
        BuildError::param(
            name,
            format!("`{label}` must be a number, found {}", v.shape()),
        )
    })
}

/// Shorthand for a [`ParamValue::Number`].
pub fn num(x: f64) -> ParamValue {
    ParamValue::Number(x)
}

/// Shorthand for a [`ParamValue::Text`].
pub fn text(s: &str) -> ParamValue {
    ParamValue::Text(s.to_string())
}

/// Shorthand for a list of numbers.
pub fn list(xs: &[f64]) -> ParamValue {
    ParamValue::List(xs.iter().copied().map(ParamValue::Number).collect())
}

impl schemars::JsonSchema for ParamValue {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "ParamValue".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "a number, an expression over the diagram's parameters (text), true/false, a list or a map",
            "anyOf": [
                {"type": "number"},
                {"type": "string"},
                {"type": "boolean"},
                {"type": "array"},
                {"type": "object"}
            ]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plain_number_reads_as_the_yaml_parser_reads_it() {
        let texts = [
            "30",
            "-0",
            "0",
            "+5",
            "007",
            "30.0000",
            "-.5",
            ".5",
            "5.",
            "-2.5",
            "1e5",
            "1E-3",
            "-2.5e+3",
            "0.1",
            "123456789012345",
            "2.5e-310",
            "1.7976931348623157e308",
        ];
        for text in texts {
            let parsed = serde_saphyr::from_str::<ParamValue>(text).unwrap();
            match plain_number(text) {
                Some(x) => assert!(
                    matches!(parsed, ParamValue::Number(y) if y.to_bits() == x.to_bits()),
                    "{text}: {x} but the parser reads {parsed:?}"
                ),
                None => panic!("{text} is a plain number"),
            }
        }
        for text in [
            "",
            "-",
            ".",
            "e5",
            "1e",
            "1.5.2",
            "0x1F",
            "1_000",
            "inf",
            ".nan",
            "5 m",
            "1e5x",
            "1234567890123456",
        ] {
            assert_eq!(plain_number(text), None, "{text}");
        }
    }

    #[test]
    fn blocks_build_alike_from_the_same_bits_and_a_scope_only_their_text_may_read() {
        const SPECS: &[ParamSpec] = &[
            ParamSpec::required("k", ParamKind::Number, "1", "1", "a number"),
            ParamSpec::required("expr", ParamKind::Formulas, "", "u", "a formula"),
        ];
        let scope = |k: f64| std::sync::Arc::new(IndexMap::from([("k".to_string(), k)]));
        let with = |k: f64, expr: ParamValue, at: f64| {
            Params::from_pairs([("k", num(k)), ("expr", expr)]).with_scope(scope(at))
        };
        let text = || ParamValue::Text("u * k".into());
        assert!(with(1.0, num(2.0), 1.0).builds_alike(&with(1.0, num(2.0), 5.0), SPECS));
        assert!(!with(1.0, text(), 1.0).builds_alike(&with(1.0, text(), 5.0), SPECS));
        assert!(with(1.0, text(), 5.0).builds_alike(&with(1.0, text(), 5.0), SPECS));
        assert!(!with(0.0, num(2.0), 1.0).builds_alike(&with(-0.0, num(2.0), 1.0), SPECS));
        assert!(!with(f64::NAN, num(2.0), 1.0).builds_alike(&with(1.0, num(2.0), 1.0), SPECS));
        let map = |pairs: &[(&str, f64)]| {
            ParamValue::Map(
                pairs
                    .iter()
                    .map(|(k, v)| (k.to_string(), num(*v)))
                    .collect(),
            )
        };
        assert!(!map(&[("a", 1.0), ("b", 2.0)]).identical(&map(&[("b", 2.0), ("a", 1.0)])));
        assert!(map(&[("a", 1.0), ("b", 2.0)]).identical(&map(&[("a", 1.0), ("b", 2.0)])));
    }

    #[test]
    fn matrix_accepts_scalars_rows_and_lists_of_rows() {
        let p = Params::from_pairs([
            ("a", num(2.0)),
            ("b", list(&[1.0, 2.0])),
            (
                "c",
                ParamValue::List(vec![list(&[1.0, 2.0]), list(&[3.0, 4.0])]),
            ),
            ("d", ParamValue::List(vec![list(&[1.0, 2.0]), list(&[3.0])])),
        ]);
        assert_eq!(p.matrix("a").unwrap(), vec![vec![2.0]]);
        assert_eq!(p.matrix("b").unwrap(), vec![vec![1.0, 2.0]]);
        assert_eq!(p.matrix("c").unwrap(), vec![vec![1.0, 2.0], vec![3.0, 4.0]]);
        let err = p.matrix("d").unwrap_err();
        assert!(err.message.contains("row 1"), "{}", err.message);
    }

    #[test]
    fn positive_refuses_zero_and_names_the_parameter() {
        let p = Params::from_pairs([("m", num(0.0))]);
        let err = p.positive("m").unwrap_err();
        assert_eq!(err.param.as_deref(), Some("m"));
    }
}

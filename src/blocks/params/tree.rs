//! Nested parameters ([`ParamKind::Tree`](super::ParamKind::Tree)) read into typed structures
//! with serde: a [`ParamValue`] is a serde `Deserializer`, so a block declares its table as a
//! `#[derive(Deserialize)]` struct and [`read_tree`] fills it, with errors that name the path
//! inside the parameter (`inputs[0].mfs.N`). A number of the table that may be an expression
//! over the diagram's parameters is a [`Numeric`], evaluated against the block's scope: the
//! structure says where a number stands, so no text is ever guessed to be one.

use indexmap::IndexMap;
use serde::de::value::{MapDeserializer, SeqDeserializer};
use serde::de::{DeserializeOwned, IntoDeserializer, Visitor};
use serde::{Deserialize, Deserializer, forward_to_deserialize_any};

use super::{BuildError, ParamValue, Params};
use crate::expr::Expr;

/// What went wrong while reading a tree into its structure.
pub type TreeError = serde::de::value::Error;

impl<'de> Deserializer<'de> for ParamValue {
    type Error = TreeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, TreeError> {
        match self {
            // whole numbers go as integers, so integer fields take them; -0.0 keeps its sign
            ParamValue::Number(x)
                if x.fract() == 0.0 && x.abs() < 9.0e15 && x.to_bits() != (-0.0f64).to_bits() =>
            {
                visitor.visit_i64(x as i64)
            }
            ParamValue::Number(x) => visitor.visit_f64(x),
            ParamValue::Bool(b) => visitor.visit_bool(b),
            ParamValue::Text(s) => visitor.visit_string(s),
            ParamValue::List(items) => visitor.visit_seq(SeqDeserializer::new(items.into_iter())),
            ParamValue::Map(map) => visitor.visit_map(MapDeserializer::new(map.into_iter())),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, TreeError> {
        visitor.visit_some(self)
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf unit
        unit_struct newtype_struct seq tuple tuple_struct map struct enum identifier ignored_any
    }
}

impl IntoDeserializer<'_, TreeError> for ParamValue {
    type Deserializer = ParamValue;

    fn into_deserializer(self) -> ParamValue {
        self
    }
}

/// Reads the tree parameter `name` into `T`; an error names the path inside it.
pub fn read_tree<T: DeserializeOwned>(p: &Params, name: &str) -> Result<T, BuildError> {
    let value = p
        .get(name)
        .cloned()
        .ok_or_else(|| BuildError::param(name, format!("parameter `{name}` is missing")))?;
    serde_path_to_error::deserialize(value).map_err(|e| {
        let mut at = name.to_string();
        for segment in e.path().iter() {
            match segment {
                serde_path_to_error::Segment::Seq { index } => at.push_str(&format!("[{index}]")),
                serde_path_to_error::Segment::Map { key } => at.push_str(&format!(".{key}")),
                serde_path_to_error::Segment::Enum { variant } => {
                    at.push_str(&format!(".{variant}"))
                }
                serde_path_to_error::Segment::Unknown => {}
            }
        }
        BuildError::param(name, format!("`{at}`: {}", e.inner()))
    })
}

/// A number inside a table: a literal, or an expression over the diagram's parameters
/// (`k_rv`, `"1/7"`) evaluated by [`Numeric::value`].
#[derive(Debug, Clone, PartialEq)]
pub enum Numeric {
    /// A number as written.
    Literal(f64),
    /// An expression, evaluated against the block's scope.
    Formula(String),
}

impl Numeric {
    /// The finite value, the expression evaluated against `p`'s scope; `at` names the place
    /// for the message (`inputs[0].gain`).
    pub fn value(&self, p: &Params, at: &str) -> Result<f64, String> {
        let x = match self {
            Numeric::Literal(x) => *x,
            Numeric::Formula(src) => {
                let names: Vec<&str> = p.scope().keys().map(String::as_str).collect();
                let values: Vec<f64> = p.scope().values().copied().collect();
                Expr::evaluate(src, &names, &values).map_err(|e| format!("`{at}`: {e}"))?
            }
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("`{at}` must be a finite number, found {x}"))
        }
    }
}

impl<'de> Deserialize<'de> for Numeric {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct NumericVisitor;
        impl Visitor<'_> for NumericVisitor {
            type Value = Numeric;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an expression over the diagram's parameters")
            }
            fn visit_i64<E>(self, v: i64) -> Result<Numeric, E> {
                Ok(Numeric::Literal(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Numeric, E> {
                Ok(Numeric::Literal(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Numeric, E> {
                Ok(Numeric::Literal(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<Numeric, E> {
                Ok(Numeric::Formula(v.to_string()))
            }
        }
        deserializer.deserialize_any(NumericVisitor)
    }
}

/// A map of a table in file order (the order gives MF and singleton indices).
pub type Ordered<T> = IndexMap<String, T>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::parse_literal;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Item {
        name: String,
        gain: Option<Numeric>,
        #[serde(default)]
        points: Vec<f64>,
    }

    fn params(yaml: &str, scope: &[(&str, f64)]) -> Params {
        Params::from_pairs([("items", parse_literal(yaml).unwrap())]).with_scope(
            scope
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect::<IndexMap<String, f64>>(),
        )
    }

    #[test]
    fn a_table_reads_into_its_structure_and_its_numbers_evaluate_in_scope() {
        let p = params(
            "[{name: a, gain: k/2, points: [1, -0.0, 2.5]}]",
            &[("k", 3.0)],
        );
        let items: Vec<Item> = read_tree(&p, "items").unwrap();
        assert_eq!(items[0].name, "a");
        assert_eq!(items[0].gain.as_ref().unwrap().value(&p, "g"), Ok(1.5));
        assert_eq!(items[0].points[0], 1.0);
        assert!(items[0].points[1].is_sign_negative(), "-0.0 keeps its sign");
    }

    #[test]
    fn an_error_names_the_path_inside_the_parameter() {
        let p = params("[{name: a}, {name: b, gian: 2}]", &[]);
        let e = read_tree::<Vec<Item>>(&p, "items").unwrap_err();
        assert!(e.message.starts_with("`items[1]"), "{}", e.message);
        assert!(e.message.contains("unknown field `gian`"), "{}", e.message);
        let p = params("[{name: a, points: [x]}]", &[]);
        let e = read_tree::<Vec<Item>>(&p, "items").unwrap_err();
        assert!(
            e.message.starts_with("`items[0].points[0]`"),
            "{}",
            e.message
        );
    }

    #[test]
    fn text_where_a_name_stands_stays_text_even_if_it_names_a_parameter() {
        let p = params("[{name: k, gain: k}]", &[("k", 2.0)]);
        let items: Vec<Item> = read_tree(&p, "items").unwrap();
        assert_eq!(items[0].name, "k");
        assert_eq!(items[0].gain.as_ref().unwrap().value(&p, "g"), Ok(2.0));
        let unknown = Numeric::Formula("q".into()).value(&p, "items[0].gain");
        assert!(unknown.unwrap_err().contains("unknown name `q`"));
    }
}

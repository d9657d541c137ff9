//! Typed parameter declarations: a block's parameters are one struct, declared with
//! [`block_params!`](crate::block_params), from which come the [`ParamSpec`]s (catalogue, JSON
//! Schema, defaults, located errors) and the reader that turns evaluated [`Params`] into the
//! struct. A parameter's name, type, unit, default and description are written once, and a
//! block reads fields, never names.
//!
//! ```ignore
//! block_params! {
//!     /// Parameters of `saturation`.
//!     pub struct SaturationParams {
//!         lower: f64 = -1.0, "-", "lower limit";
//!         upper: f64 = 1.0, "-", "upper limit (≥ lower)";
//!     }
//! }
//! ```
//!
//! A field is `name: Type = default, unit, doc;` (the default's tokens are its YAML text),
//! `name: Type, example VALUE, unit, doc;` for a required parameter (`example_yaml TEXT` when
//! the example is a `&str` constant), or `name: Option<T>, unit, doc;` for one that may be
//! left out. `field ("name"): …` gives the parameter a name that is not a Rust identifier
//! (`fn`). `..name: OtherParams;` embeds another declaration (a sample clock) whose
//! parameters follow the struct's own.

use std::path::PathBuf;

use serde::de::DeserializeOwned;

use super::tree::read_tree;
use super::{BuildError, ParamKind, ParamSpec, Params};

/// A Rust type a block parameter can be read into.
pub trait ParamType: Sized {
    /// The shape of value the diagram must give.
    const KIND: ParamKind;
    /// Reads parameter `name` of `p` (present: the resolver filled the defaults).
    fn read(p: &Params, name: &str) -> Result<Self, BuildError>;
}

impl ParamType for f64 {
    const KIND: ParamKind = ParamKind::Number;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.number(name)
    }
}

impl ParamType for bool {
    const KIND: ParamKind = ParamKind::Bool;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.flag(name)
    }
}

impl ParamType for String {
    const KIND: ParamKind = ParamKind::Text;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.text(name).map(str::to_string)
    }
}

impl ParamType for Vec<f64> {
    const KIND: ParamKind = ParamKind::Vector;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.vector(name)
    }
}

/// A matrix parameter: rows of equal length, at least one element.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix(pub Vec<Vec<f64>>);

impl ParamType for Matrix {
    const KIND: ParamKind = ParamKind::Matrix;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.matrix(name).map(Matrix)
    }
}

/// A parameter that may be left out: `None` when the diagram does not give it.
impl<T: ParamType> ParamType for Option<T> {
    const KIND: ParamKind = T::KIND;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.get(name).map(|_| T::read(p, name)).transpose()
    }
}

/// A number that must be finite and strictly positive (masses, time constants, step sizes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Positive(pub f64);

impl ParamType for Positive {
    const KIND: ParamKind = ParamKind::Number;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.positive(name).map(Positive)
    }
}

/// A number that must be finite and not negative (delays, offsets, widths of a dead band).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonNegative(pub f64);

impl ParamType for NonNegative {
    const KIND: ParamKind = ParamKind::Number;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.non_negative(name).map(NonNegative)
    }
}

/// A whole number from `MIN` to [`MAX_COUNT`](super::MAX_COUNT) (ports, elements, buffer
/// lengths).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Count<const MIN: usize>(pub usize);

impl<const MIN: usize> ParamType for Count<MIN> {
    const KIND: ParamKind = ParamKind::Integer;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.count(name, MIN).map(Count)
    }
}

/// A list of names, taken literally (an `expr` block's inputs, a table's columns).
#[derive(Debug, Clone, PartialEq)]
pub struct Names(pub Vec<String>);

impl ParamType for Names {
    const KIND: ParamKind = ParamKind::Names;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        texts(p, name).map(Names)
    }
}

/// Formulas the block compiles itself, binding the diagram's parameters in its scope.
#[derive(Debug, Clone, PartialEq)]
pub struct Formulas(pub Vec<String>);

impl ParamType for Formulas {
    const KIND: ParamKind = ParamKind::Formulas;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        texts(p, name).map(Formulas)
    }
}

/// The texts of a list parameter that the resolver brought into a list of texts.
fn texts(p: &Params, name: &str) -> Result<Vec<String>, BuildError> {
    let Some(super::ParamValue::List(items)) = p.get(name) else {
        return Err(BuildError::param(
            name,
            format!("`{name}` must be a list of names"),
        ));
    };
    items
        .iter()
        .map(|item| {
            item.as_text().map(str::to_string).ok_or_else(|| {
                BuildError::param(
                    name,
                    format!("`{name}` must list names, found {}", item.shape()),
                )
            })
        })
        .collect()
}

/// A data file: its canonical path, checked by the resolver to lie within the project.
#[derive(Debug, Clone, PartialEq)]
pub struct DataFile(pub PathBuf);

impl ParamType for DataFile {
    const KIND: ParamKind = ParamKind::File;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        p.text(name).map(|s| DataFile(PathBuf::from(s)))
    }
}

/// A nested table read into the serde structure `T` (numbers in it are
/// [`Numeric`](super::tree::Numeric), evaluated by the block against its scope).
#[derive(Debug, Clone, PartialEq)]
pub struct Tree<T>(pub T);

impl<T: DeserializeOwned> ParamType for Tree<T> {
    const KIND: ParamKind = ParamKind::Tree;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        read_tree(p, name).map(Tree)
    }
}

/// `N` specs: `parts` one after another (the length of an embedding declaration's list).
pub const fn concat<const N: usize>(parts: &[&[ParamSpec]]) -> [ParamSpec; N] {
    let mut out = [ParamSpec::required("", ParamKind::Number, "", "", ""); N];
    let (mut i, mut k) = (0, 0);
    while k < parts.len() {
        let mut j = 0;
        while j < parts[k].len() {
            out[i] = parts[k][j];
            i += 1;
            j += 1;
        }
        k += 1;
    }
    assert!(i == N, "the lengths of the parts must add up to N");
    out
}

/// Declares a block's parameters as a struct (see the [module](self) documentation).
#[macro_export]
macro_rules! block_params {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $(
                $field:ident $(($param:literal))? : $ty:ty
                $(= $default:expr)?
                $(, example $example:expr)?
                $(, example_yaml $example_yaml:expr)?
                , $unit:literal, $doc:literal;
            )*
            $(..$embedded:ident : $embedded_ty:ty;)*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        $vis struct $name {
            $(
                // the description may hold source markers such as [P]: not written as rustdoc,
                // where they would read as links; it is in `SPECS` and the catalogue
                #[doc = concat!(
                    "The `", $crate::block_params!(@name $field $($param)?),
                    "` parameter (unit `", $unit, "`; described in the catalogue)."
                )]
                pub $field: $ty,
            )*
            $(
                #[doc = concat!("The parameters of [`", stringify!($embedded_ty), "`].")]
                pub $embedded: $embedded_ty,
            )*
        }

        impl $name {
            /// The struct's own parameters.
            const OWN: &'static [$crate::blocks::params::ParamSpec] = &[$(
                $crate::blocks::params::ParamSpec {
                    name: $crate::block_params!(@name $field $($param)?),
                    kind: <$ty as $crate::blocks::params::typed::ParamType>::KIND,
                    unit: $unit,
                    default: $crate::block_params!(
                        @default [$($default)?] [$($example)?] [$($example_yaml)?]
                    ),
                    doc: $doc,
                },
            )*];

            /// Every parameter: the struct's own, then the embedded declarations'.
            pub const SPECS: &'static [$crate::blocks::params::ParamSpec] =
                &$crate::blocks::params::typed::concat::<
                    { $name::OWN.len() $(+ <$embedded_ty>::SPECS.len())* },
                >(&[$name::OWN $(, <$embedded_ty>::SPECS)*]);

            /// Reads the evaluated parameters into the struct.
            pub fn read(
                p: &$crate::blocks::params::Params,
            ) -> ::std::result::Result<Self, $crate::blocks::params::BuildError> {
                Ok(Self {
                    $(
                        $field: <$ty as $crate::blocks::params::typed::ParamType>::read(
                            p,
                            $crate::block_params!(@name $field $($param)?),
                        )?,
                    )*
                    $($embedded: <$embedded_ty>::read(p)?,)*
                })
            }
        }
    };
    (@name $field:ident) => {
        stringify!($field)
    };
    (@name $field:ident $param:literal) => {
        $param
    };
    (@default [$default:expr] [] []) => {
        $crate::blocks::params::ParamDefault::Value(stringify!($default))
    };
    (@default [] [$example:expr] []) => {
        $crate::blocks::params::ParamDefault::Required { example: stringify!($example) }
    };
    (@default [] [] [$example:expr]) => {
        $crate::blocks::params::ParamDefault::Required { example: $example }
    };
    (@default [] [] []) => {
        $crate::blocks::params::ParamDefault::Absent
    };
}

/// Declares a parameter that takes one of a few words, as an enum (`Choice` kind).
#[macro_export]
macro_rules! param_choice {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident { $($(#[$vmeta:meta])* $variant:ident = $word:literal),+ $(,)? }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        $vis enum $name { $($(#[$vmeta])* $variant),+ }

        impl $crate::blocks::params::typed::ParamType for $name {
            const KIND: $crate::blocks::params::ParamKind =
                $crate::blocks::params::ParamKind::Choice(&[$($word),+]);
            fn read(
                p: &$crate::blocks::params::Params,
                name: &str,
            ) -> ::std::result::Result<Self, $crate::blocks::params::BuildError> {
                match p.text(name)? {
                    $($word => Ok($name::$variant),)+
                    other => Err($crate::blocks::params::BuildError::param(
                        name,
                        format!("`{name}` must be one of {}, found `{other}`", [$($word),+].join(", ")),
                    )),
                }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{ParamDefault, ParamValue, num, text};

    crate::param_choice! {
        /// A test choice.
        enum Mode { Fast = "fast", Exact = "exact" }
    }

    crate::block_params! {
        /// A clock to embed.
        struct Clock {
            ts: Positive, example 0.1, "s", "sample time";
        }
    }

    crate::block_params! {
        /// A declaration using every form.
        struct Example {
            lower: f64 = -1.0, "-", "lower limit";
            table: Vec<f64> = [1, 0.5], "-", "a list";
            mode: Mode = exact, "", "how";
            limit: Option<f64>, "-", "optional limit";
            width: Count<1> = 2, "1", "elements";
            ..clock: Clock;
        }
    }

    #[test]
    fn the_declaration_gives_specs_with_defaults_written_once() {
        let names: Vec<&str> = Example::SPECS.iter().map(|s| s.name).collect();
        assert_eq!(names, ["lower", "table", "mode", "limit", "width", "ts"]);
        assert_eq!(Example::SPECS[0].default, ParamDefault::Value("-1.0"));
        assert_eq!(Example::SPECS[1].default, ParamDefault::Value("[1, 0.5]"));
        assert_eq!(
            Example::SPECS[2].kind,
            ParamKind::Choice(&["fast", "exact"])
        );
        assert_eq!(Example::SPECS[3].default, ParamDefault::Absent);
        assert_eq!(Example::SPECS[4].kind, ParamKind::Integer);
        assert_eq!(
            Example::SPECS[5].default,
            ParamDefault::Required { example: "0.1" }
        );
    }

    #[test]
    fn the_reader_fills_the_struct_and_checks_the_types_constraints() {
        let p = |ts: f64| {
            Params::from_pairs([
                ("lower", num(-2.0)),
                ("table", ParamValue::List(vec![num(1.0)])),
                ("mode", text("fast")),
                ("width", num(3.0)),
                ("ts", num(ts)),
            ])
        };
        let e = Example::read(&p(0.5)).unwrap();
        assert_eq!(
            (e.lower, e.mode, e.limit, e.width, e.clock.ts),
            (-2.0, Mode::Fast, None, Count(3), Positive(0.5))
        );
        let err = Example::read(&p(0.0)).unwrap_err();
        assert_eq!(err.param.as_deref(), Some("ts"));
    }
}

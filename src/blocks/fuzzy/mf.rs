//! Membership functions of fuzzy inputs, written in a diagram as `[shape, numbers…]`:
//! `[tri, a, b, c]`, `[trap, a, b, c, d]`, `[gauss, sigma, c]`.

use crate::blocks::emit::{Binary, Emitter, Num, Unary};
use serde::de::{Deserialize, Deserializer, SeqAccess, Visitor};

use crate::blocks::params::tree::Numeric;

/// A membership function as written, `[shape, numbers…]`; the numbers may be expressions.
#[derive(Debug, Clone, PartialEq)]
pub struct MfDecl {
    /// `tri`, `trap` or `gauss`.
    pub shape: String,
    /// The numbers after the shape.
    pub points: Vec<Numeric>,
}

impl<'de> Deserialize<'de> for MfDecl {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct MfVisitor;
        impl<'de> Visitor<'de> for MfVisitor {
            type Value = MfDecl;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a list [shape, numbers…] such as [tri, -1, 0, 1] (shape tri, trap or gauss)",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<MfDecl, A::Error> {
                let shape: String = seq
                    .next_element()?
                    .ok_or_else(|| serde::de::Error::invalid_length(0, &self))?;
                let mut points = Vec::new();
                while let Some(point) = seq.next_element()? {
                    points.push(point);
                }
                Ok(MfDecl { shape, points })
            }
        }
        deserializer.deserialize_seq(MfVisitor)
    }
}

/// A membership function: the degree (0…1) to which a value belongs to a fuzzy set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Membership {
    /// 0 below `a`, rising linearly to 1 at `b`, 1 up to `c`, falling to 0 at `d`
    /// (a ≤ b ≤ c ≤ d, a < d; `b = a` or `d = c` make a shoulder). A triangle has `b = c`.
    Trapezoid {
        /// Left foot.
        a: f64,
        /// Left shoulder.
        b: f64,
        /// Right shoulder.
        c: f64,
        /// Right foot.
        d: f64,
    },
    /// exp(−(x − centre)² / (2 sigma²)), sigma > 0.
    Gaussian {
        /// Width.
        sigma: f64,
        /// Centre (degree 1).
        centre: f64,
    },
}

impl Membership {
    /// The membership function of `shape` (tri, trap or gauss) through `points`; the message
    /// says what is wrong with them (the caller adds where they are).
    pub fn new(shape: &str, points: &[f64]) -> Result<Self, String> {
        let expect = |n: usize, form: &str| {
            if points.len() == n {
                Ok(())
            } else {
                Err(format!(
                    "`{shape}` takes {n} numbers ({form}), found {}",
                    points.len()
                ))
            }
        };
        let sorted = |form: &str| {
            if points.windows(2).all(|w| w[0] <= w[1]) && points[0] < points[points.len() - 1] {
                Ok(())
            } else {
                Err(format!(
                    "`{shape}` points must be sorted {form} and not all equal, found {points:?}"
                ))
            }
        };
        match shape {
            "tri" => {
                expect(3, "a, b, c")?;
                sorted("a ≤ b ≤ c")?;
                Ok(Membership::Trapezoid {
                    a: points[0],
                    b: points[1],
                    c: points[1],
                    d: points[2],
                })
            }
            "trap" => {
                expect(4, "a, b, c, d")?;
                sorted("a ≤ b ≤ c ≤ d")?;
                Ok(Membership::Trapezoid {
                    a: points[0],
                    b: points[1],
                    c: points[2],
                    d: points[3],
                })
            }
            "gauss" => {
                expect(2, "sigma, c")?;
                if points[0] <= 0.0 {
                    return Err(format!("`gauss` needs sigma > 0, found {}", points[0]));
                }
                Ok(Membership::Gaussian {
                    sigma: points[0],
                    centre: points[1],
                })
            }
            other => Err(format!(
                "has the unknown shape `{other}`; use tri, trap or gauss{}",
                crate::suggest::did_you_mean(other, ["tri", "trap", "gauss"])
            )),
        }
    }

    /// [`Membership::degree`] of `x` as arithmetic ([`crate::blocks::emit`]).
    pub fn emit(&self, e: &mut dyn Emitter, x: Num) -> Num {
        let c = |e: &mut dyn Emitter, v: f64| e.constant(v);
        match *self {
            Membership::Trapezoid { a, b, c: top, d } => {
                let (a, b, top, d) = (c(e, a), c(e, b), c(e, top), c(e, d));
                let below = e.binary(Binary::Lt, x, a);
                let above = e.binary(Binary::Gt, x, d);
                let outside = e.binary(Binary::Or, below, above);
                let rise = e.binary(Binary::Sub, x, a);
                let rise_width = e.binary(Binary::Sub, b, a);
                let rising = e.binary(Binary::Div, rise, rise_width);
                let fall = e.binary(Binary::Sub, d, x);
                let fall_width = e.binary(Binary::Sub, d, top);
                let falling = e.binary(Binary::Div, fall, fall_width);
                let on_rise = e.binary(Binary::Lt, x, b);
                let on_top = e.binary(Binary::Le, x, top);
                let (zero, one) = (c(e, 0.0), c(e, 1.0));
                let right = e.select(on_top, one, falling);
                let inside = e.select(on_rise, rising, right);
                e.select(outside, zero, inside)
            }
            Membership::Gaussian { sigma, centre } => {
                let (sigma, centre, half) = (c(e, sigma), c(e, centre), c(e, -0.5));
                let offset = e.binary(Binary::Sub, x, centre);
                let z = e.binary(Binary::Div, offset, sigma);
                let scaled = e.binary(Binary::Mul, half, z);
                let exponent = e.binary(Binary::Mul, scaled, z);
                e.unary(Unary::Exp, exponent)
            }
        }
    }

    /// The degree of membership of `x`, in [0, 1].
    pub fn degree(&self, x: f64) -> f64 {
        match *self {
            Membership::Trapezoid { a, b, c, d } => {
                if x < a || x > d {
                    0.0
                } else if x < b {
                    (x - a) / (b - a)
                } else if x <= c {
                    1.0
                } else {
                    (d - x) / (d - c)
                }
            }
            Membership::Gaussian { sigma, centre } => {
                let z = (x - centre) / sigma;
                (-0.5 * z * z).exp()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::tree::read_tree;
    use crate::blocks::params::{Params, parse_literal};

    /// The MF written `yaml`, its numbers evaluated with `half` = 0.5 in scope.
    fn mf(yaml: &str) -> Result<Membership, String> {
        let p = Params::from_pairs([("mf", parse_literal(yaml).unwrap())])
            .with_scope(indexmap::IndexMap::from([("half".to_string(), 0.5)]));
        let decl: MfDecl = read_tree(&p, "mf").map_err(|e| e.message)?;
        let points: Vec<f64> = decl
            .points
            .iter()
            .map(|x| x.value(&p, "mf"))
            .collect::<Result<_, _>>()?;
        Membership::new(&decl.shape, &points)
    }

    #[test]
    fn shapes_evaluate_by_hand() {
        let tri = mf("[tri, -1, 0, 1]").unwrap();
        for (x, d) in [
            (-2.0, 0.0),
            (-1.0, 0.0),
            (-0.25, 0.75),
            (0.0, 1.0),
            (0.5, 0.5),
            (1.0, 0.0),
            (3.0, 0.0),
        ] {
            assert_eq!(tri.degree(x), d, "x = {x}");
        }
        let trap = mf("[trap, 0, 1, 2, 4]").unwrap();
        assert_eq!(
            [trap.degree(0.5), trap.degree(1.5), trap.degree(3.0)],
            [0.5, 1.0, 0.5]
        );
        let shoulder = mf("[tri, 0, 0, 2]").unwrap();
        assert_eq!(
            [
                shoulder.degree(0.0),
                shoulder.degree(1.0),
                shoulder.degree(-0.1)
            ],
            [1.0, 0.5, 0.0]
        );
        assert_eq!(
            mf("[tri, 0, half, 1]"),
            mf("[tri, 0, 0.5, 1]"),
            "points are numbers"
        );
        let gauss = mf("[gauss, 0.5, 1]").unwrap();
        assert_eq!(gauss.degree(1.0), 1.0);
        assert!((gauss.degree(1.5) - (-0.5f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn bad_shapes_are_refused() {
        for (yaml, needle) in [
            ("[tri, 0, -1, 1]", "sorted"),
            ("[tri, 1, 1, 1]", "not all equal"),
            ("[tri, 0, 1]", "takes 3"),
            ("[trap, 0, 1, 2]", "takes 4"),
            ("[gauss, 0, 1]", "sigma > 0"),
            ("[tri, 0, half/0, 1]", "must be a finite number"),
            ("[tri, 0, q, 1]", "unknown name `q`"),
            ("[triangle, 0, 1, 2]", "did you mean"),
            ("[1, 2, 3]", "expected a string"),
            ("0.5", "[shape, numbers…]"),
        ] {
            let err = mf(yaml).unwrap_err();
            assert!(err.contains(needle), "{yaml}: {err}");
        }
    }
}

//! Membership functions of fuzzy inputs, written in a diagram as `[shape, numbers…]`:
//! `[tri, a, b, c]`, `[trap, a, b, c, d]`, `[gauss, sigma, c]`.

use crate::blocks::params::ParamValue;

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
    /// Reads `[tri, a, b, c]`, `[trap, a, b, c, d]` or `[gauss, sigma, c]`; the message says
    /// what is wrong with it (the caller adds where it is).
    pub fn parse(value: &ParamValue) -> Result<Self, String> {
        let items = match value {
            ParamValue::List(items) if !items.is_empty() => items,
            other => {
                return Err(format!(
                    "must be a list [shape, numbers…] such as [tri, -1, 0, 1], found {}",
                    other.shape()
                ));
            }
        };
        let shape = items[0].as_text().ok_or_else(|| {
            format!(
                "must start with its shape (tri, trap or gauss), found {}",
                items[0].shape()
            )
        })?;
        let points = items[1..]
            .iter()
            .map(|v| match v {
                ParamValue::Number(x) if x.is_finite() => Ok(*x),
                ParamValue::Text(s) => Err(format!(
                    "has the non-numeric point `{s}`: membership-function points must be literal numbers"
                )),
                other => Err(format!("has a point that is {}, not a finite number", other.shape())),
            })
            .collect::<Result<Vec<f64>, String>>()?;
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
    use crate::blocks::params::parse_literal;

    fn mf(yaml: &str) -> Result<Membership, String> {
        Membership::parse(&parse_literal(yaml).unwrap())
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
            ("[tri, 0, 1/2, 1]", "non-numeric point `1/2`"),
            ("[triangle, 0, 1, 2]", "did you mean"),
            ("[1, 2, 3]", "shape"),
            ("0.5", "list"),
        ] {
            let err = mf(yaml).unwrap_err();
            assert!(err.contains(needle), "{yaml}: {err}");
        }
    }
}

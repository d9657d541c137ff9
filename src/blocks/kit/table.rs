//! Tables of breakpoints and rows: the piecewise-linear (or held) lookups of `lookup_1d`,
//! `from_table`, `repeating_table` and `from_csv`, O(1) amortised for a time moving forward.

use std::cmp::Ordering;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};

use super::time::reached;
use crate::blocks::params::typed::ParamType;
use crate::blocks::params::{BuildError, ParamKind, ParamValue, Params};

crate::param_choice! {
    /// The `extrapolation` parameter of the tables (`lookup_1d`, `lookup_2d`, `from_table`):
    /// beyond the ends, hold the end values or extend the end segments.
    pub(crate) enum Extrapolation { Hold = "hold", Linear = "linear" }
}

/// The values of a table parameter as rows, one per breakpoint: a flat list (or a number) is
/// one value per breakpoint, a list of lists one row per breakpoint.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rows(pub Vec<Vec<f64>>);

impl ParamType for Rows {
    const KIND: ParamKind = ParamKind::Matrix;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        match p.get(name) {
            Some(ParamValue::List(items))
                if items.iter().any(|v| matches!(v, ParamValue::List(_))) =>
            {
                p.matrix(name).map(Rows)
            }
            _ => Ok(Rows(p.vector(name)?.into_iter().map(|v| vec![v]).collect())),
        }
    }
}

/// A piecewise-linear (or piecewise-constant) table: strictly increasing breakpoints, one row
/// of values per breakpoint. Lookups start from the segment of the previous one, so a time
/// that moves forward costs O(1) amortised.
#[derive(Debug)]
pub(crate) struct Table {
    x: Vec<f64>,
    /// Rows of `width` values, one per breakpoint, concatenated.
    y: Vec<f64>,
    width: usize,
    /// Beyond the ends: extend the end segments (else hold the end values).
    linear: bool,
    /// Between breakpoints: hold the value of the segment's start (else interpolate).
    hold: bool,
    /// The breakpoints reached at the last lookup: where the next one starts looking.
    hint: AtomicUsize,
}

impl Table {
    /// The table of breakpoints `x` and `rows`, checked (at least two strictly increasing
    /// breakpoints, one row per breakpoint; errors blame the parameters `x_name` and `y_name`).
    pub(crate) fn checked(
        x: Vec<f64>,
        x_name: &str,
        y_name: &str,
        rows: Vec<Vec<f64>>,
        extrapolation: Extrapolation,
    ) -> Result<Self, BuildError> {
        if x.len() < 2 {
            return Err(BuildError::param(
                x_name,
                format!(
                    "`{x_name}` has {} point(s); a table needs at least two",
                    x.len()
                ),
            ));
        }
        if let Some(i) = x
            .windows(2)
            .position(|w| w[0].partial_cmp(&w[1]) != Some(Ordering::Less))
        {
            return Err(BuildError::param(
                x_name,
                format!(
                    "`{x_name}` must be strictly increasing, but `{x_name}[{}]` = {} follows {}",
                    i + 1,
                    x[i + 1],
                    x[i]
                ),
            ));
        }
        if rows.len() != x.len() {
            return Err(BuildError::param(
                y_name,
                format!(
                    "`{y_name}` has {} entries, `{x_name}` has {} points: give one per point",
                    rows.len(),
                    x.len()
                ),
            ));
        }
        Ok(Table::from_columns(
            x,
            rows.concat(),
            rows[0].len(),
            extrapolation == Extrapolation::Linear,
            false,
        ))
    }

    /// The table of breakpoints `x` (strictly increasing, checked by the caller) and the rows
    /// `y` of `width` values each, concatenated.
    pub(crate) fn from_columns(
        x: Vec<f64>,
        y: Vec<f64>,
        width: usize,
        linear: bool,
        hold: bool,
    ) -> Self {
        Table {
            x,
            y,
            width,
            linear,
            hold,
            hint: AtomicUsize::new(0),
        }
    }

    /// The first and the last breakpoint.
    pub(crate) fn span(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// How many breakpoints `select` has reached: from the last lookup's answer when it, or
    /// the next, still holds (a time moving forward), else by bisection.
    fn passed(&self, select: f64) -> usize {
        let n = self.x.len();
        let holds = |h: usize| {
            (h == 0 || reached(select, self.x[h - 1])) && (h == n || !reached(select, self.x[h]))
        };
        let hint = self.hint.load(AtomicOrdering::Relaxed);
        let passed = if hint <= n && holds(hint) {
            hint
        } else if hint < n && holds(hint + 1) {
            hint + 1
        } else {
            self.x.partition_point(|&b| reached(select, b))
        };
        self.hint.store(passed, AtomicOrdering::Relaxed);
        passed
    }

    /// Number of values per breakpoint.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// The first breakpoint that `select` has not reached.
    pub(crate) fn next_breakpoint(&self, select: f64) -> Option<f64> {
        self.x.get(self.passed(select)).copied()
    }

    /// Every column of the segment that contains `select`, evaluated at `at`, into `out` (a
    /// table source's output).
    pub(crate) fn row_into(&self, select: f64, at: f64, out: &mut [f64]) {
        for (col, y) in out.iter_mut().enumerate() {
            *y = self.value(select, at, col);
        }
    }

    /// Column `col` of the segment that contains `select`, evaluated at `at` (held or extended
    /// beyond the ends).
    pub(crate) fn value(&self, select: f64, at: f64, col: usize) -> f64 {
        let n = self.x.len();
        let y = |i: usize| self.y[i * self.width + col];
        let passed = self.passed(select);
        if self.hold {
            return y(passed.saturating_sub(1));
        }
        if !self.linear {
            if passed == 0 {
                return y(0);
            }
            if passed == n {
                return y(n - 1);
            }
        }
        let i = passed.saturating_sub(1).min(n - 2);
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        y(i) + (y(i + 1) - y(i)) * (at - x0) / (x1 - x0)
    }
}

//! `signals.csv`: first column `t`, then one column per scalar signal (vector elements as
//! `name[i]`), one row per recorded step, numbers in Rust's shortest round-trip form.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::sim::Recorder;

/// Rows written between two looks at the `abandon` flag.
const ROWS_PER_CHECK: usize = 4096;

/// Writes the recorded columns as CSV to `path`; stops with an error (`Interrupted`) when
/// `abandon` is set (a second Ctrl-C during a long write).
pub fn write_signals(
    path: &Path,
    log: &Recorder,
    abandon: Option<&AtomicBool>,
) -> std::io::Result<()> {
    let file = std::fs::File::create(path)?;
    let mut w = ::csv::Writer::from_writer(std::io::BufWriter::new(file));
    let header = std::iter::once("t").chain(log.columns.iter().map(|c| c.name.as_str()));
    w.write_record(header).map_err(std::io::Error::other)?;
    let mut buffer = FloatText::default();
    for k in 0..log.len() {
        if k % ROWS_PER_CHECK == 0 && abandon.is_some_and(|a| a.load(Ordering::Relaxed)) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "writing stopped by a second interrupt",
            ));
        }
        w.write_field(buffer.format(log.t[k]))
            .map_err(std::io::Error::other)?;
        for &v in log.row(k) {
            w.write_field(buffer.format(v))
                .map_err(std::io::Error::other)?;
        }
        w.write_record(None::<&[u8]>)
            .map_err(std::io::Error::other)?;
    }
    let mut inner = w
        .into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    inner.flush()?;
    inner.get_ref().sync_all()
}

/// A reusable buffer for formatting floats without a fresh allocation per number.
#[derive(Default)]
struct FloatText(String);

impl FloatText {
    /// The shortest text that reads back as exactly `v`: Rust's `{}` (as `0.25`, `1250`)
    /// between 1e-5 and 1e16 in magnitude, its `{:e}` (as `1e-300`) outside, so no number takes
    /// more than about 24 bytes.
    fn format(&mut self, v: f64) -> &str {
        use std::fmt::Write as _;
        self.0.clear();
        let a = v.abs();
        let _ = if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
            write!(self.0, "{v}")
        } else {
            write!(self.0, "{v:e}")
        };
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::FloatText;

    #[test]
    fn numbers_are_short_and_round_trip() {
        let mut f = FloatText::default();
        for (v, text) in [
            (0.25, "0.25"),
            (1250.0, "1250"),
            (1e-300, "1e-300"),
            (-2.5e20, "-2.5e20"),
            (1e-5, "0.00001"),
            (0.1 + 0.2, "0.30000000000000004"),
            (0.0, "0"),
        ] {
            assert_eq!(f.format(v), text);
            assert_eq!(f.format(v).parse::<f64>().unwrap(), v);
        }
        for k in -320..300 {
            let v = 1.2345678901234567 * 10f64.powi(k);
            let t = f.format(v).to_string();
            assert!(t.len() <= 24, "{t}");
            assert_eq!(t.parse::<f64>().unwrap(), v);
        }
    }
}

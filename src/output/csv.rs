//! `signals.csv`: first column `t`, then one column per scalar signal (vector elements as
//! `name[i]`), one row per recorded step, numbers in Rust's shortest round-trip form.

use std::io::Write;
use std::path::Path;

use crate::sim::Recorder;

/// Writes the recorded columns as CSV to `path`.
pub fn write_signals(path: &Path, log: &Recorder) -> std::io::Result<()> {
    let file = std::fs::File::create(path)?;
    let mut w = ::csv::Writer::from_writer(std::io::BufWriter::new(file));
    let header = std::iter::once("t").chain(log.columns.iter().map(|c| c.name.as_str()));
    w.write_record(header).map_err(std::io::Error::other)?;
    let mut buffer = FloatText::default();
    for k in 0..log.len() {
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
    fn format(&mut self, v: f64) -> &str {
        use std::fmt::Write as _;
        self.0.clear();
        let _ = write!(self.0, "{v}");
        &self.0
    }
}

//! Columnar results in Apache Parquet (snappy-compressed; read by pandas, polars, DuckDB):
//! - signals: `t` (s) and one DOUBLE column per logged scalar signal, with a `case` column
//!   (INT64) in front for a sweep, one row group per case in the order the cases finished.
//!   A signal that some cases do not
//!   have (a variant without that block) is null in their rows.
//! - a sweep's table: one row per case, its settings, status and metrics; a column whose
//!   every value is a whole number (or empty) is INT64, a number DOUBLE, `true`/`false`
//!   BOOLEAN, any other UTF-8 text; empty values are null.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::Arc;

use indexmap::IndexMap;
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::{
    SerializedColumnWriter, SerializedFileWriter, SerializedRowGroupWriter,
};
use parquet::schema::types::Type;

use crate::sim::Recorder;

fn io(e: parquet::errors::ParquetError) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

fn column(name: &str, physical: Physical, required: bool) -> std::io::Result<Arc<Type>> {
    let mut builder = Type::primitive_type_builder(name, physical).with_repetition(if required {
        Repetition::REQUIRED
    } else {
        Repetition::OPTIONAL
    });
    if physical == Physical::BYTE_ARRAY {
        builder = builder.with_logical_type(Some(LogicalType::String));
    }
    builder.build().map(Arc::new).map_err(io)
}

fn writer(
    path: &Path,
    name: &str,
    fields: Vec<Arc<Type>>,
) -> std::io::Result<SerializedFileWriter<BufWriter<File>>> {
    let schema = Type::group_type_builder(name)
        .with_fields(fields)
        .build()
        .map_err(io)?;
    let properties = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("blocksim {}", env!("CARGO_PKG_VERSION")))
        .build();
    let file = BufWriter::new(File::create(path)?);
    SerializedFileWriter::new(file, Arc::new(schema), Arc::new(properties)).map_err(io)
}

/// Writes a file's footer and flushes it to disk.
fn close(writer: SerializedFileWriter<BufWriter<File>>) -> std::io::Result<()> {
    writer
        .into_inner()
        .map_err(io)?
        .into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))?
        .sync_all()
}

/// A signals file being written, one row group per run.
pub struct SignalsWriter {
    writer: SerializedFileWriter<BufWriter<File>>,
    /// The signal columns, in file order.
    columns: Vec<String>,
    /// Whether rows carry a `case` column (a sweep).
    cases: bool,
}

impl SignalsWriter {
    /// A file at `path` with `t` and the signal `columns` (and `case` first, for a sweep).
    pub fn create(path: &Path, columns: Vec<String>, cases: bool) -> std::io::Result<Self> {
        let mut fields = Vec::with_capacity(columns.len() + 2);
        if cases {
            fields.push(column("case", Physical::INT64, true)?);
        }
        fields.push(column("t", Physical::DOUBLE, true)?);
        for name in &columns {
            // a sweep's signal may be missing from some cases
            fields.push(column(name, Physical::DOUBLE, !cases)?);
        }
        Ok(Self {
            writer: writer(path, "signals", fields)?,
            columns,
            cases,
        })
    }

    /// Writes the rows of one run (sweep case `case`) as a row group.
    pub fn write(&mut self, case: Option<usize>, log: &Recorder) -> std::io::Result<()> {
        let rows = log.len();
        let width = log.columns.len();
        let position: IndexMap<&str, usize> = (log.columns.iter().enumerate())
            .map(|(i, c)| (c.name.as_str(), i))
            .collect();
        let mut group = self.writer.next_row_group().map_err(io)?;
        if self.cases {
            let mut c = next_column(&mut group)?;
            let index = case.unwrap_or(0) as i64;
            c.typed::<Int64Type>()
                .write_batch(&vec![index; rows], None, None)
                .map_err(io)?;
            c.close().map_err(io)?;
        }
        let mut c = next_column(&mut group)?;
        c.typed::<DoubleType>()
            .write_batch(&log.t, None, None)
            .map_err(io)?;
        c.close().map_err(io)?;
        let mut values = Vec::with_capacity(rows);
        for name in &self.columns {
            let mut c = next_column(&mut group)?;
            values.clear();
            match position.get(name.as_str()) {
                Some(&j) => {
                    values.extend((0..rows).map(|k| log.data[k * width + j]));
                    let defined = vec![1i16; rows];
                    let levels = self.cases.then_some(defined.as_slice());
                    c.typed::<DoubleType>()
                        .write_batch(&values, levels, None)
                        .map_err(io)?;
                }
                None => {
                    c.typed::<DoubleType>()
                        .write_batch(&[], Some(&vec![0i16; rows]), None)
                        .map_err(io)?;
                }
            }
            c.close().map_err(io)?;
        }
        group.close().map_err(io)?;
        Ok(())
    }

    /// Writes the footer and flushes the file to disk.
    pub fn finish(self) -> std::io::Result<()> {
        close(self.writer)
    }
}

/// The next column of a row group being written.
fn next_column<'a, W: std::io::Write + Send>(
    group: &'a mut SerializedRowGroupWriter<'_, W>,
) -> std::io::Result<SerializedColumnWriter<'a>> {
    group
        .next_column()
        .map_err(io)?
        .ok_or_else(|| std::io::Error::other("parquet: fewer columns than the schema"))
}

/// The rows of one run's signals in a file of their own.
pub fn write_signals(path: &Path, log: &Recorder) -> std::io::Result<()> {
    let columns = log.columns.iter().map(|c| c.name.clone()).collect();
    let mut writer = SignalsWriter::create(path, columns, false)?;
    writer.write(None, log)?;
    writer.finish()
}

/// What a table column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Whole,
    Number,
    Flag,
    Text,
}

/// The cells of column `name`, row by row (empty where a row lacks it).
fn cells<'a>(
    rows: &'a [IndexMap<String, String>],
    name: &'a str,
) -> impl Iterator<Item = &'a str> + 'a {
    rows.iter()
        .map(move |r| r.get(name).map_or("", String::as_str))
}

/// A sweep's table (one row per case, its cells as text) with typed columns.
pub fn write_table(path: &Path, rows: &[IndexMap<String, String>]) -> std::io::Result<()> {
    let mut names: Vec<&str> = Vec::new();
    for row in rows {
        for name in row.keys() {
            if !names.contains(&name.as_str()) {
                names.push(name);
            }
        }
    }
    let kinds: Vec<Kind> = names
        .iter()
        .map(|name| {
            let mut filled = cells(rows, name).filter(|v| !v.is_empty()).peekable();
            if filled.peek().is_none() {
                Kind::Text
            } else if cells(rows, name).all(|v| v.is_empty() || v.parse::<i64>().is_ok()) {
                Kind::Whole
            } else if cells(rows, name).all(|v| v.is_empty() || v.parse::<f64>().is_ok()) {
                Kind::Number
            } else if cells(rows, name).all(|v| matches!(v, "" | "true" | "false")) {
                Kind::Flag
            } else {
                Kind::Text
            }
        })
        .collect();
    let fields = names
        .iter()
        .zip(&kinds)
        .map(|(name, kind)| {
            let physical = match kind {
                Kind::Whole => Physical::INT64,
                Kind::Number => Physical::DOUBLE,
                Kind::Flag => Physical::BOOLEAN,
                Kind::Text => Physical::BYTE_ARRAY,
            };
            column(name, physical, false)
        })
        .collect::<std::io::Result<Vec<_>>>()?;
    let mut writer = writer(path, "sweep", fields)?;
    let mut group = writer.next_row_group().map_err(io)?;
    for (name, kind) in names.iter().zip(&kinds) {
        let mut c = group
            .next_column()
            .map_err(io)?
            .ok_or_else(|| std::io::Error::other("parquet: fewer columns than the schema"))?;
        let levels: Vec<i16> = cells(rows, name)
            .map(|v| i16::from(!v.is_empty()))
            .collect();
        let filled = cells(rows, name).filter(|v| !v.is_empty());
        match kind {
            Kind::Whole => {
                let values: Vec<i64> = filled.filter_map(|v| v.parse().ok()).collect();
                c.typed::<Int64Type>()
                    .write_batch(&values, Some(&levels), None)
                    .map_err(io)?;
            }
            Kind::Number => {
                let values: Vec<f64> = filled.filter_map(|v| v.parse().ok()).collect();
                c.typed::<DoubleType>()
                    .write_batch(&values, Some(&levels), None)
                    .map_err(io)?;
            }
            Kind::Flag => {
                let values: Vec<bool> = filled.map(|v| v == "true").collect();
                c.typed::<BoolType>()
                    .write_batch(&values, Some(&levels), None)
                    .map_err(io)?;
            }
            Kind::Text => {
                let values: Vec<ByteArray> = filled.map(ByteArray::from).collect();
                c.typed::<ByteArrayType>()
                    .write_batch(&values, Some(&levels), None)
                    .map_err(io)?;
            }
        }
        c.close().map_err(io)?;
    }
    group.close().map_err(io)?;
    close(writer)
}

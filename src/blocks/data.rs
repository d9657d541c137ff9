//! Signals from data files: `from_csv` reads columns of a CSV file (path relative to the
//! diagram) into a table of time, interpolated linearly or held, with the sources' left-limit
//! rule and breakpoints.

use super::kit::{TIME_TOL, Table, reached};
use super::params::typed::{DataFile, Names};
use super::params::{BuildError, Params};
use super::{Block, BlockSpec, BlockType, Context, Family, Fault, Outputs, PortSpec};
use crate::suggest::did_you_mean;

/// The data block types.
pub const TYPES: &[BlockType] = &[FROM_CSV];

/// `from_csv`: columns of a CSV file as a signal of time.
pub const FROM_CSV: BlockType = BlockType {
    name: "from_csv",
    family: Family::Sources,
    summary: "A signal from the columns of a CSV file, interpolated in time",
    doc: "Reads `file` (a path relative to the diagram, within its project) once, when the \
          diagram is built: a header row naming the columns, then one row per time point \
          (strictly increasing in the column `time`). out holds the chosen `columns` (all the \
          others when absent), in order: interpolated linearly (`linear`) or held from each \
          row to the next (`zoh`), the segment chosen at the step's start (the left-limit \
          rule) and every row a breakpoint a variable step lands on. Before the first and \
          after the last row: hold the end values, extend the end segments (`linear`), or \
          stop the run (`error`). A missing file, an unknown column, a time that does not \
          increase or a cell that is not a number is an error naming the file, row and \
          column.\n\
          Simulink: From Spreadsheet / From File; bdsim: —.",
    params: FromCsvParams::SPECS,
    build: build_from_csv,
};

crate::param_choice! {
    /// Between the rows of a data file.
    enum Interpolation { Linear = "linear", Zoh = "zoh" }
}

crate::param_choice! {
    /// Outside a data file's time span.
    enum OutOfSpan { Hold = "hold", Linear = "linear", Error = "error" }
}

crate::block_params! {
    /// The parameters of `from_csv`.
    struct FromCsvParams {
        file: DataFile, example_yaml "diagrams/data/speed_profile.csv", "", "the CSV file, relative to the diagram's folder";
        columns: Option<Names>, "", "the columns to output, in order (absent: every column but the time)";
        time: String = t, "", "the time column's header (s)";
        interpolation: Interpolation = linear, "", "between rows: linear, or zero-order hold";
        extrapolation: OutOfSpan = hold, "", "outside the data's time span: hold the end values, extend the end segments, or stop the run";
    }
}

/// The columns read from a file: the time and the chosen values, row by row.
#[derive(Debug)]
struct Columns {
    names: Vec<String>,
    time: Vec<f64>,
    /// One row of `names.len()` values per time point, concatenated.
    values: Vec<f64>,
}

/// Reads `path`'s `time` column and the `wanted` ones (`None`: all others); `shown` names the
/// file in messages.
fn read_columns(
    bytes: &[u8],
    shown: &str,
    time: &str,
    wanted: Option<&[String]>,
) -> Result<Columns, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| format!("{shown}: row 1 (the header): {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    let find = |name: &str| -> Result<usize, String> {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            format!(
                "{shown}: no column `{name}` in the header (row 1){}; the columns: {}",
                did_you_mean(name, headers.iter().map(String::as_str)),
                headers.join(", ")
            )
        })
    };
    let t_col = find(time)?;
    let names: Vec<String> = match wanted {
        Some(names) => names.to_vec(),
        None => headers
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != t_col)
            .map(|(_, h)| h.clone())
            .collect(),
    };
    if names.is_empty() {
        return Err(format!(
            "{shown}: no column to output besides the time `{time}`"
        ));
    }
    let cols: Vec<usize> = names.iter().map(|n| find(n)).collect::<Result<_, _>>()?;
    let mut columns = Columns {
        names,
        time: Vec::new(),
        values: Vec::new(),
    };
    let mut record = csv::ByteRecord::new();
    let mut row = 1;
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(false) => break,
            Ok(true) => row += 1,
            Err(e) => return Err(format!("{shown}: row {}: {e}", row + 1)),
        }
        let cell = |c: usize| -> Result<f64, String> {
            let raw = record.get(c).unwrap_or_default();
            std::str::from_utf8(raw)
                .ok()
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{shown}: row {row}, column `{}` ({}): `{}` is not a finite number",
                        headers[c],
                        c + 1,
                        String::from_utf8_lossy(raw)
                    )
                })
        };
        let t = cell(t_col)?;
        if let Some(&previous) = columns.time.last()
            && t <= previous
        {
            return Err(format!(
                "{shown}: row {row}, column `{time}`: the time {t} does not increase (the row before has {previous}); rows must be in strictly increasing time"
            ));
        }
        columns.time.push(t);
        for &c in &cols {
            columns.values.push(cell(c)?);
        }
    }
    if columns.time.len() < 2 {
        return Err(format!(
            "{shown}: {} data row(s); a signal needs at least two",
            columns.time.len()
        ));
    }
    Ok(columns)
}

fn build_from_csv(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let q = FromCsvParams::read(p)?;
    let path = q.file.0;
    let shown = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let bytes = crate::files::read_limited(&path, crate::files::MAX_DATA_BYTES, "data file")
        .map_err(|e| BuildError::param("file", e))?;
    let wanted = q.columns.map(|names| names.0);
    let columns = read_columns(&bytes, &shown, &q.time, wanted.as_deref())
        .map_err(|e| BuildError::param("file", e))?;
    let width = columns.names.len();
    Ok(Box::new(FromCsv {
        table: Table::from_columns(
            columns.time,
            columns.values,
            width,
            q.extrapolation == OutOfSpan::Linear,
            q.interpolation == Interpolation::Zoh,
        ),
        names: columns.names,
        file: shown,
        strict: q.extrapolation == OutOfSpan::Error,
    }))
}

#[derive(Debug)]
struct FromCsv {
    table: Table,
    names: Vec<String>,
    file: String,
    /// Outside the data's span the run stops.
    strict: bool,
}

impl Block for FromCsv {
    fn spec(&self) -> BlockSpec {
        BlockSpec::source(vec![PortSpec::new(
            "out",
            self.names.len(),
            "-",
            "the chosen columns at t",
        )])
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let (first, last) = self.table.span();
        // a stage time outside the rows, before the first or past the last
        let beyond = ctx.t > last + TIME_TOL * last.abs().max(1.0);
        if self.strict && (!reached(ctx.t, first) || beyond) {
            return Err(Fault::new(format!(
                "t = {} lies outside the data of `{}` ({first} … {last} s); use `extrapolation: hold` or `linear` to go beyond",
                ctx.t, self.file
            )));
        }
        self.table.row_into(ctx.t_step, ctx.t, y.port(0));
        Ok(())
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.table.next_breakpoint(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_by_name_and_errors_that_name_file_row_and_column() {
        let text = b"t, a, b\n0, 1, 10\n1, 3, 20\n2, 5, 40\n";
        let c = read_columns(
            text,
            "d.csv",
            "t",
            Some(&["b".to_string(), "a".to_string()]),
        )
        .unwrap();
        assert_eq!(c.time, [0.0, 1.0, 2.0]);
        assert_eq!(c.values, [10.0, 1.0, 20.0, 3.0, 40.0, 5.0]);
        let all = read_columns(text, "d.csv", "t", None).unwrap();
        assert_eq!(all.names, ["a", "b"]);
        let err = |bytes: &[u8], cols: Option<&[String]>| {
            read_columns(bytes, "d.csv", "t", cols).unwrap_err()
        };
        let unknown = err(text, Some(&["c".to_string()]));
        assert!(
            unknown.contains("no column `c`") && unknown.contains("t, a, b"),
            "{unknown}"
        );
        let bad = err(b"t,a\n0,1\n1,x\n", None);
        assert!(
            bad.contains("row 3, column `a` (2): `x` is not a finite number"),
            "{bad}"
        );
        let back = err(b"t,a\n0,1\n2,1\n1,1\n", None);
        assert!(
            back.contains("row 4, column `t`: the time 1 does not increase"),
            "{back}"
        );
        assert!(err(b"t,a\n0,1\n", None).contains("at least two"));
    }
}

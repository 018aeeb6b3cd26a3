//! The one way every CSV file of granresp is written and read: a serde row type per file
//! ([`Row`]), its documented columns ([`Column`]: name, unit, meaning; the README's "Output
//! files" section lists them and `tests/output_files.rs` checks that it does), and the `csv`
//! crate underneath. A writer and its reader share the row type, so a file can only hold
//! what its reader reads.
//!
//! Numbers keep today's text: floats are written in Rust's shortest round-trip form (`{:?}`,
//! e.g. `0.25`, `1.0`, `1e-9`, `-0.0`, `NaN`) through [`round_trip`], or in the plain form of
//! `{}` (`1`, `0.25`) through [`plain`] where a column always had it, so the bytes of every
//! file are those of the hand-written writers they replace, and reading gives the bits back.
//!
//! Reading checks that the header starts with the row type's columns (more columns may follow
//! and are ignored: a newer writer's extra column does not break an older reader), skips blank
//! lines, trims fields, and reports a bad value as one line naming the file, the line and the
//! column.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One column of a table: its header name, its unit and what it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// The header name.
    pub name: &'static str,
    /// The unit (`<D>` the mean diameter, `<m> g` the mean grain weight, `1` dimensionless,
    /// `-` for labels, counts and flags).
    pub unit: &'static str,
    /// What the column holds.
    pub meaning: &'static str,
}

/// Shorthand for a [`Column`].
pub const fn col(name: &'static str, unit: &'static str, meaning: &'static str) -> Column {
    Column { name, unit, meaning }
}

/// A row type of one CSV file: serde gives its fields in the order of [`Row::COLUMNS`].
pub trait Row: Serialize + DeserializeOwned {
    /// The file (or file pattern) this row type is written to, e.g. `ensemble.csv`.
    const FILE: &'static str;
    /// The columns, in order (the serde field names).
    const COLUMNS: &'static [Column];

    /// The header line, without the newline.
    fn header() -> String {
        Self::COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>().join(",")
    }

    /// The columns as the markdown table of the README's "Output files" section:
    /// `| column | unit | meaning |`, one line per column.
    fn markdown() -> String {
        let mut s = String::from("| column | unit | meaning |\n| --- | --- | --- |\n");
        for c in Self::COLUMNS {
            s.push_str(&format!("| `{}` | `{}` | {} |\n", c.name, c.unit, c.meaning));
        }
        s
    }
}

/// Why a table could not be read; one line naming the file and, for a row, the line and column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The header does not start with the row type's columns.
    #[error("{path}:1: expected the header {expected}, got '{got}'")]
    Header {
        /// The table's name.
        path: String,
        /// The header the row type writes.
        expected: String,
        /// The header line found.
        got: String,
    },
    /// A row that cannot be read.
    #[error("{path}:{line}: {what}")]
    Row {
        /// The table's name.
        path: String,
        /// The 1-based line number.
        line: u64,
        /// What is wrong (the column and the value).
        what: String,
    },
}

/// The CSV text of `rows` of `R`: the header, then one line per row (`\n` line ends).
pub fn to_csv<'a, R: Row + 'a>(rows: impl IntoIterator<Item = &'a R>) -> String {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    let mut text = R::header();
    text.push('\n');
    for r in rows {
        w.serialize(r).expect("a row of numbers and labels serializes to memory");
    }
    let body = w.into_inner().expect("writing to memory cannot fail");
    text.push_str(std::str::from_utf8(&body).expect("rows are UTF-8"));
    text
}

/// The CSV text of rows of `R` each led by the values of `keys` (a study's varied keys, one
/// column each): the header `keys..., R's columns`, then per row its key values and the row.
pub fn to_csv_keyed<'a, R: Row + 'a>(keys: &[String], rows: impl IntoIterator<Item = (&'a [String], &'a R)>) -> String {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    let header = keys.iter().map(String::as_str).chain(R::COLUMNS.iter().map(|c| c.name));
    w.write_record(header).expect("writing to memory cannot fail");
    for (values, r) in rows {
        for v in values {
            w.write_field(v).expect("writing to memory cannot fail");
        }
        w.serialize(r).expect("a row of numbers and labels serializes to memory");
    }
    String::from_utf8(w.into_inner().expect("writing to memory cannot fail")).expect("rows are UTF-8")
}

/// Appends one row of `R` to `text` (for tables written as the run goes, such as `log.csv`).
pub fn append_row<R: Row>(text: &mut String, row: &R) {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    w.serialize(row).expect("a row of numbers and labels serializes to memory");
    let line = w.into_inner().expect("writing to memory cannot fail");
    text.push_str(std::str::from_utf8(&line).expect("rows are UTF-8"));
}

/// Reads the rows of `R` from the CSV `text`; `src` names it in errors.
pub fn from_csv<R: Row>(text: &str, src: &str) -> Result<Vec<R>, TableError> {
    let mut r = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).from_reader(text.as_bytes());
    let header_error = || TableError::Header {
        path: src.to_string(),
        expected: R::header(),
        got: text.lines().next().unwrap_or("").trim().to_string(),
    };
    let headers = r.headers().map_err(|_| header_error())?.clone();
    let names: Vec<&str> = headers.iter().collect();
    let want: Vec<&str> = R::COLUMNS.iter().map(|c| c.name).collect();
    if names.len() < want.len() || names[..want.len()] != want[..] {
        return Err(header_error());
    }
    let mut rows = Vec::new();
    for record in r.records() {
        let record = record.map_err(|e| row_error(src, &e, &names, R::COLUMNS, None))?;
        if record.len() < want.len() {
            let line = record.position().map_or(0, |p| p.line());
            let what =
                format!("missing column {} ({} fields, expected {})", want[record.len()], record.len(), want.len());
            return Err(TableError::Row { path: src.to_string(), line, what });
        }
        rows.push(
            record
                .deserialize::<R>(Some(&headers))
                .map_err(|e| row_error(src, &e, &names, R::COLUMNS, Some(&record)))?,
        );
    }
    Ok(rows)
}

/// The [`TableError::Row`] of a csv error, naming the column of a bad value. The csv crate
/// names the field of a parse error but not of a message of a reader of labels and flags
/// (which quote the value, `'2' must be 0 or 1`): that column is the last one of `columns`
/// without a unit (`-`) whose field in `record` holds the quoted value.
fn row_error(
    src: &str,
    e: &csv::Error,
    names: &[&str],
    columns: &[Column],
    record: Option<&csv::StringRecord>,
) -> TableError {
    let line = e.position().map_or(0, |p| p.line());
    let what = match e.kind() {
        csv::ErrorKind::Deserialize { err, .. } => {
            let message = deserialize_message(err);
            let quoted = message.split('\'').nth(1);
            let field = err.field().map(|k| k as usize).or_else(|| {
                let (record, quoted) = (record?, quoted?);
                let holds = |k: &usize| record.get(*k) == Some(quoted) && columns[*k].unit == "-";
                (0..columns.len().min(record.len())).rev().find(holds)
            });
            match field {
                Some(k) => format!("column {}: {message}", names.get(k).copied().unwrap_or("?")),
                None => message,
            }
        }
        _ => e.to_string(),
    };
    TableError::Row { path: src.to_string(), line, what }
}

/// The message of a value error, without the csv crate's own position prefix.
fn deserialize_message(err: &csv::DeserializeError) -> String {
    match err.kind() {
        csv::DeserializeErrorKind::Message(m) => m.clone(),
        csv::DeserializeErrorKind::ParseFloat(e) => format!("not a number ({e})"),
        csv::DeserializeErrorKind::ParseInt(e) => format!("not an integer ({e})"),
        other => other.to_string(),
    }
}

/// A float in the shortest round-trip form of `{:?}` (`1.0`, `0.25`, `1e-9`, `-0.0`, `NaN`).
pub fn round_trip<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:?}"))
}

/// A float in the plain form of `{}` (`1`, `0.25`), for the columns that always had it (the
/// depths of the probes).
pub fn plain<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v}"))
}

/// Optional floats in the [`round_trip`] form, an empty field for None.
pub fn round_trip_opt<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => round_trip(v, s),
        None => s.serialize_str(""),
    }
}

/// A flag written as `0` or `1`.
pub fn flag<S: Serializer>(v: &bool, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u8(*v as u8)
}

/// A flag read from `0` or `1` (anything else is refused).
pub fn read_flag<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
    match <&str>::deserialize(d)? {
        "0" => Ok(false),
        "1" => Ok(true),
        other => Err(serde::de::Error::custom(format!("'{other}' must be 0 or 1"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    struct Sample {
        #[serde(serialize_with = "plain")]
        depth: f64,
        #[serde(serialize_with = "round_trip")]
        value: f64,
        count: usize,
        #[serde(serialize_with = "flag", deserialize_with = "read_flag")]
        on: bool,
    }

    impl Row for Sample {
        const FILE: &'static str = "sample.csv";
        const COLUMNS: &'static [Column] = &[
            col("depth", "1", "a depth"),
            col("value", "1", "a value"),
            col("count", "-", "a count"),
            col("on", "-", "a flag"),
        ];
    }

    #[test]
    fn floats_keep_the_text_of_debug_and_display_and_read_back_bit_exactly() {
        let rows = [
            Sample { depth: 1.0, value: 1e-9, count: 3, on: true },
            Sample { depth: 0.25, value: -0.0, count: 0, on: false },
            Sample { depth: 0.5, value: 0.1 + 0.2, count: 7, on: true },
        ];
        let text = to_csv(&rows);
        assert_eq!(text, "depth,value,count,on\n1,1e-9,3,1\n0.25,-0.0,0,0\n0.5,0.30000000000000004,7,1\n");
        let back: Vec<Sample> = from_csv(&text, "s.csv").unwrap();
        assert_eq!(back, rows);
        assert!(back[1].value.is_sign_negative());
    }

    #[test]
    fn keyed_rows_lead_with_their_key_values_quoted_where_needed() {
        let row = Sample { depth: 1.0, value: 0.5, count: 2, on: true };
        let keys = ["contact.mu".to_string(), "label".to_string()];
        let values = ["0.3".to_string(), "a,b".to_string()];
        let text = to_csv_keyed(&keys, [(&values[..], &row)]);
        assert_eq!(text, "contact.mu,label,depth,value,count,on\n0.3,\"a,b\",1,0.5,2,1\n");
    }

    #[test]
    fn the_header_must_start_with_the_columns_and_extra_columns_are_ignored() {
        let e = from_csv::<Sample>("depth,count\n1,2\n", "s.csv").unwrap_err();
        assert_eq!(e.to_string(), "s.csv:1: expected the header depth,value,count,on, got 'depth,count'");
        let rows: Vec<Sample> = from_csv("depth,value,count,on,later\n1,2,3,0,x\n\n", "s.csv").unwrap();
        assert_eq!(rows, [Sample { depth: 1.0, value: 2.0, count: 3, on: false }]);
    }

    #[test]
    fn a_bad_value_names_the_line_and_the_column() {
        let e = from_csv::<Sample>("depth,value,count,on\n1,2,3,0\n1,x,3,0\n", "s.csv").unwrap_err();
        assert!(e.to_string().starts_with("s.csv:3: column value: not a number"), "{e}");
        let e = from_csv::<Sample>("depth,value,count,on\n1,2,3,2\n", "s.csv").unwrap_err();
        assert_eq!(e.to_string(), "s.csv:2: column on: '2' must be 0 or 1");
        let e = from_csv::<Sample>("depth,value,count,on\n1,2\n", "s.csv").unwrap_err();
        assert_eq!(e.to_string(), "s.csv:2: missing column count (2 fields, expected 4)");
    }
}

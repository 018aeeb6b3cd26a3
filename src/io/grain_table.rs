//! Grain tables (SPEC section 8): CSV with the header `id,x,y,r,vx,vy,omega,fixed`, one grain
//! per line, `fixed` 0 or 1. Extra columns may follow; they are ignored on read and never
//! written.
//!
//! Coordinates are those of the simulation (`x` horizontal in `[0, W)`, `y` up), velocities
//! and `omega` (counter-clockwise positive) in the scene's units.
//!
//! Reading refuses, with one line naming the file, the line and the column or value: a missing
//! or wrong header, a row whose number of fields differs from the header's, a value that is not
//! a number, a NaN or infinite value, `r <= 0`, `fixed` other than 0/1, ids that are not exactly
//! `0..n-1`, and an empty table. Records come back sorted by id, with `tag = id`.
//!
//! Writing uses the shortest round-trip float formatting (`{:?}`), so write -> read is bit-exact
//! (including `-0.0`), and is atomic (a unique temporary, sync, rename).
//!
//! Owns the file format only; nothing here computes physics.

use crate::engine::{GrainRecord, Tag};
use crate::io::input_file::{max_table_bytes, read_limited};
use crate::io::table::{Column, Row, col, flag, read_flag, round_trip, to_csv};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use crate::io::atomic::write_atomic;

/// The required columns, in order, of every grain table (those of [`GrainLine`]).
pub const GRAIN_TABLE_HEADER: [&str; 8] = ["id", "x", "y", "r", "vx", "vy", "omega", "fixed"];

/// One line of a grain table (`grains.csv`, `final.csv`, the `--grains` input).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct GrainLine {
    pub id: Tag,
    #[serde(serialize_with = "round_trip")]
    pub x: f64,
    #[serde(serialize_with = "round_trip")]
    pub y: f64,
    #[serde(serialize_with = "round_trip")]
    pub r: f64,
    #[serde(serialize_with = "round_trip")]
    pub vx: f64,
    #[serde(serialize_with = "round_trip")]
    pub vy: f64,
    #[serde(serialize_with = "round_trip")]
    pub omega: f64,
    #[serde(serialize_with = "flag", deserialize_with = "read_flag")]
    pub fixed: bool,
}

impl Row for GrainLine {
    const FILE: &'static str = "grains.csv";
    const COLUMNS: &'static [Column] = &[
        col("id", "-", "the grain's tag: mobile grains 0..N row by row of the preparation grid, then the bottom line"),
        col("x", "L", "centre, horizontal (periodic, in [0, W))"),
        col("y", "L", "centre, vertical, up (the bottom line's centres at y = 0)"),
        col("r", "L", "radius"),
        col("vx", "L/T", "velocity, x"),
        col("vy", "L/T", "velocity, y"),
        col("omega", "1/T", "angular velocity, counter-clockwise positive"),
        col("fixed", "-", "1 for a fixed (bottom, infinite-mass) grain, else 0"),
    ];
}

impl From<&GrainRecord> for GrainLine {
    fn from(g: &GrainRecord) -> GrainLine {
        GrainLine { id: g.tag, x: g.x, y: g.y, r: g.r, vx: g.vx, vy: g.vy, omega: g.omega, fixed: g.fixed }
    }
}

/// Longest excerpt of an offending value quoted in an error message.
const MAX_QUOTED: usize = 40;

/// A refused grain table; every variant displays as one line naming the file (and, where one
/// applies, the line number and the offending column or value).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GrainTableError {
    /// The file could not be read (or is not UTF-8).
    #[error("{file}: cannot read grain table: {reason}")]
    Read {
        /// The table's file name.
        file: String,
        /// Why it could not be read.
        reason: String,
    },
    /// No header line at all.
    #[error("{file}: empty grain table (expected the header `id,x,y,r,vx,vy,omega,fixed`)")]
    Empty {
        /// The table's file name.
        file: String,
    },
    /// A header without any grain line.
    #[error("{file}: line {line}: the grain table has a header but no grains")]
    NoGrains {
        /// The table's file name.
        file: String,
        /// The 1-based line number of the header.
        line: usize,
    },
    /// The header does not start with the required columns.
    #[error(
        "{file}: line {line}: header column {column} is {found}, expected `{expected}` (the header must start with `id,x,y,r,vx,vy,omega,fixed`)"
    )]
    Header {
        /// The table's file name.
        file: String,
        /// The 1-based line number of the header.
        line: usize,
        /// The 1-based position of the wrong column.
        column: usize,
        /// The column name found (quoted), or `missing`.
        found: String,
        /// The column name required at that position.
        expected: &'static str,
    },
    /// A row with a different number of fields than the header.
    #[error("{file}: line {line}: {found} fields, expected {expected} as in the header")]
    FieldCount {
        /// The table's file name.
        file: String,
        /// The 1-based line number of the row.
        line: usize,
        /// The number of fields in the row.
        found: usize,
        /// The number of columns in the header.
        expected: usize,
    },
    /// An impossible value in one column.
    #[error("{file}: line {line}: column `{column}`: value {value} {reason}")]
    Value {
        /// The table's file name.
        file: String,
        /// The 1-based line number of the row.
        line: usize,
        /// The column's name.
        column: &'static str,
        /// The offending value (an excerpt, quoted).
        value: String,
        /// Why the value is refused.
        reason: String,
    },
    /// Ids that are not exactly `0..n-1`.
    #[error("{file}: line {line}: column `id`: {reason}")]
    Ids {
        /// The table's file name.
        file: String,
        /// The 1-based line number of the offending row.
        line: usize,
        /// What is wrong with the ids.
        reason: String,
    },
}

/// Reads and checks the grain table at `path` (see the module documentation).
pub fn read_grain_table(path: &Path) -> Result<Vec<GrainRecord>, GrainTableError> {
    let file = path.display().to_string();
    let bytes = read_limited(path, max_table_bytes(), "a grain table (a 64th of the memory limit)")
        .map_err(|e| GrainTableError::Read { file: file.clone(), reason: e.to_string() })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        GrainTableError::Read { file: file.clone(), reason: format!("line {line}: not valid UTF-8 text") }
    })?;
    parse_grain_table(&text, &file)
}

/// Parses and checks a grain table; `source` names it in errors (a file name).
pub fn parse_grain_table(text: &str, source: &str) -> Result<Vec<GrainRecord>, GrainTableError> {
    let file = || source.to_string();
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .split('\n')
        .enumerate()
        .map(|(k, l)| (k + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| !l.trim().is_empty());

    let Some((header_line, header)) = lines.next() else {
        return Err(GrainTableError::Empty { file: file() });
    };
    let columns = split_fields(header);
    for (k, &expected) in GRAIN_TABLE_HEADER.iter().enumerate() {
        match columns.get(k) {
            Some(c) if c == expected => {}
            found => {
                return Err(GrainTableError::Header {
                    file: file(),
                    line: header_line,
                    column: k + 1,
                    found: found.map_or_else(|| "missing".to_string(), |c| format!("`{}`", excerpt(c))),
                    expected,
                });
            }
        }
    }
    let n_fields = columns.len();

    // (record, line) in file order.
    let mut rows: Vec<(GrainRecord, usize)> = Vec::new();
    for (line, content) in lines {
        let fields = split_fields(content);
        if fields.len() != n_fields {
            return Err(GrainTableError::FieldCount { file: file(), line, found: fields.len(), expected: n_fields });
        }
        let bad = |column: &'static str, value: &str, reason: &str| GrainTableError::Value {
            file: file(),
            line,
            column,
            value: format!("`{}`", excerpt(value)),
            reason: reason.to_string(),
        };
        let id_text = fields[0].as_str();
        let id: Tag = id_text.parse().map_err(|_| bad("id", id_text, "is not a non-negative integer id"))?;
        let mut num = [0.0f64; 6];
        for (k, slot) in num.iter_mut().enumerate() {
            let column = GRAIN_TABLE_HEADER[k + 1];
            let s = fields[k + 1].as_str();
            let v: f64 = s.parse().map_err(|_| bad(column, s, "is not a number"))?;
            if !v.is_finite() {
                return Err(bad(column, s, "is not finite"));
            }
            *slot = v;
        }
        let [x, y, r, vx, vy, omega] = num;
        if r <= 0.0 {
            return Err(bad("r", &fields[3], "must be > 0"));
        }
        let fixed = match fields[7].as_str() {
            "0" => false,
            "1" => true,
            other => return Err(bad("fixed", other, "must be 0 or 1")),
        };
        rows.push((GrainRecord { tag: id, x, y, r, vx, vy, omega, fixed }, line));
    }
    if rows.is_empty() {
        return Err(GrainTableError::NoGrains { file: file(), line: header_line });
    }

    // Ids must be exactly 0..n-1: no duplicate, then nothing out of range (hence no gap).
    let n = rows.len();
    let mut line_of_id: Vec<Option<usize>> = vec![None; n];
    for &(rec, line) in &rows {
        if let Some(slot) = line_of_id.get_mut(rec.tag as usize) {
            if let Some(first) = *slot {
                return Err(GrainTableError::Ids {
                    file: file(),
                    line,
                    reason: format!("duplicate id {} (first on line {first})", rec.tag),
                });
            }
            *slot = Some(line);
        }
    }
    if let Some(&(rec, line)) = rows.iter().find(|(rec, _)| rec.tag as usize >= n) {
        let missing = line_of_id.iter().position(Option::is_none).unwrap_or(0);
        return Err(GrainTableError::Ids {
            file: file(),
            line,
            reason: format!(
                "id {} is out of range: {n} grains need the ids 0..{} exactly (id {missing} is missing)",
                rec.tag,
                n - 1
            ),
        });
    }
    let mut records: Vec<GrainRecord> = rows.into_iter().map(|(rec, _)| rec).collect();
    records.sort_unstable_by_key(|rec| rec.tag);
    Ok(records)
}

/// The grain table of `records`, in the given order, `id = tag`, floats in shortest
/// round-trip form (write -> read is bit-exact), no extra columns.
pub fn grain_table_string(records: &[GrainRecord]) -> String {
    let lines: Vec<GrainLine> = records.iter().map(GrainLine::from).collect();
    to_csv(&lines)
}

/// Writes the grain table of `records` to `path` atomically (`<path>.tmp`, sync, rename).
pub fn write_grain_table(path: &Path, records: &[GrainRecord]) -> std::io::Result<()> {
    write_atomic(path, grain_table_string(records).as_bytes())
}

/// Splits one CSV line into trimmed fields with the `csv` crate (double-quoted fields may
/// hold commas, `""` is a quote), so that quoted text in extra columns does not shift the count.
fn split_fields(line: &str) -> Vec<String> {
    // Lines are already split at `\n`: a lone `\r` inside one is an ordinary character.
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_reader(line.as_bytes());
    let mut record = csv::StringRecord::new();
    match r.read_record(&mut record) {
        Ok(true) => record.iter().map(str::to_string).collect(),
        // An unreadable line (e.g. an unclosed quote) is one field: its count is refused.
        _ => vec![line.trim().to_string()],
    }
}

/// A value as quoted in an error: control characters escaped, long values cut.
fn excerpt(value: &str) -> String {
    let escaped: String = value.escape_debug().collect();
    if escaped.chars().count() > MAX_QUOTED {
        let cut: String = escaped.chars().take(MAX_QUOTED).collect();
        format!("{cut}...")
    } else {
        escaped
    }
}

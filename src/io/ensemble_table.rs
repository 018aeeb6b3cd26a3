//! `ensemble.csv`: the ensemble of a response study, one [`EnsembleRow`] per line
//! (`component,depth_over_h,x_over_h,mean,stderr,count`), written and read back with the same
//! row type. Owns the file format only: the averages are computed in
//! [`crate::response::ensemble`], and nothing here selects or fits them.

use crate::response::ensemble::{Component, EnsembleRow};
use std::path::Path;

/// The header line of `ensemble.csv`.
pub const ENSEMBLE_HEADER: &str = "component,depth_over_h,x_over_h,mean,stderr,count";

/// Why an `ensemble.csv` could not be read.
#[derive(Debug, thiserror::Error)]
pub enum EnsembleTableError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The table's file name.
        path: String,
        /// The underlying read error.
        source: std::io::Error,
    },
    /// The first line is not [`ENSEMBLE_HEADER`].
    #[error("{path}:1: expected the header {ENSEMBLE_HEADER}, got '{got}'")]
    Header {
        /// The table's file name.
        path: String,
        /// The header line found.
        got: String,
    },
    /// A row with a missing or unreadable column.
    #[error("{path}:{line}: {what}")]
    Row {
        /// The table's file name.
        path: String,
        /// The 1-based line number of the row.
        line: usize,
        /// What is wrong with the row.
        what: String,
    },
}

/// `ensemble.csv` of `rows`: means and standard errors in full precision (`{:?}`).
pub fn ensemble_csv(rows: &[EnsembleRow]) -> String {
    let mut s = format!("{ENSEMBLE_HEADER}\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{:?},{:?},{}\n",
            r.component.name(),
            r.depth_over_h,
            r.x_over_h,
            r.mean,
            r.stderr,
            r.count
        ));
    }
    s
}

/// Parses the text of an `ensemble.csv` (`src` names it in errors). Every component the
/// writer writes is accepted; blank lines are skipped.
pub fn parse_ensemble_csv(text: &str, src: &str) -> Result<Vec<EnsembleRow>, EnsembleTableError> {
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|(_, h)| h.trim()).unwrap_or("");
    let want: Vec<&str> = ENSEMBLE_HEADER.split(',').collect();
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    if cols.len() < want.len() || cols[..want.len()] != want[..] {
        return Err(EnsembleTableError::Header { path: src.to_string(), got: header.to_string() });
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let bad = |what: String| EnsembleTableError::Row { path: src.to_string(), line: i + 1, what };
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let field = |c: usize| f.get(c).copied().ok_or_else(|| bad(format!("missing column {}", want[c])));
        let num = |c: usize| -> Result<f64, EnsembleTableError> {
            let v = field(c)?;
            v.parse::<f64>().map_err(|_| bad(format!("bad {} '{v}'", want[c])))
        };
        let name = field(0)?;
        let component = Component::from_name(name).ok_or_else(|| {
            let known: Vec<&str> = Component::ALL.iter().map(|c| c.name()).collect();
            bad(format!("unknown component '{name}' (known: {})", known.join(", ")))
        })?;
        let count = field(5)?;
        rows.push(EnsembleRow {
            component,
            depth_over_h: num(1)?,
            x_over_h: num(2)?,
            mean: num(3)?,
            stderr: num(4)?,
            count: count.parse().map_err(|_| bad(format!("bad count '{count}'")))?,
        });
    }
    Ok(rows)
}

/// Reads an `ensemble.csv` written by [`ensemble_csv`].
pub fn read_ensemble_csv(path: &Path) -> Result<Vec<EnsembleRow>, EnsembleTableError> {
    let src = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|source| EnsembleTableError::Read { path: src.clone(), source })?;
    parse_ensemble_csv(&text, &src)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_component_reads_back_as_written() {
        let rows: Vec<EnsembleRow> = Component::ALL
            .iter()
            .enumerate()
            .map(|(i, &component)| EnsembleRow {
                component,
                depth_over_h: 0.25 * (i % 4 + 1) as f64,
                x_over_h: -0.05 * i as f64,
                mean: 0.1 + i as f64 / 3.0,
                stderr: if i == 0 { f64::NAN } else { 1e-3 * i as f64 },
                count: i + 1,
            })
            .collect();
        let text = ensemble_csv(&rows);
        let back = parse_ensemble_csv(&text, "e.csv").unwrap();
        assert_eq!(ensemble_csv(&back), text);
        assert!(back[0].stderr.is_nan());
        assert_eq!(&back[1..], &rows[1..]);
    }

    #[test]
    fn bad_rows_name_the_line_and_column() {
        let e = parse_ensemble_csv("component,depth_over_h,x_over_h,mean,stderr,count\nsigma_yy,1,0,1,1,1\n", "e.csv");
        assert!(e.unwrap_err().to_string().starts_with("e.csv:2: unknown component 'sigma_yy'"));
        let e = parse_ensemble_csv("component,depth_over_h,x_over_h,mean,stderr,count\nsigma_zz,1,x,1,1,1\n", "e.csv");
        assert_eq!(e.unwrap_err().to_string(), "e.csv:2: bad x_over_h 'x'");
        assert!(matches!(parse_ensemble_csv("a,b\n", "e.csv"), Err(EnsembleTableError::Header { .. })));
    }
}

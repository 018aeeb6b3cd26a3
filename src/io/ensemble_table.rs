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
    #[error("{path}: cannot read: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("{path}:1: expected the header {ENSEMBLE_HEADER}, got '{got}'")]
    Header { path: String, got: String },
    #[error("{path}:{line}: {what}")]
    Row { path: String, line: usize, what: String },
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

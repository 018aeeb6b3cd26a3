//! `ensemble.csv`: the ensemble of a response study, one [`EnsembleLine`] per line
//! (`component,depth_over_h,x_over_h,mean,stderr,count`), written and read back with the same
//! row type ([`crate::io::table`]). Owns the file format only: the averages are computed in
//! [`crate::response::ensemble`], and nothing here selects or fits them.

use crate::io::table::{Column, Row, TableError, col, from_csv, plain, round_trip, to_csv};
use crate::response::ensemble::{Component, EnsembleRow};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::Path;

/// One line of `ensemble.csv`: [`EnsembleRow`] as the file holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleLine {
    /// The stress component.
    #[serde(serialize_with = "component_name", deserialize_with = "component_of")]
    pub component: Component,
    /// Depth of the probe `z/h`.
    #[serde(serialize_with = "plain")]
    pub depth_over_h: f64,
    /// Grid position `x/h` from the overload point.
    #[serde(serialize_with = "plain")]
    pub x_over_h: f64,
    /// Mean of `h delta_sigma / F0` over the points.
    #[serde(serialize_with = "round_trip")]
    pub mean: f64,
    /// Its standard error.
    #[serde(serialize_with = "round_trip")]
    pub stderr: f64,
    /// Points averaged.
    pub count: usize,
}

impl Row for EnsembleLine {
    const FILE: &'static str = "ensemble.csv";
    const COLUMNS: &'static [Column] = &[
        col(
            "component",
            "-",
            "sigma_zz, sigma_xz, sigma_xx (line probes), cg_sigma_zz, cg_sigma_xz, cg_sigma_xx (coarse-grained)",
        ),
        col("depth_over_h", "h", "depth z of the probe below the top surface (1 = the bottom)"),
        col("x_over_h", "h", "horizontal distance from the overload point, on the grid k * 0.05"),
        col(
            "mean",
            "1",
            "mean over the points of the response h delta_sigma / F0 (dimensionless; compression positive)",
        ),
        col("stderr", "1", "standard error of the mean, sd / sqrt(count) (NaN for one point)"),
        col("count", "-", "points averaged at this depth and x"),
    ];
}

impl From<&EnsembleRow> for EnsembleLine {
    fn from(r: &EnsembleRow) -> EnsembleLine {
        let (component, depth_over_h, x_over_h) = (r.component, r.depth_over_h, r.x_over_h);
        EnsembleLine { component, depth_over_h, x_over_h, mean: r.mean, stderr: r.stderr, count: r.count }
    }
}

impl From<EnsembleLine> for EnsembleRow {
    fn from(l: EnsembleLine) -> EnsembleRow {
        let EnsembleLine { component, depth_over_h, x_over_h, mean, stderr, count } = l;
        EnsembleRow { component, depth_over_h, x_over_h, mean, stderr, count }
    }
}

fn component_name<S: Serializer>(c: &Component, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(c.name())
}

fn component_of<'de, D: Deserializer<'de>>(d: D) -> Result<Component, D::Error> {
    let name = <&str>::deserialize(d)?;
    Component::from_name(name).ok_or_else(|| {
        let known: Vec<&str> = Component::ALL.iter().map(|c| c.name()).collect();
        serde::de::Error::custom(format!("unknown component '{name}' (known: {})", known.join(", ")))
    })
}

/// Why an `ensemble.csv` could not be read.
#[derive(Debug, thiserror::Error)]
pub enum EnsembleTableError {
    /// The file could not be read.
    #[error("{path}: cannot read: {reason}")]
    Read {
        /// The table's file name.
        path: String,
        /// The underlying read error.
        reason: std::io::Error,
    },
    /// A wrong header or an unreadable row.
    #[error(transparent)]
    Table(#[from] TableError),
}

/// `ensemble.csv` of `rows`: means and standard errors in full precision (`{:?}`).
pub fn ensemble_csv(rows: &[EnsembleRow]) -> String {
    let lines: Vec<EnsembleLine> = rows.iter().map(EnsembleLine::from).collect();
    to_csv(&lines)
}

/// Parses the text of an `ensemble.csv` (`src` names it in errors). Every component the
/// writer writes is accepted; blank lines are skipped.
pub fn parse_ensemble_csv(text: &str, src: &str) -> Result<Vec<EnsembleRow>, EnsembleTableError> {
    Ok(from_csv::<EnsembleLine>(text, src)?.into_iter().map(EnsembleRow::from).collect())
}

/// Reads an `ensemble.csv` written by [`ensemble_csv`].
pub fn read_ensemble_csv(path: &Path) -> Result<Vec<EnsembleRow>, EnsembleTableError> {
    let src = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|reason| EnsembleTableError::Read { path: src.clone(), reason })?;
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
        assert!(e.unwrap_err().to_string().starts_with("e.csv:2: column component: unknown component 'sigma_yy'"));
        let e = parse_ensemble_csv("component,depth_over_h,x_over_h,mean,stderr,count\nsigma_zz,1,x,1,1,1\n", "e.csv");
        assert!(e.unwrap_err().to_string().starts_with("e.csv:2: column x_over_h: not a number"));
        let e = parse_ensemble_csv("a,b\n", "e.csv").unwrap_err();
        assert!(e.to_string().starts_with("e.csv:1: expected the header component,"), "{e}");
    }
}

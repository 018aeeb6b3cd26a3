//! Merging a study's done tasks: per parameter combination and size, the overload points of
//! every done realization averaged together ([`crate::response::ensemble`]) into one row of
//! `results.csv` (every varied key a column), the ensemble into `ensembles/`, and per
//! combination the collapse figure (bottom profile against `x/h`, one curve per size) into
//! `figures/`.

use super::plan::{Plan, id_safe, value_text};
use super::run::{TaskState, read_record, read_summary, task_dir, task_state};
use super::{make_out_dir, write_text};
use crate::io::ensemble_table::ensemble_csv;
use crate::io::figures::{Curve, profiles};
use crate::io::points_table::parse_points_csv;
use crate::io::study_tables::ResultLine;
use crate::io::table::to_csv_keyed;
use crate::response::ensemble::{Component, EnsembleRow, Sample, bottom_peak, ensemble};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// What [`merge`] wrote.
pub struct MergeReport {
    /// `results.csv`.
    pub results: PathBuf,
    /// Rows written (combinations x sizes).
    pub rows: usize,
    /// Tasks not done, left out of the averages.
    pub missing: usize,
    /// Figures written (SVG and PNG pairs).
    pub figures: usize,
}

/// The CSV cell text of a value (floats in round-trip form, arrays joined by `;`; the csv
/// writer quotes a text that holds a comma).
fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f:?}"),
        toml::Value::Array(a) => a.iter().map(cell).collect::<Vec<_>>().join(";"),
        other => value_text(other),
    }
}

/// Merges the done tasks of `plan` in `out` into `out/results.csv`, `out/ensembles/` and
/// `out/figures/`.
pub fn merge(plan: &Plan, out: &Path) -> Result<MergeReport> {
    make_out_dir(&out.join("ensembles"))?;
    make_out_dir(&out.join("figures"))?;
    let mut lines: Vec<(Vec<String>, ResultLine)> = Vec::new();
    let (mut rows, mut missing, mut figures) = (0, 0, 0);
    for (c, values) in plan.combos.iter().enumerate() {
        let label: String = plan
            .keys
            .iter()
            .zip(values)
            .map(|(k, v)| format!("{}{}", k.rsplit('.').next().unwrap_or(k), value_text(v)))
            .collect::<Vec<_>>()
            .join("-");
        let label = if label.is_empty() { "all".to_string() } else { id_safe(&label) };
        let mut curves = Vec::new();
        for &n in &plan.study.sizes {
            let tasks: Vec<_> = plan.tasks.iter().filter(|t| t.combo == c && t.n_grains == n).collect();
            let done: Vec<_> = tasks.iter().filter(|t| task_state(out, t) == TaskState::Done).collect();
            missing += tasks.len() - done.len();
            let mut owned = Vec::new();
            let (mut h_over_d, mut residual, mut steps, mut wall, mut cpu) = (0.0, 0.0f64, 0u64, 0.0, 0.0);
            for t in &done {
                let s = read_summary(out, t)?;
                let path = task_dir(out, t).join("points.csv");
                let text =
                    std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))?;
                let points = parse_points_csv(&text, &path.display().to_string()).map_err(anyhow::Error::msg)?;
                h_over_d += s.h_over_mean_d.iter().sum::<f64>() / s.h_over_mean_d.len() as f64;
                residual = residual.max(s.max_sum_rule_residual);
                let r = read_record(out, t).context("task.json of a done task")?;
                steps += r.deposit_steps + r.response_steps;
                wall += r.wall_s;
                cpu += r.cpu_s;
                owned.push((s, points));
            }
            let samples: Vec<Sample> = owned
                .iter()
                .flat_map(|(s, pts)| pts.iter().map(move |(l, p)| Sample { h: s.h[*l], f0: s.f0, point: p }))
                .collect();
            let rows_e = ensemble(&samples);
            let peak = bottom_peak(&samples);
            let nan = f64::NAN;
            let (pk, pe, fw, fe) =
                peak.map_or((nan, nan, nan, nan), |p| (p.peak, p.peak_stderr, p.fwhm_over_h, p.fwhm_stderr));
            let h_mean = if done.is_empty() { nan } else { h_over_d / done.len() as f64 };
            let line = ResultLine {
                n_grains: n,
                realizations: done.len(),
                missing: tasks.len() - done.len(),
                points: samples.len(),
                h_over_mean_d: h_mean,
                peak: pk,
                peak_stderr: pe,
                fwhm_over_h: fw,
                fwhm_stderr: fe,
                max_sum_rule_residual: if done.is_empty() { nan } else { residual },
                total_steps: steps,
                wall_s: wall,
                cpu_s: cpu,
            };
            lines.push((values.iter().map(cell).collect(), line));
            rows += 1;
            if !rows_e.is_empty() {
                write_text(&out.join("ensembles").join(format!("{label}-N{n}.csv")), &ensemble_csv(&rows_e))?;
            }
            let bottom: Vec<&EnsembleRow> = rows_e
                .iter()
                .filter(|r| {
                    r.component == Component::SigmaZz && (r.depth_over_h - 1.0).abs() < 1e-9 && r.mean.is_finite()
                })
                .collect();
            if !bottom.is_empty() {
                curves.push(Curve {
                    label: format!("N = {n}"),
                    x: bottom.iter().map(|r| r.x_over_h).collect(),
                    y: bottom.iter().map(|r| r.mean).collect(),
                    err: Some(bottom.iter().map(|r| if r.stderr.is_finite() { r.stderr } else { 0.0 }).collect()),
                });
            }
        }
        if !curves.is_empty() {
            profiles(
                &out.join("figures").join(format!("collapse-{label}")),
                &format!("bottom response, {}", label.replace('-', ", ")),
                "x / h",
                "h Δσ_zz / F0",
                &curves,
            )?;
            figures += 1;
        }
    }
    let results = out.join("results.csv");
    write_text(&results, &to_csv_keyed(&plan.keys, lines.iter().map(|(k, l)| (&k[..], l))))?;
    Ok(MergeReport { results, rows, missing, figures })
}

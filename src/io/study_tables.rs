//! The result tables of whole studies, one [`Row`] type each: `sweep.csv` (one line per size
//! of a sweep), `results.csv` (one line per parameter combination and size of a study, after
//! the varied keys), `convergence.csv` (one line per case of the error-against-run-time study) and
//! `elastic.csv` (the elastic layer's profiles). Owns the formats only; the numbers come
//! from [`crate::study`].

use crate::io::table::{Column, Row, col, plain, round_trip, round_trip_opt};
use serde::{Deserialize, Serialize};

/// The peak, width and residual columns shared by `sweep.csv` and `results.csv`.
macro_rules! peak_columns {
    () => {
        [
            col("h_over_mean_d", "<D>", "mean layer thickness h over the realizations"),
            col("peak", "1", "height of the mean bottom response h delta_sigma_zz / F0"),
            col("peak_stderr", "1", "its jackknife standard error over the points"),
            col("fwhm_over_h", "h", "full width at half maximum of the mean bottom response"),
            col("fwhm_stderr", "h", "its jackknife standard error"),
            col(
                "max_sum_rule_residual",
                "1",
                "largest sum-rule residual abs(int delta_sigma_zz dx - F0) / F0 of any point and depth",
            ),
        ]
    };
}

/// One line of `sweep.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct SweepLine {
    pub n_grains: usize,
    pub realizations: usize,
    pub points: usize,
    #[serde(serialize_with = "round_trip")]
    pub h_over_mean_d: f64,
    #[serde(serialize_with = "round_trip")]
    pub peak: f64,
    #[serde(serialize_with = "round_trip")]
    pub peak_stderr: f64,
    #[serde(serialize_with = "round_trip")]
    pub fwhm_over_h: f64,
    #[serde(serialize_with = "round_trip")]
    pub fwhm_stderr: f64,
    #[serde(serialize_with = "round_trip")]
    pub max_sum_rule_residual: f64,
    #[serde(serialize_with = "round_trip")]
    pub deposit_wall_s: f64,
    #[serde(serialize_with = "round_trip")]
    pub respond_wall_s: f64,
}

const fn sweep_columns() -> [Column; 11] {
    let p = peak_columns!();
    [
        col("n_grains", "-", "mobile grains N of the size"),
        col("realizations", "-", "layers (seeds) of the size"),
        col("points", "-", "overload points over all realizations"),
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        col("deposit_wall_s", "s", "wall time of the depositions (or of reading the layers)"),
        col("respond_wall_s", "s", "wall time of the responses"),
    ]
}

const SWEEP_COLUMNS: [Column; 11] = sweep_columns();

impl Row for SweepLine {
    const FILE: &'static str = "sweep.csv";
    const COLUMNS: &'static [Column] = &SWEEP_COLUMNS;
}

/// The columns of one line of `results.csv` that follow the study's varied keys (one column
/// each, named by its dotted key, holding its value: floats in round-trip form, lists joined
/// by `;`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct ResultLine {
    pub n_grains: usize,
    pub realizations: usize,
    pub missing: usize,
    pub points: usize,
    #[serde(serialize_with = "round_trip")]
    pub h_over_mean_d: f64,
    #[serde(serialize_with = "round_trip")]
    pub peak: f64,
    #[serde(serialize_with = "round_trip")]
    pub peak_stderr: f64,
    #[serde(serialize_with = "round_trip")]
    pub fwhm_over_h: f64,
    #[serde(serialize_with = "round_trip")]
    pub fwhm_stderr: f64,
    #[serde(serialize_with = "round_trip")]
    pub max_sum_rule_residual: f64,
    pub total_steps: u64,
    #[serde(serialize_with = "round_trip")]
    pub wall_s: f64,
    #[serde(serialize_with = "round_trip")]
    pub cpu_s: f64,
}

const fn result_columns() -> [Column; 13] {
    let p = peak_columns!();
    [
        col("n_grains", "-", "mobile grains N of the size"),
        col("realizations", "-", "done realizations averaged"),
        col("missing", "-", "tasks of the combination and size not done (left out)"),
        col("points", "-", "overload points averaged"),
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        col("total_steps", "-", "deposition plus response steps of the done tasks"),
        col("wall_s", "s", "wall time of the done tasks, summed"),
        col("cpu_s", "s", "CPU time of the done tasks, summed"),
    ]
}

const RESULT_COLUMNS: [Column; 13] = result_columns();

impl Row for ResultLine {
    const FILE: &'static str = "results.csv";
    const COLUMNS: &'static [Column] = &RESULT_COLUMNS;
}

/// One line of `convergence.csv`: one case (an axis moved away from the defaults, or the
/// defaults), measured against the reference run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct ConvergenceLine {
    pub axis: String,
    #[serde(serialize_with = "plain")]
    pub value: f64,
    #[serde(serialize_with = "plain")]
    pub steps_per_contact: f64,
    #[serde(serialize_with = "round_trip")]
    pub dt: f64,
    pub ramp_steps: u64,
    #[serde(serialize_with = "plain")]
    pub static_tol_factor: f64,
    pub steps: u64,
    #[serde(serialize_with = "round_trip")]
    pub wall_s: f64,
    #[serde(serialize_with = "round_trip")]
    pub cpu_s: f64,
    #[serde(serialize_with = "round_trip")]
    pub peak: f64,
    #[serde(serialize_with = "round_trip")]
    pub fwhm_over_h: f64,
    #[serde(serialize_with = "round_trip")]
    pub peak_error: f64,
    #[serde(serialize_with = "round_trip")]
    pub fwhm_error: f64,
    #[serde(serialize_with = "round_trip")]
    pub profile_error: f64,
    #[serde(serialize_with = "round_trip_opt")]
    pub peak_order: Option<f64>,
    #[serde(serialize_with = "round_trip_opt")]
    pub fwhm_order: Option<f64>,
    #[serde(serialize_with = "round_trip_opt")]
    pub profile_order: Option<f64>,
    pub static_refusals: u64,
    #[serde(serialize_with = "round_trip")]
    pub max_sum_rule_residual: f64,
}

impl Row for ConvergenceLine {
    const FILE: &'static str = "convergence.csv";
    const COLUMNS: &'static [Column] = &[
        col(
            "axis",
            "-",
            "the numerical knob varied: dt (time step), ramp (steps of the F0 ramp) or static_tol (factor on the static solve's force tolerance); the defaults' row is in every axis (one run)",
        ),
        col(
            "value",
            "1",
            "the axis's value: t_c / dt, the ramp steps at the layer's time step, or the tolerance factor",
        ),
        col("steps_per_contact", "1", "s = t_c / dt"),
        col("dt", "T", "the time step"),
        col("ramp_steps", "-", "steps of the F0 ramp at this dt (the ramp lasts the same physical time at every dt)"),
        col("static_tol_factor", "1", "factor on the static solve's force tolerance (1 = the protocol's)"),
        col("steps", "-", "steps of the run: every reference relaxation plus every overload run"),
        col("wall_s", "s", "wall time of the run (every reference relaxation and every overload)"),
        col("cpu_s", "s", "CPU time of the process during the run, all threads (NaN where unknown)"),
        col("peak", "1", "peak of the ensemble mean bottom response h delta_sigma_zz / F0 over every point of the set"),
        col("fwhm_over_h", "h", "its full width at half maximum"),
        col("peak_error", "1", "abs(peak - peak_ref) / peak_ref against the reference run"),
        col("fwhm_error", "1", "abs(fwhm - fwhm_ref) / fwhm_ref against the reference run"),
        col(
            "profile_error",
            "1",
            "max abs(R - R_ref) / max abs(R_ref) of the single-point bottom profiles R = delta_sigma_zz(x), concatenated",
        ),
        col(
            "peak_order",
            "1",
            "observed order ln(e1 / e2) / ln(q2 / q1) of peak_error from the previous case of the axis (q = s, ramp steps, 1 / factor); empty for the first case and where either error is not above 10 times the reference's own error",
        ),
        col("fwhm_order", "1", "the same for fwhm_error"),
        col("profile_order", "1", "the same for profile_error"),
        col(
            "static_refusals",
            "-",
            "static solves refused (the relaxation went on by MD) over every relaxation of the run",
        ),
        col(
            "max_sum_rule_residual",
            "1",
            "largest bottom sum-rule residual abs(int delta_sigma_zz dx - F0) / F0 over the points",
        ),
    ];
}

/// One line of `elastic.csv`: the elastic layer's response at one `x`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct ElasticLine {
    #[serde(serialize_with = "plain")]
    pub x_over_h: f64,
    #[serde(serialize_with = "plain")]
    pub sigma_zz: f64,
    #[serde(serialize_with = "plain")]
    pub sigma_xz: f64,
    #[serde(serialize_with = "plain")]
    pub sigma_xx: f64,
}

impl Row for ElasticLine {
    const FILE: &'static str = "elastic.csv";
    const COLUMNS: &'static [Column] = &[
        col("x_over_h", "h", "horizontal distance from the point load"),
        col(
            "sigma_zz",
            "1",
            "h sigma_zz / F0 at depth --z-over-h, smoothed by the probe length (compression positive)",
        ),
        col("sigma_xz", "1", "h sigma_xz / F0"),
        col("sigma_xx", "1", "h sigma_xx / F0 (compression positive)"),
    ];
}

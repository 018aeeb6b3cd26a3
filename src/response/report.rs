//! The response summary (`summary.json` of `respond` and of each size of `sweep`): per-point
//! facts, the sum-rule verdict and the terminal lines. Builds them only: printing the lines and
//! writing `summary.json` are the caller's.

use crate::protocol::Criteria;
use crate::response::ensemble::PeakStats;
use crate::response::overload::PointResponse;
use crate::scene::{Scene, Units};
use serde::{Deserialize, Serialize};

/// Per-point facts in the response summary.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PointSummary {
    /// Index of the point's layer in `layers`.
    pub layer: usize,
    /// Permanent tag of the overloaded surface grain.
    pub tag: u32,
    /// x of the overloaded grain in the reference layer (length units).
    pub x0: f64,
    /// Steps of the load and relaxation, ramp included (0 for the linear method).
    pub steps: u64,
    /// Wall time of the point (seconds; 0 for the linear method).
    pub wall_s: f64,
    /// The equilibrium criteria at the end of the relaxation.
    pub criteria: Criteria,
    /// The static solve that finished the relaxation (absent: MD to the end, or linear).
    #[serde(default)]
    pub static_solve: Option<crate::protocol::statics::StaticSolve>,
    /// Static solves refused before, as `"step N: why"` (the run then went on by MD).
    #[serde(default)]
    pub static_refusals: Vec<String>,
    /// `|integral delta sigma_zz dx - F0| / F0` per depth (same order as `depths_over_h`).
    pub sum_rule_residuals: Vec<f64>,
    /// `|integral delta sigma_xz dx| / F0` per depth.
    pub horizontal_residuals: Vec<f64>,
}

impl PointSummary {
    /// The summary of one point.
    pub fn of(layer: usize, p: &PointResponse) -> PointSummary {
        PointSummary {
            layer,
            tag: p.tag,
            x0: p.x0,
            steps: p.steps,
            wall_s: p.wall_s,
            criteria: p.criteria,
            static_solve: p.static_solve,
            static_refusals: p.static_refusals.clone(),
            sum_rule_residuals: p.depths.iter().map(|d| d.sum_rule_residual).collect(),
            horizontal_residuals: p.depths.iter().map(|d| d.horizontal_residual).collect(),
        }
    }
}

/// `summary.json` of a response run (read back by `sweep` to reuse a finished size).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ResponseSummary {
    /// The command that ran: the subcommand and its main arguments.
    pub command: String,
    /// The granresp version that wrote the summary.
    pub version: String,
    /// How the responses were computed: `md` (dynamics to equilibrium) or `linear` (stiffness solve).
    pub method: String,
    /// Sizes and timings of the linear solves (one per layer; empty for MD).
    #[serde(default)]
    pub linear: Vec<crate::response::linear::LinearCost>,
    /// Names of the responded layers (their checkpoint files).
    pub layers: Vec<String>,
    /// Seed of each layer.
    pub seeds: Vec<u64>,
    /// Mobile grains per layer.
    pub n_grains: usize,
    /// Thickness `h` of each unloaded layer (length units).
    pub h: Vec<f64>,
    /// Thickness of each layer in mean diameters, `h / <D>`.
    pub h_over_mean_d: Vec<f64>,
    /// Periodic width `W` of the layers (length units).
    pub width: f64,
    /// `F0` in mean grain weights and in force units.
    pub f0_weights: f64,
    /// Overload `F0` in force units.
    pub f0: f64,
    /// Probe depths `z/h`, `z` down from the top surface (1 is the bottom).
    pub depths_over_h: Vec<f64>,
    /// Probe length rule `l = window_over_z * z` (dimensionless).
    pub window_over_z: f64,
    /// Overload points: surface grains this many mean diameters apart, unless `requested_points`.
    #[serde(default = "default_spacing")]
    pub spacing_over_mean_d: f64,
    /// Tags of the overloaded grains when given explicitly (absent: chosen by spacing).
    #[serde(default)]
    pub requested_points: Option<Vec<u32>>,
    /// Steps that relaxed each unloaded layer to the response criteria.
    pub reference_steps: Vec<u64>,
    /// Per-point facts, layer by layer.
    pub points: Vec<PointSummary>,
    /// Largest `|integral delta sigma_zz dx - F0| / F0` over points and depths (dimensionless).
    pub max_sum_rule_residual: f64,
    /// Largest `|integral delta sigma_xz dx| / F0` over points and depths (dimensionless).
    pub max_horizontal_residual: f64,
    /// Tolerance on both residuals, `overload.sum_rule_tol` of the scene (dimensionless).
    pub sum_rule_tol: f64,
    /// False when any residual exceeds `sum_rule_tol`: an error of the run.
    pub sum_rule_ok: bool,
    /// Peak and width of the mean bottom response `h delta sigma_zz / F0` (absent without a bottom profile).
    pub bottom_peak: Option<PeakStats>,
    /// Wall-clock seconds of the whole response run.
    pub wall_s: f64,
    /// CPU seconds of the process (user + system, all threads), where known.
    pub cpu_s: Option<f64>,
    /// Worker threads of the run.
    pub threads: usize,
    /// The unit symbols of the outputs (README, Output files) with this scene's `<D>` and `<m> g`.
    #[serde(default)]
    pub units: Units,
    /// The scene of the layers, with the response options applied.
    pub scene: Scene,
    /// Time step of the overload runs, `overload.time_step_factor` times the layers' (time
    /// units; 0 in a summary written before it was recorded, which `sweep` then runs again).
    #[serde(default)]
    pub dt: f64,
    /// Per layer, the overload runs' step as a multiple of the layer's: `overload.time_step_factor`,
    /// or less where the layer's contact network needs it ([`crate::engine::NetworkModes`];
    /// empty in a summary written before it was recorded, which `sweep` then runs again).
    #[serde(default)]
    pub time_step_factors: Vec<f64>,
    /// Per layer, the stability limit of the reference's contact network (time units).
    #[serde(default)]
    pub network_step_limits: Vec<f64>,
}

/// The spacing of overload points when a summary does not say (the CLI default).
fn default_spacing() -> f64 {
    6.0
}

impl ResponseSummary {
    /// Recomputes the residual maxima and the verdict from the points.
    pub fn judge(&mut self) {
        let all = |f: fn(&PointSummary) -> &Vec<f64>| {
            self.points.iter().flat_map(|p| f(p).iter().cloned()).fold(0.0, f64::max)
        };
        self.max_sum_rule_residual = all(|p| &p.sum_rule_residuals);
        self.max_horizontal_residual = all(|p| &p.horizontal_residuals);
        self.sum_rule_ok =
            self.max_sum_rule_residual <= self.sum_rule_tol && self.max_horizontal_residual <= self.sum_rule_tol;
    }

    /// Human-readable lines.
    pub fn terminal_lines(&self) -> Vec<String> {
        let mut v = vec![format!(
            "{}: {} points on {} layer(s), F0 = {} <m>g, {:.1} s wall on {} thread(s)",
            self.command,
            self.points.len(),
            self.layers.len(),
            self.f0_weights,
            self.wall_s,
            self.threads
        )];
        let steps: Vec<u64> = self.points.iter().map(|p| p.steps).collect();
        if steps.iter().any(|&s| s > 0) {
            v.push(format!(
                "  steps per point: min {} / mean {:.0} / max {}",
                steps.iter().min().unwrap(),
                steps.iter().sum::<u64>() as f64 / steps.len() as f64,
                steps.iter().max().unwrap()
            ));
            let solved = self.points.iter().filter(|p| p.static_solve.is_some()).count();
            v.push(match self.scene.overload.static_solve_quiet_tests {
                0 => "  relaxation: MD to rest (--md-to-rest)".to_string(),
                q => format!(
                    "  relaxation: MD, then a static solve after {q} quiet tests: {solved} of {} points (the rest MD to rest)",
                    self.points.len()
                ),
            });
            let (asked, pair) = (self.scene.overload.time_step_factor, self.scene.response_time_step_factor());
            v.push(if pair == asked {
                format!("  time step of the overload runs: dt = {:.4e} ({asked} x the layer's, overload.time_step_factor)", self.dt)
            } else {
                format!(
                    "  time step of the overload runs: dt = {:.4e} ({pair} x the layer's: overload.time_step_factor = {asked}, lowered below 0.8 of one pair's stability limit)",
                    self.dt
                )
            });
            let lowered: Vec<String> = self
                .time_step_factors
                .iter()
                .zip(&self.seeds)
                .filter(|(f, _)| **f < pair)
                .map(|(f, seed)| format!("seed {seed}: {f} x"))
                .collect();
            if !lowered.is_empty() {
                v.push(format!(
                    "  lowered to stay below {} of the contact network's stability limit: {}",
                    crate::engine::network_modes::NETWORK_STEP_MARGIN,
                    lowered.join(", ")
                ));
            }
        }
        v.push(format!(
            "  sum rule |int d sigma_zz dx - F0|/F0: max {:.2e}; |int d sigma_xz dx|/F0: max {:.2e} (tol {:.0e}) [{}]",
            self.max_sum_rule_residual,
            self.max_horizontal_residual,
            self.sum_rule_tol,
            if self.sum_rule_ok { "ok" } else { "VIOLATED" }
        ));
        for (l, c) in self.linear.iter().enumerate() {
            v.push(format!(
                "  linear, layer {l}: {} dofs, nnz {}, factor {:.2} MB, {} grains excluded; assembly {:.1} ms, factorization {:.1} ms, all solves {:.1} ms, probes {:.1} ms",
                c.dofs,
                c.nnz,
                c.factor_bytes as f64 / 1e6,
                c.excluded_grains,
                1e3 * c.assembly_s,
                1e3 * c.factor_s,
                1e3 * c.solve_s,
                1e3 * c.probe_s
            ));
        }
        if let Some(p) = &self.bottom_peak {
            v.push(format!(
                "  bottom response h dsigma_zz/F0: peak {:.3} +- {:.3}, FWHM {:.3} +- {:.3} h ({} points)",
                p.peak, p.peak_stderr, p.fwhm_over_h, p.fwhm_stderr, p.points
            ));
        }
        v
    }
}

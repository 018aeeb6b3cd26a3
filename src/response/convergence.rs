//! Error against run time: one small response problem run at several time
//! steps and equilibrium tolerances, each compared with the finest run.
//!
//! A case is a pair `(s, f)`: the time step `dt = t_c / s` ([`crate::engine::TimeStep`],
//! `s` = `numerics.steps_per_contact`) and the factor `f` that scales every tolerance of the
//! response runs (`equilibrium.bottom_force_tol`, `overload.sum_rule_tol`,
//! `overload.kinetic_energy_tol`, so that both criterion 3 and criterion 5 of the response
//! scene scale by `f`). The protocol is kept fixed in *physical time*, not in steps: the ramp,
//! the interval between two tests of the criteria and the step limit are multiplied by
//! `s / s0` (`s0 = t_c / dt` of the deposited layer), so that `dt -> 0` approaches one
//! continuous protocol instead of an ever faster ramp.
//!
//! A static layer is static at any `dt` (the force balance does not involve it), so one
//! deposited layer serves every case; each case relaxes it again into its own reference at its
//! own `dt` and tolerances ([`reference_of`]), then overloads the same surface grains.
//!
//! The error of a case is the relative L2 difference of the bottom responses
//! `delta sigma_zz(x) = sigma_zz(loaded) - sigma_zz(unloaded)` at `z = h`, concatenated over the
//! points, against the reference case (largest `s`, smallest `f`):
//! `e = || R - R_ref || / || R_ref ||` (dimensionless).
//!
//! Prints nothing and writes no files: the outputs are [`crate::study::convergence`]'s.

use crate::engine::Tag;
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::response::overload::ResponseSetup;
use crate::response::study::{Method, PointChoice, StudyError, reference_of, run_study};
use crate::response::surface::overload_points;
use crate::response::validity::rel_l2;
use crate::scene::SceneError;
use crate::with_world;
use serde::Serialize;
use std::time::Instant;

/// Why a convergence study failed.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    /// The rescaled scene is refused (e.g. `dt` above the stability limit).
    #[error("steps per contact {steps_per_contact}: {cause}")]
    Scene {
        /// The case's `s = t_c / dt`.
        steps_per_contact: f64,
        /// Why the rescaled scene is refused.
        cause: SceneError,
    },
    /// A run of a case failed (blow-up, no equilibrium).
    #[error("steps per contact {steps_per_contact}, tolerance factor {tol_factor}: {cause}")]
    Run {
        /// The case's `s = t_c / dt`.
        steps_per_contact: f64,
        /// The case's factor on the response tolerances.
        tol_factor: f64,
        /// Why the run failed.
        cause: StudyError,
    },
    /// Inconsistent input or results.
    #[error("{0}")]
    Invalid(String),
}

/// One case of the study.
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// `s = t_c / dt`.
    pub steps_per_contact: f64,
    /// Time step (units of `sqrt(<D>/g)`).
    pub dt: f64,
    /// Factor on the response tolerances (1 = the scene's).
    pub tol_factor: f64,
    /// `|| R - R_ref || / || R_ref ||` of the concatenated bottom responses (0 for the reference).
    pub error: f64,
    /// Wall time of the case: relaxing the reference and every overload (seconds).
    pub wall_s: f64,
    /// CPU time of the process during the case, all threads (seconds; None where unknown).
    /// Less sensitive than the wall time to other jobs on a shared machine.
    pub cpu_s: Option<f64>,
    /// Steps of the case: reference relaxation plus every overload run.
    pub steps: u64,
    /// Steps of the reference relaxation alone.
    pub reference_steps: u64,
    /// Largest sum-rule residual `|int d sigma_zz dx - F0| / F0` at the bottom over the points.
    pub max_sum_rule_residual: f64,
    /// The concatenated bottom responses `delta sigma_zz` (force per length), points in order.
    #[serde(skip)]
    pub bottom: Vec<f64>,
}

/// The observed order `p` between two cases of one tolerance: `e1 / e2 = (s2 / s1)^p`.
#[derive(Clone, Debug, Serialize)]
pub struct Order {
    /// Factor on the response tolerances shared by the two cases.
    pub tol_factor: f64,
    /// Coarser and finer `s = t_c / dt`.
    pub from_steps_per_contact: f64,
    /// `s = t_c / dt` of the finer case.
    pub to_steps_per_contact: f64,
    /// From the errors against the reference: `ln(e1 / e2) / ln(s2 / s1)`.
    pub against_reference: Option<f64>,
    /// From successive differences (no reference needed):
    /// `ln(||R1 - R2|| / ||R2 - R3||) / ln(s2 / s1)`, for three successive cases of ratio
    /// `s2/s1 = s3/s2`; None otherwise.
    pub successive: Option<f64>,
}

/// Everything a convergence study measured.
#[derive(Clone, Debug, Serialize)]
pub struct ConvergenceReport {
    /// Overloaded surface grains.
    pub points: Vec<Tag>,
    /// `s` and tolerance factor of the reference case.
    pub reference_steps_per_contact: f64,
    /// Factor on the response tolerances of the reference case (the smallest).
    pub reference_tol_factor: f64,
    /// Cases, tolerance factors descending (loosest first), then `s` ascending.
    pub cases: Vec<CaseResult>,
    /// Observed orders in `dt` between successive cases of each tolerance factor.
    pub orders: Vec<Order>,
}

/// The layer rescaled to `dt = t_c / steps_per_contact` and tolerances times `tol_factor`,
/// with the protocol's step counts (ramp, test interval, step limit) times `s / s0`.
pub fn rescaled_layer(layer: &Layer, steps_per_contact: f64, tol_factor: f64) -> Result<Layer, ConvergenceError> {
    let scene_error = |cause| ConvergenceError::Scene { steps_per_contact, cause };
    let mut l = layer.clone();
    let ts = with_world!(&layer.world, w => *w.time_step());
    let ratio = steps_per_contact * ts.dt / ts.t_c;
    let scaled = |n: u64| ((n as f64 * ratio).round() as u64).max(1);
    let s = &mut l.scene;
    s.numerics.dt = 0.0;
    s.numerics.steps_per_contact = steps_per_contact;
    s.overload.ramp_steps = scaled(s.overload.ramp_steps);
    s.equilibrium.check_interval = scaled(s.equilibrium.check_interval);
    s.equilibrium.max_steps = scaled(s.equilibrium.max_steps);
    s.equilibrium.bottom_force_tol *= tol_factor;
    s.overload.sum_rule_tol *= tol_factor;
    s.overload.kinetic_energy_tol *= tol_factor;
    let time_step = s.validate().map_err(scene_error)?.dynamics.time_step;
    with_world!(&mut l.world, w => w.set_time_step(time_step));
    Ok(l)
}

/// At most `n` overload points on the surface of the deposited layer, the first `n` of those
/// at least `W / (n + 1)` apart ([`overload_points`] keeps the periodic gap too, so spacing
/// `W / n` would give fewer than `n`).
pub fn spread_points(layer: &Layer, n: usize) -> Vec<Tag> {
    let width = layer.scene.width();
    let mut tags = with_world!(&layer.world, w => overload_points(w.grains(), width, width / (n + 1) as f64));
    tags.truncate(n);
    tags
}

/// Runs one case: relaxes the rescaled layer into a reference and overloads every point.
/// `setup.depths_over_h` must hold the bottom (1.0); its index is `bottom`.
fn run_case(
    layer: &Layer,
    setup: &ResponseSetup,
    tags: &[Tag],
    (steps_per_contact, tol_factor): (f64, f64),
    tick: &(dyn Fn() + Sync),
) -> Result<CaseResult, ConvergenceError> {
    let bottom = setup.depths_over_h.iter().position(|&d| d == 1.0).ok_or_else(|| {
        ConvergenceError::Invalid("the convergence study needs the bottom probe (depth 1) in its setup".into())
    })?;
    let l = rescaled_layer(layer, steps_per_contact, tol_factor)?;
    let run_error = |cause| ConvergenceError::Run { steps_per_contact, tol_factor, cause };
    let start = Instant::now();
    let cpu0 = cpu_seconds();
    let reference = reference_of(&l, setup, &mut |_| {}).map_err(|e| run_error(e.into()))?;
    let reference_steps = reference.steps() - with_world!(&l.world, w => w.step_count());
    let (study, _) = run_study(
        &[reference],
        setup,
        &PointChoice::Tags(tags.to_vec()),
        Method::Md,
        tick,
        &crate::response::study::NoStore,
    )
    .map_err(run_error)?;
    let wall_s = start.elapsed().as_secs_f64();
    let depth = |p: &crate::response::overload::PointResponse| p.depths[bottom].clone();
    let profiles: Vec<_> = study.points.iter().map(|(_, p)| depth(p)).collect();
    Ok(CaseResult {
        steps_per_contact,
        dt: with_world!(&l.world, w => w.dt()),
        tol_factor,
        error: f64::NAN,
        wall_s,
        cpu_s: cpu_seconds().zip(cpu0).map(|(b, a)| b - a),
        steps: reference_steps + study.points.iter().map(|(_, p)| p.steps).sum::<u64>(),
        reference_steps,
        max_sum_rule_residual: profiles.iter().map(|d| d.sum_rule_residual).fold(0.0, f64::max),
        bottom: profiles.iter().flat_map(|d| d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(a, b)| a - b)).collect(),
    })
}

/// `ln(a / b) / ln(ratio)`, or None when it is undefined.
fn order(a: f64, b: f64, ratio: f64) -> Option<f64> {
    let p = (a / b).ln() / ratio.ln();
    (a > 0.0 && b > 0.0 && p.is_finite()).then_some(p)
}

/// The observed orders of each tolerance's cases (`s` ascending).
fn orders(cases: &[CaseResult], tolerances: &[f64]) -> Vec<Order> {
    let mut out = Vec::new();
    for &f in tolerances {
        let series: Vec<&CaseResult> = cases.iter().filter(|c| c.tol_factor == f).collect();
        let norm = |c: &CaseResult| c.bottom.iter().map(|v| v * v).sum::<f64>().sqrt();
        for i in 0..series.len().saturating_sub(1) {
            let (c1, c2) = (series[i], series[i + 1]);
            let ratio = c2.steps_per_contact / c1.steps_per_contact;
            let successive = series.get(i + 2).and_then(|c3| {
                let same_ratio = (c3.steps_per_contact / c2.steps_per_contact - ratio).abs() < 1e-9 * ratio;
                let d12 = rel_l2(&c1.bottom, &c2.bottom) * norm(c2);
                let d23 = rel_l2(&c2.bottom, &c3.bottom) * norm(c3);
                if same_ratio { order(d12, d23, ratio) } else { None }
            });
            out.push(Order {
                tol_factor: f,
                from_steps_per_contact: c1.steps_per_contact,
                to_steps_per_contact: c2.steps_per_contact,
                against_reference: order(c1.error, c2.error, ratio),
                successive,
            });
        }
    }
    out
}

/// The values ascending, each once.
pub fn sorted_unique(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.dedup();
    s
}

/// Runs every case `(s, f)` of `steps_per_contact` x `tolerances` on `layer` (the points in
/// parallel on the current rayon pool, the cases one after the other so that their wall
/// times are comparable) and measures each against the case of the largest `s` and the
/// smallest `f`. `tick` is called once per finished point.
pub fn convergence(
    layer: &Layer,
    setup: &ResponseSetup,
    tags: &[Tag],
    steps_per_contact: &[f64],
    tolerances: &[f64],
    tick: &(dyn Fn() + Sync),
) -> Result<ConvergenceReport, ConvergenceError> {
    let positive = |v: &[f64]| !v.is_empty() && v.iter().all(|x| x.is_finite() && *x > 0.0);
    if !positive(steps_per_contact) || !positive(tolerances) || tags.is_empty() {
        return Err(ConvergenceError::Invalid(
            "steps per contact and tolerance factors must be positive numbers, and there must be a point".into(),
        ));
    }
    let s_sorted = sorted_unique(steps_per_contact);
    // Refuse an unstable time step before anything runs.
    for &s in &s_sorted {
        rescaled_layer(layer, s, 1.0)?;
    }
    let reference_s = *s_sorted.last().expect("non-empty");
    // Loosest tolerance first.
    let tolerances: Vec<f64> = sorted_unique(tolerances).into_iter().rev().collect();
    let reference_f = *tolerances.last().expect("non-empty");
    let mut cases = Vec::new();
    for &f in &tolerances {
        for &s in &s_sorted {
            cases.push(run_case(layer, setup, tags, (s, f), tick)?);
        }
    }
    let reference = cases
        .iter()
        .find(|c| c.steps_per_contact == reference_s && c.tol_factor == reference_f)
        .map(|c| c.bottom.clone())
        .expect("the reference case is one of the cases");
    for c in &mut cases {
        if c.bottom.len() != reference.len() {
            return Err(ConvergenceError::Invalid(format!(
                "steps per contact {}: the response grid has {} values, the reference {} (the layer's h moved)",
                c.steps_per_contact,
                c.bottom.len(),
                reference.len()
            )));
        }
        c.error = rel_l2(&c.bottom, &reference);
    }
    let orders = orders(&cases, &tolerances);
    Ok(ConvergenceReport {
        points: tags.to_vec(),
        reference_steps_per_contact: reference_s,
        reference_tol_factor: reference_f,
        cases,
        orders,
    })
}

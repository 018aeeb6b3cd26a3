//! Error against run time: a small set of response problems (a few layers, a few points on
//! each) run at numerical settings varied one at a time around the defaults, each measured
//! against a reference run finer than every case on every axis.
//!
//! # Axes
//! A run's [`Numerics`] are three knobs, each of which moves the response:
//! - `dt`: the time step `dt = t_c / s` ([`crate::engine::TimeStep`], `s` =
//!   `numerics.steps_per_contact`). The protocol is held fixed in *physical time*: the ramp,
//!   the interval between two tests of the criteria and the step limit are multiplied by
//!   `s / s0` (`s0 = t_c / dt` of the deposited layer), so that `dt -> 0` approaches one
//!   continuous protocol instead of an ever faster ramp.
//! - `ramp`: the steps of the linear `F0` ramp at the layer's own time step (`overload.ramp_steps`;
//!   at another `dt` it lasts the same physical time `ramp_steps * dt0`).
//! - `static_tol`: a factor on the force tolerance of the static solve that ends every
//!   relaxation ([`crate::protocol::statics`]; the tolerance itself is
//!   [`crate::protocol::RunState::force_tol`], scaled here for the reference relaxation of every
//!   layer and for every point's relaxation).
//!
//! A case is the defaults with one axis moved ([`Grid::cases`]); each axis's series holds the
//! defaults too (run once).
//!
//! # Reference and its own error
//! The reference is finer than every case in `dt` and the ramp and at the tightest static
//! tolerance of the cases ([`Grid::reference`]): `s_ref = 2 max s`, `ramp_ref = 2 max ramp`,
//! `f_ref = min f`. The tolerance is not tightened further: Newton's iterations end far below
//! the tolerance (its factor moves the ensemble peak by 2e-7 between 1 and 1e4 on paper-400,
//! README, "Error against run time"), while on wide layers the protocol's tolerance is
//! already near the residual's round-off floor, where a solve is refused and the relaxation
//! goes on by MD. Its own error is estimated by the
//! *check* run, the finest case of every axis at once ([`Grid::check`]: `max s`, `max ramp`,
//! `min f`): the estimate of a quantity is `|Q_ref - Q_check|` (relative as the errors are).
//! For an error that falls by at least 2 per halving this bounds the reference's own error
//! from above.
//!
//! # Quantities (all relative, dimensionless)
//! - `peak_error = |P - P_ref| / P_ref`, `P` the peak of the ensemble mean bottom response
//!   `h delta sigma_zz / F0` over every point of every layer ([`bottom_peak`]);
//! - `fwhm_error = |W - W_ref| / W_ref`, `W` its full width at half maximum (units of `h`);
//! - `profile_error = max_x |R - R_ref| / max_x |R_ref|` over the concatenated single-point
//!   bottom profiles `R = delta sigma_zz(x)` (force per length).
//!
//! The statistical error of the set is the reference's jackknife standard error over the
//! points, relative: `peak_stderr / P_ref`, `fwhm_stderr / W_ref`.
//!
//! # Orders
//! Between two consecutive cases of an axis, coarse `1` and fine `2`, the observed order is
//! `p = ln(e1 / e2) / ln(q2 / q1)` with `q` the axis's refinement ([`Axis::refinement`]:
//! `s`, the ramp steps, `1 / f`); it is reported only when both errors exceed
//! [`ORDER_MARGIN`] times the reference's own error estimate ([`observed_order`]), since
//! below that the error measured is the reference's.
//!
//! Prints nothing and writes no files: the outputs are [`crate::study::convergence`]'s.

use crate::engine::{Friction, Tag, World};
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::protocol::{Outcome, RunError, RunState, Tolerances};
use crate::response::ensemble::{PeakStats, Sample, bottom_peak};
use crate::response::overload::{PointResponse, Reference, ResponseSetup, measure_point, ramped_point, relax_ramped};
use crate::response::surface::overload_points;
use crate::scene::{Scene, SceneError};
use crate::with_world;
use rayon::prelude::*;
use serde::Serialize;
use std::time::{Duration, Instant};

/// Orders are reported only between cases whose errors both exceed this many times the
/// reference's own error estimate.
pub const ORDER_MARGIN: f64 = 10.0;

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
    /// A run failed (blow-up, no equilibrium).
    #[error("{numerics}: {cause}")]
    Run {
        /// The run's settings.
        numerics: Numerics,
        /// Why the run failed.
        cause: RunError,
    },
    /// Inconsistent input or results.
    #[error("{0}")]
    Invalid(String),
}

/// A numerical knob of the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// The time step `dt = t_c / s`.
    Dt,
    /// The steps of the `F0` ramp at the layer's time step.
    Ramp,
    /// The factor on the static solve's force tolerance.
    StaticTol,
}

impl Axis {
    /// Every axis, in the order of the outputs.
    pub const ALL: [Axis; 3] = [Axis::Dt, Axis::Ramp, Axis::StaticTol];

    /// The axis's name in the outputs: `dt`, `ramp`, `static_tol`.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Dt => "dt",
            Axis::Ramp => "ramp",
            Axis::StaticTol => "static_tol",
        }
    }

    /// The axis's value of `n`: `s = t_c / dt`, the ramp steps, or the tolerance factor.
    pub fn value(self, n: &Numerics) -> f64 {
        match self {
            Axis::Dt => n.steps_per_contact,
            Axis::Ramp => n.ramp_steps as f64,
            Axis::StaticTol => n.static_tol_factor,
        }
    }

    /// How fine `n` is along the axis (larger = finer): `s`, the ramp steps, `1 / f`.
    pub fn refinement(self, n: &Numerics) -> f64 {
        match self {
            Axis::StaticTol => 1.0 / n.static_tol_factor,
            _ => self.value(n),
        }
    }

    /// `n` with the axis set to `value`.
    fn with(self, n: Numerics, value: f64) -> Numerics {
        match self {
            Axis::Dt => Numerics { steps_per_contact: value, ..n },
            Axis::Ramp => Numerics { ramp_steps: value as u64, ..n },
            Axis::StaticTol => Numerics { static_tol_factor: value, ..n },
        }
    }
}

/// The numerical settings of one run of the set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Numerics {
    /// `s = t_c / dt`.
    pub steps_per_contact: f64,
    /// Steps of the `F0` ramp at the layer's time step (it lasts `ramp_steps * dt0`).
    pub ramp_steps: u64,
    /// Factor on the static solve's force tolerance (1 = the protocol's).
    pub static_tol_factor: f64,
}

impl std::fmt::Display for Numerics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "t_c/dt {}, ramp {} steps, static tolerance x {}",
            self.steps_per_contact, self.ramp_steps, self.static_tol_factor
        )
    }
}

/// The defaults and the values of each axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The settings every axis is varied around.
    pub defaults: Numerics,
    /// Values of `s = t_c / dt`.
    pub steps_per_contact: Vec<f64>,
    /// Ramp steps at the layer's time step.
    pub ramp_steps: Vec<u64>,
    /// Factors on the static solve's force tolerance.
    pub static_tol_factors: Vec<f64>,
}

impl Grid {
    /// The values of `axis`, the default among them, coarse to fine.
    pub fn series(&self, axis: Axis) -> Vec<f64> {
        let mut v: Vec<f64> = match axis {
            Axis::Dt => self.steps_per_contact.clone(),
            Axis::Ramp => self.ramp_steps.iter().map(|&r| r as f64).collect(),
            Axis::StaticTol => self.static_tol_factors.clone(),
        };
        v.push(axis.value(&self.defaults));
        let mut v = sorted_unique(&v);
        if axis == Axis::StaticTol {
            v.reverse();
        }
        v
    }

    /// Every case: each axis's series around the defaults.
    pub fn cases(&self) -> Vec<(Axis, Numerics)> {
        Axis::ALL.iter().flat_map(|&a| self.series(a).into_iter().map(move |v| (a, a.with(self.defaults, v)))).collect()
    }

    /// The check run: the finest value of every axis at once.
    pub fn check(&self) -> Numerics {
        let finest = |a: Axis| *self.series(a).last().expect("a series holds the default");
        Numerics {
            steps_per_contact: finest(Axis::Dt),
            ramp_steps: finest(Axis::Ramp) as u64,
            static_tol_factor: finest(Axis::StaticTol),
        }
    }

    /// The reference: [`Grid::check`] with half its `dt` and twice its ramp (`2 s`, `2 ramp`,
    /// the tightest static tolerance `min f`).
    pub fn reference(&self) -> Numerics {
        let c = self.check();
        Numerics { steps_per_contact: 2.0 * c.steps_per_contact, ramp_steps: 2 * c.ramp_steps, ..c }
    }
}

/// What one run of the set measured.
#[derive(Clone, Debug, Serialize)]
pub struct Measured {
    /// Time step (units of `sqrt(<D>/g)`).
    pub dt: f64,
    /// Steps of the ramp at this run's `dt`.
    pub ramp_steps_run: u64,
    /// Wall time of the run: every reference relaxation and every overload (seconds).
    pub wall_s: f64,
    /// CPU time of the process during the run, all threads (seconds; None where unknown).
    pub cpu_s: Option<f64>,
    /// Steps of the run: reference relaxations plus every overload run.
    pub steps: u64,
    /// Static solves refused (the relaxation then went on by MD), over every relaxation.
    pub static_refusals: usize,
    /// Each refusal: `layer L, unloaded` or `layer L, point TAG`, then `step N: why`.
    pub refusal_reasons: Vec<String>,
    /// Largest bottom sum-rule residual `|int d sigma_zz dx - F0| / F0` over the points.
    pub max_sum_rule_residual: f64,
    /// Peak and width of the ensemble mean bottom response, with their standard errors.
    pub bottom: PeakStats,
    /// The concatenated single-point bottom responses `delta sigma_zz` (force per length),
    /// layers then points in order.
    #[serde(skip)]
    pub profiles: Vec<f64>,
}

/// The three relative errors of a run against the reference (or the reference's estimate).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Errors {
    /// `|P - P_ref| / P_ref` of the bottom peak.
    pub peak: f64,
    /// `|W - W_ref| / W_ref` of the bottom FWHM.
    pub fwhm: f64,
    /// `max |R - R_ref| / max |R_ref|` of the single-point bottom profiles.
    pub profile: f64,
}

impl Errors {
    /// The errors of `m` against `reference`.
    fn of(m: &Measured, reference: &Measured) -> Errors {
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        let scale = reference.profiles.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let diff = m.profiles.iter().zip(&reference.profiles).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        Errors {
            peak: rel(m.bottom.peak, reference.bottom.peak),
            fwhm: rel(m.bottom.fwhm_over_h, reference.bottom.fwhm_over_h),
            profile: diff / scale,
        }
    }
}

/// Observed orders of a case from the previous (coarser) case of its axis; None where a
/// quantity's errors are not both above [`ORDER_MARGIN`] times the reference's estimate,
/// and for the coarsest case.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Orders {
    /// Order of the peak error.
    pub peak: Option<f64>,
    /// Order of the FWHM error.
    pub fwhm: Option<f64>,
    /// Order of the profile error.
    pub profile: Option<f64>,
}

/// One case: an axis moved away from the defaults (or the defaults themselves).
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    /// The axis the case belongs to.
    pub axis: Axis,
    /// The run's settings.
    pub numerics: Numerics,
    /// What the run measured.
    pub measured: Measured,
    /// Its errors against the reference.
    pub errors: Errors,
    /// Orders from the previous case of the axis.
    pub orders: Orders,
}

/// Everything a convergence study measured.
#[derive(Clone, Debug, Serialize)]
pub struct ConvergenceReport {
    /// Overloaded surface grains, per layer.
    pub points: Vec<Vec<Tag>>,
    /// The settings every axis is varied around.
    pub defaults: Numerics,
    /// The reference's settings.
    pub reference_numerics: Numerics,
    /// What the reference measured.
    pub reference: Measured,
    /// The check run's settings (one notch coarser than the reference on every axis).
    pub check_numerics: Numerics,
    /// The reference's own error estimate: the check run's errors against it.
    pub reference_error: Errors,
    /// Relative statistical errors of the set (the reference's standard errors over points;
    /// `profile` is 0, a single-point profile has none).
    pub statistical_error: Errors,
    /// Cases, axis by axis, coarse to fine.
    pub cases: Vec<Case>,
}

impl ConvergenceReport {
    /// The case of the defaults on `axis`.
    pub fn default_case(&self, axis: Axis) -> Option<&Case> {
        self.cases.iter().find(|c| c.axis == axis && c.numerics == self.defaults)
    }
}

/// The layer rescaled to `dt = t_c / s` and the ramp `ramp_steps` (at the layer's own `dt`),
/// with the protocol's step counts (ramp, test interval, step limit) times `s / s0`.
pub fn rescaled_layer(layer: &Layer, n: &Numerics) -> Result<Layer, ConvergenceError> {
    let steps_per_contact = n.steps_per_contact;
    let scene_error = |cause| ConvergenceError::Scene { steps_per_contact, cause };
    let mut l = layer.clone();
    let ts = with_world!(&layer.world, w => *w.time_step());
    let ratio = steps_per_contact * ts.dt / ts.t_c;
    let scaled = |n: u64| ((n as f64 * ratio).round() as u64).max(1);
    let s = &mut l.scene;
    s.numerics.dt = 0.0;
    s.numerics.steps_per_contact = steps_per_contact;
    s.overload.ramp_steps = scaled(n.ramp_steps);
    s.equilibrium.check_interval = scaled(s.equilibrium.check_interval);
    s.equilibrium.max_steps = scaled(s.equilibrium.max_steps);
    // The case's time step is the one its runs use (not a multiple of it).
    s.overload.time_step_factor = 1.0;
    let time_step = s.validate().map_err(scene_error)?.dynamics.time_step;
    with_world!(&mut l.world, w => w.set_time_step(time_step));
    Ok(l)
}

/// At most `n` overload points on the surface of the deposited layer, the first `n` of those
/// at least `W / (n + 1)` apart ([`overload_points`] keeps the periodic gap too, so spacing
/// `W / n` would give fewer than `n`).
pub fn spread_points(layer: &Layer, n: usize) -> Vec<Tag> {
    let mut tags = with_world!(&layer.world, w => overload_points(w.grains(), w.width(), w.width() / (n + 1) as f64));
    tags.truncate(n);
    tags
}

/// A relaxation to the end, nothing saved, its static solve's tolerance times `factor`: of a
/// ramped point of `reference` when given (the outcome's steps count the ramp), else of the
/// unloaded world `w` to `tol`.
fn relax<F: Friction>(
    w: &mut World<F>,
    mut run: RunState,
    tol: &Tolerances,
    factor: f64,
    reference: Option<&Reference<F>>,
) -> Result<Outcome, RunError> {
    run.force_tol *= factor;
    match reference {
        Some(r) => relax_ramped(r, w, &mut run, &mut |_| {}, Duration::MAX, &|| false, &mut |_, _| Ok(())),
        None => {
            let load = w.vertical_load();
            let save = &mut |_: &World<F>, _: &RunState| Ok::<(), RunError>(());
            run.run_saving(w, tol, load, &mut |_| {}, Duration::MAX, &|| false, save, |w, n| w.run(n))
        }
    }
}

/// One layer of a run: its unloaded reference relaxed to the response tolerances, then every
/// point (in parallel); the points, the layer's `h`, its steps and static-solve refusals
/// (`unloaded` or `point TAG`, then `step N: why`).
fn layer_run<F: Friction>(
    mut world: World<F>,
    scene: &Scene,
    setup: &ResponseSetup,
    tags: &[Tag],
    factor: f64,
    tick: &(dyn Fn() + Sync),
) -> Result<(Vec<PointResponse>, f64, u64, Vec<String>), RunError> {
    let tol = Tolerances::response(scene, setup.f0, world.mobile_weight());
    let run = RunState::start(&world, &tol, 0.0);
    let unloaded = relax(&mut world, run, &tol, factor, None)?;
    let mut steps = unloaded.steps;
    let mut refusals: Vec<String> =
        unloaded.static_refusals.iter().map(|(step, why)| format!("unloaded, step {step}: {why}")).collect();
    let r = Reference::new(world, scene, setup, tol);
    let points = tags
        .par_iter()
        .map(|&tag| {
            let (mut w, run) = ramped_point(&r, setup, tag);
            let out = relax(&mut w, run, &r.tolerances, factor, Some(&r))?;
            tick();
            Ok(measure_point(&r, setup, tag, &out, &w))
        })
        .collect::<Result<Vec<_>, RunError>>()?;
    for p in &points {
        steps += p.steps;
        refusals.extend(p.static_refusals.iter().map(|why| format!("point {}, {why}", p.tag)));
    }
    Ok((points, r.frame.geometry.h, steps, refusals))
}

/// Runs the whole set (`tags[l]` on `layers[l]`, the layers and their points in parallel on
/// the current rayon pool) at the settings `n`.
fn run_set(
    layers: &[Layer],
    setup: &ResponseSetup,
    tags: &[Vec<Tag>],
    n: &Numerics,
    tick: &(dyn Fn() + Sync),
) -> Result<Measured, ConvergenceError> {
    let scaled: Vec<Layer> = layers.iter().map(|l| rescaled_layer(l, n)).collect::<Result<_, _>>()?;
    let start = Instant::now();
    let cpu0 = cpu_seconds();
    let per_layer = scaled
        .par_iter()
        .zip(tags)
        .map(|(l, t)| with_world!(&l.world, w => layer_run(w.clone(), &l.scene, setup, t, n.static_tol_factor, tick)))
        .collect::<Result<Vec<_>, RunError>>()
        .map_err(|cause| ConvergenceError::Run { numerics: *n, cause })?;
    let wall_s = start.elapsed().as_secs_f64();
    let cpu_s = cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
    let samples: Vec<Sample> = per_layer
        .iter()
        .flat_map(|(points, h, _, _)| points.iter().map(|p| Sample { h: *h, f0: setup.f0, point: p }))
        .collect();
    let bottom_index = setup.depths_over_h.iter().position(|&d| d == 1.0).ok_or_else(|| {
        ConvergenceError::Invalid("the convergence study needs the bottom probe (depth 1) in its setup".into())
    })?;
    let bottom = bottom_peak(&samples)
        .ok_or_else(|| ConvergenceError::Invalid(format!("{n}: no bottom profile was measured")))?;
    let depth = |s: &Sample| s.point.depths[bottom_index].clone();
    Ok(Measured {
        dt: with_world!(&scaled[0].world, w => w.dt()),
        ramp_steps_run: scaled[0].scene.overload.ramp_steps,
        wall_s,
        cpu_s,
        steps: per_layer.iter().map(|(_, _, s, _)| s).sum(),
        static_refusals: per_layer.iter().map(|(_, _, _, r)| r.len()).sum(),
        refusal_reasons: per_layer
            .iter()
            .enumerate()
            .flat_map(|(l, (_, _, _, r))| r.iter().map(move |why| format!("layer {l}, {why}")))
            .collect(),
        max_sum_rule_residual: samples.iter().map(|s| depth(s).sum_rule_residual).fold(0.0, f64::max),
        bottom,
        profiles: samples
            .iter()
            .flat_map(|s| {
                let d = depth(s);
                d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(a, b)| a - b).collect::<Vec<_>>()
            })
            .collect(),
    })
}

/// The observed order `ln(coarse / fine) / ln(refinement)` of two errors measured against a
/// reference whose own error is `reference_error`, or None when either error is not above
/// [`ORDER_MARGIN`] times it (the difference would then be the reference's) or the order is
/// undefined. `refinement` > 1 is how much finer the second case is (`s2 / s1`, ...).
pub fn observed_order(coarse: f64, fine: f64, refinement: f64, reference_error: f64) -> Option<f64> {
    let floor = ORDER_MARGIN * reference_error;
    let p = (coarse / fine).ln() / refinement.ln();
    (coarse > floor && fine > floor && fine > 0.0 && p.is_finite()).then_some(p)
}

/// The orders of every case from the previous case of its axis.
fn set_orders(cases: &mut [Case], reference_error: &Errors) {
    for i in 1..cases.len() {
        let (prev, this) = (&cases[i - 1], &cases[i]);
        if prev.axis != this.axis {
            continue;
        }
        let q = this.axis.refinement(&this.numerics) / this.axis.refinement(&prev.numerics);
        let (a, b) = (prev.errors, this.errors);
        cases[i].orders = Orders {
            peak: observed_order(a.peak, b.peak, q, reference_error.peak),
            fwhm: observed_order(a.fwhm, b.fwhm, q, reference_error.fwhm),
            profile: observed_order(a.profile, b.profile, q, reference_error.profile),
        };
    }
}

/// The values ascending, each once.
pub fn sorted_unique(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.dedup();
    s
}

/// The distinct runs of a study of `grid`: every case's settings once, then the check and
/// the reference.
pub fn distinct_runs(grid: &Grid) -> Vec<Numerics> {
    let mut runs: Vec<Numerics> = Vec::new();
    for n in grid.cases().into_iter().map(|(_, n)| n).chain([grid.check(), grid.reference()]) {
        if !runs.contains(&n) {
            runs.push(n);
        }
    }
    runs
}

/// Runs every distinct setting of `grid` on the set (`tags[l]` on `layers[l]`; the runs one
/// after the other so that their wall times are comparable) and measures every case against
/// the reference. `tick` is called once per finished point.
pub fn convergence(
    layers: &[Layer],
    setup: &ResponseSetup,
    tags: &[Vec<Tag>],
    grid: &Grid,
    tick: &(dyn Fn() + Sync),
) -> Result<ConvergenceReport, ConvergenceError> {
    let positive = |v: &[f64]| v.iter().all(|x| x.is_finite() && *x > 0.0);
    let ramps: Vec<f64> = grid.ramp_steps.iter().map(|&r| r as f64).collect();
    if layers.is_empty() || layers.len() != tags.len() || tags.iter().any(|t| t.is_empty()) {
        return Err(ConvergenceError::Invalid("every layer of the set needs at least one point".into()));
    }
    if !positive(&grid.steps_per_contact) || !positive(&grid.static_tol_factors) || !positive(&ramps) {
        return Err(ConvergenceError::Invalid(
            "steps per contact, ramp steps and static tolerance factors must be positive numbers".into(),
        ));
    }
    let runs = distinct_runs(grid);
    // Refuse an unstable time step before anything runs.
    for n in &runs {
        for l in layers {
            rescaled_layer(l, n)?;
        }
    }
    let mut measured = Vec::with_capacity(runs.len());
    for n in &runs {
        measured.push(run_set(layers, setup, tags, n, tick)?);
    }
    let find = |n: &Numerics| measured[runs.iter().position(|r| r == n).expect("every setting was run")].clone();
    let reference = find(&grid.reference());
    let check = find(&grid.check());
    if let Some(m) = measured.iter().find(|m| m.profiles.len() != reference.profiles.len()) {
        return Err(ConvergenceError::Invalid(format!(
            "t_c/dt = {}: the response grid has {} values, the reference {} (the layer's h moved)",
            with_world!(&layers[0].world, w => w.time_step().t_c) / m.dt,
            m.profiles.len(),
            reference.profiles.len()
        )));
    }
    let reference_error = Errors::of(&check, &reference);
    let mut cases: Vec<Case> = grid
        .cases()
        .into_iter()
        .map(|(axis, numerics)| {
            let m = find(&numerics);
            let errors = Errors::of(&m, &reference);
            Case { axis, numerics, measured: m, errors, orders: Orders::default() }
        })
        .collect();
    set_orders(&mut cases, &reference_error);
    let b = &reference.bottom;
    let statistical_error =
        Errors { peak: b.peak_stderr / b.peak.abs(), fwhm: b.fwhm_stderr / b.fwhm_over_h.abs(), profile: 0.0 };
    Ok(ConvergenceReport {
        points: tags.to_vec(),
        defaults: grid.defaults,
        reference_numerics: grid.reference(),
        reference,
        check_numerics: grid.check(),
        reference_error,
        statistical_error,
        cases,
    })
}

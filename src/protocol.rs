//! Preparation (grid of mobile grains over a fixed bottom line), the five equilibrium
//! criteria of SPEC section 4, and the run to equilibrium with blow-up detection.

use crate::contact::{Friction, pair_key};
use crate::engine::World;
use crate::grains::{GrainRecord, Grains};
use crate::scene::{EquilibriumParams, Scene};
use crate::statics::{Refusal, StaticSolve, solve_static};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The random stream of a realization: ChaCha8 seeded from the realization's seed.
pub fn realization_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// The prepared layer of SPEC section 4, as grain records in tag order.
///
/// Tags `0..N` are the mobile grains, row by row from the bottom (`N = n_rows * n_cols`, on
/// the nodes of a grid of spacing `2 Rmax`, the first row at `y = 2 Rmax`), then the fixed
/// bottom grains, centres at `y = 0`. Draws, in this order: bottom radii, mobile radii,
/// mobile velocities (uniform in `[-v0, v0]` per component).
pub fn prepare(scene: &Scene, rng: &mut ChaCha8Rng) -> Vec<GrainRecord> {
    let (rmin, rmax) = (scene.grains.r_min, scene.grains.r_max);
    let w = scene.width();
    let radius = |rng: &mut ChaCha8Rng| rmin + (rmax - rmin) * rng.random::<f64>();
    // Bottom line: as many grains as fit side by side, then equal gaps g = (W - sum d)/n,
    // so that the gap is below 2 r_next / n <= 2 Rmin for n >= 2 (no grain passes through).
    let mut bottom_r = Vec::new();
    let mut used = 0.0;
    loop {
        let r = radius(rng);
        if used + 2.0 * r > w && bottom_r.len() >= 2 {
            break;
        }
        used += 2.0 * r;
        bottom_r.push(r);
    }
    let gap = ((w - used) / bottom_r.len() as f64).max(0.0);
    let n = scene.n_mobile();
    let spacing = 2.0 * rmax;
    let mut recs = Vec::with_capacity(n + bottom_r.len());
    let mobile_r: Vec<f64> = (0..n).map(|_| radius(rng)).collect();
    let v0 = scene.layer.v0;
    for (k, &r) in mobile_r.iter().enumerate() {
        let (row, col) = (k / scene.layer.n_cols, k % scene.layer.n_cols);
        let vx = v0 * (2.0 * rng.random::<f64>() - 1.0);
        let vy = v0 * (2.0 * rng.random::<f64>() - 1.0);
        recs.push(GrainRecord {
            tag: k as u32,
            x: ((col as f64 + 0.5) * spacing).rem_euclid(w),
            y: (row as f64 + 1.0) * spacing,
            r,
            vx,
            vy,
            omega: 0.0,
            fixed: false,
        });
    }
    let mut x = 0.0;
    for (b, &r) in bottom_r.iter().enumerate() {
        if b > 0 {
            x += bottom_r[b - 1] + gap + r;
        } else {
            x = r;
        }
        recs.push(GrainRecord { tag: (n + b) as u32, x, y: 0.0, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed: true });
    }
    recs
}

/// The five criteria of SPEC section 4 (field names are part of the output contract).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Criteria {
    /// 1. Contacts gained plus contacts lost since the previous test.
    pub contacts_changed: u64,
    /// 2. Contacts at the Coulomb limit at the last step.
    pub sliding_contacts: u64,
    /// 3. `|F_bottom - (0, weight + loads)| / (weight + loads)`, with `F_bottom` the force
    ///    vector on the fixed grains (downward positive; its horizontal part must vanish too).
    pub bottom_force_rel_error: f64,
    /// 4. Least number of contacts of a mobile grain.
    pub min_contacts: u32,
    /// 5. Kinetic energy per mobile grain in units of `<m> g <D>`.
    pub kinetic_energy_per_grain: f64,
    /// All five hold.
    pub all_hold: bool,
}

/// Keeps the contact set of the previous test, to count what changed.
#[derive(Clone, Debug, Default)]
pub struct EquilibriumMonitor {
    previous: Option<Vec<u64>>,
}

impl EquilibriumMonitor {
    /// Evaluates the criteria on the current state. `load` is the total external vertical
    /// load (downward positive) the bottom must carry besides the weight.
    pub fn test<F: Friction>(&mut self, w: &World<F>, p: &EquilibriumParams, energy_unit: f64, load: f64) -> Criteria {
        let g = &w.grains;
        let contacts = w.contacts();
        let mut keys: Vec<u64> = contacts.iter().map(|c| pair_key(g.tag[c.i], g.tag[c.j])).collect();
        keys.sort_unstable();
        let changed = match &self.previous {
            None => keys.len() as u64,
            Some(prev) => symmetric_difference_len(prev, &keys),
        };
        self.previous = Some(keys);
        let mut count = vec![0u32; g.len()];
        let mut sliding = 0u64;
        for c in &contacts {
            count[c.i] += 1;
            count[c.j] += 1;
            sliding += c.force.sliding as u64;
        }
        let mobile: Vec<usize> = (0..g.len()).filter(|&k| !g.is_fixed(k)).collect();
        let min_contacts = mobile.iter().map(|&k| count[k]).min().unwrap_or(0);
        let weight = w.mobile_weight() + load;
        // The whole force vector on the bottom against (0, weight + loads): the horizontal
        // part catches a layer that still sways, which the kinetic energy hardly sees.
        let (bx, by) = w.bottom_force_vector();
        let miss = bx.hypot(by - weight);
        let bottom_err = if weight > 0.0 { miss / weight } else { miss };
        let ke = w.kinetic_energy() / mobile.len().max(1) as f64 / energy_unit;
        let all_hold = changed == 0
            && sliding == 0
            && bottom_err <= p.bottom_force_tol
            && min_contacts >= p.min_contacts
            && ke <= p.kinetic_energy_tol;
        Criteria {
            contacts_changed: changed,
            sliding_contacts: sliding,
            bottom_force_rel_error: bottom_err,
            min_contacts,
            kinetic_energy_per_grain: ke,
            all_hold,
        }
    }
}

fn symmetric_difference_len(a: &[u64], b: &[u64]) -> u64 {
    let (mut i, mut j, mut n) = (0, 0, 0u64);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => {
                n += 1;
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                n += 1;
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                i += 1;
                j += 1;
            }
        }
    }
    n + (a.len() - i + b.len() - j) as u64
}

/// Why a run stopped without reaching equilibrium.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    #[error("blew up at step {step}: {what}; likely cause: {cause}")]
    BlowUp { step: u64, what: String, cause: String },
    #[error("no equilibrium after {steps} steps (equilibrium.max_steps); last criteria: {criteria}")]
    NotStatic { steps: u64, criteria: String },
}

/// Live status of a run, handed to the progress display at every test of the criteria.
#[derive(Clone, Copy, Debug)]
pub struct Status {
    pub step: u64,
    pub criteria: Criteria,
    pub elapsed_s: f64,
}

/// What a run to equilibrium did.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub criteria: Criteria,
    /// Steps of this run.
    pub steps: u64,
    pub wall_s: f64,
    /// The static solve that finished the relaxation, if one was accepted.
    pub static_solve: Option<StaticSolve>,
    /// Why each static solve tried before was refused, with the step of the try.
    pub static_refusals: Vec<(u64, Refusal)>,
}

/// When a relaxation tries a static solve ([`crate::statics`]): after
/// `static_solve_quiet_tests` consecutive tests with criteria 1, 2 and 4 holding and the
/// kinetic energy below `static_solve_kinetic_energy`. A refused solve doubles the quiet
/// tests asked for the next try; after [`STATIC_SOLVE_TRIES`] refusals the run stays MD.
struct StaticSolvePolicy {
    quiet_needed: u32,
    quiet: u32,
    tries: u32,
    /// Largest net force on a grain the solve must reach (force units).
    force_tol: f64,
}

/// Static solves tried at most per run.
pub const STATIC_SOLVE_TRIES: u32 = 3;

/// Newton iterations allowed per static solve.
pub const STATIC_SOLVE_ITERATIONS: u32 = 12;

impl StaticSolvePolicy {
    /// The residual force asked of a solve: a thousandth of criterion 3's tolerance on the
    /// whole bottom force, shared among the mobile grains (the bottom force misses the
    /// weight by at most the sum of the grains' residuals).
    fn new(p: &EquilibriumParams, carried: f64, mobile: usize) -> StaticSolvePolicy {
        let force_tol = 1e-3 * p.bottom_force_tol * carried / mobile.max(1) as f64;
        StaticSolvePolicy { quiet_needed: p.static_solve_quiet_tests, quiet: 0, tries: 0, force_tol }
    }

    /// Counts a test; true when a solve is due.
    fn due(&mut self, c: &Criteria, p: &EquilibriumParams) -> bool {
        if self.quiet_needed == 0 || self.tries >= STATIC_SOLVE_TRIES {
            return false;
        }
        let quiet = c.contacts_changed == 0 && c.sliding_contacts == 0 && c.min_contacts >= p.min_contacts;
        self.quiet = if quiet { self.quiet + 1 } else { 0 };
        self.quiet >= self.quiet_needed && c.kinetic_energy_per_grain <= p.static_solve_kinetic_energy
    }

    /// Records a refused solve.
    fn refused(&mut self) {
        self.tries += 1;
        self.quiet = 0;
        self.quiet_needed *= 2;
    }
}

/// Energy scale `<m> g <D>` of criterion 5.
pub fn energy_unit(scene: &Scene) -> f64 {
    scene.mean_weight() * scene.mean_diameter()
}

/// Steps `w` until the five criteria hold at a test (every `check_interval` steps), with the
/// bottom carrying the weight plus `load`. Stops with [`RunError::BlowUp`] on NaN, an overlap
/// above `max_overlap_fraction` of a radius, or kinetic energy above the energy available.
pub fn run_to_equilibrium<F: Friction>(
    w: &mut World<F>,
    scene: &Scene,
    load: f64,
    progress: &mut dyn FnMut(&Status),
) -> Result<Outcome, RunError> {
    equilibrate(w, scene, load, progress, |w, n| w.run(n))
}

/// [`run_to_equilibrium`] calling `each_step` after every step (e.g. to record which
/// contacts slid); the plain version passes a no-op that compiles away.
pub fn run_to_equilibrium_observed<F: Friction, O: FnMut(&World<F>)>(
    w: &mut World<F>,
    scene: &Scene,
    load: f64,
    progress: &mut dyn FnMut(&Status),
    mut each_step: O,
) -> Result<Outcome, RunError> {
    equilibrate(w, scene, load, progress, |w, n| {
        for _ in 0..n {
            w.step();
            each_step(w);
        }
    })
}

/// The equilibration loop, advancing `n` steps at a time with `advance(w, n)`.
fn equilibrate<F: Friction, A: FnMut(&mut World<F>, u64)>(
    w: &mut World<F>,
    scene: &Scene,
    load: f64,
    progress: &mut dyn FnMut(&Status),
    mut advance: A,
) -> Result<Outcome, RunError> {
    let p = &scene.equilibrium;
    let unit = energy_unit(scene);
    let start = Instant::now();
    let step0 = w.step;
    let mut monitor = EquilibriumMonitor::default();
    // Energy available: kinetic + potential above the bottom + work of the loads over the height.
    let g = &w.grains;
    let height = g.y.iter().cloned().fold(0.0, f64::max) + 1.0;
    let ext: f64 = g.ext_fx.iter().chain(&g.ext_fy).map(|f| f.abs()).sum();
    let energy_bound = 2.0 * (w.kinetic_energy() + w.potential_energy().max(0.0) + ext * height) + 1e-6 * unit;
    let mobile = (0..g.len()).filter(|&k| !g.is_fixed(k)).count();
    let mut policy = StaticSolvePolicy::new(p, w.mobile_weight() + load, mobile);
    let mut accepted = None;
    let mut refusals = Vec::new();
    loop {
        advance(w, p.check_interval);
        let steps = w.step - step0;
        let g = &w.grains;
        if g.x.iter().chain(&g.y).chain(&g.vx).chain(&g.vy).any(|v| !v.is_finite()) {
            return Err(blow_up(w.step, "a grain position or velocity is NaN or infinite".into(), scene));
        }
        let overlap = w.max_overlap_fraction();
        if overlap > scene.numerics.max_overlap_fraction {
            let what = format!(
                "an overlap reached {overlap:.3} of a radius (numerics.max_overlap_fraction = {})",
                scene.numerics.max_overlap_fraction
            );
            return Err(blow_up(w.step, what, scene));
        }
        let ke = w.kinetic_energy();
        if ke > energy_bound {
            let what = format!("kinetic energy {ke:.4e} exceeds the energy available {energy_bound:.4e}");
            return Err(blow_up(w.step, what, scene));
        }
        let criteria = monitor.test(w, p, unit, load);
        progress(&Status { step: w.step, criteria, elapsed_s: start.elapsed().as_secs_f64() });
        if criteria.all_hold {
            let wall_s = start.elapsed().as_secs_f64();
            return Ok(Outcome { criteria, steps, wall_s, static_solve: accepted, static_refusals: refusals });
        }
        if accepted.is_none() && policy.due(&criteria, p) {
            match solve_static(w, policy.force_tol, STATIC_SOLVE_ITERATIONS) {
                Ok(solve) => accepted = Some(solve),
                Err(why) => {
                    refusals.push((w.step, why));
                    policy.refused();
                }
            }
        }
        if steps >= p.max_steps {
            return Err(RunError::NotStatic { steps, criteria: format!("{criteria:?}") });
        }
    }
}

fn blow_up(step: u64, what: String, scene: &Scene) -> RunError {
    let cause = format!(
        "the time step is too large for the stiffness, or kn = {} is too soft for the load (try a smaller numerics.dt or a larger numerics.steps_per_contact)",
        scene.contact.kn
    );
    RunError::BlowUp { step, what, cause }
}

/// Thickness of a layer and derived ratios (SPEC section 6).
///
/// `h = <y_top(x)>_x - <y_b + r_b>`: the top surface `y_top(x)` is the highest point of any
/// mobile grain above `x` (`y_i + sqrt(r_i^2 - (x - x_i)^2)`), sampled at 16 points per mean
/// diameter and averaged over x; the top of the bottom line is the mean of `y + r` of the
/// fixed grains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerGeometry {
    pub h: f64,
    pub h_over_mean_d: f64,
    pub h_over_max_d: f64,
    pub width_over_h: f64,
    /// Height of the top of the bottom line.
    pub y_bottom_top: f64,
    /// Mean height of the top surface.
    pub y_top: f64,
}

impl LayerGeometry {
    /// Measures the layer of `g` in a periodic width `w`.
    pub fn measure(g: &Grains, w: f64, mean_d: f64, max_d: f64) -> LayerGeometry {
        let samples = ((16.0 * w / mean_d).ceil() as usize).max(16);
        let mut top = vec![f64::NEG_INFINITY; samples];
        let dxs = w / samples as f64;
        for k in (0..g.len()).filter(|&k| !g.is_fixed(k)) {
            let (x, y, r) = (g.x[k], g.y[k], g.r[k]);
            let lo = ((x - r) / dxs).floor() as i64;
            let hi = ((x + r) / dxs).ceil() as i64;
            for s in lo..=hi {
                let xs = (s as f64 + 0.5) * dxs;
                let d = xs - x;
                if d.abs() < r {
                    let idx = s.rem_euclid(samples as i64) as usize;
                    top[idx] = top[idx].max(y + (r * r - d * d).sqrt());
                }
            }
        }
        let covered: Vec<f64> = top.iter().cloned().filter(|t| t.is_finite()).collect();
        let y_top = covered.iter().sum::<f64>() / covered.len().max(1) as f64;
        let fixed: Vec<usize> = (0..g.len()).filter(|&k| g.is_fixed(k)).collect();
        let y_bottom_top = fixed.iter().map(|&k| g.y[k] + g.r[k]).sum::<f64>() / fixed.len().max(1) as f64;
        let h = y_top - y_bottom_top;
        LayerGeometry {
            h,
            h_over_mean_d: h / mean_d,
            h_over_max_d: h / max_d,
            width_over_h: w / h,
            y_bottom_top,
            y_top,
        }
    }
}

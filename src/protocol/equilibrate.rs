//! The run to equilibrium: steps a world until the five criteria hold at a test, with
//! blow-up detection and, when the tolerances ask for it, a static solve that finishes the
//! relaxation once nothing slips or changes any more.

use crate::engine::{Friction, World};
use crate::protocol::criteria::{Criteria, EquilibriumMonitor, Tolerances};
use crate::protocol::statics::{Refusal, StaticSolve, solve_static};
use crate::scene::EquilibriumParams;
use std::time::Instant;

/// Why a run stopped without reaching equilibrium.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The dynamics diverged: a non-finite state, an overlap too large or more kinetic energy
    /// than the layer can hold.
    #[error("blew up at step {step}: {what}; likely cause: {cause}")]
    BlowUp {
        /// World step at which the blow-up was detected.
        step: u64,
        /// What was seen, with the values.
        what: String,
        /// The likely cause and the scene keys to change.
        cause: String,
    },
    /// The criteria did not all hold within `equilibrium.max_steps`.
    #[error("no equilibrium after {steps} steps (equilibrium.max_steps); last criteria: {criteria}")]
    NotStatic {
        /// Steps of this run.
        steps: u64,
        /// The last criteria tested, printed.
        criteria: String,
    },
}

/// Live status of a run, handed to the progress display at every test of the criteria.
#[derive(Clone, Copy, Debug)]
pub struct Status {
    /// The world's step count at this test.
    pub step: u64,
    /// The five criteria at this test.
    pub criteria: Criteria,
    /// Wall-clock time since the run started (s).
    pub elapsed_s: f64,
}

/// What a run to equilibrium did.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The criteria at the test where they all held.
    pub criteria: Criteria,
    /// Steps of this run.
    pub steps: u64,
    /// Wall-clock time of this run (s).
    pub wall_s: f64,
    /// The static solve that finished the relaxation, if one was accepted.
    pub static_solve: Option<StaticSolve>,
    /// Why each static solve tried before was refused, with the step of the try.
    pub static_refusals: Vec<(u64, Refusal)>,
}

/// When a relaxation tries a static solve ([`crate::protocol::statics`]): after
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

/// Steps `w` until the five criteria of `tol` hold at a test (every `check_interval` steps),
/// with the bottom carrying the weight plus `load`. Stops with [`RunError::BlowUp`] on NaN, an overlap
/// above `max_overlap_fraction` of a radius, or kinetic energy above the energy available.
pub fn run_to_equilibrium<F: Friction>(
    w: &mut World<F>,
    tol: &Tolerances,
    load: f64,
    progress: &mut dyn FnMut(&Status),
) -> Result<Outcome, RunError> {
    equilibrate(w, tol, load, progress, |w, n| w.run(n))
}

/// [`run_to_equilibrium`] calling `each_step` after every step (e.g. to record which
/// contacts slid); the plain version passes a no-op that compiles away.
pub fn run_to_equilibrium_observed<F: Friction, O: FnMut(&World<F>)>(
    w: &mut World<F>,
    tol: &Tolerances,
    load: f64,
    progress: &mut dyn FnMut(&Status),
    mut each_step: O,
) -> Result<Outcome, RunError> {
    equilibrate(w, tol, load, progress, |w, n| {
        for _ in 0..n {
            w.step();
            each_step(w);
        }
    })
}

/// The equilibration loop, advancing `n` steps at a time with `advance(w, n)`.
fn equilibrate<F: Friction, A: FnMut(&mut World<F>, u64)>(
    w: &mut World<F>,
    tol: &Tolerances,
    load: f64,
    progress: &mut dyn FnMut(&Status),
    mut advance: A,
) -> Result<Outcome, RunError> {
    let p = &tol.equilibrium;
    let unit = tol.energy_unit;
    let start = Instant::now();
    let step0 = w.step_count();
    let mut monitor = EquilibriumMonitor::default();
    // Energy available: kinetic + potential above the bottom + work of the loads over the height.
    let g = w.grains();
    let height = g.y.iter().cloned().fold(0.0, f64::max) + 1.0;
    let ext: f64 = g.ext_fx.iter().chain(&g.ext_fy).map(|f| f.abs()).sum();
    let energy_bound = 2.0 * (w.kinetic_energy() + w.potential_energy().max(0.0) + ext * height) + 1e-6 * unit;
    let mobile = (0..g.len()).filter(|&k| !g.is_fixed(k)).count();
    let mut policy = StaticSolvePolicy::new(p, w.mobile_weight() + load, mobile);
    let mut accepted = None;
    let mut refusals = Vec::new();
    loop {
        advance(w, p.check_interval);
        let steps = w.step_count() - step0;
        let g = w.grains();
        if g.x.iter().chain(&g.y).chain(&g.vx).chain(&g.vy).any(|v| !v.is_finite()) {
            return Err(blow_up(w.step_count(), "a grain position or velocity is NaN or infinite".into(), tol.kn));
        }
        let overlap = w.max_overlap_fraction();
        if overlap > tol.max_overlap_fraction {
            let what = format!(
                "an overlap reached {overlap:.3} of a radius (numerics.max_overlap_fraction = {})",
                tol.max_overlap_fraction
            );
            return Err(blow_up(w.step_count(), what, tol.kn));
        }
        let ke = w.kinetic_energy();
        if ke > energy_bound {
            let what = format!("kinetic energy {ke:.4e} exceeds the energy available {energy_bound:.4e}");
            return Err(blow_up(w.step_count(), what, tol.kn));
        }
        let criteria = monitor.test(w, p, unit, load);
        progress(&Status { step: w.step_count(), criteria, elapsed_s: start.elapsed().as_secs_f64() });
        if criteria.all_hold {
            let wall_s = start.elapsed().as_secs_f64();
            return Ok(Outcome { criteria, steps, wall_s, static_solve: accepted, static_refusals: refusals });
        }
        if accepted.is_none() && policy.due(&criteria, p) {
            match solve_static(w, policy.force_tol, STATIC_SOLVE_ITERATIONS) {
                Ok(solve) => accepted = Some(solve),
                Err(why) => {
                    refusals.push((w.step_count(), why));
                    policy.refused();
                }
            }
        }
        if steps >= p.max_steps {
            return Err(RunError::NotStatic { steps, criteria: format!("{criteria:?}") });
        }
    }
}

fn blow_up(step: u64, what: String, kn: f64) -> RunError {
    let cause = format!(
        "the time step is too large for the stiffness, or kn = {} is too soft for the load (try a smaller numerics.dt or a larger numerics.steps_per_contact)",
        kn
    );
    RunError::BlowUp { step, what, cause }
}

//! The run to equilibrium: steps a world until the five criteria hold at a test, with
//! blow-up detection and, when the tolerances ask for it, a static solve that finishes the
//! relaxation once nothing slips or changes any more.

use crate::engine::network_modes::stable_factor;
use crate::engine::{Contact, Friction, Grains, NetworkModes, Tag, World};
use crate::protocol::criteria::{Criteria, EquilibriumMonitor, Tolerances};
use crate::protocol::statics::{Slips, StaticSolve, solve_static};
use crate::scene::{EquilibriumParams, steps_at_factor};
use std::time::Instant;

/// Why a run stopped without reaching equilibrium.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The dynamics diverged: a non-finite state, an overlap too large or more kinetic energy
    /// than the layer can hold.
    #[error("blew up at step {step}, grain {grain} at (x = {x:.4}, y = {y:.4}): {what}; likely cause: {cause}")]
    BlowUp {
        /// World step at which the blow-up was detected.
        step: u64,
        /// Tag of the grain where it was seen (the non-finite one, the one of the deepest
        /// overlap, or the fastest).
        grain: Tag,
        /// Its centre's `x` (length units, as the scene's).
        x: f64,
        /// Its centre's `y` (length units).
        y: f64,
        /// What was seen, with the values.
        what: String,
        /// The likely cause and the scene keys to change.
        cause: String,
    },
    /// The caller asked the run to stop (a signal) before its end.
    #[error("stopped on request at step {step}")]
    Stopped {
        /// World step at which the run stopped.
        step: u64,
    },
    /// The criteria did not all hold within `equilibrium.max_steps`.
    #[error("no equilibrium after {steps} steps (equilibrium.max_steps); last criteria: {criteria}")]
    NotStatic {
        /// Steps of this run.
        steps: u64,
        /// The last criteria tested.
        criteria: Criteria,
    },
}

/// Live status of a run, handed to the progress display at every test of the criteria.
#[derive(Clone, Copy, Debug)]
pub struct Status {
    /// The world's step count at this test.
    pub step: u64,
    /// The world's simulated time at this test ([`World::time`], time units).
    pub time: f64,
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
    /// Why each static solve tried before was refused (the refusal's message), with the step
    /// of the try.
    pub static_refusals: Vec<(u64, String)>,
}

/// Test intervals (of simulated time at `dt`) between two choices of the settling step
/// before the first switch: at the first boundary of `SETTLE_SWITCH_TESTS` intervals after
/// the kinetic energy fell below `equilibrium.settle_kinetic_energy`, the run takes the
/// largest step its contact network allows ([`stable_factor`] of
/// `equilibrium.settle_time_step_factor`).
pub const SETTLE_SWITCH_TESTS: f64 = 10.0;

/// Test intervals between two choices while settling at a coarser step: every
/// `SETTLE_REVIEW_TESTS` the step is chosen again, lowered as contacts form and raised back
/// as they settle. A choice costs two Lanczos runs on the network (12 ms on paper-6400), about
/// 5% of the steps between two choices.
pub const SETTLE_REVIEW_TESTS: f64 = 40.0;

/// Whether the simulated time crossed a multiple of `tests` test intervals (`interval`,
/// time units) between `before` and `after`: a schedule read from the state alone, so a
/// resumed run chooses where an uninterrupted one does.
fn crosses_review(before: f64, after: f64, interval: f64, tests: f64) -> bool {
    let period = tests * interval;
    (after / period).floor() > (before / period).floor()
}

/// When a relaxation tries a static solve ([`crate::protocol::statics`]): after
/// `static_solve_quiet_tests` consecutive tests with criteria 1, 2 and 4 holding and the
/// kinetic energy below `static_solve_kinetic_energy`; with `static_solve_creep`, criterion 2
/// is not asked (contacts creeping at the Coulomb limit finish their slip in the solve,
/// [`Slips::Finish`]). A refused solve doubles the quiet tests asked for the next try; after
/// [`STATIC_SOLVE_TRIES`] refusals the run stays MD.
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
        let still = p.static_solve_creep || c.sliding_contacts == 0;
        let quiet = c.contacts_changed == 0 && still && c.min_contacts >= p.min_contacts;
        self.quiet = if quiet { self.quiet + 1 } else { 0 };
        self.quiet >= self.quiet_needed && c.kinetic_energy_per_grain <= p.static_solve_kinetic_energy
    }

    /// How the solve treats contacts at the Coulomb limit.
    fn slips(p: &EquilibriumParams) -> Slips {
        if p.static_solve_creep { Slips::Finish } else { Slips::Refused }
    }

    /// Records a refused solve.
    fn refused(&mut self) {
        self.tries += 1;
        self.quiet = 0;
        self.quiet_needed *= 2;
    }
}

/// What saves a run part way: handed the world and the run state at a test boundary.
pub type SaveRun<'a, F, E> = dyn FnMut(&World<F>, &RunState) -> Result<(), E> + 'a;

/// What a call of [`RunState::advance`] ended with, short of an error.
#[derive(Clone, Debug)]
pub enum Advance {
    /// The criteria all held at a test.
    Done(Outcome),
    /// The caller asked for a pause at a test boundary; calling [`RunState::advance`] again
    /// continues exactly where the run stopped.
    Paused,
}

/// The whole state of a run to equilibrium besides the world, so that a run stopped at a
/// test boundary (and saved) continues bit-identically: the contact set of the previous
/// test, the static-solve policy's counters, the run's first step (its step budget and the
/// steps it reports count from there), the accepted solve and the refusals so far, and the
/// blow-up energy bound computed at the start.
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    /// World step at which the run started.
    pub first_step: u64,
    /// Kinetic energy above which the run has blown up (energy units), fixed at the start.
    pub energy_bound: f64,
    /// Sorted pair keys of the contacts at the previous test (None before the first test).
    pub previous_contacts: Option<Vec<u64>>,
    /// Consecutive quiet tests asked for before the next static solve.
    pub quiet_needed: u32,
    /// Consecutive quiet tests so far.
    pub quiet: u32,
    /// Static solves tried and refused so far.
    pub tries: u32,
    /// Largest net force on a grain the static solve must reach (force units).
    pub force_tol: f64,
    /// The static solve that was accepted, if any.
    pub accepted: Option<StaticSolve>,
    /// Refused static solves: the step of the try and why.
    pub refusals: Vec<(u64, String)>,
    /// Wall-clock time spent in earlier sessions of this run (s).
    pub wall_before_s: f64,
}

impl RunState {
    /// The state of a run starting now on `w`, the bottom carrying the weight plus `load`.
    pub fn start<F: Friction>(w: &World<F>, tol: &Tolerances, load: f64) -> RunState {
        let p = &tol.equilibrium;
        // Energy available: kinetic + potential above the bottom + work of the loads over the height.
        let g = w.grains();
        let height = g.y.iter().cloned().fold(0.0, f64::max) + 1.0;
        let ext: f64 = g.ext_fx.iter().chain(&g.ext_fy).map(|f| f.abs()).sum();
        let energy_bound =
            2.0 * (w.kinetic_energy() + w.potential_energy().max(0.0) + ext * height) + 1e-6 * tol.energy_unit;
        let mobile = (0..g.len()).filter(|&k| !g.is_fixed(k)).count();
        let policy = StaticSolvePolicy::new(p, w.mobile_weight() + load, mobile);
        RunState {
            first_step: w.step_count(),
            energy_bound,
            previous_contacts: None,
            quiet_needed: policy.quiet_needed,
            quiet: policy.quiet,
            tries: policy.tries,
            force_tol: policy.force_tol,
            accepted: None,
            refusals: Vec::new(),
            wall_before_s: 0.0,
        }
    }

    /// Steps `w` by `check_interval` steps at a time and tests the criteria, until they all
    /// hold ([`Advance::Done`]) or `pause` (asked at every test boundary, after the test and
    /// the static solve it may trigger) returns true ([`Advance::Paused`]). `advance(w, n)`
    /// runs `n` steps.
    pub fn advance<F: Friction, A: FnMut(&mut World<F>, u64)>(
        &mut self,
        w: &mut World<F>,
        tol: &Tolerances,
        load: f64,
        progress: &mut dyn FnMut(&Status),
        pause: &mut dyn FnMut(&Status) -> bool,
        mut advance: A,
    ) -> Result<Advance, RunError> {
        let p = &tol.equilibrium;
        let unit = tol.energy_unit;
        let start = Instant::now();
        let mut monitor = EquilibriumMonitor::with_previous(self.previous_contacts.take());
        let mut policy = StaticSolvePolicy {
            quiet_needed: self.quiet_needed,
            quiet: self.quiet,
            tries: self.tries,
            force_tol: self.force_tol,
        };
        let mut rebuilds_before = w.counters().rebuilds;
        let result = loop {
            // Settling at a coarser step: tests as often in physical time.
            let coarseness = tol.settle.map_or(1.0, |(fine, _)| w.dt() / fine.dt);
            let settling = coarseness != 1.0;
            let interval = if settling { steps_at_factor(p.check_interval, coarseness) } else { p.check_interval };
            let time_before = w.time();
            advance(w, interval);
            let steps = w.step_count() - self.first_step;
            if let Some((row, what)) = non_finite(w) {
                break Err(blown(w, row, what, stiffness_cause(tol.kn)));
            }
            if let Some((row, what)) = too_fast(w) {
                break Err(blown(w, row, what, TOO_FAST.into()));
            }
            let rebuilds = w.counters().rebuilds - rebuilds_before;
            rebuilds_before = w.counters().rebuilds;
            if let Some(what) = rebuilt_too_often(rebuilds, interval, w.dynamics().skin) {
                break Err(blown(w, fastest(w), what, TOO_FAST.into()));
            }
            if let Some(blown) = blow_up(w, tol, self.energy_bound) {
                break Err(blown);
            }
            let criteria = monitor.test(w, p, unit, load);
            let elapsed_s = self.wall_before_s + start.elapsed().as_secs_f64();
            let status = Status { step: w.step_count(), time: w.time(), criteria, elapsed_s };
            progress(&status);
            if criteria.all_hold {
                if let Some((fine, _)) = tol.settle {
                    w.set_time_step(fine);
                }
                let outcome = Outcome {
                    criteria,
                    steps,
                    wall_s: elapsed_s,
                    static_solve: self.accepted,
                    static_refusals: self.refusals.clone(),
                };
                break Ok(Advance::Done(outcome));
            }
            if self.accepted.is_none() && policy.due(&criteria, p) {
                match solve_static(w, policy.force_tol, STATIC_SOLVE_ITERATIONS, StaticSolvePolicy::slips(p)) {
                    Ok(solve) => self.accepted = Some(solve),
                    Err(why) => {
                        self.refusals.push((w.step_count(), why.to_string()));
                        policy.refused();
                    }
                }
            }
            if let Some((fine, factor)) = tol.settle
                && criteria.kinetic_energy_per_grain < p.settle_kinetic_energy
                && crosses_review(
                    time_before,
                    w.time(),
                    p.check_interval as f64 * fine.dt,
                    if settling { SETTLE_REVIEW_TESTS } else { SETTLE_SWITCH_TESTS },
                )
            {
                let q = stable_factor(factor, fine.dt, NetworkModes::of(w).step_limit());
                w.set_time_step(if q > 1.0 { fine.scaled(q) } else { fine });
            }
            if steps >= p.max_steps {
                break Err(RunError::NotStatic { steps, criteria });
            }
            if pause(&status) {
                break Ok(Advance::Paused);
            }
        };
        self.previous_contacts = monitor.into_previous();
        (self.quiet_needed, self.quiet, self.tries) = (policy.quiet_needed, policy.quiet, policy.tries);
        self.wall_before_s += start.elapsed().as_secs_f64();
        result
    }

    /// Runs to the end, handing the state to `save` at the first test boundary after each
    /// `every` of wall time (and when `stop` turns true), and failing with
    /// [`RunError::Stopped`] after the save that `stop` asked for; `advance(w, n)` runs `n`
    /// steps. Saving does not change the run: the outcome is bit-identical to an
    /// uninterrupted one.
    #[allow(clippy::too_many_arguments)] // the run's inputs, its report, and when and how it saves
    pub fn run_saving<F: Friction, E: From<RunError>, A: FnMut(&mut World<F>, u64)>(
        &mut self,
        w: &mut World<F>,
        tol: &Tolerances,
        load: f64,
        progress: &mut dyn FnMut(&Status),
        every: std::time::Duration,
        stop: &dyn Fn() -> bool,
        save: &mut SaveRun<'_, F, E>,
        mut advance: A,
    ) -> Result<Outcome, E> {
        loop {
            let since = Instant::now();
            match self.advance(w, tol, load, progress, &mut |_| since.elapsed() >= every || stop(), &mut advance)? {
                Advance::Done(o) => return Ok(o),
                Advance::Paused => {
                    save(w, self)?;
                    if stop() {
                        return Err(RunError::Stopped { step: w.step_count() }.into());
                    }
                }
            }
        }
    }

    /// Runs to the end without pausing.
    fn finish<F: Friction, A: FnMut(&mut World<F>, u64)>(
        mut self,
        w: &mut World<F>,
        tol: &Tolerances,
        load: f64,
        progress: &mut dyn FnMut(&Status),
        advance: A,
    ) -> Result<Outcome, RunError> {
        match self.advance(w, tol, load, progress, &mut |_| false, advance)? {
            Advance::Done(o) => Ok(o),
            Advance::Paused => unreachable!("a run that is never asked to pause does not pause"),
        }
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
    RunState::start(w, tol, load).finish(w, tol, load, progress, |w, n| w.run(n))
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
    RunState::start(w, tol, load).finish(w, tol, load, progress, |w, n| {
        for _ in 0..n {
            w.step();
            each_step(w);
        }
    })
}

/// The first non-finite value of a blown-up world, named: a grain's position, velocity,
/// angular velocity or force ([`World::first_non_finite`]), then a grain's kinetic energy
/// `m v^2 / 2 + I omega^2 / 2` (finite velocities of ~1e155 or more overflow it), then the
/// elastic energy of the contacts (at the grain of the deepest overlap): the grain's storage
/// row and what was seen.
pub fn non_finite<F: Friction>(w: &World<F>) -> Option<(usize, String)> {
    let g = w.grains();
    if let Some(tag) = w.first_non_finite() {
        return Some((g.row_of[tag as usize] as usize, "its position, velocity or force is NaN or infinite".into()));
    }
    if let Some(row) = (0..g.len()).find(|&row| !g.is_fixed(row) && !grain_kinetic_energy(g, row).is_finite()) {
        return Some((row, format!("it has an infinite kinetic energy (vx = {:?}, vy = {:?})", g.vx[row], g.vy[row])));
    }
    let elastic = w.elastic_energy();
    if !elastic.is_finite() {
        let row = deepest_overlap(w).map_or(0, |(c, _)| c.i);
        return Some((
            row,
            format!("the elastic energy of the contacts is {elastic:?} (this grain's overlap is the deepest)"),
        ));
    }
    None
}

/// The first mobile grain whose surface moves more than half the skin in one step (its
/// storage row), with its speed and spin: its translation `|v| dt` plus its rotation
/// `|omega| r dt`. At that speed its neighbour list is stale within a step and a collision
/// lasts a step or two, so the run is blown up even while its energies are finite (a grain
/// spinning at 1e14 rad per time unit, say, would slide on its contacts for ever).
pub fn too_fast<F: Friction>(w: &World<F>) -> Option<(usize, String)> {
    let g = w.grains();
    let half_skin = 0.5 * w.dynamics().skin;
    let per_step = |k: usize| surface_step(w, k);
    (0..g.len()).find(|&k| !g.is_fixed(k) && per_step(k) > half_skin).map(|k| {
        let what = format!(
            "it moves its surface by {:.3e} per step (speed {:.3e}, spin {:.3e}), more than numerics.skin/2 = {half_skin}",
            per_step(k),
            g.vx[k].hypot(g.vy[k]),
            g.omega[k]
        );
        (k, what)
    })
}

/// How far the surface of the grain in storage row `k` moves in one step: `(|v| + |omega| r) dt`.
fn surface_step<F: Friction>(w: &World<F>, k: usize) -> f64 {
    let g = w.grains();
    (g.vx[k].hypot(g.vy[k]) + g.omega[k].abs() * g.r[k]) * w.dt()
}

/// The storage row of the mobile grain whose surface moves most per step (0 if none is mobile).
fn fastest<F: Friction>(w: &World<F>) -> usize {
    let g = w.grains();
    (0..g.len())
        .filter(|&k| !g.is_fixed(k))
        .max_by(|&a, &b| surface_step(w, a).total_cmp(&surface_step(w, b)))
        .unwrap_or(0)
}

/// A blow-up seen at the grain in storage row `row` of `w`, at its step.
fn blown<F: Friction>(w: &World<F>, row: usize, what: String, cause: String) -> RunError {
    let g = w.grains();
    RunError::BlowUp { step: w.step_count(), grain: g.tag[row], x: g.x[row], y: g.y[row], what, cause }
}

/// The likely cause of a blow-up of an overlap, an energy or a non-finite value.
fn stiffness_cause(kn: f64) -> String {
    format!(
        "the time step is too large for the stiffness, or kn = {kn} is too soft for the load (try a smaller numerics.dt or a larger numerics.steps_per_contact)"
    )
}

/// Most neighbour-list rebuilds per step of a test interval before a run counts as blown
/// up: a rebuild on more than a quarter of the steps means grains cross an eighth of the
/// skin per step, at which a head-on collision overlaps by `skin steps_per_contact / (8 pi r)`
/// of a radius (0.6 at the paper's values), and a run that goes on would crawl (each rebuild
/// bins every grain). It catches what [`too_fast`] misses by looking at the test steps only.
pub const MAX_REBUILDS_PER_STEP: f64 = 0.25;

/// Shortest interval over which the rebuild rate is judged (shorter ones are too noisy).
const MIN_REBUILD_WINDOW: u64 = 10;

const TOO_FAST: &str = "grains move faster than the time step and the Verlet skin resolve (a load, an initial speed or a spin far too large for the contacts, or a time step far too long); try a smaller overload.f0 or layer.v0, or a larger numerics.steps_per_contact";

/// The diagnosis of a run whose neighbour list was rebuilt `rebuilds` times in `steps` steps,
/// when that is more than [`MAX_REBUILDS_PER_STEP`] per step.
pub fn rebuilt_too_often(rebuilds: u64, steps: u64, skin: f64) -> Option<String> {
    (steps >= MIN_REBUILD_WINDOW && rebuilds as f64 > MAX_REBUILDS_PER_STEP * steps as f64).then(|| {
        format!(
            "the neighbour list was rebuilt {rebuilds} times in {steps} steps (a grain moved more than numerics.skin/2 = {} on more than a fraction {} of the steps)",
            0.5 * skin,
            MAX_REBUILDS_PER_STEP
        )
    })
}

/// The blow-up of `w`'s current state, if any: an overlap above `tol.max_overlap_fraction` of
/// the smaller radius, or kinetic energy above `energy_bound`; the error names the grain (the
/// mobile grain of the deepest overlap, or the grain with the most kinetic energy) with its
/// position and the step. Non-finite values are [`non_finite`]'s.
fn blow_up<F: Friction>(w: &World<F>, tol: &Tolerances, energy_bound: f64) -> Option<RunError> {
    let g = w.grains();
    let (row, what) = if let Some((c, overlap)) = deepest_overlap(w).filter(|&(_, o)| o > tol.max_overlap_fraction) {
        let (mobile, other) = if g.is_fixed(c.i) { (c.j, c.i) } else { (c.i, c.j) };
        let what = format!(
            "its overlap with grain {} reached {overlap:.3} of the smaller radius (numerics.max_overlap_fraction = {})",
            g.tag[other], tol.max_overlap_fraction
        );
        (mobile, what)
    } else {
        let ke = w.kinetic_energy();
        if ke <= energy_bound {
            return None;
        }
        let fastest = (0..g.len())
            .filter(|&k| !g.is_fixed(k))
            .max_by(|&a, &b| grain_kinetic_energy(g, a).total_cmp(&grain_kinetic_energy(g, b)))?;
        let what = format!(
            "the kinetic energy {ke:.4e} exceeds the energy available {energy_bound:.4e}; this grain's is {:.4e}",
            grain_kinetic_energy(g, fastest)
        );
        (fastest, what)
    };
    Some(blown(w, row, what, stiffness_cause(tol.kn)))
}

/// The touching pair with the largest overlap as a fraction of the smaller radius, and that
/// fraction (the quantity of [`World::max_overlap_fraction`]).
fn deepest_overlap<F: Friction>(w: &World<F>) -> Option<(Contact, f64)> {
    let r = &w.grains().r;
    w.contacts()
        .into_iter()
        .map(|c| {
            let fraction = c.force.delta / r[c.i].min(r[c.j]);
            (c, fraction)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// Kinetic energy of the grain in storage row `k`, translation + rotation (energy units).
fn grain_kinetic_energy(g: &Grains, k: usize) -> f64 {
    let m = g.mass(k);
    let spin = if g.inv_inertia[k] > 0.0 { g.omega[k] * g.omega[k] / g.inv_inertia[k] } else { 0.0 };
    0.5 * (m * (g.vx[k] * g.vx[k] + g.vy[k] * g.vy[k]) + spin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_rebuilt_on_more_than_a_quarter_of_the_steps_is_a_diagnosis() {
        assert_eq!(rebuilt_too_often(25, 100, 0.1), None);
        let what = rebuilt_too_often(26, 100, 0.1).unwrap();
        assert!(what.contains("rebuilt 26 times in 100 steps") && what.contains("numerics.skin/2 = 0.05"), "{what}");
        // Too short an interval to judge.
        assert_eq!(rebuilt_too_often(9, 9, 0.1), None);
    }
}

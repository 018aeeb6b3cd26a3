//! One overload: from the unloaded reference equilibrium, a vertical downward force `F0` on
//! one surface grain, ramped linearly over `ramp_steps`, then held until the equilibrium
//! criteria hold with the bottom carrying weight + `F0`; line-probe profiles of the unloaded
//! and loaded layers at every depth, and the sum-rule residual of each. Prints nothing and
//! writes no files.

use crate::engine::{Friction, Tag, World};
use crate::protocol::statics::StaticSolve;
use crate::protocol::{
    Advance, Criteria, Outcome, RunError, RunState, Status, Tolerances, run_to_equilibrium, run_to_equilibrium_observed,
};
use crate::scene::Scene;
use crate::stress::profiles::{DepthProfile, ProbeFrame, measure};
use serde::Serialize;
use std::time::Instant;

/// What a response measurement asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseSetup {
    /// Overload in force units (`F0` times the mean grain weight).
    pub f0: f64,
    /// Depths as fractions `z/h`; 1 is the bottom probe.
    pub depths_over_h: Vec<f64>,
    /// Probe length rule `l = window_over_z * z` (the paper: [`crate::stress::profiles::PAPER_WINDOW_OVER_Z`]).
    pub window_over_z: f64,
}

impl ResponseSetup {
    /// The setup of an overload of `f0_weights` mean grain weights (`mean_weight` in force
    /// units, see [`Scene::mean_weight`]), probed at `depths_over_h` with `l = window_over_z * z`.
    pub fn from_weights(
        f0_weights: f64,
        mean_weight: f64,
        depths_over_h: Vec<f64>,
        window_over_z: f64,
    ) -> ResponseSetup {
        ResponseSetup { f0: f0_weights * mean_weight, depths_over_h, window_over_z }
    }
}

/// The reference (unloaded) layer: the static world every overload starts from, its
/// measurement frame, and the tolerances and ramp of the response runs.
#[derive(Clone, Debug)]
pub struct Reference<F: Friction> {
    /// The static unloaded world.
    pub world: World<F>,
    /// Its probes, thickness and contacts.
    pub frame: ProbeFrame,
    /// Tolerances of the response runs ([`Tolerances::response`]).
    pub tolerances: Tolerances,
    /// Steps of the linear ramp of a load.
    pub ramp_steps: u64,
}

impl<F: Friction> Reference<F> {
    /// The reference of a static layer of `scene`, with the response tolerances `tolerances`.
    pub fn new(world: World<F>, scene: &Scene, setup: &ResponseSetup, tolerances: Tolerances) -> Reference<F> {
        let frame = ProbeFrame::new(&world, scene.mean_diameter(), 2.0 * scene.grains.r_max, &setup.depths_over_h);
        Reference { world, frame, tolerances, ramp_steps: scene.overload.ramp_steps }
    }
}

/// The result of one overload point.
#[derive(Clone, Debug, Serialize)]
pub struct PointResponse {
    /// Permanent tag of the overloaded surface grain.
    pub tag: Tag,
    /// x of the overloaded grain in the reference layer.
    pub x0: f64,
    /// Steps of the load and relaxation, ramp included (0 for the linear method).
    pub steps: u64,
    /// Wall time of the point (seconds; 0 for the linear method).
    pub wall_s: f64,
    /// The equilibrium criteria at the end of the relaxation.
    pub criteria: Criteria,
    /// The static solve that finished the relaxation (None: MD to the end).
    pub static_solve: Option<StaticSolve>,
    /// Static solves refused before, as `"step N: why"`.
    pub static_refusals: Vec<String>,
    /// Unloaded and loaded profiles at every probe depth, x from the overload point.
    pub depths: Vec<DepthProfile>,
}

/// Something that looks at the world after every step.
pub type StepObserver<'a, F> = dyn FnMut(&World<F>) + 'a;

/// Ramps the vertical loads `(tag, F)` (downward positive) linearly from their current
/// values to the given ones over `ramp_steps`, holds them until the criteria of `tol` hold,
/// and returns what the relaxation did, its `steps` counting the ramp too. `each_step`, when
/// given, sees the world after every step; without it the relaxation runs many steps per call
/// (`World::run`), which is faster.
pub fn load_and_relax<F: Friction>(
    world: &mut World<F>,
    tol: &Tolerances,
    ramp_steps: u64,
    loads: &[(Tag, f64)],
    each_step: Option<&mut StepObserver<F>>,
) -> Result<Outcome, RunError> {
    load_and_relax_with(world, tol, ramp_steps, loads, each_step, &mut |_| {}, &|| false)
}

/// [`load_and_relax`] reporting each test of the criteria to `progress`, and stopping with
/// [`RunError::Stopped`] at the first test boundary after `stop` returns true.
pub fn load_and_relax_with<F: Friction>(
    world: &mut World<F>,
    tol: &Tolerances,
    ramp_steps: u64,
    loads: &[(Tag, f64)],
    mut each_step: Option<&mut StepObserver<F>>,
    progress: &mut dyn FnMut(&Status),
    stop: &dyn Fn() -> bool,
) -> Result<Outcome, RunError> {
    let ramp = ramp_steps.max(1);
    let start = world.step_count();
    let initial: Vec<f64> = loads.iter().map(|&(tag, _)| -world.external_force(tag).1).collect();
    for s in 1..=ramp {
        let frac = s as f64 / ramp as f64;
        for (&(tag, f), &f_start) in loads.iter().zip(&initial) {
            world.set_vertical_load(tag, f_start + (f - f_start) * frac);
        }
        world.step();
        if let Some(observe) = each_step.as_mut() {
            observe(world);
        }
    }
    let total = world.vertical_load();
    let out = match each_step {
        Some(observe) => run_to_equilibrium_observed(world, tol, total, progress, observe)?,
        None => {
            let mut run = RunState::start(world, tol, total);
            match run.advance(world, tol, total, progress, &mut |_| stop(), |w, n| w.run(n))? {
                Advance::Done(o) => o,
                Advance::Paused => return Err(RunError::Stopped { step: world.step_count() }),
            }
        }
    };
    Ok(Outcome { steps: world.step_count() - start, ..out })
}

/// The response of the reference layer to `F0` on grain `tag`, with the loaded world.
pub fn respond_point<F: Friction>(
    reference: &Reference<F>,
    setup: &ResponseSetup,
    tag: Tag,
) -> Result<(PointResponse, World<F>), RunError> {
    let t0 = Instant::now();
    let (out, w) = relax_point(reference, setup, tag, &mut |_| {}, &|| false)?;
    let out = Outcome { wall_s: t0.elapsed().as_secs_f64(), ..out };
    Ok((measure_point(reference, setup, tag, &out, &w), w))
}

/// The loaded run of [`respond_point`] without the measurement: the outcome (its `wall_s`
/// the run's) and the loaded world; `progress` and `stop` as in [`load_and_relax_with`].
pub fn relax_point<F: Friction>(
    reference: &Reference<F>,
    setup: &ResponseSetup,
    tag: Tag,
    progress: &mut dyn FnMut(&Status),
    stop: &dyn Fn() -> bool,
) -> Result<(Outcome, World<F>), RunError> {
    let mut w = reference.world.clone();
    let out = load_and_relax_with(
        &mut w,
        &reference.tolerances,
        reference.ramp_steps,
        &[(tag, setup.f0)],
        None,
        progress,
        stop,
    )?;
    Ok((out, w))
}

/// The point response of the loaded world `w` (grain `tag` overloaded, its run's `outcome`),
/// measured against the reference; its `wall_s` is the outcome's.
pub fn measure_point<F: Friction>(
    reference: &Reference<F>,
    setup: &ResponseSetup,
    tag: Tag,
    out: &Outcome,
    w: &World<F>,
) -> PointResponse {
    let g_ref = reference.world.grains();
    let x0 = g_ref.x[g_ref.row_of[tag as usize] as usize];
    let depths = measure(&reference.frame, w.grains(), &w.contacts(), &[tag], x0, setup.f0, setup.window_over_z);
    let static_refusals = out.static_refusals.iter().map(|(step, why)| format!("step {step}: {why}")).collect();
    let (steps, criteria, static_solve, wall_s) = (out.steps, out.criteria, out.static_solve, out.wall_s);
    PointResponse { tag, x0, steps, wall_s, criteria, static_solve, static_refusals, depths }
}

/// Relaxes a deposited layer of `scene` without load to the response tolerances
/// ([`Tolerances::response`]) and measures its probes.
pub fn prepare_reference<F: Friction>(
    world: World<F>,
    scene: &Scene,
    setup: &ResponseSetup,
) -> Result<Reference<F>, RunError> {
    prepare_reference_observed(world, scene, setup, &mut |_| {})
}

/// [`prepare_reference`], reporting the relaxation's progress to `progress`.
pub fn prepare_reference_observed<F: Friction>(
    mut world: World<F>,
    scene: &Scene,
    setup: &ResponseSetup,
    progress: &mut dyn FnMut(&Status),
) -> Result<Reference<F>, RunError> {
    let tolerances = Tolerances::response(scene, setup.f0, world.mobile_weight());
    run_to_equilibrium(&mut world, &tolerances, 0.0, progress)?;
    Ok(Reference::new(world, scene, setup, tolerances))
}

//! One overload: from the unloaded reference equilibrium, a vertical downward force `F0` on
//! one surface grain, ramped linearly over `ramp_steps`, then held until the equilibrium
//! criteria hold with the bottom carrying weight + `F0`; line-probe profiles of the unloaded
//! and loaded layers at every depth, and the sum-rule residual of each. Prints nothing and
//! writes no files.

use crate::engine::network_modes::stable_factor;
use crate::engine::{Friction, NetworkModes, Tag, World};
use crate::protocol::statics::StaticSolve;
use crate::protocol::{
    Criteria, Outcome, RunError, RunState, SaveRun, Status, Tolerances, run_to_equilibrium, run_to_equilibrium_observed,
};
use crate::scene::Scene;
use crate::stress::profiles::{DepthProfile, ProbeFrame, measure};
use serde::Serialize;
use std::time::{Duration, Instant};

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
    /// The overload runs' step as a multiple of the layer's: `overload.time_step_factor`, or
    /// less where the contact network's stability limit asks for it
    /// ([`crate::engine::network_modes::stable_factor`]).
    pub time_step_factor: f64,
    /// The reference network's stability limit ([`NetworkModes::step_limit`], time units).
    pub network_step_limit: f64,
}

impl<F: Friction> Reference<F> {
    /// The reference of a static layer of `scene` (relaxed at the layer's own time step),
    /// with the response tolerances `tolerances` (at the layer's test interval and step
    /// budget): the world, ramp and tolerances are put on the response runs' time step
    /// ([`Scene::response_scene`]), which every overload run of it then uses, its factor
    /// lowered where the reference network's stability limit ([`NetworkModes`]) asks for it.
    ///
    /// # Panics
    /// When `scene` is not a validated scene ([`Scene::validate`] checks the response scene).
    pub fn new(mut world: World<F>, scene: &Scene, setup: &ResponseSetup, mut tolerances: Tolerances) -> Reference<F> {
        let frame = ProbeFrame::new(&world, scene.mean_diameter(), 2.0 * scene.grains.r_max, &setup.depths_over_h);
        let network_step_limit = NetworkModes::of(&world).step_limit();
        let requested = scene.overload.time_step_factor;
        let time_step_factor = stable_factor(requested, world.dt(), network_step_limit);
        let mut effective = scene.clone();
        effective.overload.time_step_factor = time_step_factor;
        let rs = effective.response_scene();
        if rs != effective {
            world.set_time_step(
                effective.response_time_step().expect("a factor at most the validated one is a valid response step"),
            );
            tolerances.equilibrium.check_interval = rs.equilibrium.check_interval;
            tolerances.equilibrium.max_steps = rs.equilibrium.max_steps;
        }
        Reference { world, frame, tolerances, ramp_steps: rs.overload.ramp_steps, time_step_factor, network_step_limit }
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
    mut each_step: Option<&mut StepObserver<F>>,
) -> Result<Outcome, RunError> {
    let start = world.step_count();
    ramp_loads(world, ramp_steps, loads, &mut each_step);
    let total = world.vertical_load();
    let out = match each_step {
        Some(observe) => run_to_equilibrium_observed(world, tol, total, &mut |_| {}, observe)?,
        None => run_to_equilibrium(world, tol, total, &mut |_| {})?,
    };
    Ok(Outcome { steps: world.step_count() - start, ..out })
}

/// Ramps the vertical loads `(tag, F)` linearly from their current values to the given ones
/// over `ramp_steps` steps (at least one): `F_start + (F - F_start) s / ramp_steps` before
/// step `s`. `each_step`, when given, sees the world after every step; without it the ramp is
/// one run ([`World::run_with_loads`], the same bits).
fn ramp_loads<F: Friction>(
    world: &mut World<F>,
    ramp_steps: u64,
    loads: &[(Tag, f64)],
    each_step: &mut Option<&mut StepObserver<F>>,
) {
    let ramp = ramp_steps.max(1);
    let initial: Vec<f64> = loads.iter().map(|&(tag, _)| -world.external_force(tag).1).collect();
    let loads_at = |s: u64| {
        let frac = s as f64 / ramp as f64;
        loads.iter().zip(&initial).map(move |(&(tag, f), &f_start)| (tag, f_start + (f - f_start) * frac))
    };
    match each_step {
        None => world.run_with_loads(ramp, &mut |s, l| loads_at(s).for_each(|(tag, f)| l.set_vertical_load(tag, f))),
        Some(observe) => {
            for s in 1..=ramp {
                loads_at(s).for_each(|(tag, f)| world.set_vertical_load(tag, f));
                world.step();
                observe(world);
            }
        }
    }
}

/// The response of the reference layer to `F0` on grain `tag`, with the loaded world.
pub fn respond_point<F: Friction>(
    reference: &Reference<F>,
    setup: &ResponseSetup,
    tag: Tag,
) -> Result<(PointResponse, World<F>), RunError> {
    let t0 = Instant::now();
    let (mut w, mut run) = ramped_point(reference, setup, tag);
    let never = Duration::MAX;
    let out = relax_ramped(reference, &mut w, &mut run, &mut |_| {}, never, &|| false, &mut |_, _| Ok(()))?;
    let out = Outcome { wall_s: t0.elapsed().as_secs_f64(), ..out };
    Ok((measure_point(reference, setup, tag, &out, &w), w))
}

/// Where the run of an overload point starts: the reference world with `F0` ramped onto
/// grain `tag` over the reference's ramp, and the state of the relaxation that follows (the
/// pair a stopped point is saved and continued as).
pub fn ramped_point<F: Friction>(reference: &Reference<F>, setup: &ResponseSetup, tag: Tag) -> (World<F>, RunState) {
    let mut w = reference.world.clone();
    ramp_loads(&mut w, reference.ramp_steps, &[(tag, setup.f0)], &mut None);
    let run = RunState::start(&w, &reference.tolerances, w.vertical_load());
    (w, run)
}

/// Relaxes a ramped point `(w, run)` (from [`ramped_point`], or saved from it) to the
/// reference's tolerances, saving and stopping as [`RunState::run_saving`] does; the
/// outcome's `steps` count from the reference, ramp included.
#[allow(clippy::too_many_arguments)] // the point, its report, and when and how it saves
pub fn relax_ramped<F: Friction>(
    reference: &Reference<F>,
    w: &mut World<F>,
    run: &mut RunState,
    progress: &mut dyn FnMut(&Status),
    every: Duration,
    stop: &dyn Fn() -> bool,
    save: &mut SaveRun<'_, F, RunError>,
) -> Result<Outcome, RunError> {
    let load = w.vertical_load();
    let out = run.run_saving(w, &reference.tolerances, load, progress, every, stop, save, |w, n| w.run(n))?;
    Ok(Outcome { steps: w.step_count() - reference.world.step_count(), ..out })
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

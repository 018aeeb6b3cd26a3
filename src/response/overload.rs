//! One overload: from the unloaded reference equilibrium, a vertical downward force `F0` on
//! one surface grain, ramped linearly over `ramp_steps`, then held until the equilibrium
//! criteria hold with the bottom carrying weight + `F0`; line-probe profiles of the unloaded
//! and loaded layers at every depth, and the sum-rule residual of each.

use crate::contact::Friction;
use crate::engine::World;
use crate::grains::Tag;
use crate::protocol::{
    Criteria, LayerGeometry, Outcome, RunError, Status, run_to_equilibrium, run_to_equilibrium_observed,
};
use crate::scene::Scene;
use crate::statics::StaticSolve;
use crate::stress::probe::{HorizontalProbe, sigma_xx_profile, total_down, windowed};
use serde::Serialize;
use std::time::Instant;

/// Grid step of the response profiles in `x/h`; grids of all layers share its multiples.
pub const DX_OVER_H: f64 = 0.05;

/// What a response measurement asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseSetup {
    /// Overload in force units (`F0` times the mean grain weight).
    pub f0: f64,
    /// Depths as fractions `z/h`; 1 is the bottom probe.
    pub depths_over_h: Vec<f64>,
    /// Probe length rule `l = window_over_z * z` (the paper: [`PAPER_WINDOW_OVER_Z`]).
    pub window_over_z: f64,
}

/// The paper's probe length rule: a line probe at depth `z` is `l = 0.77 z` long.
pub const PAPER_WINDOW_OVER_Z: f64 = 0.77;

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

/// The reference (unloaded) layer's probes and profiles, shared by every overload point.
#[derive(Clone, Debug)]
pub struct Reference<F: Friction> {
    pub world: World<F>,
    pub geometry: LayerGeometry,
    pub probes: Vec<HorizontalProbe>,
    /// Contacts of the reference state.
    pub contacts: Vec<crate::contact::Contact>,
    /// Largest radius.
    pub r_max: f64,
}

impl<F: Friction> Reference<F> {
    /// Probes of a static reference layer.
    pub fn new(world: World<F>, scene: &Scene, setup: &ResponseSetup) -> Reference<F> {
        let geometry =
            LayerGeometry::measure(&world.grains, world.dyn_.width, scene.mean_diameter(), 2.0 * scene.grains.r_max);
        let probes: Vec<HorizontalProbe> = setup
            .depths_over_h
            .iter()
            .map(|&d| {
                let bottom = (d - 1.0).abs() < 1e-12;
                HorizontalProbe::new(&world.grains, geometry.y_top, d * geometry.h, bottom, geometry.y_bottom_top)
            })
            .collect();
        let contacts = world.contacts();
        let r_max = world.grains.r.iter().cloned().fold(0.0, f64::max);
        Reference { world, geometry, probes, contacts, r_max }
    }
}

/// Profiles of one depth for one overload point, on the grid `x/h = k * DX_OVER_H`.
#[derive(Clone, Debug, Serialize)]
pub struct DepthProfile {
    pub depth_over_h: f64,
    pub depth: f64,
    /// Probe length `l`.
    pub window: f64,
    /// Grid indices `k` (x/h = k * DX_OVER_H), x measured from the overload point, wrapped.
    pub grid: Vec<i32>,
    pub szz_unloaded: Vec<f64>,
    pub szz_loaded: Vec<f64>,
    pub sxz_unloaded: Vec<f64>,
    pub sxz_loaded: Vec<f64>,
    /// `sigma_xx` from vertical probes of height `l` centred at the line's height.
    pub sxx_unloaded: Vec<f64>,
    pub sxx_loaded: Vec<f64>,
    /// Coarse-grained fields at the line's height (Gaussian of width `l/sqrt(12)`, the
    /// window's variance): `[sigma_zz, sigma_xz, sigma_xx]`, unloaded and loaded.
    pub cg_unloaded: [Vec<f64>; 3],
    pub cg_loaded: [Vec<f64>; 3],
    /// `|integral of delta sigma_zz dx - F0| / F0`, from the crossing forces (exact integral).
    pub sum_rule_residual: f64,
    /// `|integral of delta sigma_xz dx| / F0` (the horizontal load is zero).
    pub horizontal_residual: f64,
}

/// The result of one overload point.
#[derive(Clone, Debug, Serialize)]
pub struct PointResponse {
    pub tag: Tag,
    /// x of the overloaded grain in the reference layer.
    pub x0: f64,
    pub steps: u64,
    pub wall_s: f64,
    pub criteria: Criteria,
    /// The static solve that finished the relaxation (None: MD to the end).
    pub static_solve: Option<StaticSolve>,
    /// Static solves refused before, as `"step N: why"`.
    pub static_refusals: Vec<String>,
    pub depths: Vec<DepthProfile>,
}

/// Grid indices covering `[-W/2, W/2)` for a layer of thickness `h`.
pub fn grid_indices(width: f64, h: f64) -> Vec<i32> {
    let kmax = ((0.5 * width / h) / DX_OVER_H).floor() as i32;
    (-kmax..=kmax).filter(|&k| (k as f64 * DX_OVER_H * h) < 0.5 * width).collect()
}

/// Something that looks at the world after every step.
pub type StepObserver<'a, F> = dyn FnMut(&World<F>) + 'a;

/// Ramps the vertical loads `(tag, F)` (downward positive) linearly from their current
/// values to the given ones over `ramp_steps`, holds them until static, and returns what the
/// relaxation did, its `steps` counting the ramp too. `each_step`, when given, sees the world
/// after every step; without it the relaxation runs many steps per call (`World::run`),
/// which is faster.
pub fn load_and_relax<F: Friction>(
    world: &mut World<F>,
    scene: &Scene,
    loads: &[(Tag, f64)],
    mut each_step: Option<&mut StepObserver<F>>,
) -> Result<Outcome, RunError> {
    let ramp = scene.overload.ramp_steps.max(1);
    let start = world.step;
    let initial: Vec<f64> =
        loads.iter().map(|&(tag, _)| -world.grains.ext_fy[world.grains.row_of[tag as usize] as usize]).collect();
    for s in 1..=ramp {
        let frac = s as f64 / ramp as f64;
        for (&(tag, f), &f_start) in loads.iter().zip(&initial) {
            let row = world.grains.row_of[tag as usize] as usize;
            world.grains.ext_fy[row] = -(f_start + (f - f_start) * frac);
        }
        world.step();
        if let Some(observe) = each_step.as_mut() {
            observe(world);
        }
    }
    let g = &world.grains;
    let total: f64 = -g.ext_fy.iter().sum::<f64>();
    let out = match each_step {
        Some(observe) => run_to_equilibrium_observed(world, scene, total, &mut |_| {}, observe)?,
        None => run_to_equilibrium(world, scene, total, &mut |_| {})?,
    };
    Ok(Outcome { steps: world.step - start, ..out })
}

/// The response of the reference layer to `F0` on grain `tag`, with the loaded world.
pub fn respond_point<F: Friction>(
    reference: &Reference<F>,
    scene: &Scene,
    setup: &ResponseSetup,
    tag: Tag,
) -> Result<(PointResponse, World<F>), RunError> {
    let t0 = Instant::now();
    let mut w = reference.world.clone();
    let out = load_and_relax(&mut w, scene, &[(tag, setup.f0)], None)?;
    let g_ref = &reference.world.grains;
    let x0 = g_ref.x[g_ref.row_of[tag as usize] as usize];
    let depths = measure(reference, &w.grains, &w.contacts(), &[tag], x0, setup.f0, setup.window_over_z);
    let wall_s = t0.elapsed().as_secs_f64();
    let static_refusals = out.static_refusals.iter().map(|(step, why)| format!("step {step}: {why}")).collect();
    let (steps, criteria, static_solve) = (out.steps, out.criteria, out.static_solve);
    Ok((PointResponse { tag, x0, steps, wall_s, criteria, static_solve, static_refusals, depths }, w))
}

/// Coarse-grained `[sigma_zz, sigma_xz, sigma_xx]` of the reference and of a loaded state at
/// height `y`, on the grid `x0 + k DX_OVER_H h` (kernel width `window/sqrt(12)`).
pub fn coarse_pair<F: Friction>(
    reference: &Reference<F>,
    g: &crate::grains::Grains,
    contacts: &[crate::contact::Contact],
    x0: f64,
    grid: &[i32],
    y: f64,
    window: f64,
) -> ([Vec<f64>; 3], [Vec<f64>; 3]) {
    let (h, width) = (reference.geometry.h, reference.world.dyn_.width);
    let dx = DX_OVER_H * h;
    let start = x0 + grid.first().copied().unwrap_or(0) as f64 * dx;
    let w = window / 12f64.sqrt();
    let at = |g: &crate::grains::Grains, c: &[crate::contact::Contact]| {
        crate::stress::coarse::paper_profile(g, c, width, start, dx, grid.len(), y, w)
    };
    (at(&reference.world.grains, &reference.contacts), at(g, contacts))
}

/// Profiles of a loaded state (grains `g` with their `contacts`) against the reference at
/// every probe depth, x measured from `x0`; `loaded` are the tags that carry the loads
/// (members of every `U`), `f0` the total vertical load the sum rule expects.
pub fn measure<F: Friction>(
    reference: &Reference<F>,
    g: &crate::grains::Grains,
    contacts: &[crate::contact::Contact],
    loaded: &[Tag],
    x0: f64,
    f0: f64,
    window_over_z: f64,
) -> Vec<DepthProfile> {
    let g_ref = &reference.world.grains;
    let (h, width) = (reference.geometry.h, reference.world.dyn_.width);
    let grid = grid_indices(width, h);
    let xs: Vec<f64> = grid.iter().map(|&k| k as f64 * DX_OVER_H * h).collect();
    reference
        .probes
        .iter()
        .map(|probe| {
            let ref_cross = &probe.crossings(g_ref, &reference.contacts, loaded);
            let loaded_cross = probe.crossings(g, contacts, loaded);
            let window = window_over_z * probe.depth;
            let (szz_u, sxz_u) = windowed(ref_cross, x0, width, window, &xs);
            let (szz_l, sxz_l) = windowed(&loaded_cross, x0, width, window, &xs);
            let reach = 4.0 * reference.r_max;
            let sxx = |g: &crate::grains::Grains, c: &[crate::contact::Contact]| {
                sigma_xx_profile(g_ref, g, c, x0, width, probe.y_line, window, reach, &xs)
            };
            let sxx_u = sxx(g_ref, &reference.contacts);
            let sxx_l = sxx(g, contacts);
            let dz = total_down(&loaded_cross) - total_down(ref_cross);
            let dx: f64 = loaded_cross.iter().map(|c| c.horizontal).sum::<f64>()
                - ref_cross.iter().map(|c| c.horizontal).sum::<f64>();
            let (cg_unloaded, cg_loaded) = coarse_pair(reference, g, contacts, x0, &grid, probe.y_line, window);
            DepthProfile {
                depth_over_h: probe.depth / h,
                depth: probe.depth,
                window,
                grid: grid.clone(),
                szz_unloaded: szz_u,
                szz_loaded: szz_l,
                sxz_unloaded: sxz_u,
                sxz_loaded: sxz_l,
                sxx_unloaded: sxx_u,
                sxx_loaded: sxx_l,
                cg_unloaded,
                cg_loaded,
                sum_rule_residual: (dz - f0).abs() / f0,
                horizontal_residual: dx.abs() / f0,
            }
        })
        .collect()
}

/// The scene of the response runs: criterion 3 tightened so that the bottom force is right
/// to `sum_rule_tol / 10` of `F0` (the deposition's tolerance is relative to the whole weight,
/// far too loose for a response of a few grain weights).
pub fn response_scene(scene: &Scene, f0: f64, weight: f64) -> Scene {
    let mut s = scene.clone();
    let tol = 0.1 * scene.overload.sum_rule_tol * f0 / (weight + f0);
    s.equilibrium.bottom_force_tol = scene.equilibrium.bottom_force_tol.min(tol);
    s.equilibrium.kinetic_energy_tol = scene.overload.kinetic_energy_tol;
    s.equilibrium.static_solve_quiet_tests = scene.overload.static_solve_quiet_tests;
    s.equilibrium.static_solve_kinetic_energy = scene.equilibrium.kinetic_energy_tol;
    s
}

/// Relaxes a deposited layer to the response scene's criteria (no load) and measures its probes.
pub fn prepare_reference<F: Friction>(
    world: World<F>,
    scene: &Scene,
    setup: &ResponseSetup,
) -> Result<(Reference<F>, Scene), RunError> {
    prepare_reference_observed(world, scene, setup, &mut |_| {})
}

/// [`prepare_reference`], reporting the relaxation's progress to `progress`.
pub fn prepare_reference_observed<F: Friction>(
    mut world: World<F>,
    scene: &Scene,
    setup: &ResponseSetup,
    progress: &mut dyn FnMut(&Status),
) -> Result<(Reference<F>, Scene), RunError> {
    let weight = world.mobile_weight();
    let rs = response_scene(scene, setup.f0, weight);
    run_to_equilibrium(&mut world, &rs, 0.0, progress)?;
    Ok((Reference::new(world, scene, setup), rs))
}

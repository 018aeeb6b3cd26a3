//! Response profiles at the probe depths: the measurement frame of a static reference layer
//! (its grains, thickness, line probes and contacts), the common grid in `x/h`, and the
//! profiles of a loaded state against the frame (line probes `sigma_zz`, `sigma_xz`,
//! `sigma_xx`, coarse-grained fields, sum-rule residuals). Knows nothing of how the loaded
//! state was reached (overload, linear solve) nor of ensembles.

use crate::engine::{Contact, Friction, Grains, Tag, World};
use crate::stress::coarse::paper_profile;
use crate::stress::geometry::LayerGeometry;
use crate::stress::probe::{HorizontalProbe, sigma_xx_profile, total_down, windowed};
use serde::Serialize;

/// Grid step of the response profiles in `x/h`; grids of all layers share its multiples.
pub const DX_OVER_H: f64 = 0.05;

/// The paper's probe length rule `l = 0.77 z`.
pub const PAPER_WINDOW_OVER_Z: f64 = 0.77;

/// What is measured on a static reference layer and shared by every loaded state of it.
#[derive(Clone, Debug)]
pub struct ProbeFrame {
    /// The reference grains (the sets `U` and the left sets are fixed by tag from them).
    pub grains: Grains,
    /// Periodic width `W`.
    pub width: f64,
    /// Thickness and surface heights.
    pub geometry: LayerGeometry,
    /// One horizontal line probe per depth.
    pub probes: Vec<HorizontalProbe>,
    /// Contacts of the reference state.
    pub contacts: Vec<Contact>,
    /// Largest radius.
    pub r_max: f64,
}

impl ProbeFrame {
    /// The frame of a static reference world: its thickness (grains of mean diameter `mean_d`
    /// and largest diameter `max_d`), a line probe at each depth `z/h` of `depths_over_h`
    /// (1 is the bottom probe), and its contacts.
    pub fn new<F: Friction>(world: &World<F>, mean_d: f64, max_d: f64, depths_over_h: &[f64]) -> ProbeFrame {
        let grains = world.grains().clone();
        let width = world.width();
        let geometry = LayerGeometry::measure(&grains, width, mean_d, max_d);
        let probes = depths_over_h
            .iter()
            .map(|&d| {
                let bottom = (d - 1.0).abs() < 1e-12;
                HorizontalProbe::new(&grains, geometry.y_top, d * geometry.h, bottom, geometry.y_bottom_top)
            })
            .collect();
        let contacts = world.contacts();
        let r_max = grains.r.iter().cloned().fold(0.0, f64::max);
        ProbeFrame { grains, width, geometry, probes, contacts, r_max }
    }
}

/// Profiles of one depth for one overload point, on the grid `x/h = k * DX_OVER_H`.
#[derive(Clone, Debug, Serialize)]
pub struct DepthProfile {
    /// Probe depth `z/h` below the top surface.
    pub depth_over_h: f64,
    /// Probe depth `z` below the top surface (length units, `z` down).
    pub depth: f64,
    /// Probe length `l`.
    pub window: f64,
    /// Grid indices `k` (x/h = k * DX_OVER_H), x measured from the overload point, wrapped.
    pub grid: Vec<i32>,
    /// Windowed `sigma_zz` of the reference state (compression positive, force per length).
    pub szz_unloaded: Vec<f64>,
    /// Windowed `sigma_zz` of the loaded state (compression positive, force per length).
    pub szz_loaded: Vec<f64>,
    /// Windowed `sigma_xz` of the reference state (force per length).
    pub sxz_unloaded: Vec<f64>,
    /// Windowed `sigma_xz` of the loaded state (force per length).
    pub sxz_loaded: Vec<f64>,
    /// `sigma_xx` from vertical probes of height `l` centred at the line's height.
    pub sxx_unloaded: Vec<f64>,
    /// `sigma_xx` of the loaded state, from the same vertical probes.
    pub sxx_loaded: Vec<f64>,
    /// Coarse-grained fields at the line's height (Gaussian of width `l/sqrt(12)`, the
    /// window's variance): `[sigma_zz, sigma_xz, sigma_xx]`, unloaded and loaded.
    pub cg_unloaded: [Vec<f64>; 3],
    /// Coarse-grained `[sigma_zz, sigma_xz, sigma_xx]` of the loaded state at the line's height.
    pub cg_loaded: [Vec<f64>; 3],
    /// `|integral of delta sigma_zz dx - F0| / F0`, from the crossing forces (exact integral).
    pub sum_rule_residual: f64,
    /// `|integral of delta sigma_xz dx| / F0` (the horizontal load is zero).
    pub horizontal_residual: f64,
}

/// Grid indices covering `[-W/2, W/2)` for a layer of thickness `h`.
pub fn grid_indices(width: f64, h: f64) -> Vec<i32> {
    let kmax = ((0.5 * width / h) / DX_OVER_H).floor() as i32;
    (-kmax..=kmax).filter(|&k| (k as f64 * DX_OVER_H * h) < 0.5 * width).collect()
}

/// Coarse-grained `[sigma_zz, sigma_xz, sigma_xx]` of the reference and of a loaded state at
/// height `y`, on the grid `x0 + k DX_OVER_H h` (kernel width `window/sqrt(12)`).
pub fn coarse_pair(
    reference: &ProbeFrame,
    g: &Grains,
    contacts: &[Contact],
    x0: f64,
    grid: &[i32],
    y: f64,
    window: f64,
) -> ([Vec<f64>; 3], [Vec<f64>; 3]) {
    let (h, width) = (reference.geometry.h, reference.width);
    let dx = DX_OVER_H * h;
    let start = x0 + grid.first().copied().unwrap_or(0) as f64 * dx;
    let w = window / 12f64.sqrt();
    let at = |g: &Grains, c: &[Contact]| paper_profile(g, c, width, start, dx, grid.len(), y, w);
    (at(&reference.grains, &reference.contacts), at(g, contacts))
}

/// Profiles of a loaded state (grains `g` with their `contacts`) against the reference at
/// every probe depth, x measured from `x0`; `loaded` are the tags that carry the loads
/// (members of every `U`), `f0` the total vertical load the sum rule expects.
pub fn measure(
    reference: &ProbeFrame,
    g: &Grains,
    contacts: &[Contact],
    loaded: &[Tag],
    x0: f64,
    f0: f64,
    window_over_z: f64,
) -> Vec<DepthProfile> {
    let g_ref = &reference.grains;
    let (h, width) = (reference.geometry.h, reference.width);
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
            let sxx =
                |g: &Grains, c: &[Contact]| sigma_xx_profile(g_ref, g, c, x0, width, probe.y_line, window, reach, &xs);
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

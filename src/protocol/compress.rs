//! The compression stage of the isotropically compressed preparation: the rain's grid,
//! gravity off, squeezed between its bottom line and a top wall by shrinking the box (the
//! periodic width and the height, each under its own stress servo) until both normal
//! stresses equal a set pressure; then the walls removed, a fresh bottom line put under the
//! packing, gravity restored and the top freed (README, Preparation histories). The
//! deposition's run to equilibrium follows.

use crate::engine::{Contact, Friction, World, wrap_delta};
use crate::protocol::prepare::bottom_line;
use crate::protocol::shear::INERTIAL_NUMBER;
use crate::scene::Scene;
use crate::stress::fabric::{FabricPair, fabric};
use rand_chacha::ChaCha8Rng;

/// The pressure of the compression, `P = PRESSURE_OVER_WEIGHT M g / W`, in units of the
/// layer's weight per width at the current width: the mean vertical stress of the layer
/// under gravity at rest (it goes from 0 at the top to `M g / W` at the bottom), so that
/// the compressed contacts carry forces of the size gravity will give them.
pub const PRESSURE_OVER_WEIGHT: f64 = 0.5;

/// Steps between two affine compression increments.
pub const STEPS_PER_INCREMENT: u64 = 50;

/// The compression ends when both normal stresses are within this fraction of `P` ...
pub const STRESS_TOLERANCE: f64 = 0.02;

/// ... at this many consecutive increments (1,000 steps).
pub const SETTLED_INCREMENTS: u32 = 20;

/// Largest linear strain `1 - W_end / W_start` of the compression: the rain's grid (area
/// fraction 0.46 at the paper's radii) jams near 0.8 at a strain of about 0.25, and a
/// strain of 0.7 would multiply its area fraction by 11; the compression stops there and
/// the record says the pressure was not reached.
pub const MAX_STRAIN: f64 = 0.7;

/// The compression gives up after this many times the duration of [`MAX_STRAIN`] at the
/// full rate (a servo that never settles), the record saying the pressure was not reached.
pub const MAX_DURATION_FACTOR: f64 = 4.0;

/// Gap left between the packing's lowest grain and the fresh bottom line (in mean
/// diameters): the packing drops onto it under gravity.
pub const BOTTOM_GAP_OVER_D: f64 = 1e-3;

/// The mean stress of the box between the walls' centre lines, from the contact virial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxStress {
    /// `sigma_xx = (1/A) sum_c F_x l_x` (compression positive, force per length).
    pub sigma_xx: f64,
    /// `sigma_zz = (1/A) sum_c F_z l_z`.
    pub sigma_zz: f64,
    /// `sigma_xz = (1/A) sum_c F_x l_z`.
    pub sigma_xz: f64,
}

/// What a compression did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompressionRecord {
    /// Periodic width before the compression (length).
    pub width_start: f64,
    /// Periodic width after it: the layer's width from then on (length).
    pub width_end: f64,
    /// Pressure asked for, `PRESSURE_OVER_WEIGHT M g / W_end` (force per length).
    pub pressure_target: f64,
    /// Vertical force per width on the top wall at the end (force per length).
    pub wall_pressure: f64,
    /// The virial stress at the end, walls in place.
    pub stress: BoxStress,
    /// The fabric of the contacts between mobile grains at the end (`None` without).
    pub fabric: Option<FabricPair>,
    /// Whether both stresses settled at `P` (before [`MAX_STRAIN`] and the
    /// [`MAX_DURATION_FACTOR`] limit).
    pub reached: bool,
    /// Steps of the compression.
    pub steps: u64,
}

/// Vertical force per width the packing exerts on the fixed grains above `y_mid` (the top
/// wall), upward positive, over the width `W`.
fn wall_pressure<F: Friction>(w: &World<F>, y_mid: f64) -> f64 {
    let g = w.grains();
    let up: f64 = (0..g.len()).filter(|&k| g.is_fixed(k) && g.y[k] > y_mid).map(|k| g.fy[k]).sum();
    up / w.width()
}

/// The virial stress `sigma_ab = (1/A) sum_c F_a l_b` of every contact (walls included),
/// `F` the force on grain `i`, `l = x_i - x_j` (periodic in x), `A = W (y_top - y_bottom)`
/// the box between the walls' centre lines.
fn box_stress<F: Friction>(w: &World<F>, y_bottom: f64, y_top: f64) -> BoxStress {
    let g = w.grains();
    let (mut xx, mut zz, mut xz) = (0.0, 0.0, 0.0);
    for c in w.contacts() {
        let (fx, fy) = c.force.on_i();
        let (lx, ly) = (wrap_delta(g.x[c.i] - g.x[c.j], w.width()), g.y[c.i] - g.y[c.j]);
        xx += fx * lx;
        zz += fy * ly;
        xz += fx * ly;
    }
    let area = w.width() * (y_top - y_bottom);
    BoxStress { sigma_xx: xx / area, sigma_zz: zz / area, sigma_xz: -xz / area }
}

/// Height of the fixed grains' centres: `(lowest, highest)`.
fn wall_lines<F: Friction>(w: &World<F>) -> (f64, f64) {
    let g = w.grains();
    (0..g.len())
        .filter(|&k| g.is_fixed(k))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), k| (lo.min(g.y[k]), hi.max(g.y[k])))
}

/// The strain rate a stress servo asks for, `eps_dot (1 - sigma / P)` clamped to
/// `[-eps_dot, eps_dot]`: the full quasi-static rate while the packing is loose, a
/// proportional approach to `P`, an expansion above it.
fn servo_rate(sigma: f64, p: f64, eps_dot: f64) -> f64 {
    eps_dot * (1.0 - sigma / p).clamp(-1.0, 1.0)
}

/// Compresses the prepared rain `w` of `scene` (grid and bottom line at step 0) to the
/// isotropic stress `P` and hands it back under gravity on a fresh bottom line, ready for
/// the run to equilibrium:
///
/// 1. A top wall, a copy of the bottom line one grid spacing `2 Rmax` above the top row
///    (the bottom line is one spacing below the first), is added; gravity is switched off.
/// 2. Every [`STEPS_PER_INCREMENT`] steps `dt_inc` the box is strained affinely about the
///    bottom line ([`World::map_affine`], the width, every grain and both walls), by
///    `lambda_a = 1 - rate_a dt_inc` in each direction, `rate_a` = [`servo_rate`] of that
///    direction's virial stress `sigma_aa` ([`box_stress`]; `sigma_zz` is the top wall's
///    force per width), at most the quasi-static `eps_dot = I sqrt(P / rho) / <D>` (`I` =
///    [`INERTIAL_NUMBER`]). `P = PRESSURE_OVER_WEIGHT M g / W`, `M g` the mobile grains'
///    weight under the scene's gravity and `W` the current width. It ends when both stresses
///    are within [`STRESS_TOLERANCE`] of `P` at [`SETTLED_INCREMENTS`] increments in a row
///    (or at [`MAX_STRAIN`], or after [`MAX_DURATION_FACTOR`] times its duration); the stresses and the fabric of the mobile grains' contacts
///    are recorded.
/// 3. Both walls go; a bottom line for the final width, drawn from `rng` as the rain draws
///    its own ([`bottom_line`]), is put `BOTTOM_GAP_OVER_D <D>` below the packing's lowest
///    point of contact with it, the packing moved so that the line is at `y = 0`; every
///    velocity is zeroed and gravity restored. The top is free.
pub fn compress<F: Friction>(w: &mut World<F>, scene: &Scene, rng: &mut ChaCha8Rng) -> CompressionRecord {
    let (g, mean_d, rho) = (scene.gravity.g, scene.mean_diameter(), scene.grains.density);
    let weight = w.mobile_weight();
    let pressure = |w: &World<F>| PRESSURE_OVER_WEIGHT * weight / w.width();
    let width_start = w.width();
    let first = w.step_count();
    // 1. The top wall.
    let y_top = (scene.layer.n_rows as f64 + 1.0) * 2.0 * scene.grains.r_max;
    let gr = w.grains();
    let bottom: Vec<(f64, f64, f64)> =
        (0..gr.len()).filter(|&k| gr.is_fixed(k)).map(|k| (gr.x[k], gr.y[k], gr.r[k])).collect();
    let walls: Vec<(f64, f64, f64)> =
        bottom.iter().copied().chain(bottom.iter().map(|&(x, _, r)| (x, y_top, r))).collect();
    w.replace_fixed(&walls, rho).expect("a prepared rain tags its mobile grains first");
    w.set_gravity(0.0);
    // 2. The servo-controlled compression.
    let eps_dot = INERTIAL_NUMBER * (pressure(w) / rho).sqrt() / mean_d;
    let dt_inc = STEPS_PER_INCREMENT as f64 * w.dt();
    let (mut settled, mut stress) = (0, BoxStress { sigma_xx: 0.0, sigma_zz: 0.0, sigma_xz: 0.0 });
    let max_increments = (MAX_DURATION_FACTOR * MAX_STRAIN / (eps_dot * dt_inc)).ceil() as u64;
    let mut increments = 0;
    while settled < SETTLED_INCREMENTS && w.width() > (1.0 - MAX_STRAIN) * width_start && increments < max_increments {
        increments += 1;
        w.run(STEPS_PER_INCREMENT);
        let (lo, hi) = wall_lines(w);
        let p = pressure(w);
        stress = box_stress(w, lo, hi);
        let near = |s: f64| (s / p - 1.0).abs() <= STRESS_TOLERANCE;
        settled = if near(stress.sigma_xx) && near(stress.sigma_zz) { settled + 1 } else { 0 };
        let lambda = |s: f64| 1.0 - servo_rate(s, p, eps_dot) * dt_inc;
        w.map_affine(lambda(stress.sigma_xx), lambda(stress.sigma_zz), lo, lo);
    }
    let (lo, hi) = wall_lines(w);
    let bulk: Vec<Contact> = {
        let g = w.grains();
        w.contacts().into_iter().filter(|c| !g.is_fixed(c.i) && !g.is_fixed(c.j)).collect()
    };
    let record = CompressionRecord {
        width_start,
        width_end: w.width(),
        pressure_target: pressure(w),
        wall_pressure: wall_pressure(w, 0.5 * (lo + hi)),
        stress,
        fabric: fabric(&bulk),
        reached: settled >= SETTLED_INCREMENTS,
        steps: w.step_count() - first,
    };
    // 3. The release onto a fresh bottom line.
    let line = bottom_line(scene, w.width(), rng);
    let y_line = lowest_support(w, &line) - BOTTOM_GAP_OVER_D * mean_d;
    w.map_affine(1.0, 1.0, y_line, 0.0);
    let fresh: Vec<(f64, f64, f64)> = line.iter().map(|&(x, r)| (x, 0.0, r)).collect();
    w.replace_fixed(&fresh, rho).expect("the walls are tagged after the mobile grains");
    w.stop_motion();
    w.set_gravity(g);
    record
}

/// The highest height `y` at which the bottom line `line` (centres `x`, radii `r`, all at
/// one height) overlaps no mobile grain of `w`: the lowest over the line's grains of
/// `y_m - sqrt((r_b + r_m)^2 - dx^2)` for the mobile grains within reach, `dx` periodic.
fn lowest_support<F: Friction>(w: &World<F>, line: &[(f64, f64)]) -> f64 {
    let g = w.grains();
    let mut y = f64::INFINITY;
    for &(xb, rb) in line {
        for m in (0..g.len()).filter(|&k| !g.is_fixed(k)) {
            let reach = rb + g.r[m];
            let dx = wrap_delta(g.x[m] - xb, w.width());
            if dx.abs() < reach {
                y = y.min(g.y[m] - (reach * reach - dx * dx).sqrt());
            }
        }
    }
    y
}

//! The crystal preparation: a triangular (hexagonal) packing of disks on a matching fixed
//! bottom line, with controlled disorder (the radius range of `[grains]` as polydispersity,
//! a fraction of empty sites).

use crate::engine::GrainRecord;
use crate::protocol::draws::{draw_radius, draw_velocity};
use crate::scene::Scene;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// The crystal of `scene`, as grain records in tag order.
///
/// Lattice spacing `s = 2 Rmax`: the bottom line is `n_cols` fixed grains at
/// `x = (b + 1/2) s`, `y = 0`; mobile row `k` (0-based) lies at `y = (k + 1) s sqrt(3)/2`,
/// its sites at `x = (c + 1/2) s`, shifted by `s/2` on even `k` so that every grain sits in
/// the hollow of the two below (the periodic width is `n_cols s`). With `Rmin = Rmax` the
/// disks touch their six neighbours with zero overlap and the area fraction is
/// `pi / (2 sqrt 3) = 0.9069`; smaller radii leave gaps that gravity closes. Draws, in this
/// order: bottom radii, site radii, site velocities (uniform in `[-v0, v0]`), then the
/// `round(vacancies n_rows n_cols)` empty sites (a partial Fisher-Yates shuffle). Tags: the
/// occupied sites row by row from the bottom, then the bottom line.
pub fn crystal(scene: &Scene, rng: &mut ChaCha8Rng) -> Vec<GrainRecord> {
    let (rows, cols) = (scene.layer.n_rows, scene.layer.n_cols);
    let s = 2.0 * scene.grains.r_max;
    let w = scene.width();
    let row_height = s * 3f64.sqrt() / 2.0;
    let bottom_r: Vec<f64> = (0..cols).map(|_| draw_radius(scene, rng)).collect();
    let site_r: Vec<f64> = (0..rows * cols).map(|_| draw_radius(scene, rng)).collect();
    let site_v: Vec<(f64, f64)> = (0..rows * cols).map(|_| draw_velocity(scene, rng)).collect();
    let mut occupied = vec![true; rows * cols];
    let mut order: Vec<usize> = (0..rows * cols).collect();
    for k in 0..scene.vacant_sites() {
        let pick = k + rng.random_range(0..order.len() - k);
        order.swap(k, pick);
        occupied[order[k]] = false;
    }
    let mut recs = Vec::with_capacity(rows * cols + cols);
    for site in (0..rows * cols).filter(|&k| occupied[k]) {
        let (row, col) = (site / cols, site % cols);
        let shift = if row % 2 == 0 { 0.5 * s } else { 0.0 };
        let (vx, vy) = site_v[site];
        recs.push(GrainRecord {
            tag: recs.len() as u32,
            x: ((col as f64 + 0.5) * s + shift).rem_euclid(w),
            y: (row as f64 + 1.0) * row_height,
            r: site_r[site],
            vx,
            vy,
            omega: 0.0,
            fixed: false,
        });
    }
    let n = recs.len();
    for (b, &r) in bottom_r.iter().enumerate() {
        let x = (b as f64 + 0.5) * s;
        recs.push(GrainRecord { tag: (n + b) as u32, x, y: 0.0, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed: true });
    }
    recs
}

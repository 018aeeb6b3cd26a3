//! Preparation of a layer (SPEC section 4): the fixed bottom line and the grid of mobile
//! grains with random radii and velocities, drawn from one ChaCha8 stream per realization;
//! the scene's `[preparation]` kind chooses the rain (SPEC), the oblique rain (the same grid
//! with a mean horizontal velocity), the crystal ([`crate::protocol::crystal`]) or the rain
//! of a sheared layer ([`crate::protocol::shear`]) or the grid an isotropically compressed
//! layer is made of ([`crate::protocol::compress`]).

use crate::engine::GrainRecord;
use crate::protocol::crystal::crystal;
use crate::protocol::draws::{draw_radius, draw_velocity};
use crate::scene::{PreparationKind, Scene, SceneError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The random stream of a realization: ChaCha8 seeded from the realization's seed.
pub fn realization_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Refuses a valid scene that cannot be rained as SPEC section 4 prepares it: without
/// gravity nothing falls and criterion 5 (in units of `<m> g <D>`) can never hold; an
/// explicit width narrower than the grid `n_cols * 2 Rmax` starts with overlapping grains.
pub fn check_preparable(scene: &Scene) -> Result<(), SceneError> {
    if scene.gravity.g <= 0.0 {
        return Err(SceneError {
            key: "gravity.g".into(),
            reason: format!(
                "must be > 0 for a deposition (got {}): the grains must fall and criterion 5 is in units of <m> g <D>",
                scene.gravity.g
            ),
        });
    }
    let grid = scene.layer.n_cols as f64 * 2.0 * scene.grains.r_max;
    if scene.layer.width > 0.0 && scene.layer.width < grid {
        return Err(SceneError {
            key: "layer.width".into(),
            reason: format!(
                "{} is narrower than the grid of the preparation, n_cols * 2 Rmax = {grid} (the grains would start overlapping)",
                scene.layer.width
            ),
        });
    }
    Ok(())
}

/// The prepared layer of the scene's `[preparation]` kind, as grain records in tag order
/// (mobile grains first, then the fixed bottom line).
pub fn prepare(scene: &Scene, rng: &mut ChaCha8Rng) -> Vec<GrainRecord> {
    let p = &scene.preparation;
    match p.kind {
        // The sheared layer starts as the rain; its shear comes after the rain is at rest
        // (crate::protocol::layer::Layer::prepare_history).
        // So do the compressed layer's (crate::protocol::compress, after the grid is made).
        PreparationKind::Rain | PreparationKind::Sheared | PreparationKind::Compressed => rain(scene, 0.0, rng),
        PreparationKind::ObliqueRain => {
            let sqrt_gd = (scene.gravity.g * scene.mean_diameter()).sqrt();
            rain(scene, p.vx_over_sqrt_gd * sqrt_gd, rng)
        }
        PreparationKind::Crystal => crystal(scene, rng),
    }
}

/// The rained layer of SPEC section 4, as grain records in tag order, every mobile grain's
/// horizontal velocity shifted by `mean_vx` (length/time; 0 for SPEC's rain).
///
/// Tags `0..N` are the mobile grains, row by row from the bottom (`N = n_rows * n_cols`, on
/// the nodes of a grid of spacing `2 Rmax`, the first row at `y = 2 Rmax`), then the fixed
/// bottom grains, centres at `y = 0`. Draws, in this order: bottom radii, mobile radii,
/// mobile velocities (uniform in `[-v0, v0]` per component).
fn rain(scene: &Scene, mean_vx: f64, rng: &mut ChaCha8Rng) -> Vec<GrainRecord> {
    let rmax = scene.grains.r_max;
    let w = scene.width();
    let bottom = bottom_line(scene, w, rng);
    let n = scene.n_mobile();
    let spacing = 2.0 * rmax;
    let mut recs = Vec::with_capacity(n + bottom.len());
    let mobile_r: Vec<f64> = (0..n).map(|_| draw_radius(scene, rng)).collect();
    for (k, &r) in mobile_r.iter().enumerate() {
        let (row, col) = (k / scene.layer.n_cols, k % scene.layer.n_cols);
        let (mut vx, vy) = draw_velocity(scene, rng);
        // Only the oblique rain shifts: `-0.0 + 0.0` would change the bits of SPEC's rain.
        if mean_vx != 0.0 {
            vx += mean_vx;
        }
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
    for (b, &(x, r)) in bottom.iter().enumerate() {
        recs.push(GrainRecord { tag: (n + b) as u32, x, y: 0.0, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed: true });
    }
    recs
}

/// The rain's bottom line for the periodic width `w`, as `(x, r)` from `x = r` on: radii
/// drawn from `rng` until no further grain fits side by side, then equal gaps
/// `g = (W - sum d) / n`, so that the gap is below `2 r_next / n <= 2 Rmin` for `n >= 2` (no
/// grain passes through).
pub fn bottom_line(scene: &Scene, w: f64, rng: &mut ChaCha8Rng) -> Vec<(f64, f64)> {
    let mut bottom_r = Vec::new();
    let mut used = 0.0;
    loop {
        let r = draw_radius(scene, rng);
        if used + 2.0 * r > w && bottom_r.len() >= 2 {
            break;
        }
        used += 2.0 * r;
        bottom_r.push(r);
    }
    let gap = ((w - used) / bottom_r.len() as f64).max(0.0);
    let mut x = 0.0;
    let mut line = Vec::with_capacity(bottom_r.len());
    for (b, &r) in bottom_r.iter().enumerate() {
        if b > 0 {
            x += bottom_r[b - 1] + gap + r;
        } else {
            x = r;
        }
        line.push((x, r));
    }
    line
}

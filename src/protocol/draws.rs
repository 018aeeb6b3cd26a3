//! The per-grain draws every preparation makes from the realization's stream, in one place
//! so that the rain and the crystal draw radii and velocities alike.

use crate::scene::Scene;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// A radius uniform in `[Rmin, Rmax]`, one draw of the stream.
pub fn draw_radius(scene: &Scene, rng: &mut ChaCha8Rng) -> f64 {
    let (rmin, rmax) = (scene.grains.r_min, scene.grains.r_max);
    rmin + (rmax - rmin) * rng.random::<f64>()
}

/// Velocity components uniform in `[-v0, v0]`, two draws of the stream (x first).
pub fn draw_velocity(scene: &Scene, rng: &mut ChaCha8Rng) -> (f64, f64) {
    let v0 = scene.layer.v0;
    let vx = v0 * (2.0 * rng.random::<f64>() - 1.0);
    let vy = v0 * (2.0 * rng.random::<f64>() - 1.0);
    (vx, vy)
}

//! Shared helpers of the physics validation tests (collision, energy_gas, coulomb, rolling,
//! column): grain records, world construction with the scene's automatic time step, a
//! dependency-free random stream, and tag-based look-ups (storage rows move at re-sorts).
#![allow(dead_code)]

use granresp::engine::Friction;
use granresp::engine::{Dynamics, World};
use granresp::engine::{GrainRecord, Grains};
use granresp::engine::TimeStep;
use granresp::scene::Scene;

/// A mobile grain record.
pub fn mobile(tag: u32, x: f64, y: f64, r: f64, vx: f64, vy: f64, omega: f64) -> GrainRecord {
    GrainRecord { tag, x, y, r, vx, vy, omega, fixed: false }
}

/// A fixed (infinite-mass) grain record.
pub fn fixed(tag: u32, x: f64, y: f64, r: f64) -> GrainRecord {
    GrainRecord { tag, x, y, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed: true }
}

/// The world of `records` under `scene`, with the time step the scene chooses
/// (`TimeStep::choose`: automatic `t_c / steps_per_contact` unless `numerics.dt` is set).
pub fn world<F: Friction>(scene: &Scene, records: &[GrainRecord]) -> World<F> {
    scene.validate().expect("test scene must be valid");
    let ts = TimeStep::choose(scene).expect("time step");
    let g = Grains::from_records(records, scene.grains.density);
    World::<F>::new(g, Dynamics::new(scene, ts.dt))
}

/// Storage row of the grain with tag `tag`.
pub fn row<F: Friction>(w: &World<F>, tag: u32) -> usize {
    w.grains.row_of[tag as usize] as usize
}

/// Mass of a grain of radius `r` at areal density `rho`: `rho pi r^2`.
pub fn disk_mass(rho: f64, r: f64) -> f64 {
    rho * std::f64::consts::PI * r * r
}

/// A 64-bit linear congruential generator (Knuth's MMIX constants), so that the test
/// configurations do not depend on any code under test.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in `[0, 1)` from the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
}

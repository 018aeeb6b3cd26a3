//! Shared helpers of the tests: grain records, world construction with the scene's automatic
//! time step, the repeated fixture of the response tests (a deposited paper layer, its
//! unloaded reference and the response setup with the paper's probe rule), a
//! dependency-free random stream, and tag-based look-ups (storage rows move at re-sorts).
#![allow(dead_code)]

use granresp::engine::{Friction, Frictional, GrainRecord, Grains, World};
use granresp::protocol::Layer;
use granresp::response::overload::{Reference, ResponseSetup, prepare_reference};
use granresp::scene::Scene;
use granresp::stress::profiles::PAPER_WINDOW_OVER_Z;
use std::process::{Command, Output};

/// Checks a refusal: exit status 2 and one line on stderr naming every one of `named`.
pub fn assert_refused(out: &Output, named: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{:?} {err}", out.status);
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    for n in named {
        assert!(err.contains(n), "the message must name {n}: {err}");
    }
}

/// Runs the `granresp` binary with `args` and waits for it.
pub fn granresp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_granresp")).args(args).output().expect("the granresp binary runs")
}

/// A mobile grain record.
pub fn mobile(tag: u32, x: f64, y: f64, r: f64, vx: f64, vy: f64, omega: f64) -> GrainRecord {
    GrainRecord { tag, x, y, r, vx, vy, omega, fixed: false }
}

/// A fixed (infinite-mass) grain record.
pub fn fixed(tag: u32, x: f64, y: f64, r: f64) -> GrainRecord {
    GrainRecord { tag, x, y, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed: true }
}

/// The world of `records` under `scene`, with the time step the scene chooses
/// (automatic `t_c / steps_per_contact` unless `numerics.dt` is set).
pub fn world<F: Friction>(scene: &Scene, records: &[GrainRecord]) -> World<F> {
    world_of(scene, Grains::from_records(records, scene.grains.density))
}

/// The world of prepared grain columns under `scene` (for columns a test edits first, e.g.
/// a grain that cannot rotate).
pub fn world_of<F: Friction>(scene: &Scene, grains: Grains) -> World<F> {
    let params = scene.validate().expect("test scene must be valid");
    World::<F>::new(grains, params.dynamics)
}

/// The time step `dt` that `scene` chooses.
pub fn dt_of(scene: &Scene) -> f64 {
    scene.validate().expect("test scene must be valid").dynamics.dt()
}

/// Storage row of the grain with tag `tag`.
pub fn row<F: Friction>(w: &World<F>, tag: u32) -> usize {
    w.grains().row_of[tag as usize] as usize
}

/// Mass of a grain of radius `r` at areal density `rho`: `rho pi r^2`.
pub fn disk_mass(rho: f64, r: f64) -> f64 {
    rho * std::f64::consts::PI * r * r
}

/// The deposited (static) frictional layer of a preset and seed.
pub fn deposited(preset: &str, seed: u64) -> (Scene, World<Frictional>) {
    let scene = Scene::preset(preset).unwrap();
    let mut layer = Layer::prepare(&scene, seed).unwrap();
    layer.deposit(&mut |_| {}).unwrap();
    let granresp::engine::AnyWorld::Frictional(w) = layer.world else { unreachable!("paper presets have friction") };
    (scene, w)
}

/// The response setup of `f0_weights` mean grain weights at `depths` (z/h), with the paper's
/// probe rule `l = 0.77 z`.
pub fn paper_setup(scene: &Scene, f0_weights: f64, depths: &[f64]) -> ResponseSetup {
    ResponseSetup {
        f0: f0_weights * scene.mean_weight(),
        depths_over_h: depths.to_vec(),
        window_over_z: PAPER_WINDOW_OVER_Z,
    }
}

/// The unloaded reference of a deposited preset layer of `seed` for a response of
/// `f0_weights` at `depths`, with its scene and setup: the fixture of the response tests.
pub fn paper_reference(
    preset: &str,
    seed: u64,
    f0_weights: f64,
    depths: &[f64],
) -> (Reference<Frictional>, Scene, ResponseSetup) {
    let (scene, w) = deposited(preset, seed);
    let setup = paper_setup(&scene, f0_weights, depths);
    let reference = prepare_reference(w, &scene, &setup).unwrap();
    (reference, scene, setup)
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

/// Byte offsets of the length fields of the layer checkpoint whose header starts at `at` in
/// `b` (the format of `granresp::io::checkpoint`, read independently): the scene's text, the
/// grain count (followed by 15 columns of that many f64), the tags, the neighbour-list
/// offsets and partners, the pair states and the sliding flags.
pub fn checkpoint_length_fields(b: &[u8], at: usize) -> [usize; 7] {
    let u = |k: usize| b.get(k..k + 8).map_or(0, |s| u64::from_le_bytes(s.try_into().unwrap()) as usize);
    let scene = at + 32;
    // Seed, rng seed, stream, word position, dt, friction flag; step and four counters.
    let n = scene + 8 + u(scene) + 8 + 32 + 8 + 16 + 8 + 1 + 5 * 8;
    let tags = n + 8 + 15 * 8 * u(n);
    let offsets = tags + 8 + 4 * u(tags);
    let partners = offsets + 8 + 4 * u(offsets);
    let s = partners + 8 + 4 * u(partners);
    let sliding = s + 8 + 8 * u(s);
    [scene, n, tags, offsets, partners, s, sliding]
}

/// Recomputes the CRC-32 of the checkpoint container whose header starts at `at`.
pub fn fix_checkpoint_crc(b: &mut [u8], at: usize) {
    let Some(len) = b.get(at + 20..at + 28).map(|s| u64::from_le_bytes(s.try_into().unwrap()) as usize) else {
        return;
    };
    let end = (at + 32).saturating_add(len).min(b.len());
    if at + 32 <= end {
        let crc = crc32fast::hash(&b[at + 32..end]);
        b[at + 28..at + 32].copy_from_slice(&crc.to_le_bytes());
    }
}

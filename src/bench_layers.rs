//! The dense static layers that the benchmarks measure (`granresp bench` and the criterion
//! benches in `benches/`): the frictional `paper-N` preset, seed 1, deposited to equilibrium
//! once and cached as `<dir>/paper-N.ckpt`.
//!
//! One place for both users, so that the CLI and the criterion benches always time the same
//! state.

use crate::engine::Frictional;
use crate::engine::Tag;
use crate::engine::{AnyWorld, World};
use crate::io::checkpoint::{self, CheckpointError};
use crate::protocol::layer::Layer;
use crate::protocol::{RunError, Status};
use crate::response::surface::surface_grains;
use crate::scene::{Scene, SceneError};
use crate::stress::stiffness::{Dof, LinearNetwork};
use std::path::{Path, PathBuf};

/// Seed of every bench layer.
pub const SEED: u64 = 1;

/// Why a bench layer could not be loaded or deposited.
#[derive(Debug, thiserror::Error)]
pub enum BenchLayerError {
    #[error("bench layer {preset}: {source}")]
    Scene { preset: String, source: SceneError },
    #[error("{source} (delete it to deposit the bench layer again)")]
    Checkpoint { source: CheckpointError },
    #[error("bench layer {preset}: deposition failed: {source}")]
    Deposit { preset: String, source: RunError },
    #[error("{path}: cannot write the bench layer: {source}")]
    Write { path: String, source: std::io::Error },
    #[error("{path}: a bench layer must be frictional")]
    Frictionless { path: String },
}

/// Name of the preset of `n` grains, `paper-N`.
pub fn preset_name(n: usize) -> String {
    format!("paper-{n}")
}

/// Where the bench layer of `preset` is cached under `dir`.
pub fn layer_path(dir: &Path, preset: &str) -> PathBuf {
    dir.join(format!("{preset}.ckpt"))
}

/// True when the bench layer of `preset` is already cached under `dir`.
pub fn is_cached(dir: &Path, preset: &str) -> bool {
    layer_path(dir, preset).is_file()
}

/// The static frictional layer of `preset` (seed [`SEED`]): read from `dir` when cached,
/// otherwise deposited to equilibrium (in the caller's rayon pool, reporting to `progress`)
/// and saved there atomically. An existing but unreadable file is an error, never silently
/// replaced.
pub fn load_or_deposit(
    dir: &Path,
    preset: &str,
    progress: &mut dyn FnMut(&Status),
) -> Result<World<Frictional>, BenchLayerError> {
    let path = layer_path(dir, preset);
    let layer = if path.exists() {
        checkpoint::load(&path).map_err(|source| BenchLayerError::Checkpoint { source })?
    } else {
        let scene_err = |source| BenchLayerError::Scene { preset: preset.to_string(), source };
        let scene = Scene::preset(preset).map_err(scene_err)?;
        let mut layer = Layer::prepare(&scene, SEED).map_err(scene_err)?;
        layer.deposit(progress).map_err(|source| BenchLayerError::Deposit { preset: preset.to_string(), source })?;
        let write_err = |source| BenchLayerError::Write { path: path.display().to_string(), source };
        std::fs::create_dir_all(dir).map_err(write_err)?;
        checkpoint::save(&layer, &path).map_err(write_err)?;
        layer
    };
    match layer.world {
        AnyWorld::Frictional(w) => Ok(w),
        AnyWorld::Frictionless(_) => Err(BenchLayerError::Frictionless { path: path.display().to_string() }),
    }
}

/// The right-hand sides of the all-surface-grain solve: the surface grains of `w` that are
/// unknowns of `net` (a surface grain excluded from the linear system, e.g. held by one
/// contact, cannot carry a load), and the number of surface grains.
pub fn loadable_surface_grains(w: &World<Frictional>, net: &LinearNetwork) -> (Vec<Tag>, usize) {
    let surface = surface_grains(w.grains(), w.width());
    let n = surface.len();
    (surface.into_iter().filter(|&t| net.dof_index(t, Dof::Uy).is_some()).collect(), n)
}

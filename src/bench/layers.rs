//! The dense static layers that the benchmarks measure (`granresp bench` and the criterion
//! benches in `benches/`): the frictional `paper-N` preset, seed 1, deposited to equilibrium
//! once and cached as `<dir>/paper-N.ckpt`; and the operations timed on them ([`Kernel`],
//! [`LinearBench`]).
//!
//! One place for both users, so that the CLI and the criterion benches always time the same
//! state and the same calls. Nothing here times anything: that is [`super::harness`] or
//! criterion.

use crate::engine::Frictional;
use crate::engine::{AnyWorld, World};
use crate::engine::Tag;
use crate::io::checkpoint::{self, CheckpointError};
use crate::protocol::layer::Layer;
use crate::protocol::{RunError, Status};
use crate::response::surface::surface_grains;
use crate::scene::{Scene, SceneError};
use crate::stress::stiffness::{Dof, LinearNetwork, StiffnessError};
use faer::Mat;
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
fn loadable_surface_grains(w: &World<Frictional>, net: &LinearNetwork) -> (Vec<Tag>, usize) {
    let surface = surface_grains(w.grains(), w.width());
    let n = surface.len();
    (surface.into_iter().filter(|&t| net.dof_index(t, Dof::Uy).is_some()).collect(), n)
}

/// An operation on a bench world that the benchmarks time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// `n` full steps ([`World::run`], as production runs step).
    Run(u64),
    /// One full step.
    Step,
    /// One force evaluation alone (pair forces and their sum onto the grains).
    Forces,
    /// One neighbour rebuild, after a Morton sort when `sort`.
    Rebuild {
        /// Morton-sort the grains first.
        sort: bool,
    },
}

impl Kernel {
    /// Runs the operation once on `w` (in the caller's rayon pool).
    pub fn apply(self, w: &mut World<Frictional>) {
        match self {
            Kernel::Run(n) => w.run(n),
            Kernel::Step => w.step(),
            Kernel::Forces => w.evaluate_forces(),
            Kernel::Rebuild { sort } => w.rebuild(sort),
        }
    }
}

/// The linear-response benchmark of a bench world: its network, and the unit loads on every
/// loadable surface grain as right-hand sides of one solve.
pub struct LinearBench {
    /// The assembled and factored network.
    pub net: LinearNetwork,
    /// One column per loaded surface grain.
    pub loads: Mat<f64>,
    /// Surface grains loaded (those that are unknowns of the network).
    pub loaded: usize,
    /// Surface grains in all.
    pub surface: usize,
}

impl LinearBench {
    /// Assembles and factors the network of `w` and sets up the all-surface-grain loads.
    pub fn new(w: &World<Frictional>) -> Result<LinearBench, StiffnessError> {
        LinearBench::with_network(w, LinearNetwork::assemble(w)?)
    }

    /// The same with the network of `w` already assembled.
    pub fn with_network(w: &World<Frictional>, net: LinearNetwork) -> Result<LinearBench, StiffnessError> {
        let (tags, surface) = loadable_surface_grains(w, &net);
        let loads = net.unit_loads(&tags)?;
        Ok(LinearBench { net, loads, loaded: tags.len(), surface })
    }

    /// The solve of every load at once (residual check included).
    pub fn solve(&self) -> Result<Mat<f64>, StiffnessError> {
        self.net.solve(&self.loads)
    }
}

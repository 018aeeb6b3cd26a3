//! The dense static layers that the benchmarks measure (`granresp bench` and the criterion
//! benches in `benches/`): the frictional `paper-N` preset, seed 1, deposited to equilibrium
//! once and cached as `<dir>/paper-N.ckpt`; and the operations timed on them ([`Kernel`],
//! [`LinearBench`]).
//!
//! One place for both users, so that the CLI and the criterion benches always time the same
//! state and the same calls. Nothing here times anything: that is [`super::harness`] or
//! criterion.

use crate::engine::Frictional;
use crate::engine::Tag;
use crate::engine::{AnyWorld, BadState, Dynamics, World, WorldState, pair_key};
use crate::io::checkpoint::{self, CheckpointError};
use crate::protocol::layer::Layer;
use crate::protocol::{RunError, Status};
use crate::response::surface::surface_grains;
use crate::scene::{Scene, SceneError};
use crate::stress::stiffness::{Dof, LinearNetwork, StiffnessError};
use faer::Mat;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Seed of every bench layer.
pub const SEED: u64 = 1;

/// Why a bench layer could not be loaded or deposited.
#[derive(Debug, thiserror::Error)]
pub enum BenchLayerError {
    /// The preset's scene is unknown or refused.
    #[error("bench layer {preset}: {source}")]
    Scene {
        /// The preset's name, `paper-N`.
        preset: String,
        /// Why the scene is refused.
        source: SceneError,
    },
    /// The cached checkpoint exists but cannot be read.
    #[error("{source} (delete it to deposit the bench layer again)")]
    Checkpoint {
        /// Why the checkpoint cannot be read.
        source: CheckpointError,
    },
    /// The deposition to equilibrium failed.
    #[error("bench layer {preset}: deposition failed: {source}")]
    Deposit {
        /// The preset's name, `paper-N`.
        preset: String,
        /// Why the deposition failed.
        source: RunError,
    },
    /// The deposited layer could not be saved.
    #[error("{path}: cannot write the bench layer: {source}")]
    Write {
        /// The checkpoint's file name.
        path: String,
        /// The underlying write error.
        source: std::io::Error,
    },
    /// The cached checkpoint holds a frictionless layer.
    #[error("{path}: a bench layer must be frictional")]
    Frictionless {
        /// The checkpoint's file name.
        path: String,
    },
}

/// Name of the preset of `n` grains, `paper-N`.
pub fn preset_name(n: usize) -> String {
    format!("paper-{n}")
}

/// Sizes of the tiled bench layers and their number of copies of the deposited
/// [`TILE_BASE`] layer side by side in x: layers past the L2 cache without a deposition of
/// hours.
pub const TILED: [(usize, usize); 2] = [(25_600, 4), (102_400, 16)];

/// The preset size the tiled bench layers repeat.
pub const TILE_BASE: usize = 6400;

/// How the bench layer of size `n` is made: `(N, copies)`, the deposited `paper-N` layer
/// repeated `copies` times in x (1: the deposited layer itself).
pub fn layer_recipe(n: usize) -> (usize, usize) {
    TILED.iter().find(|t| t.0 == n).map_or((n, 1), |&(_, copies)| (TILE_BASE, copies))
}

/// Label of the bench layer of size `n` in the tables: `paper-N`, or `paper-6400x4` for a
/// tiled one.
pub fn layer_label(n: usize) -> String {
    match layer_recipe(n) {
        (base, 1) => preset_name(base),
        (base, copies) => format!("{}x{copies}", preset_name(base)),
    }
}

/// `copies` copies of the static layer `w` side by side in x, a static layer of width
/// `copies * W`: the layer is periodic in x, so the copy `k` at offset `k W` touches the
/// copies `k +- 1` exactly where the original touches its own periodic image. Grain
/// `t + k N` of the result is grain `t` of copy `k`; every listed pair carries the tangential
/// history, sliding flag and normal force of its original pair, and the forces are evaluated
/// once (as after a load), so each grain carries its original's force up to the order of the
/// additions. The result is Morton-sorted as a whole (a new world's first build).
pub fn tiled(w: &World<Frictional>, copies: usize) -> Result<World<Frictional>, BadState> {
    let n = w.grains().len();
    let width = w.width();
    let mut g = w.grains().clone();
    for col in g.f64_columns_mut() {
        let one = std::mem::take(col);
        col.extend((0..copies).flat_map(|_| one.iter().copied()));
    }
    for k in 1..copies {
        let shift = k as f64 * width;
        for row in k * n..(k + 1) * n {
            g.x[row] += shift;
            g.x_build[row] += shift;
        }
    }
    let copy_tags =
        |col: &[u32]| -> Vec<u32> { (0..copies).flat_map(|k| col.iter().map(move |&t| t + (k * n) as u32)).collect() };
    g.tag = copy_tags(&g.tag[..n]);
    g.row_of = copy_tags(&g.row_of[..n]);
    let dynamics = Dynamics { width: copies as f64 * width, ..*w.dynamics() };
    let original = w.to_state();
    let mut by_pair = HashMap::new();
    for (slot, i, j) in slots(&original) {
        by_pair.insert(
            pair_key(original.tag[i], original.tag[j]),
            (original.s[slot], original.sliding[slot], original.f_n[slot]),
        );
    }
    let mut st = World::<Frictional>::new(g, dynamics).to_state();
    let base_tag = |t: u32| t % n as u32;
    for (slot, i, j) in slots(&st) {
        let (s, sliding, f_n) =
            by_pair.get(&pair_key(base_tag(st.tag[i]), base_tag(st.tag[j]))).copied().unwrap_or((0.0, 0, 0.0));
        (st.s[slot], st.sliding[slot], st.f_n[slot]) = (s, sliding, f_n);
    }
    let mut t = World::from_state(st, dynamics)?;
    t.evaluate_forces();
    Ok(t)
}

/// `(slot, i, j)` of every pair of a saved half list, `i`, `j` storage rows.
fn slots(st: &WorldState) -> Vec<(usize, usize, usize)> {
    (0..st.tag.len())
        .flat_map(|i| (st.offsets[i] as usize..st.offsets[i + 1] as usize).map(move |s| (s, i, st.partner[s] as usize)))
        .collect()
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

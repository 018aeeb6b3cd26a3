//! A layer: the scene, the realization's seed and random stream, and the world. The unit
//! that deposition produces, checkpoints store, and every later stage reads.

use crate::engine::{AnyWorld, GrainRecord, Grains};
use crate::protocol::criteria::Tolerances;
use crate::protocol::equilibrate::{Outcome, RunError, Status, run_to_equilibrium};
use crate::protocol::prepare::{check_preparable, prepare, realization_rng};
use crate::scene::{Params, Scene, SceneError};
use rand_chacha::ChaCha8Rng;

/// Scene, seed, random stream and dynamic state of one realization.
#[derive(Clone, Debug)]
pub struct Layer {
    /// The scene the layer was made with (validated).
    pub scene: Scene,
    /// The realization's seed.
    pub seed: u64,
    /// The realization's stream after everything drawn so far.
    pub rng: ChaCha8Rng,
    /// The dynamic state.
    pub world: AnyWorld,
}

impl Layer {
    /// The prepared (grid) layer of a scene and seed, at step 0.
    pub fn prepare(scene: &Scene, seed: u64) -> Result<Layer, SceneError> {
        let params = scene.validate()?;
        check_preparable(scene)?;
        let mut rng = realization_rng(seed);
        let records = prepare(scene, &mut rng);
        Ok(Layer::of_records(params, seed, rng, &records))
    }

    /// A layer of explicit grains (a grain table), at step 0.
    pub fn from_records(
        scene: &Scene,
        seed: u64,
        rng: ChaCha8Rng,
        records: &[GrainRecord],
    ) -> Result<Layer, SceneError> {
        Ok(Layer::of_records(scene.validate()?, seed, rng, records))
    }

    /// The layer of validated parameters and grain records.
    pub fn of_records(params: Params, seed: u64, rng: ChaCha8Rng, records: &[GrainRecord]) -> Layer {
        let grains = Grains::from_records(records, params.scene.grains.density);
        let world = AnyWorld::new(grains, params.dynamics);
        Layer { scene: params.scene, seed, rng, world }
    }
}

impl Layer {
    /// Steps the layer until the five criteria of `tol` hold (the deposition, when `tol` is
    /// [`Tolerances::deposition`] of its scene), reporting each test to `progress`.
    pub fn settle(&mut self, tol: &Tolerances, progress: &mut dyn FnMut(&Status)) -> Result<Outcome, RunError> {
        crate::with_world!(&mut self.world, w => run_to_equilibrium(w, tol, 0.0, progress))
    }

    /// The deposition: [`Layer::settle`] with the tolerances of the layer's own scene.
    pub fn deposit(&mut self, progress: &mut dyn FnMut(&Status)) -> Result<Outcome, RunError> {
        let tol = Tolerances::deposition(&self.scene);
        self.settle(&tol, progress)
    }
}

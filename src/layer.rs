//! A layer: the scene, the realization's seed and random stream, and the world. The unit
//! that deposition produces, checkpoints store, and every later stage reads.

use crate::engine::{AnyWorld, Dynamics};
use crate::grains::{GrainRecord, Grains};
use crate::integrate::TimeStep;
use crate::protocol::{prepare, realization_rng};
use crate::scene::{Scene, SceneError};
use rand_chacha::ChaCha8Rng;

/// Scene, seed, random stream and dynamic state of one realization.
#[derive(Clone, Debug)]
pub struct Layer {
    pub scene: Scene,
    pub seed: u64,
    /// The realization's stream after everything drawn so far.
    pub rng: ChaCha8Rng,
    pub time_step: TimeStep,
    pub world: AnyWorld,
}

impl Layer {
    /// The prepared (grid) layer of a validated scene and seed, at step 0.
    pub fn prepare(scene: &Scene, seed: u64) -> Result<Layer, SceneError> {
        scene.validate()?;
        let mut rng = realization_rng(seed);
        let records = prepare(scene, &mut rng);
        Layer::from_records(scene, seed, rng, &records)
    }

    /// A layer of explicit grains (a grain table), at step 0.
    pub fn from_records(
        scene: &Scene,
        seed: u64,
        rng: ChaCha8Rng,
        records: &[GrainRecord],
    ) -> Result<Layer, SceneError> {
        scene.validate()?;
        let time_step = TimeStep::choose(scene)?;
        let grains = Grains::from_records(records, scene.grains.density);
        let world = AnyWorld::new(grains, Dynamics::new(scene, time_step.dt));
        Ok(Layer { scene: scene.clone(), seed, rng, time_step, world })
    }
}

//! A layer: the scene, the realization's seed and random stream, and the world. The unit
//! that deposition produces, checkpoints store, and every later stage reads.

use crate::engine::{AnyWorld, GrainRecord, Grains};
use crate::protocol::compress::compress;
use crate::protocol::criteria::Tolerances;
use crate::protocol::equilibrate::{Outcome, RunError, Status, run_to_equilibrium};
use crate::protocol::fall::capped_fall;
use crate::protocol::prepare::{check_preparable, prepare, realization_rng};
use crate::protocol::shear::shear;
use crate::scene::{Params, PreparationKind, Scene, SceneError};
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

    /// The deposition: [`Layer::prepare_history`], then [`Layer::settle`] with the
    /// tolerances of the layer's own scene.
    pub fn deposit(&mut self, progress: &mut dyn FnMut(&Status)) -> Result<Outcome, RunError> {
        self.prepare_history(progress)?;
        let tol = Tolerances::deposition(&self.scene);
        self.settle(&tol, progress)
    }

    /// The stages of the preparation that come before the deposition's run to equilibrium,
    /// on a prepared layer at step 0: with `preparation.max_fall_speed` set, the capped fall
    /// ([`capped_fall`]); then, for a `sheared` scene, the rain brought to rest (the five
    /// criteria of the deposition, progress reported) and sheared by
    /// `preparation.shear_strain` ([`shear`]); for a `compressed` scene, the isotropic
    /// compression and the release onto a fresh bottom line ([`compress`]). Nothing for the
    /// other kinds, or once the layer
    /// has stepped (a resumed deposition is past these stages). The stages write no partial
    /// checkpoint: a run killed inside them starts them again from step 0 (they are
    /// deterministic, so it ends with the same layer).
    pub fn prepare_history(&mut self, progress: &mut dyn FnMut(&Status)) -> Result<(), RunError> {
        let step = crate::with_world!(&self.world, w => w.step_count());
        if step != 0 {
            return Ok(());
        }
        let s = &self.scene;
        if s.preparation.max_fall_speed > 0.0 {
            let (g, d) = (s.gravity.g, s.mean_diameter());
            let v_max = s.preparation.max_fall_speed * (g * d).sqrt();
            crate::with_world!(&mut self.world, w => capped_fall(w, v_max, g));
        }
        if s.preparation.kind == PreparationKind::Compressed {
            let (scene, rng) = (&self.scene, &mut self.rng);
            crate::with_world!(&mut self.world, w => compress(w, scene, rng));
            return Ok(());
        }
        if s.preparation.kind != PreparationKind::Sheared {
            return Ok(());
        }
        let tol = Tolerances::deposition(&self.scene);
        self.settle(&tol, progress)?;
        let s = &self.scene;
        let (gamma, cols, d, rho) = (s.preparation.shear_strain, s.layer.n_cols, s.mean_diameter(), s.grains.density);
        crate::with_world!(&mut self.world, w => shear(w, gamma, cols, d, rho));
        Ok(())
    }
}

//! Explicit grains (a grain table) checked against the scene they are run in, before any
//! step: radii within the scene's range (the time step is chosen for the scene's lightest
//! grain), centres wrapped into the periodic box, and no initial overlap above the blow-up
//! fraction.

use crate::engine::{Friction, GrainRecord, World};
use crate::scene::Scene;

/// Why a grain table does not fit its scene: one line naming the grain and the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct GrainMismatch(pub String);

/// The records with every centre wrapped into `[0, W)`, or the first grain that does not fit:
/// a radius outside `[grains.r_min, grains.r_max]` (relative slack `1e-12`).
pub fn fit_to_scene(scene: &Scene, records: &[GrainRecord]) -> Result<Vec<GrainRecord>, GrainMismatch> {
    let (lo, hi) = (scene.grains.r_min, scene.grains.r_max);
    let w = scene.width();
    records
        .iter()
        .map(|g| {
            if g.r < lo * (1.0 - 1e-12) || g.r > hi * (1.0 + 1e-12) {
                return Err(GrainMismatch(format!(
                    "grain {}: radius {:?} is outside [grains.r_min, grains.r_max] = [{lo}, {hi}] of the scene (the time step is chosen for the scene's lightest grain; widen the range)",
                    g.tag, g.r
                )));
            }
            Ok(GrainRecord { x: g.x.rem_euclid(w), ..*g })
        })
        .collect()
}

/// Refuses a world whose largest initial overlap is above `numerics.max_overlap_fraction` of
/// the smaller radius (the run would start blown up), naming the pair.
pub fn check_overlaps<F: Friction>(w: &World<F>, scene: &Scene) -> Result<(), GrainMismatch> {
    let limit = scene.numerics.max_overlap_fraction;
    let g = w.grains();
    for c in w.contacts() {
        let fraction = c.force.delta / g.r[c.i].min(g.r[c.j]);
        if fraction > limit {
            return Err(GrainMismatch(format!(
                "grains {} and {} overlap by {fraction:.3} of the smaller radius at the start, above numerics.max_overlap_fraction = {limit}",
                g.tag[c.i], g.tag[c.j]
            )));
        }
    }
    Ok(())
}

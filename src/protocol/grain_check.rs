//! Explicit grains (a grain table) checked against the scene they are run in, before any
//! step: radii within the scene's range (the time step is chosen for the scene's lightest
//! grain), centres wrapped into the periodic box, and no initial overlap above the blow-up
//! fraction.

use crate::engine::GrainRecord;
use crate::engine::neighbors::wrap_delta;
use crate::scene::Scene;
use rustc_hash::FxHashMap as HashMap;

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

/// Refuses grains whose initial overlap is above `numerics.max_overlap_fraction` of the
/// smaller radius (the run would start blown up), naming the first such pair in table order,
/// before any world is built: the centres are binned into cells no smaller than the largest
/// contact distance `2 max r`, and each grain is compared with the grains before it in its
/// 3 x 3 cells (periodic in x), so a table of 1e5 grains at one place is refused at its
/// second grain instead of building a neighbour list of 5e9 pairs. Centres must be wrapped
/// into `[0, W)` first ([`fit_to_scene`]).
pub fn check_overlaps(scene: &Scene, records: &[GrainRecord]) -> Result<(), GrainMismatch> {
    let limit = scene.numerics.max_overlap_fraction;
    let w = scene.width();
    let cell = 2.0 * records.iter().map(|g| g.r).fold(0.0, f64::max);
    if records.len() < 2 || cell <= 0.0 {
        return Ok(());
    }
    let nx = ((w / cell).floor() as i64).clamp(1, 1 << 40);
    let cell_w = w / nx as f64;
    let cell_of = |g: &GrainRecord| (((g.x / cell_w) as i64).clamp(0, nx - 1), (g.y / cell).floor() as i64);
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::default();
    for (k, g) in records.iter().enumerate() {
        let (cx, cy) = cell_of(g);
        let mut columns = [cx, (cx + 1) % nx, (cx + nx - 1) % nx];
        columns.sort_unstable();
        let mut last = None;
        for &col in &columns {
            if last == Some(col) {
                continue;
            }
            last = Some(col);
            for row in [cy.saturating_sub(1), cy, cy.saturating_add(1)] {
                for &j in cells.get(&(col, row)).into_iter().flatten() {
                    let o = &records[j];
                    let dx = wrap_delta(g.x - o.x, w);
                    let dy = g.y - o.y;
                    let fraction = (g.r + o.r - (dx * dx + dy * dy).sqrt()) / g.r.min(o.r);
                    if fraction > limit {
                        return Err(GrainMismatch(format!(
                            "grains {} and {} overlap by {fraction:.3} of the smaller radius at the start, above numerics.max_overlap_fraction = {limit}",
                            o.tag, g.tag
                        )));
                    }
                }
            }
        }
        cells.entry((cx, cy)).or_default().push(k);
    }
    Ok(())
}

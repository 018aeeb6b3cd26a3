//! The mutators that change the box rather than the grains' motion, for preparations that
//! compress a layer between walls ([`crate::protocol::compress`]): gravity switched off and
//! on, an affine compression of the whole box (the periodic width included), and the fixed
//! grains (walls, bottom line) replaced. Each leaves a consistent world: the neighbour list
//! rebuilt with the mobile grains' tangential histories carried by tag, and the forces of the
//! new state evaluated, so a run can follow at once.

use crate::engine::contact::friction::Friction;
use crate::engine::contact::history::PairStates;
use crate::engine::grains::{GrainRecord, Grains, Tag};
use crate::engine::neighbors::NeighborList;
use crate::engine::world::World;

/// Why the fixed grains of a world cannot be replaced.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct BadReplacement(pub String);

impl<F: Friction> World<F> {
    /// Sets gravity `g` (acceleration along `-y`, length/time^2; 0 switches it off). The
    /// weights are re-derived at the next force evaluation, which this one does.
    pub fn set_gravity(&mut self, g: f64) {
        self.dynamics.gravity = g;
        self.evaluate_forces();
    }

    /// Maps the whole box affinely: every grain, fixed ones included, moves to
    /// `x' = lambda_x x`, `y' = y_to + lambda_y (y - y_from)`, and the periodic width becomes
    /// `lambda_x W` (`lambda_x, lambda_y > 0`; below 1 a compression about the line
    /// `y = y_from`, at 1 with `y_to != y_from` a vertical translation). Velocities and spins
    /// are kept, and so is every tangential history: the jump is a change of the box, not a
    /// motion the contact law integrates (as LAMMPS `fix deform ... remap x` does; a uniform
    /// isotropic strain rotates no pair axis, so there the contact points would not slip at
    /// all), while each overlap grows by the strain times its centre distance. The list is
    /// rebuilt (the bins depend on `W`) and the forces are evaluated.
    pub fn map_affine(&mut self, lambda_x: f64, lambda_y: f64, y_from: f64, y_to: f64) {
        let width = lambda_x * self.dynamics.width;
        let g = &mut self.grains;
        for k in 0..g.len() {
            g.x[k] = (lambda_x * g.x[k]).rem_euclid(width);
            g.y[k] = y_to + lambda_y * (g.y[k] - y_from);
        }
        self.dynamics.width = width;
        self.rebuild(false);
        self.evaluate_forces();
    }

    /// Replaces every fixed grain by the fixed grains `(x, y, r)` of `fixed`, tagged
    /// `n_mobile, n_mobile + 1, ...` in that order; the mobile grains keep their tags, state,
    /// external forces and the tangential histories of their contacts with each other, and
    /// the contacts with the old fixed grains are forgotten. `density` is the areal density
    /// of the grains (mass per area) the mobile masses were made with. Refused when the
    /// mobile grains are not tagged `0..n_mobile` (fixed tags must come last).
    pub fn replace_fixed(&mut self, fixed: &[(f64, f64, f64)], density: f64) -> Result<(), BadReplacement> {
        let g = &self.grains;
        let mobile: Vec<GrainRecord> = g.records_by_tag().into_iter().filter(|r| !r.fixed).collect();
        let n_mobile = mobile.len();
        if let Some(r) = mobile.iter().enumerate().find(|(k, r)| r.tag as usize != *k) {
            return Err(BadReplacement(format!(
                "mobile grain {} comes after a fixed grain in tag order: the fixed grains must be tagged last",
                r.1.tag
            )));
        }
        let ext: Vec<(f64, f64)> = (0..n_mobile).map(|t| self.external_force(t as Tag)).collect();
        if F::ON {
            // Forget every history with a fixed grain, then keep the others by tag.
            for (slot, i, j) in self.neighbors.slot_rows() {
                if g.is_fixed(i) || g.is_fixed(j) {
                    self.pairs.s[slot] = 0.0;
                    self.pairs.sliding[slot] = 0;
                }
            }
            self.table.stash(&self.neighbors, &self.grains.tag, &self.pairs);
        }
        let mut records = mobile;
        records.extend(fixed.iter().enumerate().map(|(k, &(x, y, r))| GrainRecord {
            tag: (n_mobile + k) as Tag,
            x: x.rem_euclid(self.dynamics.width),
            y,
            r,
            vx: 0.0,
            vy: 0.0,
            omega: 0.0,
            fixed: true,
        }));
        self.grains = Grains::from_records(&records, density);
        for (t, &(fx, fy)) in ext.iter().enumerate() {
            self.set_external_force(t as Tag, fx, fy);
        }
        // An empty list: the rebuild finds nothing to stash and restores from the table.
        self.neighbors = NeighborList::from_csr(Vec::new(), Vec::new(), self.neighbors.builds);
        self.pairs = PairStates::default();
        self.rebuild(true);
        self.evaluate_forces();
        Ok(())
    }
}

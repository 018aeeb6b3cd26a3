//! One visualisation frame: the grains and contacts of a world at one step, as plain rows in
//! tag order, the common input of the VTK and extended-XYZ writers ([`crate::io::vtk`],
//! [`crate::io::xyz`]). The values are those of `grains.csv` and `contacts.csv` at that step.

use crate::engine::{Friction, GrainRecord, World, pair_key};
use std::collections::BTreeMap;

/// One grain of a frame: its record (the row of the grain table) and its number of contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameGrain {
    /// Tag, position, radius, velocity, spin and fixedness.
    pub record: GrainRecord,
    /// Number of touching contacts of the grain.
    pub contacts: u32,
}

/// One contact of a frame, between the grains of tags `i` and `j`, as the row of
/// `contacts.csv` (the pair in the engine's order, `f_t` on i).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameContact {
    /// Tag of the first grain.
    pub i: u32,
    /// Tag of the second grain.
    pub j: u32,
    /// Centre of grain i, `(x, y)`.
    pub from: (f64, f64),
    /// Centre of grain j, its x unwrapped to the periodic image nearest to grain i (a contact
    /// across the seam `x = 0 = W` is drawn as the short segment, partly outside `[0, W)`).
    pub to: (f64, f64),
    /// Normal force, compression positive (force units).
    pub f_n: f64,
    /// Tangential force on i along `t = (-n_y, n_x)` (force units).
    pub f_t: f64,
    /// At the Coulomb limit.
    pub sliding: bool,
    /// Change of `f_n` against the reference state (a response run; 0 for a contact that the
    /// reference lacks is `f_n` itself), None outside response runs.
    pub delta_f_n: Option<f64>,
}

/// The grains and contacts of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// World step.
    pub step: u64,
    /// World time `step * dt`.
    pub time: f64,
    /// Periodic width `W`.
    pub width: f64,
    /// Every grain, in tag order.
    pub grains: Vec<FrameGrain>,
    /// Every touching pair, sorted by `(i, j)` as `contacts.csv`.
    pub contacts: Vec<FrameContact>,
}

/// Normal forces of a reference state by pair key ([`pair_key`] of the two tags).
pub type ReferenceForces = BTreeMap<u64, f64>;

/// The normal force of every contact of `w`, the reference of [`Frame::of`].
pub fn reference_forces<F: Friction>(w: &World<F>) -> ReferenceForces {
    let g = w.grains();
    w.contacts().iter().map(|c| (pair_key(g.tag[c.i], g.tag[c.j]), c.force.f_n)).collect()
}

impl Frame {
    /// The frame of `w` now; with `reference`, every contact carries its change of `f_n`.
    pub fn of<F: Friction>(w: &World<F>, reference: Option<&ReferenceForces>) -> Frame {
        let g = w.grains();
        let width = w.width();
        let contacts = w.contacts();
        let mut count = vec![0u32; g.len()];
        let mut rows: Vec<FrameContact> = contacts
            .iter()
            .map(|c| {
                count[g.tag[c.i] as usize] += 1;
                count[g.tag[c.j] as usize] += 1;
                let (a, b) = (c.i, c.j);
                let (ti, tj) = (g.tag[a], g.tag[b]);
                let (xi, xj) = (g.x[a], g.x[b]);
                let dx = xj - xi;
                let xj = xj - width * (dx / width).round();
                let f_t = c.force.ft;
                let f_n = c.force.f_n;
                FrameContact {
                    i: ti,
                    j: tj,
                    from: (xi, g.y[a]),
                    to: (xj, g.y[b]),
                    f_n,
                    f_t,
                    sliding: c.force.sliding,
                    delta_f_n: reference.map(|r| f_n - r.get(&pair_key(ti, tj)).copied().unwrap_or(0.0)),
                }
            })
            .collect();
        rows.sort_by_key(|c| (c.i, c.j));
        let grains = g
            .records_by_tag()
            .into_iter()
            .map(|record| FrameGrain { record, contacts: count[record.tag as usize] })
            .collect();
        Frame { step: w.step_count(), time: w.time(), width, grains, contacts: rows }
    }

    /// The vertical extent `(y_lo, y_hi)` of the grains, `min(y - r)` to `max(y + r)` (a
    /// frame without grains: `(0, 0)`).
    pub fn height_range(&self) -> (f64, f64) {
        if self.grains.is_empty() {
            return (0.0, 0.0);
        }
        let lo = self.grains.iter().map(|g| g.record.y - g.record.r).fold(f64::INFINITY, f64::min);
        let hi = self.grains.iter().map(|g| g.record.y + g.record.r).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }
}

//! Contacts: the compile-time friction switch, the touching pairs of a state as the
//! measurements see them, and (in submodules) the contact law and the pair histories.

pub mod friction;
pub mod history;
pub mod law;

pub use friction::{Friction, Frictional, Frictionless};

use crate::engine::contact::history::PairStates;
use crate::engine::contact::law::{ContactLaw, PackedGrain, PairForce, PairKinematics, normal_damping};
use crate::engine::grains::Grains;
use crate::engine::neighbors::NeighborList;

/// One touching pair of the current state, for criteria, reports and stress probes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Storage rows (i < j).
    pub i: usize,
    /// Storage row of the second grain (`j > i`).
    pub j: usize,
    /// Contact point: the middle of the overlap, `x_j + (r_j - delta/2) n`, x wrapped to `[0, W)`.
    pub xc: f64,
    /// Height of the contact point, `y_j + (r_j - delta/2) n_y` (`y` up, length units).
    pub yc: f64,
    /// The law's force at this contact: normal `n` from j to i, overlap, `f_n`, `f_t` on i, sliding.
    pub force: PairForce,
}

/// Every touching pair of the current state, evaluated with the law (without advancing any
/// history). With friction, `f_n`, `f_t = -kt s` and `sliding` are those of the last force
/// evaluation; without, `f_n` is re-evaluated from the end-of-step velocities.
pub fn contacts<F: Friction>(
    g: &Grains,
    nl: &NeighborList,
    st: &PairStates,
    law: &ContactLaw,
    width: f64,
) -> Vec<Contact> {
    let mut out = Vec::new();
    for (slot, i, j) in nl.slot_rows() {
        let gn = normal_damping(law, g.inv_mass[i] + g.inv_mass[j]);
        let k = PairKinematics::of(&PackedGrain::current(g, i), &PackedGrain::current(g, j), g.r[i], g.r[j], width, gn);
        let mut dummy = 0.0;
        let frozen = ContactLaw { mu: 0.0, kt: 0.0, gt: 0.0, ..*law };
        if let Some(mut f) = frozen.apply::<Frictionless>(&k, 0.0, &mut dummy) {
            if F::ON {
                f.f_n = st.f_n[slot];
                f.ft = -law.kt * st.s[slot];
                f.sliding = st.sliding[slot] != 0;
            }
            let a = g.r[j] - 0.5 * f.delta;
            let xc = (g.x[j] + a * f.nx).rem_euclid(width);
            out.push(Contact { i, j, xc, yc: g.y[j] + a * f.ny, force: f });
        }
    }
    out
}

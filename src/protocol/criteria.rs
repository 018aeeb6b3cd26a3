//! The five equilibrium criteria of SPEC section 4, evaluated on a world's read-only state,
//! and the tolerances of one run to equilibrium (a deposition's, or a response's tightened
//! ones): values handed to the protocol, never a mutated scene.

use crate::engine::{Friction, TimeStep, World, pair_key};
use crate::scene::{EquilibriumParams, Scene};
use serde::{Deserialize, Serialize};

/// The thresholds of one run to equilibrium: the five criteria and the static-solve trigger
/// (`equilibrium`), the blow-up overlap, and the energy unit of criterion 5.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerances {
    /// Criteria thresholds, test interval, step budget and static-solve trigger.
    pub equilibrium: EquilibriumParams,
    /// A run blows up when an overlap exceeds this fraction of the smaller radius.
    pub max_overlap_fraction: f64,
    /// Energy scale `<m> g <D>` of criterion 5.
    pub energy_unit: f64,
    /// Normal stiffness, named in blow-up diagnoses.
    pub kn: f64,
    /// The run's time step and the largest multiple of it its settling stage may take
    /// ([`Scene::settling_steps`]), when the run settles at a coarser step once the kinetic
    /// energy per grain is below `equilibrium.settle_kinetic_energy` (a deposition with
    /// `equilibrium.settle_time_step_factor` set; never a response run).
    pub settle: Option<(TimeStep, f64)>,
}

impl Tolerances {
    /// The deposition's tolerances: the scene's `[equilibrium]` section.
    pub fn deposition(scene: &Scene) -> Tolerances {
        Tolerances {
            equilibrium: scene.equilibrium.clone(),
            max_overlap_fraction: scene.numerics.max_overlap_fraction,
            energy_unit: scene.mean_weight() * scene.mean_diameter(),
            kn: scene.contact.kn,
            settle: scene.settling_steps(),
        }
    }

    /// The tolerances of the response runs of a layer of mobile weight `weight` under a total
    /// load `f0` (force units): criterion 3 tightened so that the bottom force is right to
    /// `sum_rule_tol / 10` of `F0` (the deposition's tolerance is relative to the whole
    /// weight, far too loose for a response of a few grain weights), criterion 5 at
    /// `overload.kinetic_energy_tol`, the static solve after `overload.static_solve_quiet_tests`
    /// quiet tests once the kinetic energy is below `overload.static_solve_kinetic_energy`.
    pub fn response(scene: &Scene, f0: f64, weight: f64) -> Tolerances {
        let mut t = Tolerances::deposition(scene);
        let e = &mut t.equilibrium;
        let tol = 0.1 * scene.overload.sum_rule_tol * f0 / (weight + f0);
        e.bottom_force_tol = scene.equilibrium.bottom_force_tol.min(tol);
        e.kinetic_energy_tol = scene.overload.kinetic_energy_tol;
        e.static_solve_quiet_tests = scene.overload.static_solve_quiet_tests;
        e.static_solve_kinetic_energy = scene.overload.static_solve_kinetic_energy;
        t.settle = None;
        t
    }
}

/// The five criteria of SPEC section 4 (field names are part of the output contract).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Criteria {
    /// 1. Contacts gained plus contacts lost since the previous test.
    pub contacts_changed: u64,
    /// 2. Contacts at the Coulomb limit at the last step.
    pub sliding_contacts: u64,
    /// 3. `|F_bottom - (0, weight + loads)| / (weight + loads)`, with `F_bottom` the force
    ///    vector on the fixed grains (downward positive; its horizontal part must vanish too).
    pub bottom_force_rel_error: f64,
    /// 4. Least number of contacts of a mobile grain.
    pub min_contacts: u32,
    /// 5. Kinetic energy per mobile grain in units of `<m> g <D>`.
    pub kinetic_energy_per_grain: f64,
    /// All five hold.
    pub all_hold: bool,
}

/// The criteria in the words of the progress line (`changed 3 | sliding 0 | bottom err
/// 2.1e-3 | min contacts 2 | KE 4.0e-9`): contacts changed, sliding contacts, criterion 3's
/// relative error, the least contacts of a mobile grain, kinetic energy per grain in `<m> g <D>`.
impl std::fmt::Display for Criteria {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "changed {} | sliding {} | bottom err {:.1e} | min contacts {} | KE {:.1e}",
            self.contacts_changed,
            self.sliding_contacts,
            self.bottom_force_rel_error,
            self.min_contacts,
            self.kinetic_energy_per_grain
        )
    }
}

/// Keeps the contact set of the previous test, to count what changed.
#[derive(Clone, Debug, Default)]
pub struct EquilibriumMonitor {
    previous: Option<Vec<u64>>,
}

impl EquilibriumMonitor {
    /// A monitor whose previous test saw the contacts `previous` (sorted pair keys), as
    /// [`EquilibriumMonitor::into_previous`] returned them.
    pub fn with_previous(previous: Option<Vec<u64>>) -> EquilibriumMonitor {
        EquilibriumMonitor { previous }
    }

    /// The sorted pair keys of the contacts at the last test (None before the first).
    pub fn into_previous(self) -> Option<Vec<u64>> {
        self.previous
    }

    /// Evaluates the criteria on the current state. `load` is the total external vertical
    /// load (downward positive) the bottom must carry besides the weight.
    pub fn test<F: Friction>(&mut self, w: &World<F>, p: &EquilibriumParams, energy_unit: f64, load: f64) -> Criteria {
        let g = w.grains();
        let contacts = w.contacts();
        let mut keys: Vec<u64> = contacts.iter().map(|c| pair_key(g.tag[c.i], g.tag[c.j])).collect();
        keys.sort_unstable();
        let changed = match &self.previous {
            None => keys.len() as u64,
            Some(prev) => symmetric_difference_len(prev, &keys),
        };
        self.previous = Some(keys);
        let mut count = vec![0u32; g.len()];
        let mut sliding = 0u64;
        for c in &contacts {
            count[c.i] += 1;
            count[c.j] += 1;
            sliding += c.force.sliding as u64;
        }
        let mobile: Vec<usize> = (0..g.len()).filter(|&k| !g.is_fixed(k)).collect();
        let min_contacts = mobile.iter().map(|&k| count[k]).min().unwrap_or(0);
        let weight = w.mobile_weight() + load;
        // The whole force vector on the bottom against (0, weight + loads): the horizontal
        // part catches a layer that still sways, which the kinetic energy hardly sees.
        let (bx, by) = w.bottom_force_vector();
        let miss = bx.hypot(by - weight);
        let bottom_err = if weight > 0.0 { miss / weight } else { miss };
        let ke = w.kinetic_energy() / mobile.len().max(1) as f64 / energy_unit;
        let all_hold = changed == 0
            && sliding == 0
            && bottom_err <= p.bottom_force_tol
            && min_contacts >= p.min_contacts
            && ke <= p.kinetic_energy_tol;
        Criteria {
            contacts_changed: changed,
            sliding_contacts: sliding,
            bottom_force_rel_error: bottom_err,
            min_contacts,
            kinetic_energy_per_grain: ke,
            all_hold,
        }
    }
}

fn symmetric_difference_len(a: &[u64], b: &[u64]) -> u64 {
    let (mut i, mut j, mut n) = (0, 0, 0u64);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => {
                n += 1;
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                n += 1;
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                i += 1;
                j += 1;
            }
        }
    }
    n + (a.len() - i + b.len() - j) as u64
}

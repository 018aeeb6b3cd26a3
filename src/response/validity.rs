//! The paper's validity tests of the overload (SPEC section 5), each as a number:
//! linearity (responses at several `F0` divided by `F0`, relative L2 difference to the
//! smallest), reversibility (load then unload: contact forces against the original ones),
//! additivity (two simultaneous overloads against the sum of the two single responses).
//! Differences are given for the bottom response profile and for the contact forces, and
//! every loaded run counts the contacts that slid, opened or closed. Prints nothing and writes
//! no files: `validate.json` is [`crate::study::validate`]'s.

use crate::engine::{Friction, Tag, World, pair_key};
use crate::protocol::RunError;
use crate::response::overload::{Reference, load_and_relax};
use crate::stress::profiles::{DepthProfile, measure};
use rustc_hash::{FxHashMap, FxHashSet};
use serde::Serialize;

/// Contact forces `(f_n, f_t)` by pair of tags.
pub type ForceMap = FxHashMap<u64, (f64, f64)>;

/// Contact forces of a state.
pub fn contact_forces<F: Friction>(w: &World<F>) -> ForceMap {
    let g = w.grains();
    w.contacts().iter().map(|c| (pair_key(g.tag[c.i], g.tag[c.j]), (c.force.f_n, c.force.ft))).collect()
}

/// `|| a - b || / || b ||` over the union of pairs (a missing pair counts as zero force).
pub fn rel_l2_forces(a: &ForceMap, b: &ForceMap) -> f64 {
    let keys: FxHashSet<u64> = a.keys().chain(b.keys()).copied().collect();
    let (mut d, mut n) = (0.0, 0.0);
    for k in keys {
        let (x, y) = (a.get(&k).copied().unwrap_or((0.0, 0.0)), b.get(&k).copied().unwrap_or((0.0, 0.0)));
        d += (x.0 - y.0).powi(2) + (x.1 - y.1).powi(2);
        n += y.0 * y.0 + y.1 * y.1;
    }
    (d / n).sqrt()
}

/// `(a - b) * scale` over the union of pairs.
fn difference(a: &ForceMap, b: &ForceMap, scale: f64) -> ForceMap {
    let keys: FxHashSet<u64> = a.keys().chain(b.keys()).copied().collect();
    keys.into_iter()
        .map(|k| {
            let (x, y) = (a.get(&k).copied().unwrap_or((0.0, 0.0)), b.get(&k).copied().unwrap_or((0.0, 0.0)));
            (k, ((x.0 - y.0) * scale, (x.1 - y.1) * scale))
        })
        .collect()
}

/// `|| a - b || / || b ||` of two profiles.
pub fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    (d / n).sqrt()
}

/// Contacts that changed during one loaded run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ContactEvents {
    /// Contacts at the Coulomb limit at some step of the run.
    pub slid: usize,
    /// Contacts of the reference that are open at the end.
    pub opened: usize,
    /// Contacts at the end that the reference did not have.
    pub closed: usize,
    /// Steps of the run, ramps included.
    pub steps: u64,
}

/// One loaded (or loaded-then-unloaded) state with what happened on the way.
pub struct Loaded<F: Friction> {
    /// The static world at the end of the last stage.
    pub world: World<F>,
    /// Its contact forces `(f_n, f_t)` by pair of tags (force units, compression positive).
    pub forces: ForceMap,
    /// Contacts that slid, opened or closed over all stages.
    pub events: ContactEvents,
}

/// Applies the successive load sets `stages` (each ramped from the previous one, then held
/// until static) to a copy of the reference, recording the contacts that slid.
pub fn load_stages<F: Friction>(reference: &Reference<F>, stages: &[Vec<(Tag, f64)>]) -> Result<Loaded<F>, RunError> {
    let mut w = reference.world.clone();
    let mut slid: FxHashSet<u64> = FxHashSet::default();
    let mut steps = 0;
    for loads in stages {
        let mut record = |w: &World<F>| slid.extend(w.sliding_pairs());
        let tol = &reference.tolerances;
        steps += load_and_relax(&mut w, tol, reference.ramp_steps, loads, Some(&mut record))?.steps;
    }
    let forces = contact_forces(&w);
    let before = contact_forces(&reference.world);
    let opened = before.keys().filter(|k| !forces.contains_key(k)).count();
    let closed = forces.keys().filter(|k| !before.contains_key(k)).count();
    Ok(Loaded { world: w, forces, events: ContactEvents { slid: slid.len(), opened, closed, steps } })
}

/// Bottom `delta sigma_zz` of a profile set.
fn bottom_response(depths: &[DepthProfile]) -> Vec<f64> {
    let d = depths.iter().find(|d| (d.depth_over_h - 1.0).abs() < 1e-9).unwrap_or(&depths[depths.len() - 1]);
    d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(l, u)| l - u).collect()
}

/// One `F0` of the linearity test.
#[derive(Clone, Debug, Serialize)]
pub struct LinearityRow {
    /// Overload `F0` in mean grain weights `<m> g`.
    pub f0_weights: f64,
    /// Relative L2 difference of `delta sigma_zz(bottom) / F0` to the smallest `F0`'s.
    pub bottom_rel_l2: f64,
    /// Relative L2 difference of the contact-force changes divided by `F0`.
    pub forces_rel_l2: f64,
    /// Contacts that slid, opened or closed during the loaded run.
    pub events: ContactEvents,
    /// `x/h` grid and `h delta sigma_zz / F0` at the bottom (for the figure).
    pub x_over_h: Vec<f64>,
    /// Bottom response `h delta sigma_zz / F0` on the `x_over_h` grid, x from the overload point.
    pub bottom_response: Vec<f64>,
}

/// Linearity on point `tag`: responses at every `f0s` (force units, ascending; `weight`
/// converts to mean grain weights), compared after division by `F0` with the first one's.
/// The loaded runs are independent and run in parallel.
pub fn linearity<F: Friction>(
    reference: &Reference<F>,
    tag: Tag,
    f0s: &[f64],
    weight: f64,
    window_over_z: f64,
) -> Result<Vec<LinearityRow>, RunError> {
    let g = reference.world.grains();
    let x0 = g.x[g.row_of[tag as usize] as usize];
    let h = reference.frame.geometry.h;
    let before = contact_forces(&reference.world);
    use rayon::prelude::*;
    let runs = f0s
        .par_iter()
        .map(|&f0| {
            let l = load_stages(reference, &[vec![(tag, f0)]])?;
            let prof = measure(&reference.frame, l.world.grains(), &l.world.contacts(), &[tag], x0, f0, window_over_z);
            let bottom: Vec<f64> = bottom_response(&prof).iter().map(|v| v * h / f0).collect();
            let grid: Vec<f64> = prof[0].grid.iter().map(|&k| k as f64 * crate::stress::profiles::DX_OVER_H).collect();
            Ok((f0, bottom, difference(&l.forces, &before, 1.0 / f0), l.events, grid))
        })
        .collect::<Result<Vec<_>, RunError>>()?;
    let (_, base_bottom, base_forces, _, _) = &runs[0];
    let rows = runs
        .iter()
        .map(|(f0, bottom, dforces, events, grid)| LinearityRow {
            f0_weights: f0 / weight,
            bottom_rel_l2: rel_l2(bottom, base_bottom),
            forces_rel_l2: rel_l2_forces(dforces, base_forces),
            events: *events,
            x_over_h: grid.clone(),
            bottom_response: bottom.clone(),
        })
        .collect();
    Ok(rows)
}

/// Reversibility and additivity numbers.
#[derive(Clone, Debug, Serialize)]
pub struct Reversibility {
    /// Overload `F0` in mean grain weights `<m> g`.
    pub f0_weights: f64,
    /// `|| f_after - f_before || / || f_before ||` over all contacts.
    pub forces_rel_to_original: f64,
    /// `|| f_after - f_before || / || f_loaded - f_before ||`: what is left of the response.
    pub forces_rel_to_response: f64,
    /// Bottom profile after unloading against the response: `|| s_after - s_before || / || ds ||`.
    pub bottom_rel_to_response: f64,
    /// Contacts that slid, opened or closed while loading.
    pub load: ContactEvents,
    /// Contacts that slid, opened or closed over loading and unloading, against the reference.
    pub load_and_unload: ContactEvents,
}

/// Load `F0` on `tag`, then unload it (ramped back to zero) and compare with the original.
pub fn reversibility<F: Friction>(
    reference: &Reference<F>,
    tag: Tag,
    f0: f64,
    weight: f64,
    window_over_z: f64,
) -> Result<Reversibility, RunError> {
    let before = contact_forces(&reference.world);
    let loaded = load_stages(reference, &[vec![(tag, f0)]])?;
    let back = load_stages(reference, &[vec![(tag, f0)], vec![(tag, 0.0)]])?;
    let g = reference.world.grains();
    let x0 = g.x[g.row_of[tag as usize] as usize];
    let prof_l =
        measure(&reference.frame, loaded.world.grains(), &loaded.world.contacts(), &[tag], x0, f0, window_over_z);
    let prof_b = measure(&reference.frame, back.world.grains(), &back.world.contacts(), &[tag], x0, f0, window_over_z);
    let residual = difference(&back.forces, &before, 1.0);
    let response = difference(&loaded.forces, &before, 1.0);
    Ok(Reversibility {
        f0_weights: f0 / weight,
        forces_rel_to_original: rel_l2_forces(&back.forces, &before),
        forces_rel_to_response: norm(&residual) / norm(&response),
        bottom_rel_to_response: {
            let after = bottom_response(&prof_b);
            let resp = bottom_response(&prof_l);
            (after.iter().map(|v| v * v).sum::<f64>() / resp.iter().map(|v| v * v).sum::<f64>()).sqrt()
        },
        load: loaded.events,
        load_and_unload: back.events,
    })
}

/// `|| m || = sqrt(sum f_n^2 + f_t^2)`.
fn norm(m: &ForceMap) -> f64 {
    m.values().map(|f| f.0 * f.0 + f.1 * f.1).sum::<f64>().sqrt()
}

/// Additivity numbers.
#[derive(Clone, Debug, Serialize)]
pub struct Additivity {
    /// Tags of the two overloaded surface grains.
    pub tags: (Tag, Tag),
    /// Overload `F0` on each grain, in mean grain weights `<m> g`.
    pub f0_weights: f64,
    /// `|| d_both - (d_1 + d_2) || / || d_1 + d_2 ||` of the bottom `delta sigma_zz`.
    pub bottom_rel_l2: f64,
    /// The same for the contact-force changes.
    pub forces_rel_l2: f64,
    /// Contacts that slid, opened or closed under the two simultaneous overloads.
    pub events_both: ContactEvents,
}

/// Two simultaneous overloads against the sum of the single ones.
pub fn additivity<F: Friction>(
    reference: &Reference<F>,
    tags: (Tag, Tag),
    f0: f64,
    weight: f64,
    window_over_z: f64,
) -> Result<Additivity, RunError> {
    let before = contact_forces(&reference.world);
    let one = load_stages(reference, &[vec![(tags.0, f0)]])?;
    let two = load_stages(reference, &[vec![(tags.1, f0)]])?;
    let both = load_stages(reference, &[vec![(tags.0, f0), (tags.1, f0)]])?;
    let all = [tags.0, tags.1];
    let bottom = |w: &World<F>, total: f64| {
        bottom_response(&measure(&reference.frame, w.grains(), &w.contacts(), &all, 0.0, total, window_over_z))
    };
    let (b1, b2, b12) = (bottom(&one.world, f0), bottom(&two.world, f0), bottom(&both.world, 2.0 * f0));
    let sum: Vec<f64> = b1.iter().zip(&b2).map(|(a, b)| a + b).collect();
    let d1 = difference(&one.forces, &before, 1.0);
    let d2 = difference(&two.forces, &before, 1.0);
    let d12 = difference(&both.forces, &before, 1.0);
    let keys: FxHashSet<u64> = d1.keys().chain(d2.keys()).copied().collect();
    let dsum: ForceMap = keys
        .into_iter()
        .map(|k| {
            let (a, b) = (d1.get(&k).copied().unwrap_or((0.0, 0.0)), d2.get(&k).copied().unwrap_or((0.0, 0.0)));
            (k, (a.0 + b.0, a.1 + b.1))
        })
        .collect();
    Ok(Additivity {
        tags,
        f0_weights: f0 / weight,
        bottom_rel_l2: rel_l2(&b12, &sum),
        forces_rel_l2: rel_l2_forces(&d12, &dsum),
        events_both: both.events,
    })
}

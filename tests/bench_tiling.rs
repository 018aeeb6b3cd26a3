//! The tiled bench layers (`granresp bench --sizes 25600,102400`): copies of a deposited
//! static layer side by side in x are one static layer of the summed width, with every
//! contact, tangential history and residual force of the original, copy by copy.

mod common;

use granresp::bench::layers::{layer_label, layer_recipe, tiled};
use granresp::engine::{Frictional, World, pair_key};

/// Grain forces `[fx, fy, torque]` by tag.
fn forces_by_tag(w: &World<Frictional>) -> Vec<[f64; 3]> {
    let g = w.grains();
    g.row_of.iter().map(|&r| [g.fx[r as usize], g.fy[r as usize], g.torque[r as usize]]).collect()
}

#[test]
fn tiled_layer_repeats_contacts_histories_and_residual_forces() {
    let (_, w) = common::deposited("paper-100", 1);
    let copies = 4;
    let n = w.grains().len();
    let mut original = w.clone();
    original.evaluate_forces();
    let t = tiled(&w, copies).unwrap();

    assert_eq!(t.grains().len(), copies * n);
    assert_eq!(t.width(), copies as f64 * w.width());
    let (c0, ct) = (original.contacts(), t.contacts());
    assert!(c0.len() > n, "a dense layer: {} contacts for {n} grains", c0.len());
    assert_eq!(ct.len(), copies * c0.len(), "every contact once per copy");

    // Largest contact force: the scale of the round-off from the shifted x (x + kW rounds
    // differently from x, so the overlaps differ in the last bits: about ulp(4W) / delta).
    let f_max = c0.iter().map(|c| c.force.f_n.abs().max(c.force.ft.abs())).fold(0.0, f64::max);
    let tol = 1e-9 * f_max;
    let (f0, ft) = (forces_by_tag(&original), forces_by_tag(&t));
    for (tag, f) in ft.iter().enumerate() {
        let o = f0[tag % n];
        for c in 0..3 {
            assert!((f[c] - o[c]).abs() <= tol, "grain {tag} component {c}: {} against {} (tol {tol:e})", f[c], o[c]);
        }
    }

    // The tangential histories: the original's, once per copy, under the copy's tags.
    let h0 = original.histories();
    let ht = t.histories();
    assert!(h0.iter().any(|h| h.1 != 0.0), "the deposited layer carries tangential histories");
    assert_eq!(ht.len(), copies * h0.len());
    let by_key: std::collections::HashMap<u64, f64> = h0.iter().map(|h| (h.0, h.1)).collect();
    let s_max = h0.iter().map(|h| h.1.abs()).fold(0.0, f64::max);
    for (key, s, _) in ht {
        let (a, b) = ((key >> 32) as usize % n, (key & 0xffff_ffff) as usize % n);
        let s0 = by_key[&pair_key(a as u32, b as u32)];
        assert!((s - s0).abs() <= 1e-9 * s_max, "pair {a}-{b}: s {s} against {s0}");
    }
}

#[test]
fn tiled_sizes_are_named_after_their_base() {
    assert_eq!(layer_recipe(25_600), (6400, 4));
    assert_eq!(layer_recipe(102_400), (6400, 16));
    assert_eq!(layer_recipe(1600), (1600, 1));
    assert_eq!(layer_label(25_600), "paper-6400x4");
    assert_eq!(layer_label(6400), "paper-6400");
}

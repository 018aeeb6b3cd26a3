//! The paper's validity tests on a paper-100 layer (SPEC section 5), with bounds measured
//! here and explained: the response of this model is linear only as long as no contact
//! slides, and contacts near the Coulomb limit slide already at a fraction of a grain weight.

mod common;

use granresp::response::surface::overload_points;
use granresp::response::validity::{additivity, linearity, load_stages, reversibility};
use granresp::scene::Scene;

fn reference() -> (granresp::response::overload::Reference<granresp::engine::Frictional>, Scene, Vec<u32>) {
    let (r, scene, _) = common::paper_reference("paper-100", 1, 0.05, &[1.0]);
    let pts = overload_points(r.world.grains(), scene.width(), 6.0);
    (r, scene, pts)
}

/// Linearity: far below the first slip the response is linear to the equilibrium tolerance;
/// at the paper's 2.5 and 5 weights it is not, because contacts slide.
/// Measured on the first point (tag 81): F0 = 0.05 vs 0.1 weights, no contact slides,
/// bottom responses / F0 differ by 1.9e-3 (each run is static only to 1e-3 of F0 in its
/// bottom force, the response criteria); F0 = 2.5 vs 5 weights: 1 and 9 contacts slide and
/// the bottom responses / F0 differ by 9.9e-2 (the paper calls its difference "reasonably
/// small" and blames "small slips").
/// Bounds: 1e-2 without slip (a few times the equilibrium tolerance), and in (1e-2, 0.3) with
/// slips, which also asserts that the difference is real and comes with slips.
#[test]
fn linearity_holds_until_contacts_slide() {
    let (r, scene, pts) = reference();
    let w = scene.mean_weight();
    let small = linearity(&r, pts[0], &[0.05 * w, 0.1 * w], w, 0.77).unwrap();
    assert_eq!(small[1].events.slid, 0, "no contact slides at 0.1 weights");
    assert!(small[1].bottom_rel_l2 < 1e-2, "small loads: {}", small[1].bottom_rel_l2);
    let paper = linearity(&r, pts[0], &[2.5 * w, 5.0 * w], w, 0.77).unwrap();
    eprintln!(
        "0.05 vs 0.1: {:.3e}; 2.5 vs 5: {:.3e} (slid {} / {})",
        small[1].bottom_rel_l2, paper[1].bottom_rel_l2, paper[0].events.slid, paper[1].events.slid
    );
    assert!(paper[1].events.slid > 0);
    assert!(paper[1].bottom_rel_l2 > 1e-2 && paper[1].bottom_rel_l2 < 0.3, "2.5 vs 5: {}", paper[1].bottom_rel_l2);
}

/// Reversibility: load, unload. At 0.1 weights no contact slides and the contact forces come
/// back to 1.3e-3 of the response (measured): the noise of two relaxations, each static to
/// 1e-3 of F0 in its bottom force. At 5 weights 11 contacts slide on the way and do not slide
/// back: the forces come back to 3.7e-2 of the original forces, 20% of the response
/// (measured). Bounds: 5e-3 of the response without slip; 5e-2 of the original forces, and
/// more than 1e-2 of the response (the irreversibility is real), with slips.
#[test]
fn reversibility_without_and_with_slips() {
    let (r, scene, pts) = reference();
    let w = scene.mean_weight();
    let tiny = reversibility(&r, pts[0], 0.1 * w, w, 0.77).unwrap();
    let paper = reversibility(&r, pts[0], 5.0 * w, w, 0.77).unwrap();
    eprintln!("{tiny:?}\n{paper:?}");
    assert_eq!(tiny.load_and_unload.slid, 0);
    assert!(tiny.forces_rel_to_response < 5e-3, "{}", tiny.forces_rel_to_response);
    assert!(paper.load_and_unload.slid > 0);
    assert!(paper.forces_rel_to_original < 5e-2, "{}", paper.forces_rel_to_original);
    assert!(paper.forces_rel_to_response > 1e-2, "{}", paper.forces_rel_to_response);
}

/// Additivity: two overloads half a width apart against the sum of the single responses.
/// At 0.1 weights each at most one contact slides (measured on the layer settled at up to
/// 4 dt, the default since session 10: one; on the layer of MD to rest of the same seed,
/// none) and the difference is the equilibrium noise, measured 2.2e-3 (bottom) and
/// 5.2e-3 (forces) (bound 1e-2). At 5 weights each (measured): 21 contacts slide, 3 open,
/// 2 close; the bottom response is 2.7e-2 from the sum, the contact forces 9.2e-2 (the slips
/// concentrate where the two responses overlap; on the layer of MD to rest 22, 3, 2, 1.9e-2
/// and 0.12). Bounds at 5 weights: 5e-2 (bottom), 0.25 (forces).
#[test]
fn two_overloads_add_up() {
    let (r, scene, pts) = reference();
    let w = scene.mean_weight();
    let pair = (pts[0], pts[pts.len() / 2]);
    let tiny = additivity(&r, pair, 0.1 * w, w, 0.77).unwrap();
    let paper = additivity(&r, pair, 5.0 * w, w, 0.77).unwrap();
    eprintln!("{tiny:?}\n{paper:?}");
    assert!(tiny.events_both.slid <= 1, "{tiny:?}");
    assert!(tiny.bottom_rel_l2 < 1e-2 && tiny.forces_rel_l2 < 1e-2, "{tiny:?}");
    assert!(paper.bottom_rel_l2 < 5e-2, "{}", paper.bottom_rel_l2);
    assert!(paper.forces_rel_l2 < 0.25, "{}", paper.forces_rel_l2);
}

/// Null test: ramping a zero load and relaxing again changes no contact force beyond the
/// equilibrium tolerance (a response measured against a drifting reference would be wrong).
#[test]
fn a_zero_load_changes_nothing() {
    let (r, _, pts) = reference();
    let null = load_stages(&r, &[vec![(pts[0], 0.0)]]).unwrap();
    let before = granresp::response::validity::contact_forces(&r.world);
    let d = granresp::response::validity::rel_l2_forces(&null.forces, &before);
    assert!(d < 1e-5, "{d:e}");
    assert_eq!(null.events.slid, 0);
}

//! The static solve that finishes a relaxation (`granresp::statics`): it must land where the
//! damped dynamics comes to rest, checked against a hand-solved equilibrium and against MD run
//! to rest from the same state.

mod common;

use granresp::engine::{AnyWorld, Frictional, GrainRecord, World, pair_key};
use granresp::protocol::statics::{Refusal, Slips, solve_static};
use granresp::protocol::{Layer, realization_rng};
use granresp::response::overload::{prepare_reference, respond_point};
use granresp::response::surface::overload_points;
use granresp::scene::Scene;
use std::collections::BTreeMap;

/// A frictionless grain of radius `r` in the V of two fixed grains at `x0 -+ a`, `y = 0`,
/// released at rest at height `y_start`, optionally above a third fixed grain of the same
/// radius whose contact begins when the grain's centre comes down to `y_c`: at rest
/// `2 kn (2r - d) (y/d) + kn max(0, y_c - y) = m g` with `d = sqrt(a^2 + y^2)` (x stays at
/// `x0` by mirror symmetry). The root is found by bisection here, independently of the engine.
/// Returns `(solve, y reached, y by hand, m g, bottom force)`.
fn rest_in_a_v(
    y_start_below_touch: f64,
    y_c_below_touch: Option<f64>,
) -> (granresp::protocol::statics::StaticSolve, f64, f64, f64, f64) {
    let (r, a, x0) = (0.5, 0.45, 5.0);
    let mut scene = Scene::default();
    scene.grains.r_min = r;
    scene.grains.r_max = r;
    scene.layer.width = 10.0;
    scene.layer.n_rows = 1;
    scene.layer.n_cols = 4;
    scene.contact.mu = 0.0;
    let (kn, mg) = (scene.contact.kn, scene.grains.density * std::f64::consts::PI * r * r * scene.gravity.g);
    let y_touch = (4.0 * r * r - a * a).sqrt();
    let y_start = y_touch - y_start_below_touch;
    let grain = |tag, x, y, fixed| GrainRecord { tag, x, y, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed };
    let mut recs = vec![grain(0, x0, y_start, false), grain(1, x0 - a, 0.0, true), grain(2, x0 + a, 0.0, true)];
    let y_c = y_c_below_touch.map(|b| y_touch - b);
    if let Some(y_c) = y_c {
        recs.push(grain(3, x0, y_c - 2.0 * r, true));
    }
    let AnyWorld::Frictionless(mut w) = Layer::from_records(&scene, 0, realization_rng(0), &recs).unwrap().world else {
        unreachable!()
    };
    let up = |y: f64| {
        let d = (a * a + y * y).sqrt();
        2.0 * kn * (2.0 * r - d) * y / d + y_c.map_or(0.0, |c| kn * (c - y).max(0.0)) - mg
    };
    let (mut lo, mut hi) = (y_touch - 0.1 * r, y_touch);
    assert!(up(lo) > 0.0 && up(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if up(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let y_eq = 0.5 * (lo + hi);
    let solve = solve_static(&mut w, 1e-12 * mg, 12, Slips::Refused).unwrap();
    let row = w.grains().row_of[0] as usize;
    assert!((w.grains().x[row] - x0).abs() < 1e-15);
    assert_eq!((w.grains().vx[row], w.grains().vy[row]), (0.0, 0.0));
    eprintln!("{solve:?}; y = {:.15} (hand {y_eq:.15})", w.grains().y[row]);
    (solve, w.grains().y[row], y_eq, mg, w.bottom_force())
}

#[test]
fn a_frictionless_grain_in_a_v_rests_at_the_hand_solved_height() {
    // Released 1% of a radius too deep: the contacts carry ~10x the weight.
    let (solve, y, y_eq, mg, bottom) = rest_in_a_v(0.005, None);
    assert!(solve.residual_before > 5.0 * mg && solve.residual_after <= 1e-12 * mg);
    assert!((y - y_eq).abs() < 1e-13, "y {y} vs {y_eq}");
    assert!((bottom / mg - 1.0).abs() < 1e-11);
    assert_eq!(solve.contact_changes, 0);
}

/// Released just touching the V (overlap 1e-4 < the 4.9e-4 of rest): on its way down the grain
/// meets a third grain, 3e-4 below, that the two-contact rest state would overlap; the solve
/// takes the new contact in and lands on the three-contact rest state.
#[test]
fn a_contact_that_forms_on_the_way_to_rest_is_taken_in() {
    let (solve, y, y_eq, mg, bottom) = rest_in_a_v(1e-4, Some(3e-4));
    assert!(solve.contact_changes >= 1, "the third contact must form");
    assert!((y - y_eq).abs() < 1e-13, "y {y} vs {y_eq}");
    assert!((bottom / mg - 1.0).abs() < 1e-11);
}

/// A paper-100 layer, deposited by MD.
fn deposited() -> (Scene, World<Frictional>) {
    common::deposited("paper-100", 3)
}

/// Contact force vectors on grain `i` by tag pair.
fn forces(w: &World<Frictional>) -> BTreeMap<u64, (f64, f64)> {
    let g = w.grains();
    w.contacts()
        .iter()
        .map(|c| {
            let f = &c.force;
            let (tx, ty) = (-f.ny, f.nx);
            let sign = if g.tag[c.i] < g.tag[c.j] { 1.0 } else { -1.0 };
            (pair_key(g.tag[c.i], g.tag[c.j]), (sign * (f.f_n * f.nx + f.ft * tx), sign * (f.f_n * f.ny + f.ft * ty)))
        })
        .collect()
}

/// Positions by tag.
fn positions(w: &World<Frictional>) -> Vec<(f64, f64)> {
    let g = w.grains();
    (0..g.len()).map(|t| g.row_of[t] as usize).map(|k| (g.x[k], g.y[k])).collect()
}

/// A loaded paper-100 layer that has stopped slipping, forked: one copy is brought to rest by
/// MD (no slip and no contact change on the way, checked at every step), the other by the
/// static solve. Their end states agree to 1e-4 of what MD still moved and changed after the
/// fork (positions and contact-force vectors).
#[test]
fn the_static_solve_lands_where_md_comes_to_rest() {
    let (scene, reference) = deposited();
    let tag = overload_points(reference.grains(), scene.width(), 6.0)[1];
    let f0 = 5.0 * scene.mean_weight();
    let mut w = reference.clone();
    for s in 1..=10_000u32 {
        w.set_vertical_load(tag, f0 * s as f64 / 10_000.0);
        w.step();
    }
    // Past the slips of the ramp (they go on for ~15,000 steps): on until no contact has
    // slid at 50 consecutive tests, 100 steps apart.
    let (mut quiet, mut tests) = (0, 0);
    while quiet < 50 {
        w.run(100);
        quiet = if w.last_counts().sliding == 0 { quiet + 1 } else { 0 };
        tests += 1;
        assert!(tests < 2000, "the loaded layer still slips");
    }
    let (mut md, mut solved) = (w.clone(), w.clone());
    let unit = scene.mean_weight() * scene.mean_diameter();
    let touching = md.last_counts().touching;
    let g = md.grains();
    let weight: f64 = (0..g.len()).filter(|&k| !g.is_fixed(k)).map(|k| md.dynamics().gravity / g.inv_mass[k]).sum();
    // At rest: the bottom carries weight + F0 to 1e-13, and the kinetic energy is at its
    // round-off floor (~3e-25 <m>g<D> per grain here).
    let at_rest = |w: &World<Frictional>| {
        let (bx, by) = w.bottom_force_vector();
        w.kinetic_energy() / 100.0 / unit < 1e-23 && bx.hypot(by - weight - f0) < 1e-13 * (weight + f0)
    };
    let mut steps = 0u64;
    while !at_rest(&md) {
        md.step();
        assert!(
            md.last_counts().sliding == 0 && md.last_counts().touching == touching,
            "MD slipped or changed contacts"
        );
        steps += 1;
        assert!(steps < 3_000_000, "MD does not come to rest");
    }
    // Positions near x = 40 quantize the overlaps to ~1e-14, the forces to ~1e-11.
    let solve = solve_static(&mut solved, 1e-10 * scene.mean_weight(), 8, Slips::Refused).unwrap();
    let (p0, p_md, p_st) = (positions(&w), positions(&md), positions(&solved));
    let wrap = |d: f64| d - scene.width() * (d / scene.width()).round();
    let mut moved: f64 = 0.0;
    let mut miss: f64 = 0.0;
    for ((a, b), c) in p0.iter().zip(&p_md).zip(&p_st) {
        moved = moved.max(wrap(b.0 - a.0).hypot(b.1 - a.1));
        miss = miss.max(wrap(c.0 - b.0).hypot(c.1 - b.1));
    }
    let (f_ref, f_md, f_st) = (forces(&w), forces(&md), forces(&solved));
    assert_eq!(f_md.keys().collect::<Vec<_>>(), f_st.keys().collect::<Vec<_>>(), "same contacts");
    let zero = (0.0, 0.0);
    let (mut changed, mut force_miss): (f64, f64) = (0.0, 0.0);
    for (k, b) in &f_md {
        let a = f_ref.get(k).unwrap_or(&zero);
        let c = f_st[k];
        changed = changed.max((b.0 - a.0).hypot(b.1 - a.1));
        force_miss = force_miss.max((c.0 - b.0).hypot(c.1 - b.1));
    }
    eprintln!(
        "MD to rest: {steps} steps; static solve {solve:?}; largest displacement {moved:.3e}, miss {miss:.3e}; \
         largest force change {changed:.3e}, miss {force_miss:.3e} (both since the fork)"
    );
    assert!(miss < 1e-4 * moved, "positions differ by {miss:e} (displacements {moved:e})");
    assert!(force_miss < 1e-4 * changed, "forces differ by {force_miss:e} (changes {changed:e})");
}

/// A layer still in flight (no contacts) cannot be solved: refused, world untouched.
#[test]
fn a_layer_in_flight_is_refused_and_left_unchanged() {
    let scene = Scene::preset("paper-100").unwrap();
    let AnyWorld::Frictional(mut w) = Layer::prepare(&scene, 3).unwrap().world else { unreachable!() };
    w.run(50);
    let before = (w.grains().x.clone(), w.grains().vy.clone(), w.histories(), w.step_count());
    let err = solve_static(&mut w, 1e-9, 8, Slips::Refused).unwrap_err();
    assert!(matches!(err, Refusal::Unheld(n) if n > 0), "{err}");
    assert_eq!(before, (w.grains().x.clone(), w.grains().vy.clone(), w.histories(), w.step_count()));
}

/// The response of `respond_point` with the static solve (the default, and the solve that
/// lets creeping contacts finish their slip) against MD to rest on the same reference: bottom
/// profiles within 1e-3 (relative L2), in fewer steps, every end state passing the five criteria.
#[test]
fn responses_with_and_without_the_static_solve_agree() {
    let (scene, w) = deposited();
    let setup = common::paper_setup(&scene, 5.0, &[1.0]);
    let reference = prepare_reference(w, &scene, &setup).unwrap();
    assert!(reference.tolerances.equilibrium.static_solve_quiet_tests > 0, "the static solve is the default");
    let mut md_reference = reference.clone();
    md_reference.tolerances.equilibrium.static_solve_quiet_tests = 0;
    let mut creep_reference = reference.clone();
    creep_reference.tolerances.equilibrium.static_solve_creep = true;
    for (fast_reference, tag) in [&reference, &creep_reference].into_iter().flat_map(|r| {
        overload_points(reference.world.grains(), scene.width(), 6.0).into_iter().take(3).map(move |t| (r, t))
    }) {
        let (fast, _) = respond_point(fast_reference, &setup, tag).unwrap();
        let (md, _) = respond_point(&md_reference, &setup, tag).unwrap();
        assert!(md.static_solve.is_none());
        let response = |p: &granresp::response::overload::PointResponse| -> Vec<f64> {
            let d = &p.depths[0];
            d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(a, b)| a - b).collect()
        };
        let (a, b) = (response(&fast), response(&md));
        let diff = a.iter().zip(&b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
        let norm = b.iter().map(|y| y * y).sum::<f64>().sqrt();
        eprintln!(
            "point {tag}: {} steps (static solve {:?}) vs {} MD steps; relative L2 difference {:.2e}",
            fast.steps,
            fast.static_solve,
            md.steps,
            diff / norm
        );
        if let Some(s) = fast.static_solve {
            assert!(fast.steps < md.steps, "the static solve must save steps");
            assert!(s.iterations >= 1);
        }
        // The creep rule finishes slips on the iterates' path, not MD's (statics module docs):
        // measured 1.7e-3 on point 80 here, against the old rule's 1.2e-4.
        let bound = if fast_reference.tolerances.equilibrium.static_solve_creep { 3e-3 } else { 1e-3 };
        assert!(diff < bound * norm, "responses differ by {:.2e}", diff / norm);
        assert!(fast.criteria.all_hold && md.criteria.all_hold);
    }
}

/// A frictionless triangular crystal of equal disks (radius 1/2), spacing 0.999 so that
/// every neighbour pair overlaps by 1e-3, on a fixed bottom line of the same spacing, 2400
/// columns wide (W = 2398, eleven times `paper-6400`'s 213) and three rows deep, released at
/// rest. At this width a contact force is only known to `kn eps W ~ 5e-10`, so a tolerance
/// of 1e-3 of the round-off floor (what a response's `1e-3 bottom_force_tol weight / N`
/// becomes on ever wider layers) cannot be met: the solve must stop at the floor and succeed,
/// with the bottom carrying the weight (summed here from the records) to the floor's size.
#[test]
fn a_layer_wider_than_round_off_allows_is_solved_to_the_round_off_floor() {
    use granresp::engine::Frictionless;
    use granresp::protocol::statics::{ROUNDOFF_CONTACTS, roundoff_floor};
    let (r, s, cols, rows) = (0.5, 0.999, 2400usize, 3usize);
    let width = cols as f64 * s;
    let mut scene = Scene::default();
    (scene.grains.r_min, scene.grains.r_max, scene.contact.mu) = (r, r, 0.0);
    (scene.layer.width, scene.layer.n_rows, scene.layer.n_cols) = (width, rows, cols);
    let grain =
        |tag, x: f64, y, fixed| GrainRecord { tag, x: x.rem_euclid(width), y, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed };
    let mut recs = Vec::new();
    for k in 0..rows {
        let shift = if k % 2 == 0 { 0.5 * s } else { 0.0 };
        for c in 0..cols {
            let y = (k + 1) as f64 * s * 3f64.sqrt() / 2.0;
            recs.push(grain(recs.len() as u32, (c as f64 + 0.5) * s + shift, y, false));
        }
    }
    for c in 0..cols {
        recs.push(grain(recs.len() as u32, (c as f64 + 0.5) * s, 0.0, true));
    }
    let AnyWorld::Frictionless(mut w): AnyWorld =
        Layer::from_records(&scene, 0, realization_rng(0), &recs).unwrap().world
    else {
        unreachable!("mu = 0")
    };
    let _: &World<Frictionless> = &w;
    let floor = roundoff_floor(&w);
    // The floor from the coordinates' largest magnitude (x just below W).
    let by_hand = ROUNDOFF_CONTACTS * scene.contact.kn * f64::EPSILON * width;
    assert!(floor <= by_hand && floor > 0.999 * by_hand, "floor {floor:e}, by hand {by_hand:e}");
    let mg = scene.grains.density * std::f64::consts::PI * r * r * scene.gravity.g;
    let asked = 1e-3 * floor;
    let solve = solve_static(&mut w, asked, 12, Slips::Refused).unwrap_or_else(|e| panic!("refused: {e}"));
    eprintln!("floor {floor:e} ({:e} m g); {solve:?}", floor / mg);
    assert!(solve.residual_before > 0.1 * mg, "the released crystal is far from rest");
    assert!(solve.residual_after <= floor, "the solve stops at the floor");
    assert!(solve.residual_after > asked, "the tolerance asked is below round-off: the floor was used");
    let weight = (rows * cols) as f64 * mg;
    let (bx, by) = w.bottom_force_vector();
    assert!(bx.hypot(by - weight) < (rows * cols) as f64 * floor, "bottom ({bx:e}, {by}) against weight {weight}");
}

/// A frictional grain (radius 1/2) squeezed between two fixed grains at `x0 -+ (1 - delta)`,
/// level with it, resting on a third fixed grain just touching it from below, released at
/// rest with no tangential history. Returns the world and `(mu kn delta, m g)`.
fn squeezed_grain(delta: f64) -> (World<Frictional>, f64, f64) {
    let (r, x0, y0) = (0.5, 5.0, 3.0);
    let mut scene = Scene::default();
    (scene.grains.r_min, scene.grains.r_max) = (r, r);
    (scene.layer.width, scene.layer.n_rows, scene.layer.n_cols) = (10.0, 1, 4);
    let grain = |tag, x, y, fixed| GrainRecord { tag, x, y, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed };
    let a = 2.0 * r - delta;
    let recs = [
        grain(0, x0, y0, false),
        grain(1, x0 - a, y0, true),
        grain(2, x0 + a, y0, true),
        grain(3, x0, y0 - 2.0 * r + 1e-9, true),
    ];
    let AnyWorld::Frictional(w) = Layer::from_records(&scene, 0, realization_rng(0), &recs).unwrap().world else {
        unreachable!("mu > 0")
    };
    let mg = scene.grains.density * std::f64::consts::PI * r * r * scene.gravity.g;
    (w, scene.contact.mu * scene.contact.kn * delta, mg)
}

/// By statics the two side contacts must carry the weight less the bottom contact's share, and
/// by symmetry equally: when `mu kn delta < m g / 2` (here 0.05 against 0.39) they can only
/// hold at the Coulomb limit while the grain settles onto the bottom grain. The state the
/// iterates reach is held by two contacts at the limit: both rules refuse it (the old one at
/// the first iterate; the creep rule because the iterates, whose elastic tangent resists
/// the slip the return mapping grants, do not converge in the iterations allowed, or end at
/// the limit) and leave the world unchanged.
#[test]
fn a_state_held_by_contacts_at_the_coulomb_limit_is_refused() {
    let (mut w, limit, mg) = squeezed_grain(1e-4);
    assert!(limit < 0.5 * mg);
    let before = (w.grains().y.clone(), w.histories());
    for slips in [Slips::Finish, Slips::Refused] {
        let err = solve_static(&mut w, 1e-10 * mg, 12, slips).unwrap_err();
        eprintln!("{slips:?}: {err}");
        assert!(matches!(err, Refusal::Slides(2) | Refusal::NotConverged { .. }), "{slips:?}: {err}");
        assert_eq!(before, (w.grains().y.clone(), w.histories()));
    }
}

/// With `mu kn delta` above `m g / 2` (0.5 against 0.39) the elastic rest state carries `m g`
/// on three contacts inside the cone: both rules land on the same bits.
#[test]
fn a_state_inside_the_cone_is_solved_by_both_rules_alike() {
    let (w, limit, mg) = squeezed_grain(1e-3);
    assert!(limit > 0.5 * mg);
    let solved = |slips| {
        let mut v = w.clone();
        solve_static(&mut v, 1e-10 * mg, 12, slips).unwrap();
        (v.grains().y.clone(), v.histories(), v.bottom_force())
    };
    let (a, b) = (solved(Slips::Finish), solved(Slips::Refused));
    assert_eq!(a, b);
    assert!((a.2 / mg - 1.0).abs() < 1e-9, "bottom {} against m g {mg}", a.2);
}

//! Rain-like deposition of the paper's smallest layers (SPEC section 4): all five criteria
//! hold at the end, checked here from the raw state, not from the criteria report.

use granresp::engine::AnyWorld;
use granresp::io::checkpoint;
use granresp::protocol::layer::Layer;
use granresp::protocol::{Tolerances, run_to_equilibrium};
use granresp::scene::Scene;
use granresp::with_world;
use std::f64::consts::PI;

fn deposit(preset: &str, seed: u64, threads: usize) -> Layer {
    deposit_scene(&Scene::preset(preset).unwrap(), seed, threads)
}

fn deposit_scene(scene: &Scene, seed: u64, threads: usize) -> Layer {
    let mut layer = Layer::prepare(scene, seed).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        with_world!(&mut layer.world, w => run_to_equilibrium(w, &Tolerances::deposition(scene), 0.0, &mut |_| {}).unwrap());
    });
    layer
}

/// The layers of `scene` and of the reference protocol `md` for `seed` (one thread), both
/// checked static ([`check_static`]) and the first one balanced grain by grain
/// ([`check_balanced`]).
fn deposit_checked_pair(scene: &Scene, md: &Scene, seed: u64) -> (Layer, Layer) {
    let (a, b) = (deposit_scene(scene, seed, 1), deposit_scene(md, seed, 1));
    check_static(&a);
    check_balanced(&a);
    check_static(&b);
    (a, b)
}

/// Checks the static layer against numbers computed here from the grains and contacts:
/// total weight `sum rho pi r^2 g`, contact counts, Coulomb inequality, kinetic energy.
fn check_static(layer: &Layer) {
    let scene = &layer.scene;
    let AnyWorld::Frictional(w) = &layer.world else { panic!("paper presets are frictional") };
    let g = &w.grains();
    let weight: f64 = (0..g.len())
        .filter(|&k| !g.is_fixed(k))
        .map(|k| scene.grains.density * PI * g.r[k] * g.r[k] * scene.gravity.g)
        .sum();
    let bottom = w.bottom_force();
    let rel = (bottom - weight).abs() / weight;
    assert!(rel <= scene.equilibrium.bottom_force_tol, "bottom force {bottom} vs weight {weight}: {rel:e}");
    let contacts = w.contacts();
    let mut count = vec![0; g.len()];
    for c in &contacts {
        count[c.i] += 1;
        count[c.j] += 1;
        assert!(c.force.f_n > 0.0, "a listed contact carries no compression");
        assert!(c.force.ft.abs() < scene.contact.mu * c.force.f_n, "a contact is at the Coulomb limit");
    }
    for k in (0..g.len()).filter(|&k| !g.is_fixed(k)) {
        assert!(count[k] >= 2, "grain {} has {} contacts", g.tag[k], count[k]);
    }
    let mean_weight_d = scene.mean_weight() * scene.mean_diameter();
    let n_mobile = scene.n_mobile() as f64;
    let ke: f64 = (0..g.len())
        .filter(|&k| !g.is_fixed(k))
        .map(|k| {
            let m = scene.grains.density * PI * g.r[k] * g.r[k];
            0.5 * m * (g.vx[k].powi(2) + g.vy[k].powi(2)) + 0.25 * m * g.r[k] * g.r[k] * g.omega[k].powi(2)
        })
        .sum();
    assert!(ke / n_mobile / mean_weight_d <= scene.equilibrium.kinetic_energy_tol);
}

#[test]
fn paper_100_deposits_static_and_identically_on_one_and_two_threads() {
    let one = deposit("paper-100", 3, 1);
    check_static(&one);
    let two = deposit("paper-100", 3, 2);
    assert_eq!(checkpoint::to_bytes(&one), checkpoint::to_bytes(&two));
}

#[test]
fn paper_400_deposits_static() {
    check_static(&deposit("paper-400", 1, 2));
}

#[test]
fn different_seeds_give_different_layers() {
    let a = deposit("paper-100", 1, 1);
    let b = deposit("paper-100", 2, 1);
    assert_ne!(checkpoint::to_bytes(&a), checkpoint::to_bytes(&b));
}

/// A layer too soft for its weight (kn = 10: the bottom overlaps reach several radii) stops
/// with a blow-up message naming the likely cause, not a panic.
#[test]
fn too_soft_a_layer_stops_with_a_blow_up_message() {
    let mut scene = Scene::preset("paper-100").unwrap();
    scene.contact.kn = 10.0;
    scene.contact.kt = 7.5;
    let mut layer = Layer::prepare(&scene, 1).unwrap();
    let err = layer.deposit(&mut |_| {}).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("blew up") && msg.contains("overlap") && msg.contains("likely cause"), "{msg}");
}

/// Net force on every mobile grain, summed here from the contact forces and the weight: at
/// most criterion 3's tolerance on the whole weight shared among the grains,
/// `bottom_force_tol W / N` (a layer whose every grain balances to that carries its weight
/// to the bottom within criterion 3).
fn check_balanced(layer: &Layer) {
    let scene = &layer.scene;
    let AnyWorld::Frictional(w) = &layer.world else { panic!("paper presets are frictional") };
    let g = w.grains();
    let mut net: Vec<(f64, f64)> =
        (0..g.len()).map(|k| (0.0, -scene.grains.density * PI * g.r[k] * g.r[k] * scene.gravity.g)).collect();
    for c in w.contacts() {
        let f = &c.force;
        let (fx, fy) = (f.f_n * f.nx - f.ft * f.ny, f.f_n * f.ny + f.ft * f.nx);
        (net[c.i].0, net[c.i].1) = (net[c.i].0 + fx, net[c.i].1 + fy);
        (net[c.j].0, net[c.j].1) = (net[c.j].0 - fx, net[c.j].1 - fy);
    }
    let n = scene.n_mobile() as f64;
    let tol = scene.equilibrium.bottom_force_tol * scene.mean_weight();
    for k in (0..g.len()).filter(|&k| !g.is_fixed(k)) {
        let f = net[k].0.hypot(net[k].1);
        assert!(f <= tol, "grain {}: net force {f:e} above {tol:e} (bottom_force_tol W / N, N = {n})", g.tag[k]);
    }
}

/// What the two protocols are compared on: contacts per mobile grain, the mean height of the
/// mobile grains' centres (the packing's compaction), and the fraction of contacts within 1%
/// of the Coulomb limit.
fn layer_statistics(layer: &Layer) -> [f64; 3] {
    let AnyWorld::Frictional(w) = &layer.world else { panic!("paper presets are frictional") };
    let g = w.grains();
    let mobile: Vec<usize> = (0..g.len()).filter(|&k| !g.is_fixed(k)).collect();
    let contacts = w.contacts();
    let ends: usize = contacts.iter().map(|c| !g.is_fixed(c.i) as usize + !g.is_fixed(c.j) as usize).sum();
    let mu = layer.scene.contact.mu;
    let near = contacts.iter().filter(|c| c.force.ft.abs() >= 0.99 * mu * c.force.f_n).count();
    let n = mobile.len() as f64;
    [ends as f64 / n, mobile.iter().map(|&k| g.y[k]).sum::<f64>() / n, near as f64 / contacts.len() as f64]
}

/// The mean over seeds and the spread (standard deviation over the seeds) of each statistic.
fn mean_and_spread(stats: &[[f64; 3]], q: usize) -> (f64, f64) {
    let n = stats.len() as f64;
    let mean = stats.iter().map(|s| s[q]).sum::<f64>() / n;
    (mean, (stats.iter().map(|s| (s[q] - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// The static finish of the deposition (`equilibrium.static_solve_quiet_tests = 10`, the
/// default) against MD to rest (`= 0`, the protocol before it), both at the layer's own `dt`
/// throughout (`settle_time_step_factor = 1`), on paper-100 seeds 1-4: the static-finished
/// layers meet the five criteria and balance the forces on every grain (measured here,
/// independently of the solver), and seed by seed their statistics differ from the MD
/// layers' by less than a tenth of the MD layers' spread over the seeds (measured over seeds
/// 1-6: contacts per grain 3.27 +- 0.024, identical per seed; the mean height differs by
/// ~1e-6 of its spread).
#[test]
fn static_finished_layers_are_static_and_match_md_to_rest() {
    let mut scene = Scene::preset("paper-100").unwrap();
    assert_eq!(scene.equilibrium.static_solve_quiet_tests, 10, "the static finish is the default");
    scene.equilibrium.settle_time_step_factor = 1.0;
    let mut md = scene.clone();
    md.equilibrium.static_solve_quiet_tests = 0;
    let (mut by_solve, mut by_md) = (Vec::new(), Vec::new());
    for seed in 1..=4 {
        let (a, b) = deposit_checked_pair(&scene, &md, seed);
        by_solve.push(layer_statistics(&a));
        by_md.push(layer_statistics(&b));
    }
    for q in 0..3 {
        let (_, spread) = mean_and_spread(&by_md, q);
        for (a, b) in by_solve.iter().zip(&by_md) {
            assert!((a[q] - b[q]).abs() <= 0.1 * spread, "statistic {q}: {} vs {} (spread {spread})", a[q], b[q]);
        }
    }
}

/// The default deposition, which settles at up to 4 `dt` once the kinetic energy per grain is
/// below `1e-2` (`equilibrium.settle_time_step_factor = 4`) and ends with the static solve, against MD
/// to rest at `dt` throughout (the paper's protocol) on paper-100 seeds 1-6: the settled
/// layers meet the five criteria and balance every grain, in fewer steps, and the means of
/// their statistics over the seeds differ from the MD layers' by less than half the MD
/// layers' spread over the seeds (a coarser settling step that changed the packing, its
/// compaction or its contact number, by a spread would fail). The path after the switch is
/// not the MD's, so the layers differ seed by seed (PERF.md, session 9: paper-400 and
/// paper-1600, mean differences 0.01-0.18 of the spread).
#[test]
fn settled_layers_are_static_and_match_md_to_rest_in_the_mean() {
    let scene = Scene::preset("paper-100").unwrap();
    assert_eq!(scene.equilibrium.settle_time_step_factor, 4.0, "the default settles at up to 4 dt");
    let mut md = scene.clone();
    md.equilibrium.static_solve_quiet_tests = 0;
    md.equilibrium.settle_time_step_factor = 1.0;
    let (mut settled, mut by_md, mut steps) = (Vec::new(), Vec::new(), (0u64, 0u64));
    for seed in 1..=6 {
        let (a, b) = deposit_checked_pair(&scene, &md, seed);
        for (layer, total) in [(&a, &mut steps.0), (&b, &mut steps.1)] {
            let AnyWorld::Frictional(w) = &layer.world else { unreachable!() };
            *total += w.step_count();
        }
        // The layer is left at the scene's own dt, its simulated time counted at both steps.
        let AnyWorld::Frictional(w) = &a.world else { unreachable!() };
        assert_eq!(w.dt().to_bits(), scene.validate().unwrap().dynamics.dt().to_bits());
        assert!(w.time() > w.step_count() as f64 * w.dt() * 1.5, "settled at 4 dt: {} {}", w.time(), w.step_count());
        settled.push(layer_statistics(&a));
        by_md.push(layer_statistics(&b));
    }
    eprintln!("steps: settled {} MD to rest {}", steps.0, steps.1);
    assert!(steps.0 * 2 < steps.1, "settling at 4 dt takes fewer steps: {steps:?}");
    for q in 0..3 {
        let ((a, _), (b, spread)) = (mean_and_spread(&settled, q), mean_and_spread(&by_md, q));
        eprintln!("statistic {q}: settled {a} MD {b} spread {spread}");
        // Contacts at the Coulomb limit: none, or nearly none, in a layer at rest (their
        // spread is 0); at most 1% of the contacts more than MD's.
        let tol = if q == 2 { 0.01 } else { 0.5 * spread };
        assert!((a - b).abs() <= tol, "statistic {q}: {a} vs {b} (spread {spread})");
    }
}

/// Every crystal preparation settles with the default `equilibrium.settle_time_step_factor = 4` to the
/// equilibrium it reaches at `dt` throughout. A crystal of equal disks is stiffer as a
/// network than one pair: the disordered frictionless one is unstable at 4 `dt` (its network
/// limit is `t_c/16.5`; before the settling step was checked against the network, it never
/// came to rest in 20 million steps, session 9). The settling stage now takes the largest
/// step below 0.8 of the network's limit, and each crystal ends where the fine run ends, to
/// 1e-3 `<D>` for every grain, with the same contacts, in fewer steps.
#[test]
fn every_crystal_settles_at_its_networks_step_to_the_fine_equilibrium() {
    for preset in
        ["crystal-100", "crystal-100-frictionless", "crystal-100-disordered", "crystal-100-disordered-frictionless"]
    {
        let coarse = Scene::preset(preset).unwrap();
        let mut fine = coarse.clone();
        fine.equilibrium.settle_time_step_factor = 1.0;
        let (a, b) = (deposit_scene(&coarse, 1, 1), deposit_scene(&fine, 1, 1));
        let state = |l: &Layer| {
            with_world!(&l.world, w => {
                let g = w.grains();
                let by_tag: Vec<(f64, f64)> =
                    (0..g.len()).map(|t| g.row_of[t] as usize).map(|r| (g.x[r], g.y[r])).collect();
                (by_tag, w.contacts().len(), w.step_count(), w.dt())
            })
        };
        let ((pa, ca, sa, dta), (pb, cb, sb, dtb)) = (state(&a), state(&b));
        let width = fine.width();
        let wrap = |dx: f64| dx - width * (dx / width).round();
        let moved = pa.iter().zip(&pb).map(|(p, q)| wrap(p.0 - q.0).hypot(p.1 - q.1)).fold(0.0f64, f64::max);
        eprintln!("{preset}: steps {sa} against {sb}, contacts {ca} {cb}, largest difference {moved:.2e}");
        assert_eq!(dta.to_bits(), dtb.to_bits(), "{preset}: the layer is left at dt");
        assert_eq!(ca, cb, "{preset}: contacts");
        assert!(moved < 1e-3 * fine.mean_diameter(), "{preset}: a grain ends {moved:e} away");
        assert!(sa < sb, "{preset}: {sa} steps against {sb}");
    }
}

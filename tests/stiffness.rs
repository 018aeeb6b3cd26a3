//! The contact-network stiffness matrix and its linear response (src/stress/stiffness.rs):
//! symmetry and positive definiteness on deposited layers, exact equilibrium of the unit
//! responses, agreement with the MD overload at small `F0`, a hand-computed grain on two
//! supports, and the reporting of grains that would make `K` singular.

mod common;

use granresp::engine::{AnyWorld, Contact, Frictional, GrainRecord, Grains, World};
use granresp::protocol::{Layer, Tolerances, realization_rng, run_to_equilibrium};
use granresp::response::overload::{load_and_relax, prepare_reference};
use granresp::response::surface::{overload_points, surface_grains};
use granresp::scene::Scene;
use granresp::stress::stiffness::{
    Dof, FailureKind, Increment, LinearNetwork, ONE_CONTACT, Options, PRUNED, RATTLER, StiffnessError,
};
use std::collections::{BTreeMap, HashMap};

/// A deposited layer of a preset (seed 1).
fn deposited(preset: &str) -> (Scene, World<Frictional>) {
    common::deposited(preset, 1)
}

/// `(max |K_ab - K_ba|, max |K_ab|)` over the stored entries.
fn asymmetry(net: &LinearNetwork) -> (f64, f64) {
    let k = net.matrix();
    let (cp, ri, v) = (k.symbolic().col_ptr(), k.symbolic().row_idx(), k.val());
    let mut map = HashMap::new();
    for c in 0..k.ncols() {
        for p in cp[c]..cp[c + 1] {
            map.insert((ri[p], c), v[p]);
        }
    }
    let (mut worst, mut big) = (0.0f64, 0.0f64);
    for (&(r, c), &x) in &map {
        let y = map.get(&(c, r)).copied().unwrap_or(0.0);
        worst = worst.max((x - y).abs());
        big = big.max(x.abs());
    }
    (worst, big)
}

#[test]
fn k_is_symmetric_and_positive_definite_on_deposited_layers() {
    for preset in ["paper-100", "paper-400"] {
        let (_, w) = deposited(preset);
        let net = LinearNetwork::assemble(&w).expect("Cholesky must succeed on a deposited layer");
        let (worst, big) = asymmetry(&net);
        eprintln!(
            "{preset}: {} dofs, nnz {}, factor nnz {} ({} bytes, supernodal {}), {} contacts ({} active, {} sliding), \
             excluded {:?}, free rotations {:?}, max |K - K^T| = {worst:e} (max |K| = {big:e})",
            net.dofs(),
            net.nnz(),
            net.factor_nnz(),
            net.factor_bytes(),
            net.is_supernodal(),
            net.contacts().len(),
            net.active_contacts(),
            net.sliding_contacts(),
            net.excluded(),
            net.free_rotations()
        );
        // Entries are symmetric term by term; only the summation order of duplicates differs.
        assert!(worst <= 1e-14 * big, "K must be symmetric to rounding: {worst:e}");
        assert!(net.excluded().is_empty(), "a deposited layer has >= 2 contacts per grain");
        // Every grain of a deposited layer keeps its three dofs.
        let mobile = (0..w.grains().len()).filter(|&k| !w.grains().is_fixed(k)).count();
        assert_eq!(net.dofs(), 3 * mobile);
        // Both Cholesky variants factor it and give the same displacements.
        let tags = surface_grains(w.grains(), w.width());
        let f = net.unit_loads(&tags).unwrap();
        let u = net.solve(&f).unwrap();
        for sn in [true, false] {
            let other =
                LinearNetwork::assemble_with(&w, Options { supernodal: Some(sn), ..Options::default() }).unwrap();
            assert_eq!(other.is_supernodal(), sn);
            let u2 = other.solve(&f).unwrap();
            let diff = (&u2 - &u).norm_l2() / u.norm_l2();
            assert!(diff < 1e-12, "supernodal {sn}: {diff:e}");
        }
    }
}

/// Per load column: (|bottom down - 1|, |bottom horizontal|, worst grain force residual,
/// worst grain torque residual).
fn equilibrium_errors(net: &LinearNetwork, g: &Grains, tags: &[u32], inc: &[Vec<Increment>]) -> Vec<[f64; 4]> {
    let contacts: &[Contact] = net.contacts();
    tags.iter()
        .zip(inc)
        .map(|(&tag, col)| {
            let n = g.len();
            let (mut fx, mut fy, mut tq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for (c, d) in contacts.iter().zip(col) {
                fx[c.i] += d.dfx;
                fy[c.i] += d.dfy;
                fx[c.j] -= d.dfx;
                fy[c.j] -= d.dfy;
                tq[c.i] -= g.r[c.i] * d.dft;
                tq[c.j] -= g.r[c.j] * d.dft;
            }
            let loaded = g.row_of[tag as usize] as usize;
            fy[loaded] -= 1.0;
            let (mut bx, mut by, mut worst_f, mut worst_t) = (0.0, 0.0, 0.0f64, 0.0f64);
            for k in 0..n {
                if g.is_fixed(k) {
                    bx += fx[k];
                    by += fy[k];
                } else {
                    worst_f = worst_f.max(fx[k].hypot(fy[k]));
                    worst_t = worst_t.max(tq[k].abs());
                }
            }
            [(-by - 1.0).abs(), bx.abs(), worst_f, worst_t]
        })
        .collect()
}

#[test]
fn unit_responses_are_exact_equilibria() {
    let (_, w) = deposited("paper-100");
    let tags = surface_grains(w.grains(), w.width());
    assert!(tags.len() >= 10, "{} surface grains", tags.len());
    let variants = [
        ("no pre-stress", Options { normal_prestress: false, ..Options::default() }),
        ("default (normal pre-stress, Cholesky)", Options::default()),
        ("normal + tangential pre-stress (LU)", Options { tangential_prestress: true, ..Options::default() }),
    ];
    let mut responses: Vec<Vec<Vec<Increment>>> = Vec::new();
    for (name, opts) in variants {
        let net = LinearNetwork::assemble_with(&w, opts).unwrap();
        let f = net.unit_loads(&tags).unwrap();
        let u = net.solve(&f).unwrap();
        let res = (net.matrix() * &u - &f).norm_max();
        let inc = net.increments(&u);
        if let Some(first) = responses.last() {
            // Relative L2 of the force-vector increments against the previous variant's.
            let (mut d, mut n) = (0.0, 0.0);
            for (a, b) in inc.iter().flatten().zip(first.iter().flatten()) {
                d += (a.dfx - b.dfx).powi(2) + (a.dfy - b.dfy).powi(2);
                n += a.dfx * a.dfx + a.dfy * a.dfy;
            }
            eprintln!("{name}: rel. L2 difference to the previous variant: {:.2e}", (d / n).sqrt());
        }
        responses.push(inc.clone());
        let worst = equilibrium_errors(&net, w.grains(), &tags, &inc)
            .into_iter()
            .fold([0.0f64; 4], |a, e| [a[0].max(e[0]), a[1].max(e[1]), a[2].max(e[2]), a[3].max(e[3])]);
        eprintln!(
            "{name}: {} loads, max |K u - f| {res:e}; bottom: |down - 1| {:e}, |horizontal| {:e}; grains: force {:e}, torque {:e}",
            tags.len(),
            worst[0],
            worst[1],
            worst[2],
            worst[3]
        );
        assert!(res < 1e-9);
        for e in worst {
            assert!(e < 1e-9, "{name}: {worst:?}");
        }
        // unit_responses is the force-vector part of unit_increments, same order.
        let r = net.unit_responses(&tags[..2]).unwrap();
        assert_eq!(r[1].len(), net.contacts().len());
        assert_eq!(r[1][7], (inc[1][7].dfx, inc[1][7].dfy));
        // The loaded contacts carry reference + unit response as force vectors.
        let lc = net.loaded_contacts(&r[0], 2.0);
        let c = &net.contacts()[3];
        let (fx, fy) = (
            lc[3].force.f_n * c.force.nx - lc[3].force.ft * c.force.ny,
            lc[3].force.f_n * c.force.ny + lc[3].force.ft * c.force.nx,
        );
        let (rx, ry) =
            (c.force.f_n * c.force.nx - c.force.ft * c.force.ny, c.force.f_n * c.force.ny + c.force.ft * c.force.nx);
        assert!((fx - rx - 2.0 * r[0][3].0).abs() < 1e-12 && (fy - ry - 2.0 * r[0][3].1).abs() < 1e-12);
    }
}

/// Force vector on the grain of smaller tag and `(f_n, f_t)`, by pair of tags.
fn by_pair(g: &Grains, contacts: &[Contact]) -> BTreeMap<(u32, u32), [f64; 4]> {
    contacts
        .iter()
        .map(|c| {
            let f = &c.force;
            let (fx, fy) = (f.f_n * f.nx - f.ft * f.ny, f.f_n * f.ny + f.ft * f.nx);
            let (ti, tj) = (g.tag[c.i], g.tag[c.j]);
            let s = if ti < tj { 1.0 } else { -1.0 };
            ((ti.min(tj), ti.max(tj)), [s * fx, s * fy, f.f_n, f.ft])
        })
        .collect()
}

/// Relative L2 differences `(force vectors, (f_n, f_t))` of the MD increments against `f0`
/// times the linear ones, over the union of the contacts (opened or closed ones count fully).
fn md_vs_linear(
    md: &BTreeMap<(u32, u32), [f64; 4]>,
    reference: &BTreeMap<(u32, u32), [f64; 4]>,
    linear: &BTreeMap<(u32, u32), [f64; 4]>,
    f0: f64,
) -> (f64, f64) {
    let keys: std::collections::BTreeSet<_> = md.keys().chain(reference.keys()).collect();
    let (mut dv, mut nv, mut ds, mut ns) = (0.0, 0.0, 0.0, 0.0);
    for k in keys {
        let z = [0.0; 4];
        let (m, r, l) = (md.get(k).unwrap_or(&z), reference.get(k).unwrap_or(&z), linear.get(k).unwrap_or(&z));
        for a in 0..4 {
            let d_md = m[a] - r[a];
            let e = (d_md - f0 * l[a]).powi(2);
            if a < 2 {
                dv += e;
                nv += d_md * d_md;
            } else {
                ds += e;
                ns += d_md * d_md;
            }
        }
    }
    ((dv / nv).sqrt(), (ds / ns).sqrt())
}

/// The linear increments by pair of tags, oriented like [`by_pair`].
fn linear_by_pair(net: &LinearNetwork, col: &[Increment]) -> BTreeMap<(u32, u32), [f64; 4]> {
    net.contact_tags()
        .iter()
        .zip(col)
        .map(|(&(ti, tj), d)| {
            let s = if ti < tj { 1.0 } else { -1.0 };
            ((ti.min(tj), ti.max(tj)), [s * d.dfx, s * d.dfy, d.dfn, d.dft])
        })
        .collect()
}

/// Contacts (by pair of tags) that were at the Coulomb limit at some step of `w`'s history
/// seen by the recorder.
fn record_slips(w: &World<Frictional>, slid: &mut std::collections::BTreeSet<u64>) {
    slid.extend(w.sliding_pairs());
}

#[test]
fn md_response_approaches_the_linear_one_at_small_f0() {
    let (mut scene, w) = deposited("paper-100");
    // MD to rest throughout: the static solve iterates with K, and this test checks K
    // against the dynamics alone.
    scene.overload.static_solve_quiet_tests = 0;
    let weight_unit = scene.mean_weight();
    let f0s = [0.01, 0.05, 0.2, 1.0, 5.0];
    // The reference relaxed to the tightest tolerance (that of the smallest F0).
    let setup = common::paper_setup(&scene, f0s[0], &[1.0]);
    let reference = prepare_reference(w, &scene, &setup).unwrap();
    let g_ref = &reference.world.grains();
    let weight: f64 = (0..g_ref.len()).filter(|&k| !g_ref.is_fixed(k)).map(|k| g_ref.mass(k) * scene.gravity.g).sum();
    let points: Vec<u32> = overload_points(g_ref, scene.width(), 6.0).into_iter().take(3).collect();
    let variants = [
        ("no pre-stress", Options { normal_prestress: false, ..Options::default() }),
        ("default", Options::default()),
        ("+ tangential (LU)", Options { tangential_prestress: true, ..Options::default() }),
    ];
    let nets: Vec<LinearNetwork> =
        variants.iter().map(|(_, o)| LinearNetwork::assemble_with(&reference.world, *o).unwrap()).collect();
    let lin: Vec<Vec<Vec<Increment>>> = nets.iter().map(|n| n.unit_increments(&points).unwrap()).collect();
    let ref_map = by_pair(g_ref, &reference.frame.contacts);
    // The load at which the linear response itself predicts the first opening or slip.
    let u = nets[1].solve(&nets[1].unit_loads(&points).unwrap()).unwrap();
    let failures: Vec<_> = (0..points.len()).map(|c| nets[1].first_failure(u.col(c)).unwrap()).collect();
    for (&p, f) in points.iter().zip(&failures) {
        let (ti, tj) = match f.kind {
            FailureKind::Closes => nets[1].gaps()[f.contact].tags,
            _ => nets[1].contact_tags()[f.contact],
        };
        eprintln!(
            "point {p}: first failure of the linear response at F0 = {:.3} <m>g ({:?}, contact {ti}-{tj})",
            f.load / weight_unit,
            f.kind
        );
    }
    // One MD overload per point: the differences per variant, and the contact events
    // (slid at some step, opened, closed).
    type PointRow = (Vec<(f64, f64)>, (usize, usize, usize));
    let run = |f0w: f64, tol: &Tolerances| -> Vec<PointRow> {
        let f0 = f0w * weight_unit;
        points
            .iter()
            .enumerate()
            .map(|(p, &tag)| {
                let mut loaded = reference.world.clone();
                let mut slid = std::collections::BTreeSet::new();
                let observe = &mut |w: &World<Frictional>| record_slips(w, &mut slid);
                load_and_relax(&mut loaded, tol, reference.ramp_steps, &[(tag, f0)], Some(observe)).unwrap();
                let md = by_pair(loaded.grains(), &loaded.contacts());
                let opened = ref_map.keys().filter(|k| !md.contains_key(k)).count();
                let closed = md.keys().filter(|k| !ref_map.contains_key(k)).count();
                let diffs = nets
                    .iter()
                    .enumerate()
                    .map(|(v, net)| md_vs_linear(&md, &ref_map, &linear_by_pair(net, &lin[v][p]), f0))
                    .collect();
                (diffs, (slid.len(), opened, closed))
            })
            .collect()
    };
    let show = |label: &str, f0w: f64, rows: &[PointRow]| {
        for (&tag, (d, ev)) in points.iter().zip(rows) {
            eprintln!(
                "F0 = {f0w:>5} <m>g{label}, point {tag}: rel. L2 |dF_MD - F0 dF_lin|/|dF_MD| (vectors; (f_n, f_t)): {} \
                 || MD: slid {}, opened {}, closed {}",
                variants
                    .iter()
                    .zip(d)
                    .map(|((n, _), d)| format!("{n} {:.2e}; {:.2e}", d.0, d.1))
                    .collect::<Vec<_>>()
                    .join(" | "),
                ev.0,
                ev.1,
                ev.2
            );
        }
    };
    let mut table = Vec::new();
    for &f0w in &f0s {
        let rows = run(f0w, &Tolerances::response(&scene, f0w * weight_unit, weight));
        show("", f0w, &rows);
        table.push(rows);
    }
    // The same small loads with an MD equilibrium ten times tighter (bottom force to 1e-4 F0
    // instead of 1e-3 F0): the remaining difference is mostly the MD's own tolerance.
    let mut tight = scene.clone();
    tight.overload.sum_rule_tol *= 0.1;
    let mut tight_rows = Vec::new();
    for f0w in [0.05, 0.2] {
        let rows = run(f0w, &Tolerances::response(&tight, f0w * weight_unit, weight));
        show(" (tight MD)", f0w, &rows);
        tight_rows.push(rows);
    }
    // Bounds, default variant (index 1). Below the point's first predicted failure (the
    // smallest load at which a contact opens or slides or a gap closes), with no event in MD,
    // the difference is the MD's equilibrium tolerance (bottom force to 1e-3 F0, kinetic energy
    // 1e-12 <m>g<D> per grain: a few 1e-3, less with a tighter MD); the neglected non-linearity
    // is O(F0 / (kn <D>)) < 1e-3 there. Beyond it, new contacts and slips make it O(1).
    let worst = |rows: &[PointRow]| rows.iter().map(|r| r.0[1].0).fold(0.0, f64::max);
    for (rows, &f0w) in table.iter().zip(&f0s) {
        for ((d, ev), f) in rows.iter().zip(&failures) {
            if f0w * weight_unit < f.load {
                assert_eq!(*ev, (0, 0, 0), "F0 = {f0w}: an MD event below the predicted first failure");
                assert!(d[1].0 < 1e-2, "F0 = {f0w}: {:e}", d[1].0);
            }
        }
    }
    // With the tight MD, the pre-stress term is clearly needed: without it the difference is
    // several times larger (the geometric term is O(f_n / (kn d)) ~ 1e-2 of the response).
    for rows in &tight_rows {
        for (d, _) in rows {
            assert!(d[0].0 > 3.0 * d[1].0, "{d:?}");
        }
    }
    assert!(worst(&table[0]) < 1e-2 && worst(&table[1]) < 1e-2);
    assert!(worst(&tight_rows[1]) < worst(&table[2]), "a tighter MD equilibrium must come closer");
    assert!(worst(&table[4]) > 10.0 * worst(&table[1]), "the difference must grow with F0");
}

/// A scene of equal disks of radius `r` in a periodic width `width`, friction `mu`.
fn small_scene(r: f64, width: f64, mu: f64) -> Scene {
    let mut scene = Scene::default();
    scene.grains.r_min = r;
    scene.grains.r_max = r;
    scene.layer.width = width;
    scene.layer.n_rows = 1;
    scene.layer.n_cols = 4;
    scene.contact.mu = mu;
    scene
}

fn world_of(scene: &Scene, pts: &[(f64, f64, bool)]) -> AnyWorld {
    let r = scene.grains.r_min;
    let recs: Vec<GrainRecord> = pts
        .iter()
        .enumerate()
        .map(|(k, &(x, y, fixed))| GrainRecord { tag: k as u32, x, y, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed })
        .collect();
    Layer::from_records(scene, 0, realization_rng(0), &recs).unwrap().world
}

/// One grain (tag 0) on two fixed grains, branch vectors at +-60 degrees from the horizontal,
/// overlap `delta`.
fn on_two_supports(delta: f64) -> Vec<(f64, f64, bool)> {
    let d = 1.0 - delta;
    let (x0, y0) = (5.0, 3f64.sqrt() / 2.0 * d);
    vec![(x0, y0, false), (x0 - 0.5 * d, 0.0, true), (x0 + 0.5 * d, 0.0, true)]
}

#[test]
fn a_grain_on_two_supports_matches_the_hand_calculation() {
    let (r, delta) = (0.5, 0.01);
    let d = 2.0 * r - delta;
    let s3 = 3f64.sqrt();
    // Frictional, with springs and the geometric term.
    let scene = small_scene(r, 10.0, 0.5);
    let (kn, kt) = (scene.contact.kn, scene.contact.kt);
    let AnyWorld::Frictional(w) = world_of(&scene, &on_two_supports(delta)) else { unreachable!() };
    let net = LinearNetwork::assemble(&w).unwrap();
    assert_eq!(net.dofs(), 3);
    let fn0 = kn * delta;
    for c in net.contacts() {
        assert!((c.force.f_n - fn0).abs() < 1e-9 && c.force.ft == 0.0, "{:?}", c.force);
    }
    // K of the grain: sum over the two contacts of kn n n^T + (kt - fn/d) t t^T on the
    // translation, kt r^2 on the rotation, -kt r t on the coupling (b_t = (t, -r)).
    let g = fn0 / d;
    let den = 1.5 * kn + 0.5 * kt - 0.5 * g;
    let k = net.matrix().to_dense();
    let (ux, uy, th) =
        (net.dof_index(0, Dof::Ux).unwrap(), net.dof_index(0, Dof::Uy).unwrap(), net.dof_index(0, Dof::Theta).unwrap());
    let expect = [
        (ux, ux, 2.0 * (0.25 * kn + 0.75 * (kt - g))),
        (uy, uy, den),
        (th, th, 2.0 * kt * r * r),
        (ux, th, s3 * kt * r),
        (uy, th, 0.0),
        (ux, uy, 0.0),
    ];
    for (a, b, v) in expect {
        assert!((k[(a, b)] - v).abs() < 1e-9 && (k[(b, a)] - v).abs() < 1e-9, "K[{a},{b}] = {} != {v}", k[(a, b)]);
    }
    // By mirror symmetry u = (0, -1/den, 0); each support: df_n = kn (sqrt3/2)/den, df_t =
    // -kt a_t with a_t = t.u = +-u_y/2 (sign by the side), and the force on the grain turns with
    // the contact: dF = df_n n + (df_t + (f_n/d) a_t) t.
    let u = net.solve(&net.unit_loads(&[0]).unwrap()).unwrap();
    assert!(u[(ux, 0)].abs() < 1e-15 && u[(th, 0)].abs() < 1e-15 && (u[(uy, 0)] + 1.0 / den).abs() < 1e-15);
    let inc = net.unit_increments(&[0]).unwrap();
    let (mut sx, mut sy) = (0.0, 0.0);
    for (c, dlt) in net.contacts().iter().zip(&inc[0]) {
        let on_grain = if w.grains().tag[c.i] == 0 { 1.0 } else { -1.0 };
        // Normal and tangent pointing from the support to the grain.
        let (nx, ny) = (on_grain * c.force.nx, on_grain * c.force.ny);
        let (tx, ty) = (-ny, nx);
        let at = ty * (-1.0 / den);
        let (dfn, dft) = (kn * s3 / 2.0 / den, -kt * at);
        assert!((dlt.dfn - dfn).abs() < 1e-12, "{} vs {dfn}", dlt.dfn);
        assert!((dlt.dft - dft).abs() < 1e-12, "{} vs {dft}", dlt.dft);
        let (fx, fy) = (dfn * nx + (dft + g * at) * tx, dfn * ny + (dft + g * at) * ty);
        assert!((on_grain * dlt.dfx - fx).abs() < 1e-12 && (on_grain * dlt.dfy - fy).abs() < 1e-12);
        sx += on_grain * dlt.dfx;
        sy += on_grain * dlt.dfy;
    }
    assert!(sx.abs() < 1e-14 && (sy - 1.0).abs() < 1e-14, "supports push up by 1: {sx}, {sy}");
    eprintln!(
        "grain on two supports (kn {kn}, kt {kt}, f_n {fn0}): df_n = {:.6} per support (frictionless rigid statics \
         1/(2 cos 30) = {:.6}), df_t = +-{:.6}",
        inc[0][0].dfn,
        1.0 / s3,
        inc[0][0].dft.abs()
    );

    // Frictionless and without pre-stress: pure statics, each support carries 1/(2 cos 30).
    let scene0 = small_scene(r, 10.0, 0.0);
    let AnyWorld::Frictionless(w0) = world_of(&scene0, &on_two_supports(delta)) else { unreachable!() };
    let net0 = LinearNetwork::assemble_with(&w0, Options { normal_prestress: false, ..Options::default() }).unwrap();
    assert_eq!(net0.dofs(), 2);
    assert_eq!(net0.free_rotations(), &[0]);
    for dlt in &net0.unit_increments(&[0]).unwrap()[0] {
        assert!((dlt.dfn - 1.0 / s3).abs() < 1e-12 && dlt.dft == 0.0);
    }
}

#[test]
fn singular_grains_are_reported_and_removed() {
    let (r, delta) = (0.5, 0.01);
    let d = 2.0 * r - delta;
    let scene = small_scene(r, 12.0, 0.5);
    let mut pts = on_two_supports(delta);
    let (x0, y0) = (pts[0].0, pts[0].1);
    // A (tag 3) on top of the grain, B (tag 4) beside A only, R (tag 5) a rattler.
    pts.push((x0, y0 + d, false));
    pts.push((x0 + d, y0 + d, false));
    pts.push((1.0, 8.0, false));
    let AnyWorld::Frictional(w) = world_of(&scene, &pts) else { unreachable!() };
    let net = LinearNetwork::assemble(&w).unwrap();
    let ex: Vec<(u32, usize, &str)> = net.excluded().iter().map(|e| (e.tag, e.contacts, e.reason)).collect();
    eprintln!("excluded: {:?}", net.excluded());
    assert_eq!(ex, vec![(3, 2, PRUNED), (4, 1, ONE_CONTACT), (5, 0, RATTLER)]);
    assert_eq!(net.dofs(), 3);
    assert!(net.dof_index(4, Dof::Uy).is_none());
    match net.unit_loads(&[4]) {
        Err(StiffnessError::NotInSystem { tag: 4, reason }) => assert!(reason.contains(ONE_CONTACT), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert!(matches!(net.unit_loads(&[1]), Err(StiffnessError::NotInSystem { tag: 1, .. })));
    // The contacts of the excluded grains carry nothing; the grain on its supports is unchanged.
    let inc = net.unit_increments(&[0]).unwrap();
    for ((ti, tj), dlt) in net.contact_tags().iter().zip(&inc[0]) {
        if *ti >= 3 || *tj >= 3 {
            assert_eq!(*dlt, Increment::default());
        } else {
            assert!(dlt.dfn > 0.4, "{dlt:?}");
        }
    }
    assert_eq!(net.active_contacts(), 2);
}

#[test]
fn a_grain_held_only_by_parallel_contacts_fails_cholesky_with_its_tag_and_dof() {
    // Frictionless: grain 0 on two supports (fine), grain 1 squeezed horizontally between two
    // fixed grains (no vertical stiffness, negative geometric term): pivot at u_y of grain 1.
    let (r, delta) = (0.5, 0.01);
    let d = 2.0 * r - delta;
    let scene = small_scene(r, 20.0, 0.0);
    let mut pts = on_two_supports(delta);
    pts.insert(1, (12.0, 4.0, false));
    pts.push((12.0 - d, 4.0, true));
    pts.push((12.0 + d, 4.0, true));
    let AnyWorld::Frictionless(w) = world_of(&scene, &pts) else { unreachable!() };
    for sn in [None, Some(true), Some(false)] {
        let err = LinearNetwork::assemble_with(&w, Options { supernodal: sn, ..Options::default() }).unwrap_err();
        eprintln!("supernodal {sn:?}: {err}");
        match err {
            StiffnessError::NotPositiveDefinite { tag: 1, dof: "u_y", .. } => {}
            other => panic!("supernodal {sn:?}: {other:?}"),
        }
    }
}

/// Timings on a paper-1600 layer: `granresp deposit --preset paper-1600 --out /tmp/L1600`,
/// then `cargo test --release --test stiffness -- --ignored --nocapture`
/// (`STIFFNESS_LAYER` overrides the checkpoint path).
#[test]
#[ignore]
fn timings_on_a_deposited_checkpoint() {
    let path = std::env::var("STIFFNESS_LAYER").unwrap_or_else(|_| "/tmp/L1600/layer.ckpt".into());
    let layer = granresp::io::checkpoint::load(std::path::Path::new(&path)).unwrap();
    let AnyWorld::Frictional(w) = layer.world else { panic!("frictional layer expected") };
    faer::set_global_parallelism(faer::Par::Seq);
    let tags = surface_grains(w.grains(), w.width());
    // Best of 5 (the machine may be shared).
    let best = |f: &mut dyn FnMut() -> f64| (0..5).map(|_| f()).fold(f64::INFINITY, f64::min);
    for sn in [None, Some(true), Some(false)] {
        let opts = Options { supernodal: sn, ..Options::default() };
        let net = LinearNetwork::assemble_with(&w, opts).unwrap();
        let t_asm = best(&mut || LinearNetwork::assemble_with(&w, opts).unwrap().assembly_seconds());
        let t_fac = best(&mut || LinearNetwork::assemble_with(&w, opts).unwrap().factor_seconds());
        let f = net.unit_loads(&tags).unwrap();
        let t_solve = best(&mut || {
            let t = std::time::Instant::now();
            std::hint::black_box(net.solve(&f).unwrap());
            t.elapsed().as_secs_f64()
        });
        let u = net.solve(&f).unwrap();
        let t_res = best(&mut || {
            let t = std::time::Instant::now();
            std::hint::black_box(net.matrix() * &u - &f);
            t.elapsed().as_secs_f64()
        });
        let t_inc = best(&mut || {
            let t = std::time::Instant::now();
            std::hint::black_box(net.increments(&u));
            t.elapsed().as_secs_f64()
        });
        let inc = net.increments(&u);
        let worst = equilibrium_errors(&net, w.grains(), &tags, &inc)
            .into_iter()
            .fold(0.0f64, |a, e| a.max(e[0]).max(e[1]).max(e[2]).max(e[3]));
        eprintln!(
            "{path} (supernodal {sn:?} -> {}): {} grains, {} contacts, {} dofs, nnz(K) {}, nnz(L) {}, factor {:.2} MB; \
             assembly {:.2} ms, factorization {:.2} ms; solve of {} RHS {:.2} ms (of which the residual check {:.2} ms); \
             increments {:.2} ms; worst equilibrium error {worst:.1e}",
            net.is_supernodal(),
            w.grains().len(),
            net.contacts().len(),
            net.dofs(),
            net.nnz(),
            net.factor_nnz(),
            net.factor_bytes() as f64 / 1e6,
            1e3 * t_asm,
            1e3 * t_fac,
            tags.len(),
            1e3 * t_solve,
            1e3 * t_res,
            1e3 * t_inc,
        );
    }
}

#[test]
fn a_frictionless_layer_has_no_rotation_dofs_and_balances_exactly() {
    let mut scene = Scene::preset("paper-100").unwrap();
    scene.contact.mu = 0.0;
    let layer = Layer::prepare(&scene, 1).unwrap();
    let AnyWorld::Frictionless(mut w) = layer.world else { unreachable!() };
    run_to_equilibrium(&mut w, &Tolerances::deposition(&scene), 0.0, &mut |_| {}).unwrap();
    let net = LinearNetwork::assemble(&w).unwrap();
    assert_eq!(net.free_rotations().len(), 100, "every rotation is free without friction");
    assert_eq!(net.dofs(), 200);
    let tags = surface_grains(w.grains(), w.width());
    let inc = net.unit_increments(&tags).unwrap();
    assert!(inc.iter().flatten().all(|d| d.dft == 0.0));
    for e in equilibrium_errors(&net, w.grains(), &tags, &inc) {
        assert!(e.iter().all(|&x| x < 1e-9), "{e:?}");
    }
}

#[test]
fn the_network_can_be_shared_across_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<LinearNetwork>();
}

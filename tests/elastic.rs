//! The elastic layer (issue 4 item 5): reference values, the Flamant limit, equilibrium, the
//! orthotropic solution against exact invariances, and the fit; the rotated orthotropic medium
//! (issue 15 item 3) against the tensor rule, the Moebius map of its roots, rotations that are
//! known exactly, the mirror image, the constitutive law, Lekhnitskii's anisotropic half-plane,
//! and the fit of its angle.
//!
//! Independent values used below (computed outside this crate, with mpmath at 40 digits):
//! * frictionless bottom, isotropic: the layer is the mirror half of a traction-free strip of
//!   thickness 2h loaded on both faces, whose Airy-function solution gives the bottom transform
//!   `S(kh) = 2 (sinh kh + kh cosh kh) / (sinh 2kh + 2kh)`, for every `nu`; then
//!   `h sigma_zz(0, h)/F0 = 0.919491007`, FWHM `1.068702272 h` (unsmoothed) and `0.816227022`,
//!   `1.214925079 h` (window `l = 0.77 h`);
//! * no-slip bottom, `nu = 1/3`: the transfer-matrix solution `y(h) = exp(A h) y(0)` of the
//!   first-order system (a different method from the crate's) gives `0.8105183943`,
//!   FWHM `1.1190938227 h` (unsmoothed).

use faer::c64;
use granresp::elastic::{
    Bottom, ElasticError, Fit, Medium, MediumKind, Profiles, Stiffness, fit, fourier, peak, plane_strain_to_2d,
    response,
};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn no_slip_nu_one_third_reference() {
    let p = peak(&Medium::isotropic(1.0 / 3.0), Bottom::NoSlip, 1.0, 0.0).unwrap();
    println!("no-slip nu=1/3, l=0: peak {:.6} fwhm {:.6}", p.height, p.fwhm_over_h);
    assert!(rel(p.height, 0.811) < 0.005 && rel(p.fwhm_over_h, 1.12) < 0.005, "{p:?}");
    assert!((p.height - 0.8105183943).abs() < 1e-6, "{p:?}");
    assert!((p.fwhm_over_h - 1.1190938227).abs() < 1e-6, "{p:?}");
    assert_eq!(p.x_over_h, 0.0);
}

#[test]
fn frictionless_reference_independent_of_nu() {
    let mut heights = Vec::new();
    for nu in [-0.6, 0.0, 0.2, 1.0 / 3.0, 0.45, 0.9] {
        let p = peak(&Medium::isotropic(nu), Bottom::Frictionless, 1.0, 0.0).unwrap();
        assert!(rel(p.height, 0.920) < 0.005 && rel(p.fwhm_over_h, 1.07) < 0.005, "nu {nu}: {p:?}");
        assert!((p.height - 0.919491007).abs() < 1e-7, "nu {nu}: {p:?}");
        assert!((p.fwhm_over_h - 1.068702272).abs() < 1e-7, "nu {nu}: {p:?}");
        heights.push(p.height);
    }
    let spread = heights.iter().fold(0.0f64, |m, h| m.max((h - heights[0]).abs()));
    assert!(spread < 1e-9, "frictionless peak depends on nu by {spread}");
}

/// The values are the unsmoothed ones with the 2D (plane-stress) Poisson ratio; the
/// smoothed (l = 0.77 h) and plane-strain readings are recorded here so that they stay known.
#[test]
fn other_conventions_are_recorded() {
    let f = peak(&Medium::isotropic(0.3), Bottom::Frictionless, 1.0, 0.77).unwrap();
    assert!((f.height - 0.816227022).abs() < 1e-7 && (f.fwhm_over_h - 1.214925079).abs() < 1e-7, "{f:?}");
    let s = peak(&Medium::isotropic(1.0 / 3.0), Bottom::NoSlip, 1.0, 0.77).unwrap();
    assert!((s.height - 0.7252).abs() < 1e-4 && (s.fwhm_over_h - 1.2704).abs() < 1e-4, "{s:?}");
    // Plane strain with nu3 = 1/3 is the 2D medium nu = 1/2: 0.8069, 0.5% below 0.811.
    let ps = peak(&Medium::isotropic(plane_strain_to_2d(1.0 / 3.0)), Bottom::NoSlip, 1.0, 0.0).unwrap();
    assert!((ps.height - 0.8069).abs() < 1e-4 && (ps.fwhm_over_h - 1.1032).abs() < 1e-4, "{ps:?}");
}

/// Flamant: `sigma_zz = (2F0/pi) z^3/r^4`, `sigma_xz = (2F0/pi) x z^2/r^4`, `sigma_xx = (2F0/pi) x^2 z/r^4`.
///
/// Tolerance, derived: the layer minus the half-space, `d sigma`, is a regular elastic field
/// with zero traction at `z = 0`. So `d sigma_zz = d sigma_xz = 0` there, equilibrium gives
/// `d_z d sigma_zz = -d_x d sigma_xz = 0` and `d_z d sigma_xz = -d_x d sigma_xx`, hence near the top
/// `d sigma_zz = (z^2/2) d_x^2 d sigma_xx(x, 0) = O(z^2 F0 / h^3)`, `d sigma_xz = O(z F0 / h^2)`,
/// `d sigma_xx = O(F0 / h)`. Halving z must divide the largest deviations by 4, 2 and 1 and the
/// relative deviation of `sigma_zz` from Flamant's peak `2 F0 / (pi z)` is `O((z/h)^3)`.
#[test]
fn thick_layer_tends_to_flamant() {
    let medium = Medium::isotropic(1.0 / 3.0);
    let mut dev = Vec::new();
    // A fixed x range, so that the deviations at the two depths are compared at the same x.
    let xs: Vec<f64> = (-40..=40).map(|i| i as f64 * 0.0125).collect();
    for z in [0.05, 0.025] {
        let p = response(&medium, Bottom::NoSlip, 1.0, z, 0.0, &xs).unwrap();
        let (mut dzz, mut dxz, mut dxx) = (0.0f64, 0.0f64, 0.0f64);
        for (i, &x) in xs.iter().enumerate() {
            let r4 = (x * x + z * z).powi(2);
            let c = 2.0 / PI / r4;
            dzz = dzz.max((p.sigma_zz[i] - c * z * z * z).abs());
            dxz = dxz.max((p.sigma_xz[i] - c * x * z * z).abs());
            dxx = dxx.max((p.sigma_xx[i] - c * x * x * z).abs());
        }
        let peak = 2.0 / (PI * z);
        println!("z = {z}: max |dev| zz {dzz:.3e} ({:.1e} of peak), xz {dxz:.3e}, xx {dxx:.3e}", dzz / peak);
        assert!(dzz / peak < 2.0 * z * z * z, "z {z}: sigma_zz deviates by {dzz}");
        dev.push((dzz, dxz, dxx));
    }
    let (a, b) = (dev[0], dev[1]);
    assert!((a.0 / b.0 - 4.0).abs() < 0.5, "sigma_zz deviation ratio {}", a.0 / b.0);
    assert!((a.1 / b.1 - 2.0).abs() < 0.3, "sigma_xz deviation ratio {}", a.1 / b.1);
    assert!((a.2 / b.2 - 1.0).abs() < 0.3 && a.2 < 1.0, "sigma_xx deviation {} -> {}", a.2, b.2);
}

/// `int sigma_zz dx = F0` and `int sigma_xz dx = 0` in real space (every medium and bottom at
/// least once, with and without the window, which preserves the integral exactly), and the
/// `k -> 0` mode `S = 1`, `T = 0` in Fourier space, for an isotropic, a real-root and a
/// complex-root medium, both bottoms, three depths.
#[test]
fn global_equilibrium() {
    let iso = Medium::isotropic(1.0 / 3.0);
    let real = Medium::Orthotropic { c11: 1.0, c33: 0.4, c13: 0.2, c55: 0.15 };
    let complex = Medium::Orthotropic { c11: 1.0, c33: 1.0, c13: 0.1, c55: 0.8 };
    let (ns, fr) = (Bottom::NoSlip, Bottom::Frictionless);
    let cases = [
        (iso, ns, 0.5, 0.0),
        (iso, fr, 1.0, 0.77),
        (real, ns, 0.5, 0.0),
        (real, fr, 1.0, 0.77),
        (complex, ns, 1.0, 0.77),
        (complex, fr, 0.5, 0.0),
    ];
    for (m, bottom, z, l) in cases {
        // Trapezoid on a wide uniform grid: spectrally accurate for these analytic,
        // exponentially decaying profiles (the soft real-root medium still has 2e-8 at 20 h).
        let dx = 0.05;
        let xs: Vec<f64> = (-800..=800).map(|i| i as f64 * dx).collect();
        let p = response(&m, bottom, 1.0, z, l, &xs).unwrap();
        let int_zz: f64 = p.sigma_zz.iter().sum::<f64>() * dx;
        let int_xz: f64 = p.sigma_xz.iter().sum::<f64>() * dx;
        assert!((int_zz - 1.0).abs() < 1e-9, "{m:?} {bottom:?} z {z}: int sigma_zz = {int_zz}");
        assert!(int_xz.abs() < 1e-10, "{m:?} {bottom:?} z {z}: int sigma_xz = {int_xz}");
        assert!(p.sigma_zz[0].abs() < 1e-11 && p.sigma_zz[1600].abs() < 1e-11, "tails not decayed");
    }
    for m in [iso, real, complex] {
        for bottom in [ns, fr] {
            for z in [0.0, 0.5, 1.0] {
                let f = fourier(&m, bottom, 1e-7, z).unwrap();
                assert!((f.szz.re - 1.0).abs() < 1e-9 && f.txz.norm() < 1e-6, "{m:?} {bottom:?} k->0 z {z}: {f:?}");
            }
        }
    }
}

/// The Fourier solution, through the public transforms only: `y = (kU, kW, T, S)` of the
/// compression-positive formulation (`kU = -ux`, `kW = -uz`) solves the first-order system
/// written from the constitutive law and equilibrium, `U' = T/c55 - kW`,
/// `W' = (S + c13 k U)/c33`, `T' = k^2 (c11 - c13^2/c33) U - c13 k S/c33`, `S' = k T`
/// (checked by central differences in z), plus `X = -c11 k U + c13 W'` and the boundary conditions.
#[test]
fn fourier_solution_solves_the_navier_equations() {
    let cases =
        [(1.0, 1.0 / 3.0, 1.0 / 3.0), (1.0 + 1e-7, 0.3, 0.35), (0.4, 0.2, 0.15), (2.0, 0.3, 0.9), (1.0, 0.1, 0.8)];
    for (c33, c13, c55) in cases {
        let m = Medium::Orthotropic { c11: 1.0, c33, c13, c55 };
        for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
            for k in [0.05, 0.7, 3.0, 12.0] {
                let y = |z: f64| {
                    let f = fourier(&m, bottom, k, z).unwrap();
                    let v = [-f.ux, -f.uz, f.txz, f.szz, f.sxx];
                    assert!(v.iter().all(|c| c.im == 0.0), "{f:?}");
                    v.map(|c| c.re)
                };
                for z in [0.2, 0.5, 0.8] {
                    let e = 1e-5;
                    let (v, vp, vm) = (y(z), y(z + e), y(z - e));
                    let (u, w, t, s) = (v[0] / k, v[1] / k, v[2], v[3]);
                    let want = [
                        k * (t / c55 - k * w),
                        k * (s + c13 * k * u) / c33,
                        k * k * (1.0 - c13 * c13 / c33) * u - c13 * k / c33 * s,
                        k * t,
                    ];
                    for r in 0..4 {
                        let d = (vp[r] - vm[r]) / (2.0 * e);
                        assert!(
                            (d - want[r]).abs() < 1e-6 * (1.0 + want[r].abs()),
                            "{c33} {c13} {c55} r {r} k {k} z {z}"
                        );
                    }
                    let x_want = -k * u + c13 * (s + c13 * k * u) / c33;
                    assert!((v[4] - x_want).abs() < 1e-10);
                }
                let (top, bot) = (y(0.0), y(1.0));
                assert!(top[2].abs() < 1e-12 && (top[3] - 1.0).abs() < 1e-12);
                let (i, j) = if bottom == Bottom::NoSlip { (0, 1) } else { (1, 2) };
                assert!(bot[i].abs() < 1e-12 && bot[j].abs() < 1e-12, "{bot:?}");
            }
        }
    }
}

#[test]
fn orthotropic_with_isotropic_constants_is_isotropic() {
    let xs: Vec<f64> = (-30..=30).map(|i| i as f64 * 0.1).collect();
    let nu = 1.0 / 3.0;
    // c11 = c33 = E/(1 - nu^2), c13 = nu c11, c55 = (1 - nu) c11 / 2: with c11 = 3, (3, 3, 1, 1).
    for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
        let iso = response(&Medium::isotropic(nu), bottom, 2.0, 2.0, 1.54, &xs).unwrap();
        let ortho = Medium::Orthotropic { c11: 3.0, c33: 3.0, c13: 1.0, c55: 1.0 };
        let o = response(&ortho, bottom, 2.0, 2.0, 1.54, &xs).unwrap();
        let near = Medium::Orthotropic { c11: 3.0, c33: 3.0 * (1.0 + 1e-6), c13: 1.0, c55: 1.0 };
        let n = response(&near, bottom, 2.0, 2.0, 1.54, &xs).unwrap();
        for (i, x) in xs.iter().enumerate() {
            for (a, b, c) in [
                (iso.sigma_zz[i], o.sigma_zz[i], n.sigma_zz[i]),
                (iso.sigma_xz[i], o.sigma_xz[i], n.sigma_xz[i]),
                (iso.sigma_xx[i], o.sigma_xx[i], n.sigma_xx[i]),
            ] {
                assert!((a - b).abs() < 1e-12, "{bottom:?} x {x}: {a} vs {b}");
                assert!((a - c).abs() < 1e-5, "{bottom:?} x {x}: near-isotropic {c} vs {a}");
            }
        }
    }
}

/// Affine map: `(c11, c33, c13, c55) = (1, a^4, a^2 nu, a^2 (1 - nu)/2)` is the isotropic medium
/// with z stretched by `a`, so `h sigma_zz/F0 (x/h) = a Phi_zz(a x/h)`, `h sigma_xz/F0 = Phi_xz(a x/h)`,
/// `h sigma_xx/F0 = Phi_xx(a x/h) / a`, `Phi` the isotropic profiles at the same `z/h`, window `a l`.
#[test]
fn stretched_isotropic_medium() {
    let (a, nu) = (1.3f64, 0.25);
    let m = Medium::Orthotropic { c11: 1.0, c33: a.powi(4), c13: a * a * nu, c55: a * a * (1.0 - nu) / 2.0 };
    let xs: Vec<f64> = (-20..=20).map(|i| i as f64 * 0.1).collect();
    let axs: Vec<f64> = xs.iter().map(|x| a * x).collect();
    for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
        for (z, l) in [(1.0, 0.5), (0.4, 0.0)] {
            let o = response(&m, bottom, 1.0, z, l, &xs).unwrap();
            let i = response(&Medium::isotropic(nu), bottom, 1.0, z, a * l, &axs).unwrap();
            for (n, x) in xs.iter().enumerate() {
                assert!((o.sigma_zz[n] - a * i.sigma_zz[n]).abs() < 1e-10, "{bottom:?} z {z} x {x}");
                assert!((o.sigma_xz[n] - i.sigma_xz[n]).abs() < 1e-10, "{bottom:?} z {z} x {x}");
                assert!((o.sigma_xx[n] - i.sigma_xx[n] / a).abs() < 1e-10, "{bottom:?} z {z} x {x}");
            }
        }
    }
}

/// With the frictionless bottom the layer is the mirror half of a traction-only strip, whose
/// stresses depend on the medium only through its characteristic roots (Lekhnitskii): two
/// different media with the same roots (here real-distinct, and complex) give the same
/// frictionless response, but different no-slip ones.
#[test]
fn frictionless_stress_depends_only_on_the_roots() {
    let xs: Vec<f64> = (-20..=20).map(|i| i as f64 * 0.1).collect();
    // Same C = c11/c33 and B = (c11 c33 - c13^2 - 2 c13 c55) / (2 c33 c55): c55 from c13.
    for (c33, two_b) in [(0.5, 3.0), (1.5, 0.9)] {
        let c55_of = |c13: f64| (c33 - c13 * c13) / (two_b * c33 + 2.0 * c13);
        let m1 = Medium::Orthotropic { c11: 1.0, c33, c13: 0.1, c55: c55_of(0.1) };
        let m2 = Medium::Orthotropic { c11: 1.0, c33, c13: 0.4, c55: c55_of(0.4) };
        let (r1, r2) = (m1.roots().unwrap(), m2.roots().unwrap());
        assert!((r1.0 - r2.0).norm() < 1e-12 && (r1.1 - r2.1).norm() < 1e-12);
        let (a, b) = (
            response(&m1, Bottom::Frictionless, 1.0, 0.7, 0.3, &xs).unwrap(),
            response(&m2, Bottom::Frictionless, 1.0, 0.7, 0.3, &xs).unwrap(),
        );
        let (c, d) = (
            response(&m1, Bottom::NoSlip, 1.0, 0.7, 0.3, &xs).unwrap(),
            response(&m2, Bottom::NoSlip, 1.0, 0.7, 0.3, &xs).unwrap(),
        );
        let mut no_slip_diff = 0.0f64;
        for (n, x) in xs.iter().enumerate() {
            assert!((a.sigma_zz[n] - b.sigma_zz[n]).abs() < 1e-10, "roots {r1:?}, x {x}");
            assert!((a.sigma_xz[n] - b.sigma_xz[n]).abs() < 1e-10);
            assert!((a.sigma_xx[n] - b.sigma_xx[n]).abs() < 1e-10);
            no_slip_diff = no_slip_diff.max((c.sigma_zz[n] - d.sigma_zz[n]).abs());
        }
        assert!(no_slip_diff > 1e-3, "no-slip responses should differ: {no_slip_diff}");
    }
}

/// A dependency-free normal deviate stream (splitmix64 + Box-Muller).
struct Normal(u64);
impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u1, u2) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

fn synthetic(nu: f64, noise: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let xs: Vec<f64> = (-40..=40).map(|i| i as f64 * 0.05).collect();
    let p = response(&Medium::isotropic(nu), Bottom::NoSlip, 1.0, 1.0, 0.77, &xs).unwrap();
    let mut g = Normal(seed);
    xs.iter().zip(&p.sigma_zz).map(|(&x, &v)| (x, v + noise * g.next(), noise)).collect()
}

#[test]
fn fit_recovers_nu() {
    let data = synthetic(0.2, 0.003, 7);
    let f: Fit = fit(Bottom::NoSlip, MediumKind::Isotropic, &data, 1.0, 0.77).unwrap();
    let nu = f.params[0].value;
    let err = f.params[0].stderr.expect("nu is determined on the no-slip bottom");
    println!("fit: nu = {nu:.4} +- {err:.4}, reduced chi2 {:.3}, {} evaluations", f.reduced_chi2, f.evaluations);
    assert!((nu - 0.2).abs() < 3.0 * err && err < 0.05, "nu = {nu} +- {err}");
    assert!(f.weighted && f.n_points == 81);
    assert!(f.reduced_chi2 > 0.6 && f.reduced_chi2 < 1.5, "{}", f.reduced_chi2);
    // Without noise the fit is exact.
    let exact = fit(Bottom::NoSlip, MediumKind::Isotropic, &synthetic(0.2, 0.0, 1), 1.0, 0.77);
    assert!(exact.is_ok_and(|f| (f.params[0].value - 0.2).abs() < 1e-5 && f.chi2 < 1e-12));
    // The frictionless profile does not depend on nu: no error bar.
    let fr = fit(Bottom::Frictionless, MediumKind::Isotropic, &data, 1.0, 0.77).unwrap();
    assert!(fr.params[0].stderr.is_none(), "{:?}", fr.params);
}

#[test]
fn orthotropic_fit_is_at_least_as_good() {
    let data = synthetic(0.2, 0.003, 11);
    let iso = fit(Bottom::NoSlip, MediumKind::Isotropic, &data, 1.0, 0.77).unwrap();
    let ortho = fit(Bottom::NoSlip, MediumKind::Orthotropic, &data, 1.0, 0.77).unwrap();
    println!("iso chi2 {:.3}, ortho chi2 {:.3} ({} evaluations)", iso.chi2, ortho.chi2, ortho.evaluations);
    assert!(ortho.chi2 <= iso.chi2 + 1e-9 && ortho.params.len() == 3);
}

#[test]
fn bad_input_is_refused() {
    let m = Medium::isotropic(0.3);
    let e = |r: Result<Profiles, ElasticError>| r.unwrap_err().to_string();
    assert!(e(response(&m, Bottom::NoSlip, 1.0, 0.0, 0.0, &[0.0])).contains("z/h = 0"));
    assert!(e(response(&m, Bottom::NoSlip, 1.0, 1.5, 0.0, &[0.0])).contains("z/h = 1.5"));
    assert!(e(response(&m, Bottom::NoSlip, -1.0, 0.5, 0.0, &[0.0])).contains("h = -1"));
    assert!(e(response(&m, Bottom::NoSlip, 1.0, 0.5, -0.1, &[0.0])).contains("l/h = -0.1"));
    assert!(e(response(&m, Bottom::NoSlip, 1.0, 0.5, 0.0, &[f64::NAN])).contains("x = NaN"));
    assert!(e(response(&Medium::isotropic(1.0), Bottom::NoSlip, 1.0, 0.5, 0.0, &[0.0])).contains("nu = 1"));
    let bad = Medium::Orthotropic { c11: 1.0, c33: 1.0, c13: 1.2, c55: 0.3 };
    assert!(e(response(&bad, Bottom::NoSlip, 1.0, 0.5, 0.0, &[0.0])).contains("not positive definite"));
    let decoupled = Medium::Orthotropic { c11: 1.0, c33: 1.0, c13: -0.3, c55: 0.3 };
    assert!(e(response(&decoupled, Bottom::NoSlip, 1.0, 0.5, 0.0, &[0.0])).contains("c13 + c55 = 0"));
    assert!(fit(Bottom::NoSlip, MediumKind::Isotropic, &[(0.0, 1.0, 0.1)], 1.0, 0.77).is_err());
}

// ---------------------------------------------------------------------------------------------
// Rotated orthotropic media (issue 15 item 3). The references below are built here from the
// definitions: the tensor rule for the rotated stiffness, the Moebius map of the roots, the
// constitutive law and equilibrium for the Fourier solution, Lekhnitskii's radial stress for
// the half-plane.

/// A valid orthotropic medium with distinct real-ish roots and a stiff vertical axis.
const ORTHO: (f64, f64, f64, f64) = (1.0, 2.0, 0.3, 0.4);

fn rotated(theta_deg: f64) -> Medium {
    let (c11, c33, c13, c55) = ORTHO;
    Medium::RotatedOrthotropic { c11, c33, c13, c55, theta_deg }
}

/// The lab Voigt stiffness `[[c11, c13, c15], [c13, c33, c35], [c15, c35, c55]]` of the
/// orthotropic `(c11, c33, c13, c55)` whose axis 3 lies along `(sin t, cos t)` in `(x, z)`, by
/// `C'_ijkl = R_ia R_jb R_kc R_ld C_abcd` on the full tensor.
fn tensor_rotation(c11: f64, c33: f64, c13: f64, c55: f64, theta_deg: f64) -> [[f64; 3]; 3] {
    let (s, c) = theta_deg.to_radians().sin_cos();
    // Columns: material axis 1 = (c, -s), axis 3 = (s, c).
    let r = [[c, s], [-s, c]];
    let voigt = |i: usize, j: usize| if i == j { i } else { 2 };
    let cm = [[c11, c13, 0.0], [c13, c33, 0.0], [0.0, 0.0, c55]];
    let lab = |i: usize, j: usize, k: usize, l: usize| {
        let mut sum = 0.0;
        for a in 0..2 {
            for b in 0..2 {
                for cc in 0..2 {
                    for d in 0..2 {
                        sum += r[i][a] * r[j][b] * r[k][cc] * r[l][d] * cm[voigt(a, b)][voigt(cc, d)];
                    }
                }
            }
        }
        sum
    };
    let pairs = [(0, 0), (1, 1), (0, 1)];
    let mut out = [[0.0; 3]; 3];
    for (m, &(i, j)) in pairs.iter().enumerate() {
        for (n, &(k, l)) in pairs.iter().enumerate() {
            out[m][n] = lab(i, j, k, l);
        }
    }
    out
}

#[test]
fn rotated_stiffness_is_the_tensor_rule() {
    for theta in [0.0, 13.0, -37.0, 45.0, 90.0, 151.0] {
        let (c11, c33, c13, c55) = ORTHO;
        let st = Stiffness::rotated_orthotropic(c11, c33, c13, c55, f64::to_radians(theta));
        let t = tensor_rotation(c11, c33, c13, c55, theta);
        let got = [[st.c11, st.c13, st.c15], [st.c13, st.c33, st.c35], [st.c15, st.c35, st.c55]];
        for i in 0..3 {
            for j in 0..3 {
                assert!((got[i][j] - t[i][j]).abs() < 1e-14, "theta {theta}: C{i}{j} {} vs {}", got[i][j], t[i][j]);
            }
        }
    }
    assert_eq!(
        rotated(0.0).stiffness().unwrap(),
        Medium::Orthotropic { c11: 1.0, c33: 2.0, c13: 0.3, c55: 0.4 }.stiffness().unwrap()
    );
    assert!(rotated(0.0).stiffness().unwrap().is_orthotropic());
}

/// The lab roots of the rotated medium are the Moebius images `mu = (mu_m c + s)/(c - mu_m s)`
/// of the material roots (`p = i mu`), computed here from the orthotropic closed form.
#[test]
fn rotated_roots_are_the_moebius_images() {
    let (c11, c33, c13, c55) = ORTHO;
    for (c33, c55) in [(c33, c55), (1.0, 0.8), (0.5, 0.2)] {
        let (q1, q2) = Medium::Orthotropic { c11, c33, c13, c55 }.roots().unwrap();
        for theta in [7.0, 30.0, -52.0, 90.0] {
            let m = Medium::RotatedOrthotropic { c11, c33, c13, c55, theta_deg: theta };
            let (p1, p2) = m.roots().unwrap();
            let (s, c) = f64::to_radians(theta).sin_cos();
            let i = c64::new(0.0, 1.0);
            let map = |q: c64| {
                let mu_m = -i * q;
                i * (mu_m * c + s) / (c64::new(c, 0.0) - mu_m * s)
            };
            let (w1, w2) = (map(q1), map(q2));
            let d = ((p1 - w1).norm() + (p2 - w2).norm()).min((p1 - w2).norm() + (p2 - w1).norm());
            assert!(d < 1e-10, "c33 {c33} c55 {c55} theta {theta}: roots {p1} {p2}, Moebius {w1} {w2}");
        }
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Largest difference of the three stress components of two responses on the same grid.
fn max_stress_diff(a: &Profiles, b: &Profiles) -> f64 {
    max_diff(&a.sigma_zz, &b.sigma_zz).max(max_diff(&a.sigma_xz, &b.sigma_xz)).max(max_diff(&a.sigma_xx, &b.sigma_xx))
}

#[test]
fn theta_zero_is_the_orthotropic_solution() {
    let (c11, c33, c13, c55) = ORTHO;
    let ortho = Medium::Orthotropic { c11, c33, c13, c55 };
    let xs: Vec<f64> = (-30..=30).map(|i| i as f64 * 0.1).collect();
    for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
        let o = response(&ortho, bottom, 1.0, 1.0, 0.77, &xs).unwrap();
        assert_eq!(response(&rotated(0.0), bottom, 1.0, 1.0, 0.77, &xs).unwrap(), o);
        // A tiny angle goes through the general root finder and the complex spectrum.
        let r = response(&rotated(1e-6), bottom, 1.0, 1.0, 0.77, &xs).unwrap();
        assert!(max_diff(&r.sigma_zz, &o.sigma_zz) < 1e-8, "{bottom:?}");
        assert!(max_diff(&r.sigma_xz, &o.sigma_xz) < 1e-8 && max_diff(&r.sigma_xx, &o.sigma_xx) < 1e-8);
    }
    assert_eq!(
        peak(&rotated(0.0), Bottom::NoSlip, 1.0, 0.77).unwrap(),
        peak(&ortho, Bottom::NoSlip, 1.0, 0.77).unwrap()
    );
}

#[test]
fn rotated_isotropic_medium_is_isotropic() {
    // nu = 1/3: (c11, c33, c13, c55) = (3, 3, 1, 1).
    let iso = Medium::isotropic(1.0 / 3.0);
    let xs: Vec<f64> = (-30..=30).map(|i| i as f64 * 0.1).collect();
    for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
        let i = response(&iso, bottom, 1.0, 0.8, 0.3, &xs).unwrap();
        for theta in [17.0, 45.0, -60.0, 90.0] {
            let m = Medium::RotatedOrthotropic { c11: 3.0, c33: 3.0, c13: 1.0, c55: 1.0, theta_deg: theta };
            let r = response(&m, bottom, 1.0, 0.8, 0.3, &xs).unwrap();
            let d = max_stress_diff(&r, &i);
            assert!(d < 1e-9, "{bottom:?} theta {theta}: differs by {d}");
        }
    }
}

#[test]
fn rotation_by_90_degrees_exchanges_c11_and_c33() {
    let (c11, c33, c13, c55) = ORTHO;
    let exchanged = Medium::Orthotropic { c11: c33, c33: c11, c13, c55 };
    let xs: Vec<f64> = (-30..=30).map(|i| i as f64 * 0.1).collect();
    for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
        for theta in [90.0, -90.0] {
            let r = response(&rotated(theta), bottom, 1.0, 1.0, 0.77, &xs).unwrap();
            let o = response(&exchanged, bottom, 1.0, 1.0, 0.77, &xs).unwrap();
            let d = max_stress_diff(&r, &o);
            assert!(d < 1e-9, "{bottom:?} theta {theta}: differs by {d}");
        }
    }
}

/// `-theta` is the mirror image: `sigma_zz, sigma_xx (x) -> (-x)`, `sigma_xz (x) -> -(-x)`; the
/// peak moves to `-x` with the same height and width, and a tilt moves it off the axis.
#[test]
fn minus_theta_is_the_mirror_image() {
    let xs: Vec<f64> = (-30..=30).map(|i| i as f64 * 0.1).collect();
    for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
        for (z, l) in [(1.0, 0.77), (0.5, 0.0)] {
            let p = response(&rotated(25.0), bottom, 1.0, z, l, &xs).unwrap();
            let m = response(&rotated(-25.0), bottom, 1.0, z, l, &xs).unwrap();
            let n = xs.len();
            for (i, x) in xs.iter().enumerate() {
                let j = n - 1 - i;
                assert!((p.sigma_zz[i] - m.sigma_zz[j]).abs() < 1e-12, "{bottom:?} z {z} x {x}");
                assert!((p.sigma_xx[i] - m.sigma_xx[j]).abs() < 1e-12);
                assert!((p.sigma_xz[i] + m.sigma_xz[j]).abs() < 1e-12);
            }
            let asym = (0..n).fold(0.0f64, |a, i| a.max((p.sigma_zz[i] - p.sigma_zz[n - 1 - i]).abs()));
            assert!(asym > 1e-3, "{bottom:?} z {z}: the tilted profile should be asymmetric ({asym})");
        }
        let (a, b) =
            (peak(&rotated(25.0), bottom, 1.0, 0.77).unwrap(), peak(&rotated(-25.0), bottom, 1.0, 0.77).unwrap());
        println!("{bottom:?} theta 25: {a:?}");
        assert!(a.x_over_h > 0.02 && (a.x_over_h + b.x_over_h).abs() < 1e-8, "{a:?} {b:?}");
        assert!((a.height - b.height).abs() < 1e-12 && (a.fwhm_over_h - b.fwhm_over_h).abs() < 1e-8, "{a:?} {b:?}");
    }
}

/// Forces and moment on the part of the layer above the bottom: `int sigma_zz dx = F0`,
/// `int sigma_xz dx = 0` (the load is vertical, also on the no-slip bottom, which takes no net
/// horizontal force), and `int x sigma_zz dx = 0` (moment about the point under the load: the
/// skewed profile keeps its mean under the load).
#[test]
fn rotated_global_equilibrium() {
    let dx = 0.05;
    let xs: Vec<f64> = (-800..=800).map(|i| i as f64 * dx).collect();
    for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
        for (theta, z, l) in [(25.0, 1.0, 0.77), (-60.0, 0.5, 0.0), (10.0, 1.0, 0.0)] {
            let p = response(&rotated(theta), bottom, 1.0, z, l, &xs).unwrap();
            let int_zz: f64 = p.sigma_zz.iter().sum::<f64>() * dx;
            let int_xz: f64 = p.sigma_xz.iter().sum::<f64>() * dx;
            let moment: f64 = xs.iter().zip(&p.sigma_zz).map(|(x, s)| x * s).sum::<f64>() * dx;
            println!("{bottom:?} theta {theta} z {z}: {int_zz} {int_xz} {moment}");
            assert!((int_zz - 1.0).abs() < 1e-9, "{bottom:?} theta {theta} z {z}: int sigma_zz = {int_zz}");
            assert!(int_xz.abs() < 1e-9, "{bottom:?} theta {theta} z {z}: int sigma_xz = {int_xz}");
            assert!(moment.abs() < 1e-9, "{bottom:?} theta {theta} z {z}: int x sigma_zz = {moment}");
        }
    }
}

/// The general Fourier solution against the definitions only: with `v = -u`,
/// `v_x^ = i U`, `v_z^ = W` (`U = -ux/k`, `W = -uz/k`), the strains `e_xx^ = -k U`,
/// `e_zz^ = W'`, `gamma^ = i (U' + k W)` (z-derivatives by central differences), the stresses
/// `s^ = C e^` with the tensor-rotated `C`, and equilibrium `i k s_xx^ + s_xz^' = 0`,
/// `i k s_xz^ + s_zz^' = 0`; plus the boundary conditions.
#[test]
fn rotated_fourier_solution_solves_the_navier_equations() {
    let (c11, c33, c13, c55) = ORTHO;
    let i = c64::new(0.0, 1.0);
    for theta in [25.0, -70.0] {
        let c = tensor_rotation(c11, c33, c13, c55, theta);
        let m = rotated(theta);
        for bottom in [Bottom::NoSlip, Bottom::Frictionless] {
            for k in [0.05, 0.7, 3.0, 12.0] {
                let f = |z: f64| fourier(&m, bottom, k, z).unwrap();
                for z in [0.2, 0.5, 0.8] {
                    let e = 1e-5;
                    let (v, vp, vm) = (f(z), f(z + e), f(z - e));
                    let d = |g: fn(&granresp::elastic::FourierStress) -> c64| (g(&vp) - g(&vm)) / (2.0 * e);
                    let u = -v.ux / k;
                    let (du, dw) = (-d(|s| s.ux) / k, -d(|s| s.uz) / k);
                    let w = -v.uz / k;
                    let strain = [-u * k, dw, i * (du + w * k)];
                    let s = |row: usize| (0..3).fold(c64::new(0.0, 0.0), |a, n| a + strain[n] * c[row][n]);
                    let tol = 1e-6 * (1.0 + v.szz.norm() + v.sxx.norm() + v.txz.norm());
                    assert!(
                        (s(0) - v.sxx).norm() < tol,
                        "theta {theta} {bottom:?} k {k} z {z}: sxx {} vs {}",
                        s(0),
                        v.sxx
                    );
                    assert!((s(1) - v.szz).norm() < tol, "theta {theta} {bottom:?} k {k} z {z}: szz");
                    assert!((s(2) - i * v.txz).norm() < tol, "theta {theta} {bottom:?} k {k} z {z}: sxz");
                    let eq_x = i * k * v.sxx + i * d(|s| s.txz);
                    let eq_z = i * k * i * v.txz + d(|s| s.szz);
                    assert!(
                        eq_x.norm() < tol * k.max(1.0) && eq_z.norm() < tol * k.max(1.0),
                        "theta {theta} k {k} z {z}"
                    );
                }
                let (top, bot) = (f(0.0), f(1.0));
                assert!(top.txz.norm() < 1e-12 && (top.szz - 1.0).norm() < 1e-12, "{top:?}");
                let bc = if bottom == Bottom::NoSlip { [bot.ux, bot.uz] } else { [bot.uz, bot.txz] };
                assert!(bc.iter().all(|v| v.norm() < 1e-12), "{bot:?}");
            }
        }
    }
}

/// Lekhnitskii's point force on an anisotropic half-plane: the stress is radial,
/// `sigma = g(n) n n / r` with `g(n) = (A n_x + B n_z) / L(n)`, `L(n) = n n : S : n n` the
/// compliance along `n = (x, z)/r` (checked outside this crate with sympy: it satisfies the
/// anisotropic compatibility equation), `A, B` from `int g n dphi = (0, F0)` over the half
/// circle. The layer minus the half-plane is a regular field with zero traction at the top,
/// so near the top its `sigma_zz` is `O(z^2)` (as for Flamant): halving z divides the largest
/// deviation of `sigma_zz` by about 4 and of `sigma_xz` by about 2.
#[test]
fn thin_rotated_layer_tends_to_the_anisotropic_half_plane() {
    let (c11, c33, c13, c55) = ORTHO;
    let theta = 30.0;
    let c = tensor_rotation(c11, c33, c13, c55, theta);
    // Compliance S = C^-1 (3x3, by cofactors).
    let det = c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1]) - c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0])
        + c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0]);
    let cof = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (k0, k1) = ((j + 1) % 3, (j + 2) % 3);
        c[r0][k0] * c[r1][k1] - c[r0][k1] * c[r1][k0]
    };
    let s = |i: usize, j: usize| cof(j, i) / det;
    let compliance = |nx: f64, nz: f64| {
        let sv = [nx * nx, nz * nz, nx * nz];
        let e: Vec<f64> = (0..3).map(|r| (0..3).map(|q| s(r, q) * sv[q]).sum()).collect();
        e[0] * nx * nx + e[1] * nz * nz + e[2] * nx * nz
    };
    // I_ab = int n_a n_b / L dphi over (-pi/2, pi/2), n = (sin phi, cos phi), Simpson.
    let n_int = 4000;
    let (mut ixx, mut ixz, mut izz) = (0.0, 0.0, 0.0);
    for j in 0..=n_int {
        let phi = -PI / 2.0 + PI * j as f64 / n_int as f64;
        let w = if j == 0 || j == n_int {
            1.0
        } else if j % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let (nx, nz) = phi.sin_cos();
        let l = compliance(nx, nz);
        ixx += w * nx * nx / l;
        ixz += w * nx * nz / l;
        izz += w * nz * nz / l;
    }
    let h = PI / n_int as f64 / 3.0;
    let (ixx, ixz, izz) = (ixx * h, ixz * h, izz * h);
    let d = ixx * izz - ixz * ixz;
    let (a, b) = (-ixz / d, ixx / d);
    let half_plane = |x: f64, z: f64| {
        let r = (x * x + z * z).sqrt();
        let (nx, nz) = (x / r, z / r);
        let g = (a * nx + b * nz) / compliance(nx, nz);
        (g * nz * nz / r, g * nx * nz / r, g * nx * nx / r)
    };
    let xs: Vec<f64> = (-40..=40).map(|i| i as f64 * 0.0125).collect();
    let mut dev = Vec::new();
    for z in [0.05, 0.025] {
        let p = response(&rotated(theta), Bottom::NoSlip, 1.0, z, 0.0, &xs).unwrap();
        let (mut dzz, mut dxz, mut zz_max) = (0.0f64, 0.0f64, 0.0f64);
        for (i, &x) in xs.iter().enumerate() {
            let (zz, xz, _) = half_plane(x, z);
            dzz = dzz.max((p.sigma_zz[i] - zz).abs());
            dxz = dxz.max((p.sigma_xz[i] - xz).abs());
            zz_max = zz_max.max(zz);
        }
        println!(
            "z = {z}: half-plane peak {zz_max:.4}, max |dev| zz {dzz:.3e} ({:.1e} of peak), xz {dxz:.3e}",
            dzz / zz_max
        );
        assert!(dzz / zz_max < 4.0 * z * z * z, "z {z}: sigma_zz deviates by {dzz}");
        dev.push((dzz, dxz));
    }
    let (p, q) = (dev[0], dev[1]);
    assert!((p.0 / q.0 - 4.0).abs() < 0.6, "sigma_zz deviation ratio {}", p.0 / q.0);
    assert!((p.1 / q.1 - 2.0).abs() < 0.4, "sigma_xz deviation ratio {}", p.1 / q.1);
}

fn synthetic_rotated(theta: f64, noise: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let xs: Vec<f64> = (-40..=40).map(|i| i as f64 * 0.05).collect();
    let m = Medium::RotatedOrthotropic { c11: 1.0, c33: 1.5, c13: 0.35, c55: 0.35, theta_deg: theta };
    let p = response(&m, Bottom::NoSlip, 1.0, 1.0, 0.77, &xs).unwrap();
    let mut g = Normal(seed);
    xs.iter().zip(&p.sigma_zz).map(|(&x, &v)| (x, v + noise * g.next(), noise)).collect()
}

#[test]
fn rotated_fit_recovers_theta() {
    let f = fit(Bottom::NoSlip, MediumKind::RotatedOrthotropic, &synthetic_rotated(15.0, 0.003, 5), 1.0, 0.77).unwrap();
    let names: Vec<&str> = f.params.iter().map(|p| p.name).collect();
    assert_eq!(names, ["c33_over_c11", "c13_over_c11", "c55_over_c11", "theta_deg"]);
    let th = &f.params[3];
    let err = th.stderr.expect("theta is determined");
    println!("fit: {:?}, reduced chi2 {:.3}, {} evaluations", f.params, f.reduced_chi2, f.evaluations);
    assert!((th.value - 15.0).abs() < 3.0 * err && err < 5.0, "theta = {} +- {err}", th.value);
    assert!(f.reduced_chi2 > 0.6 && f.reduced_chi2 < 1.5, "{}", f.reduced_chi2);
    assert!(matches!(f.medium, Medium::RotatedOrthotropic { .. }));
    // The untilted fit of the same data is worse.
    let o = fit(Bottom::NoSlip, MediumKind::Orthotropic, &synthetic_rotated(15.0, 0.003, 5), 1.0, 0.77).unwrap();
    assert!(o.chi2 > f.chi2 + 9.0, "orthotropic chi2 {} vs rotated {}", o.chi2, f.chi2);
    // Axes beyond 45 deg are reported as the exchanged medium within (-45, 45]: data made at
    // 70 deg (c33/c11 = 1.5) come back near -20 deg with c33/c11 near 1/1.5.
    let g = fit(Bottom::NoSlip, MediumKind::RotatedOrthotropic, &synthetic_rotated(70.0, 0.0, 1), 1.0, 0.77).unwrap();
    let Medium::RotatedOrthotropic { c33, theta_deg, .. } = g.medium else { panic!("{:?}", g.medium) };
    println!("70 deg: {:?} chi2 {}", g.medium, g.chi2);
    assert!(theta_deg > -45.0 && theta_deg <= 45.0, "{theta_deg}");
    assert!((theta_deg + 20.0).abs() < 1.0 && (c33 - 1.0 / 1.5).abs() < 0.03, "{:?}", g.medium);
}

#[test]
fn bad_rotations_are_refused() {
    let e = |m: Medium| response(&m, Bottom::NoSlip, 1.0, 0.5, 0.0, &[0.0]).unwrap_err().to_string();
    assert!(e(rotated(f64::NAN)).contains("theta = NaN"), "{}", e(rotated(f64::NAN)));
    assert!(e(rotated(f64::INFINITY)).contains("theta = inf"));
    assert!(e(rotated(200.0)).contains("[-180, 180]"));
    let bad = Medium::RotatedOrthotropic { c11: 1.0, c33: 1.0, c13: 1.2, c55: 0.3, theta_deg: 10.0 };
    assert!(e(bad).contains("not positive definite"));
}

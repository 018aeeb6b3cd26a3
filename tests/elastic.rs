//! The elastic layer (issue 4 item 5): reference values, the Flamant limit, equilibrium, the
//! orthotropic solution against exact invariances, and the fit.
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

use granresp::elastic::{
    Bottom, ElasticError, Fit, Medium, MediumKind, fit, fourier, peak, plane_strain_to_2d, response,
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
                assert!((f.szz - 1.0).abs() < 1e-9 && f.txz.abs() < 1e-6, "{m:?} {bottom:?} k->0 z {z}: {f:?}");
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
                    assert!(f.imag < 1e-10, "{f:?}");
                    [-f.ux, -f.uz, f.txz, f.szz, f.sxx]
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
    let e = |r: Result<granresp::elastic::Profiles, ElasticError>| r.unwrap_err().to_string();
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

//! The Fourier-space solution of one wavenumber: characteristic roots, the four-term general
//! solution, and the 4x4 boundary-value system (solved with faer's partial-pivoting LU).
//!
//! Lengths are in units of `h` (the layer is `0 <= z <= 1`), the load is `F0 = 1`, and the
//! elastic constants are divided by `c11` (the stresses of a prescribed-load problem do not
//! depend on the overall modulus).
//!
//! The unknowns are the compression-positive stress `s = -sigma` and `v = -u`, which obey the
//! usual equations `s = C : eps(v)`, `div s = 0`. With `v_x = i U(z) e^{ikx}`,
//! `v_z = W(z) e^{ikx}` (k > 0) the Navier equations are the real
//! ODEs `c55 U'' - c11 k^2 U + k (c13 + c55) W' = 0`, `c33 W'' - c55 k^2 W - k (c13 + c55) U' = 0`,
//! and the stress transforms are `sigma_zz^ = S = -c13 k U + c33 W'`, `sigma_xz^ = i T` with
//! `T = c55 (U' + k W)`, `sigma_xx^ = X = -c11 k U + c13 W'`. A mode `e^{-k p z}` has
//! polarisation `(a, b) = ((c13 + c55) p, c55 p^2 - c11)` where `p^2` solves
//! `c33 c55 p^4 - (c11 c33 - c13^2 - 2 c13 c55) p^2 + c11 c55 = 0`, i.e. `p = ±q1, ±q2` with
//! `Re q > 0`. The basis is `e^{-k q z}` (decaying away from the top) and `e^{-k q (1 - z)}`
//! (decaying away from the bottom), so no exponential ever exceeds 1; the two roots of each
//! family enter through `phi(q1)` and the divided difference `(phi(q2) - phi(q1)) / (q2 - q1)`,
//! which stays a valid, independent solution as `q2 -> q1` (it tends to the `z e^{-kqz}`
//! solution of the isotropic double root), so isotropic, near-isotropic, real and complex roots
//! all go through the same code.

use crate::elastic::medium::{Bottom, ElasticError, Medium};
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};

/// Stress transforms at one `(k h, z / h)`, for `F0 = 1`, in units of `F0` (i.e. `sigma^ / F0`,
/// the transform of `h sigma / F0` over `x / h`): `sigma_zz^ = szz`, `sigma_xz^ = i txz`,
/// `sigma_xx^ = sxx`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FourierStress {
    /// `sigma_zz^(k, z) / F0` (even in k; equals 1 at k -> 0 at every depth).
    pub szz: f64,
    /// `T` with `sigma_xz^ = i T` (odd in k; tends to 0 at k -> 0).
    pub txz: f64,
    /// `sigma_xx^(k, z) / F0`.
    pub sxx: f64,
    /// Horizontal displacement: `u_x^ = i ux F0 / (c11 k)` (`c11` in the medium's own unit;
    /// the true displacement, so with the compression-positive stresses
    /// `sigma = -C : eps(u)`, e.g. `sigma_zz^ = -(c13 (i k) u_x^ + c33 d/dz u_z^)`).
    pub ux: f64,
    /// Vertical displacement, positive downward (along z): `u_z^ = uz F0 / (c11 k)`.
    pub uz: f64,
    /// Largest imaginary part dropped from the five (complex roots give complex
    /// intermediate values; the exact result is real): a rounding diagnostic.
    pub imag: f64,
}

/// The normalised medium and its characteristic roots.
#[derive(Clone, Debug)]
pub(crate) struct Kernel {
    c33: f64,
    c13: f64,
    c55: f64,
    /// `c13 + c55` (the coupling; `c11 = 1`).
    c: f64,
    pub(crate) q1: c64,
    pub(crate) q2: c64,
    bottom: Bottom,
}

type V5 = [c64; 5];

fn re(x: f64) -> c64 {
    c64::new(x, 0.0)
}

/// `sinh(x) / x` for `|x| < 0.1` (series, error < 1e-17).
fn sinhc_small(x: c64) -> c64 {
    let x2 = x * x;
    re(1.0) + x2 * (re(1.0 / 6.0) + x2 * (re(1.0 / 120.0) + x2 * (re(1.0 / 5040.0) + x2 * re(1.0 / 362880.0))))
}

impl Kernel {
    /// `c = (1, c33, c13, c55)` normalised by `c11`; validated by the caller.
    pub(crate) fn new(c33: f64, c13: f64, c55: f64, bottom: Bottom) -> Result<Kernel, ElasticError> {
        let c = c13 + c55;
        let half_b = (c33 - c13 * c13 - 2.0 * c13 * c55) / (2.0 * c33 * c55);
        let cc = 1.0 / c33;
        let mut disc = half_b * half_b - cc;
        if disc.abs() <= 1e-13 * (half_b * half_b).max(cc) {
            disc = 0.0; // the isotropic double root, exactly
        }
        let sq = if disc >= 0.0 { re(disc.sqrt()) } else { c64::new(0.0, (-disc).sqrt()) };
        let q1 = (re(half_b) + sq).sqrt();
        let q2 = (re(half_b) - sq).sqrt();
        if !(q1.re > 1e-9 && q2.re > 1e-9 && q1.is_finite() && q2.is_finite()) {
            return Err(ElasticError::Medium(format!(
                "characteristic roots q1 = {q1}, q2 = {q2} have no positive real part (not elliptic)"
            )));
        }
        Ok(Kernel { c33, c13, c55, c, q1, q2, bottom })
    }

    /// `(U k, W k, T, S, X)` per unit amplitude of the mode `e^{-k p z}` (the common factor
    /// `k e^{-kpz}` taken out).
    fn w(&self, p: c64) -> V5 {
        let (c33, c13, c55, c) = (self.c33, self.c13, self.c55, self.c);
        let p2 = p * p;
        [
            re(c) * p,
            re(c55) * p2 - re(1.0),
            -re(c55) * (re(1.0) + re(c13) * p2),
            -(re(c13 * c - c33) * p + re(c33 * c55) * p2 * p),
            -re(c55) * p * (re(1.0) + re(c13) * p2),
        ]
    }

    /// Divided difference `(w(p2) - w(p1)) / (p2 - p1)`, exact polynomial form.
    fn wdd(&self, p1: c64, p2: c64) -> V5 {
        let (c33, c13, c55, c) = (self.c33, self.c13, self.c55, self.c);
        let s1 = p1 + p2;
        let s2 = p1 * p1 + p1 * p2 + p2 * p2;
        [
            re(c),
            re(c55) * s1,
            -re(c55 * c13) * s1,
            -(re(c13 * c - c33) + re(c33 * c55) * s2),
            -re(c55) * (re(1.0) + re(c13) * s2),
        ]
    }

    /// `e^{-a q1}` and the divided difference `(e^{-a q2} - e^{-a q1}) / (q2 - q1)`, `a >= 0`.
    fn exp_pair(&self, a: f64) -> (c64, c64) {
        let (q1, q2) = (self.q1, self.q2);
        let e1 = (-re(a) * q1).exp();
        let d = q2 - q1;
        let x = re(0.5 * a) * d;
        let dd = if x.norm() < 0.05 {
            let qm = re(0.5) * (q1 + q2);
            -re(a) * (-re(a) * qm).exp() * sinhc_small(x)
        } else {
            ((-re(a) * q2).exp() - e1) / d
        };
        (e1, dd)
    }

    /// The four basis solutions evaluated at depth `z` (units of h), wavenumber `k` (units of 1/h).
    fn columns(&self, k: f64, z: f64) -> [V5; 4] {
        let (q1, q2) = (self.q1, self.q2);
        let (e_top, dd_top) = self.exp_pair(k * z);
        let (e_bot, dd_bot) = self.exp_pair(k * (1.0 - z));
        let (w1, w2, w12) = (self.w(q1), self.w(q2), self.wdd(q1, q2));
        let (m1, m2, m12) = (self.w(-q1), self.w(-q2), self.wdd(-q1, -q2));
        let mut cols = [[re(0.0); 5]; 4];
        for r in 0..5 {
            cols[0][r] = w1[r] * e_top;
            cols[1][r] = dd_top * w2[r] + e_top * w12[r];
            cols[2][r] = m1[r] * e_bot;
            cols[3][r] = dd_bot * m2[r] - e_bot * m12[r];
        }
        cols
    }

    /// Coefficients of the four basis solutions: the 4x4 system of the boundary conditions
    /// (top: `T = 0`, `S = 1`; bottom: `U = W = 0` (no-slip) or `W = T = 0` (frictionless)).
    fn coefficients(&self, k: f64) -> Result<[c64; 4], ElasticError> {
        let top = self.columns(k, 0.0);
        let bot = self.columns(k, 1.0);
        // Component indices: 0 U, 1 W, 2 T, 3 S.
        let rows: [(usize, &[V5; 4]); 4] = match self.bottom {
            Bottom::NoSlip => [(2, &top), (3, &top), (0, &bot), (1, &bot)],
            Bottom::Frictionless => [(2, &top), (3, &top), (1, &bot), (2, &bot)],
        };
        let m = Mat::<c64>::from_fn(4, 4, |i, j| rows[i].1[j][rows[i].0]);
        let rhs = Mat::<c64>::from_fn(4, 1, |i, _| if i == 1 { re(1.0) } else { re(0.0) });
        let sol = m.partial_piv_lu().solve(&rhs);
        let a = [sol[(0, 0)], sol[(1, 0)], sol[(2, 0)], sol[(3, 0)]];
        if a.iter().all(|v| v.is_finite()) { Ok(a) } else { Err(ElasticError::Singular { kh: k }) }
    }

    /// The stress transforms at wavenumber `k` (1/h) and depths `zs` (h), one solve for all.
    pub(crate) fn stresses(&self, k: f64, zs: &[f64]) -> Result<Vec<FourierStress>, ElasticError> {
        let a = self.coefficients(k)?;
        Ok(zs
            .iter()
            .map(|&z| {
                let cols = self.columns(k, z);
                let comp = |r: usize| (0..4).fold(re(0.0), |s, j| s + a[j] * cols[j][r]);
                let (u, w, t, s, x) = (comp(0), comp(1), comp(2), comp(3), comp(4));
                let imag = [u, w, t, s, x].iter().fold(0.0f64, |m, v| m.max(v.im.abs()));
                // The solved system is for the compression-positive stress -sigma, i.e. for -u.
                FourierStress { szz: s.re, txz: t.re, sxx: x.re, ux: -u.re, uz: -w.re, imag }
            })
            .collect())
    }
}

impl Medium {
    /// The characteristic roots `(q1, q2)` (complex, `Re q > 0`): the solutions decay like
    /// `e^{-k q z}`. `q^2` solves `c33 c55 q^4 - (c11 c33 - c13^2 - 2 c13 c55) q^2 + c11 c55 = 0`;
    /// `q1 = q2 = 1` for every isotropic medium.
    pub fn roots(&self) -> Result<(faer::c64, faer::c64), ElasticError> {
        let (c33, c13, c55) = self.ratios()?;
        let k = Kernel::new(c33, c13, c55, Bottom::NoSlip)?;
        Ok((k.q1, k.q2))
    }
}

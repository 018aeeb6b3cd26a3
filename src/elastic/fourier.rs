//! The Fourier-space solution of one wavenumber: the four-term general solution and the 4x4
//! boundary-value system (solved with faer's partial-pivoting LU), for a general 2D
//! anisotropic medium ([`Stiffness`]; the roots are [`mod@crate::elastic::roots`]).
//!
//! Lengths are in units of `h` (the layer is `0 <= z <= 1`), the load is `F0 = 1`, and the
//! elastic constants are divided by the medium's reference modulus (`c11` of its own axes; the
//! stresses of a prescribed-load problem do not depend on the overall modulus).
//!
//! The unknowns are the compression-positive stress `s = -sigma` and `v = -u`, which obey the
//! usual equations `s = C : eps(v)`, `div s = 0`. With `v_x = i U(z) e^{ikx}`,
//! `v_z = W(z) e^{ikx}` (k > 0), `gamma^ = i (U' + k W)`, the stress transforms are
//! `sigma_zz^ = S = -c13 k U + c33 W' + i c35 (U' + k W)`, `sigma_xz^ = i T` with
//! `T = c55 (U' + k W) + i c15 k U - i c35 W'`, `sigma_xx^ = X = -c11 k U + c13 W' + i c15 (U' + k W)`,
//! and equilibrium is `T' = -k X`, `S' = k T`. A mode `(U, W) = (A, B) e^{-k p z} / k` solves
//! `M(p) (A, B) = 0`,
//! `M = [[c55 p^2 - 2i c15 p - c11, -D], [D, c33 p^2 - 2i c35 p - c55]]`,
//! `D = (c13 + c55) p + i c35 p^2 - i c15`, so `det M = 0` gives the four roots and the
//! polarisation is `(A, B) = (D(p), c55 p^2 - 2i c15 p - c11)`: with `T, S, X` (the common factor
//! `k e^{-kpz}` taken out) five polynomials of degree <= 3 in `p`. For an orthotropic medium
//! (`c15 = c35 = 0`) everything is real and `(A, B) = ((c13 + c55) p, c55 p^2 - c11)`.
//! The basis is `e^{-k q z}` (top roots `q`, decaying away from the top) and `e^{-k r (1 - z)}`
//! (bottom roots `-r`, decaying away from the bottom), so no exponential ever exceeds 1; the two
//! roots of each family enter through `phi(q1)` and the divided difference
//! `(phi(q2) - phi(q1)) / (q2 - q1)`, which stays a valid, independent solution as `q2 -> q1`
//! (it tends to the `z e^{-kqz}` solution of the isotropic double root), so isotropic,
//! near-isotropic, real and complex roots all go through the same code. The polarisation of
//! `(c13 + c55) = 0` (decoupled) media vanishes; they are refused.

use crate::elastic::medium::{Bottom, ElasticError, Medium};
use crate::elastic::roots::{Roots, roots};
use crate::elastic::stiffness::Stiffness;
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};

/// Stress and displacement transforms at one `(k h, z / h)`, for `F0 = 1`, in units of `F0`
/// (i.e. `sigma^ / F0`, the transform `f^(k) = int f(x) e^{-ikx} dx` of `h sigma / F0` over
/// `x / h`; `f^(-k) = conj f^(k)`): `sigma_zz^ = szz`, `sigma_xz^ = i txz`, `sigma_xx^ = sxx`.
/// For an orthotropic medium (axes x, z) all five are real (imaginary parts exactly 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FourierStress {
    /// `sigma_zz^(k, z) / F0` (equals 1 at k -> 0 at every depth).
    pub szz: c64,
    /// `T` with `sigma_xz^ = i T` (tends to 0 at k -> 0).
    pub txz: c64,
    /// `sigma_xx^(k, z) / F0`.
    pub sxx: c64,
    /// Horizontal displacement: `u_x^ = i ux F0 / (c11 k)` (`c11` the reference modulus in the
    /// medium's own unit; the true displacement, so with the compression-positive stresses
    /// `sigma = -C : eps(u)`, e.g. `sigma_zz^ = -(c13 (i k) u_x^ + c33 d/dz u_z^ + c35 gamma^)`).
    pub ux: c64,
    /// Vertical displacement, positive downward (along z): `u_z^ = uz F0 / (c11 k)`.
    pub uz: c64,
}

/// Coefficients of `p^0 .. p^3`.
type Poly = [c64; 4];
type V5 = [c64; 5];

/// The normalised medium: the five polynomials `(U k, W k, T, S, X)` of a mode, and its roots.
#[derive(Clone, Debug)]
pub(crate) struct Kernel {
    poly: [Poly; 5],
    pub(crate) roots: Roots,
    /// `c15 = c35 = 0`: the transforms are real.
    real: bool,
    bottom: Bottom,
}

fn re(x: f64) -> c64 {
    c64::new(x, 0.0)
}

/// `sinh(x) / x` for `|x| < 0.1` (series, error < 1e-17).
fn sinhc_small(x: c64) -> c64 {
    let x2 = x * x;
    re(1.0) + x2 * (re(1.0 / 6.0) + x2 * (re(1.0 / 120.0) + x2 * (re(1.0 / 5040.0) + x2 * re(1.0 / 362880.0))))
}

/// `sum_j f_j a_j` of polynomials.
fn combine(terms: &[(c64, &Poly)]) -> Poly {
    let mut out = [re(0.0); 4];
    for (f, a) in terms {
        for n in 0..4 {
            out[n] += *f * a[n];
        }
    }
    out
}

/// `p a(p)` (the degree-3 term of `a` must be 0).
fn times_p(a: &Poly) -> Poly {
    [re(0.0), a[0], a[1], a[2]]
}

/// `(U k, W k, T, S, X)` per unit amplitude of the mode `e^{-k p z}` as polynomials in `p` (see
/// the module documentation).
fn mode_polynomials(st: &Stiffness) -> [Poly; 5] {
    let Stiffness { c11, c13, c15, c33, c35, c55 } = *st;
    let i = c64::new(0.0, 1.0);
    let a: Poly = [-i * re(c15), re(c13 + c55), i * re(c35), re(0.0)];
    let b: Poly = [re(-c11), -i * re(2.0 * c15), re(c55), re(0.0)];
    let (pa, pb) = (times_p(&a), times_p(&b));
    let one = re(1.0);
    // B - p A, i.e. (U' + k W) per k e^{-kpz}.
    let g = combine(&[(one, &b), (-one, &pa)]);
    let t = combine(&[(re(c55), &g), (i * re(c15), &a), (i * re(c35), &pb)]);
    let s = combine(&[(re(-c13), &a), (re(-c33), &pb), (i * re(c35), &g)]);
    let x = combine(&[(re(-c11), &a), (re(-c13), &pb), (i * re(c15), &g)]);
    [a, b, t, s, x]
}

impl Kernel {
    /// The kernel of the stiffness `st` (validated by the caller).
    pub(crate) fn new(st: &Stiffness, bottom: Bottom) -> Result<Kernel, ElasticError> {
        Ok(Kernel { poly: mode_polynomials(st), roots: roots(st)?, real: st.is_orthotropic(), bottom })
    }

    /// The five polynomials at `p` (Horner).
    fn w(&self, p: c64) -> V5 {
        self.poly.map(|c| c[0] + p * (c[1] + p * (c[2] + p * c[3])))
    }

    /// Divided difference `(w(p2) - w(p1)) / (p2 - p1)`, exact polynomial form:
    /// `c1 + c2 (p1 + p2) + c3 (p1^2 + p1 p2 + p2^2)`.
    fn wdd(&self, p1: c64, p2: c64) -> V5 {
        let s1 = p1 + p2;
        let s2 = p1 * p1 + p1 * p2 + p2 * p2;
        self.poly.map(|c| c[1] + c[2] * s1 + c[3] * s2)
    }

    /// `e^{-a q1}` and the divided difference `(e^{-a q2} - e^{-a q1}) / (q2 - q1)`, `a >= 0`.
    fn exp_pair(a: f64, [q1, q2]: [c64; 2]) -> (c64, c64) {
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
        let ([q1, q2], [r1, r2]) = (self.roots.top, self.roots.bottom);
        let (e_top, dd_top) = Kernel::exp_pair(k * z, self.roots.top);
        let (e_bot, dd_bot) = Kernel::exp_pair(k * (1.0 - z), self.roots.bottom);
        let (w1, w2, w12) = (self.w(q1), self.w(q2), self.wdd(q1, q2));
        let (m1, m2, m12) = (self.w(-r1), self.w(-r2), self.wdd(-r1, -r2));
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
        // An orthotropic medium's transforms are real: what is left of the imaginary parts
        // (complex roots give complex intermediate values) is rounding.
        let keep = |v: c64| if self.real { re(v.re) } else { v };
        Ok(zs
            .iter()
            .map(|&z| {
                let cols = self.columns(k, z);
                let comp = |r: usize| keep((0..4).fold(re(0.0), |s, j| s + a[j] * cols[j][r]));
                // The solved system is for the compression-positive stress -sigma, i.e. for -u.
                FourierStress { szz: comp(3), txz: comp(2), sxx: comp(4), ux: -comp(0), uz: -comp(1) }
            })
            .collect())
    }
}

impl Medium {
    /// The characteristic roots `(q1, q2)` (complex, `Re q > 0`): the solutions decay like
    /// `e^{-k q z}` away from the top. For an orthotropic medium `q^2` solves
    /// `c33 c55 q^4 - (c11 c33 - c13^2 - 2 c13 c55) q^2 + c11 c55 = 0`; `q1 = q2 = 1` for every
    /// isotropic medium; see [`mod@crate::elastic::roots`] for the general medium.
    pub fn roots(&self) -> Result<(faer::c64, faer::c64), ElasticError> {
        let r = roots(&self.stiffness()?)?;
        Ok((r.top[0], r.top[1]))
    }
}

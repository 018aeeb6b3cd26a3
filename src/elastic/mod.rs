//! Stress response of a 2D elastic layer to a point load (the paper's announced comparison,
//! issue 4 item 5).
//!
//! # Problem
//! A layer `0 <= z <= h` (z = depth below the free top surface, as in the paper) of a 2D
//! linear elastic medium rests on a rigid bottom at `z = h`. A vertical point force `F0`
//! pushes down on the top at `x = 0`. Stresses are **compression positive**, like the line
//! probes of SPEC section 6: `sigma_zz` is the downward force per length that the material
//! above a horizontal line exerts on the material below, `sigma_xz` the force in `+x` on the
//! same line, `sigma_xx` the force in `+x` that the material left of a vertical line exerts on
//! the right. Boundary conditions:
//! * top `z = 0`: `sigma_zz = F0 delta(x)`, `sigma_xz = 0`;
//! * bottom `z = h`: [`Bottom::NoSlip`] `u_x = u_z = 0`, or [`Bottom::Frictionless`]
//!   `u_z = 0`, `sigma_xz = 0`.
//!
//! # 2D elasticity, not plane strain
//! A disk packing is a 2D medium: stress is force per length, there is no third direction to
//! constrain. We use the genuinely 2D constitutive law `sigma = C : eps` with 2D constants
//! (2D Voigt notation, axes x and z):
//! `sigma_xx = c11 e_xx + c13 e_zz`, `sigma_zz = c13 e_xx + c33 e_zz`, `sigma_xz = 2 c55 e_xz`.
//! The isotropic 2D medium has Lame constants `lambda`, `mu`, Poisson ratio
//! `nu = lambda / (lambda + 2 mu)` in `(-1, 1)` and Young modulus `E = 4 mu (lambda + mu) / (lambda + 2 mu)`:
//! `c11 = c33 = E / (1 - nu^2)`, `c13 = nu c11`, `c55 = (1 - nu) c11 / 2`. These are the
//! equations of **plane stress** with `(E, nu)` read as the 2D constants. (Plane strain with a 3D
//! ratio `nu3` is the same medium with `nu = nu3 / (1 - nu3)`; [`plane_strain_to_2d`].)
//!
//! # What the stresses depend on
//! A prescribed-load problem is invariant under scaling all `c_ij` by one factor, so the
//! stresses depend only on the ratios `c33/c11`, `c13/c11`, `c55/c11` (isotropic: on `nu`
//! alone; with the frictionless bottom not even on `nu`, because that layer is the mirror half
//! of a traction-only layer of thickness `2h`). They scale as `F0 / h`: everything here is
//! `h sigma / F0` as a function of `x/h`, `z/h`, `l/h`.
//!
//! # Method
//! Per wavenumber `k`, the general solution is a combination of four exponential solutions
//! (see [`mod@fourier`]); the four boundary conditions are a 4x4 complex linear system solved with
//! faer. The transforms are inverted by Gauss-Legendre quadrature on `k in [0, K]`:
//! `h sigma_zz / F0 = (1/pi) int_0^K S(k) sinc(k l / 2) cos(k x) dk` (k in 1/h),
//! `h sigma_xx / F0` likewise with `X(k)`, `h sigma_xz / F0 = -(1/pi) int_0^K T(k) sinc(k l/2) sin(k x) dk`.
//! The point load's transform is constant, but at a depth `z > 0` every term of the solution
//! decays at least like `e^{-k Re(q_min) z}` (`q_min` the smallest characteristic root,
//! 1 for isotropic media), so the integral converges absolutely; `K = 46 / (Re(q_min) z)`
//! truncates it below `1e-18` of the peak. The surface `z = 0` itself (a delta) is refused.
//! `sinc(k l / 2) = sin(k l/2) / (k l/2)` is the transform of the line probe's window
//! `[x - l/2, x + l/2)` (average over the window); `l = 0` is the point value. The same
//! x-window is applied to `sigma_xx` (the DEM's vertical probe averages over depth instead).
//! Global equilibrium is exact: the `k = 0` mode is `S = 1`, `T = 0` at every depth, i.e.
//! `int sigma_zz dx = F0` and `int sigma_xz dx = 0`.
//!
//! # Reference values (the convention)
//! The numbers are the **unsmoothed** (`l = 0`) bottom stress with the **2D**
//! (plane-stress) Poisson ratio: for `nu = 1/3` on the no-slip bottom,
//! `h sigma_zz(0, h) / F0 = 0.81052` (issue: 0.811) with full width at half maximum
//! `1.11909 h` (issue: 1.12); on the frictionless bottom `0.91949` (issue: 0.920), width
//! `1.06870 h` (issue: 1.07), for every `nu`. The other readings do not match: with the
//! paper's window `l = 0.77 h` the peaks are `0.7252` (width `1.2704 h`) and `0.8162`
//! (`1.2149 h`); plane strain with `nu3 = 1/3` (2D `nu = 1/2`) gives `0.8069` (`1.1032 h`).
//! See `tests/elastic.rs`, which also checks these against independent computations.

pub mod fit;
pub mod fourier;

pub use fit::{Fit, MediumKind, fit};
pub use fourier::FourierStress;

use fourier::Kernel;
use serde::Serialize;

/// Condition at the rigid bottom `z = h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bottom {
    /// Glued bottom: `u_x = u_z = 0` at `z = h`.
    NoSlip,
    /// Frictionless bottom: `u_z = 0`, `sigma_xz = 0` at `z = h`.
    Frictionless,
}

impl Bottom {
    /// `no-slip` or `frictionless`.
    pub fn name(self) -> &'static str {
        match self {
            Bottom::NoSlip => "no-slip",
            Bottom::Frictionless => "frictionless",
        }
    }
}

/// The elastic medium (2D constants, see the module documentation). Any positive overall
/// scale of the constants gives the same stresses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Medium {
    /// Isotropic 2D medium of 2D Poisson ratio `nu` in `(-1, 1)`.
    Isotropic {
        /// 2D Poisson ratio `nu = lambda / (lambda + 2 mu)`, dimensionless.
        nu: f64,
    },
    /// Orthotropic 2D medium with symmetry axes x (horizontal) and z (vertical), 2D Voigt
    /// stiffnesses (any one unit of force per length): `sigma_xx = c11 e_xx + c13 e_zz`,
    /// `sigma_zz = c13 e_xx + c33 e_zz`, `sigma_xz = 2 c55 e_xz`. Must be positive definite
    /// (`c11, c33, c55 > 0`, `c13^2 < c11 c33`) with `c13 + c55 != 0` (the decoupled case is
    /// not supported). Isotropic when `c11 = c33 = c13 + 2 c55` (then `nu = c13 / c11`).
    Orthotropic {
        /// Horizontal stiffness `c11 = sigma_xx / e_xx` at `e_zz = 0`.
        c11: f64,
        /// Vertical stiffness `c33 = sigma_zz / e_zz` at `e_xx = 0`.
        c33: f64,
        /// Cross term `c13`.
        c13: f64,
        /// Shear stiffness `c55 = sigma_xz / (2 e_xz)`.
        c55: f64,
    },
}

impl Medium {
    /// The isotropic medium of 2D Poisson ratio `nu`.
    pub fn isotropic(nu: f64) -> Medium {
        Medium::Isotropic { nu }
    }

    /// Validated constants divided by `c11`: `(c33/c11, c13/c11, c55/c11)`.
    pub fn ratios(&self) -> Result<(f64, f64, f64), ElasticError> {
        match *self {
            Medium::Isotropic { nu } => {
                if !(nu.is_finite() && nu > -1.0 && nu < 1.0) {
                    return Err(ElasticError::Medium(format!("nu = {nu}: the 2D Poisson ratio must be in (-1, 1)")));
                }
                Ok((1.0, nu, 0.5 * (1.0 - nu)))
            }
            Medium::Orthotropic { c11, c33, c13, c55 } => {
                if ![c11, c33, c13, c55].iter().all(|v| v.is_finite()) {
                    return Err(ElasticError::Medium(format!(
                        "c11 = {c11}, c33 = {c33}, c13 = {c13}, c55 = {c55}: constants must be finite"
                    )));
                }
                if !(c11 > 0.0 && c33 > 0.0 && c55 > 0.0 && c13 * c13 < c11 * c33) {
                    return Err(ElasticError::Medium(format!(
                        "c11 = {c11}, c33 = {c33}, c13 = {c13}, c55 = {c55}: not positive definite \
                         (need c11, c33, c55 > 0 and c13^2 < c11 c33)"
                    )));
                }
                if (c13 + c55).abs() <= 1e-9 * (c11 * c33).sqrt() {
                    return Err(ElasticError::Medium(format!(
                        "c13 = {c13}, c55 = {c55}: c13 + c55 = 0 (decoupled medium) is not supported"
                    )));
                }
                Ok((c33 / c11, c13 / c11, c55 / c11))
            }
        }
    }

    /// The characteristic roots `(q1, q2)` (complex, `Re q > 0`): the solutions decay like
    /// `e^{-k q z}`. `q^2` solves `c33 c55 q^4 - (c11 c33 - c13^2 - 2 c13 c55) q^2 + c11 c55 = 0`;
    /// `q1 = q2 = 1` for every isotropic medium.
    pub fn roots(&self) -> Result<(faer::c64, faer::c64), ElasticError> {
        let (c33, c13, c55) = self.ratios()?;
        let k = Kernel::new(c33, c13, c55, Bottom::NoSlip)?;
        Ok((k.q1, k.q2))
    }
}

/// 2D Poisson ratio of the plane-strain medium of 3D Poisson ratio `nu3`: `nu3 / (1 - nu3)`.
pub fn plane_strain_to_2d(nu3: f64) -> f64 {
    nu3 / (1.0 - nu3)
}

/// Why an elastic response could not be computed. One line, naming the bad value.
#[derive(Debug, thiserror::Error)]
pub enum ElasticError {
    /// Invalid or unsupported elastic constants.
    #[error("elastic medium: {0}")]
    Medium(String),
    /// Invalid geometry: `h`, `z`, `l` or an `x`.
    #[error("elastic geometry: {0}")]
    Geometry(String),
    /// The 4x4 system was singular (non-finite solution) at this `k h`.
    #[error("elastic solution: singular 4x4 system at k h = {kh}")]
    Singular {
        /// Dimensionless wavenumber `k h`.
        kh: f64,
    },
    /// Invalid data given to [`fit()`].
    #[error("elastic fit: {0}")]
    Data(String),
}

/// Response profiles, as given `x` (the caller's length unit) and `h sigma / F0`
/// (dimensionless; compression positive).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Profiles {
    /// The abscissae as given (same unit as `h`).
    pub x: Vec<f64>,
    /// `h sigma_zz(x, z) / F0`, even in x.
    pub sigma_zz: Vec<f64>,
    /// `h sigma_xz(x, z) / F0`, odd in x (positive at x > 0: the load spreads outward).
    pub sigma_xz: Vec<f64>,
    /// `h sigma_xx(x, z) / F0`, even in x.
    pub sigma_xx: Vec<f64>,
}

/// The stress transforms of a layer at depth `z_over_h`, wavenumber `kh = k h`:
/// `sigma_zz^ = szz F0`, `sigma_xz^ = i txz F0`, `sigma_xx^ = sxx F0` (transform
/// `f^(k) = int f(x) e^{-ikx} dx`). `kh > 0`; `z_over_h` in `[0, 1]`.
pub fn fourier(medium: &Medium, bottom: Bottom, kh: f64, z_over_h: f64) -> Result<FourierStress, ElasticError> {
    if !(kh.is_finite() && kh > 0.0) {
        return Err(ElasticError::Geometry(format!("k h = {kh}: must be > 0")));
    }
    if !(0.0..=1.0).contains(&z_over_h) {
        return Err(ElasticError::Geometry(format!("z/h = {z_over_h}: must be in [0, 1]")));
    }
    let (c33, c13, c55) = medium.ratios()?;
    let kern = Kernel::new(c33, c13, c55, bottom)?;
    Ok(kern.stresses(kh, &[z_over_h])?[0])
}

/// Gauss-Legendre nodes and weights on `[-1, 1]` (Newton on the Legendre recurrence).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for j in 2..=n {
                let p2 = ((2 * j - 1) as f64 * x * p1 - (j - 1) as f64 * p0) / j as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// Nodes per quadrature panel.
const GL_NODES: usize = 16;
/// Most panels one profile may use (guards against `z / h` so small that the integral is huge).
const MAX_PANELS: usize = 50_000;

/// The sampled spectrum of one (medium, bottom, z, l): quadrature nodes in `k h` with
/// weights `w / pi` and the windowed transforms, evaluable at any `x / h` up to the
/// resolution it was built for.
pub(crate) struct Spectrum {
    k: Vec<f64>,
    /// `w/pi * sinc * S`, `w/pi * sinc * T`, `w/pi * sinc * X`.
    s: Vec<f64>,
    t: Vec<f64>,
    x: Vec<f64>,
}

impl Spectrum {
    /// `z`, `l` and `x_max` in units of h.
    pub(crate) fn new(medium: &Medium, bottom: Bottom, z: f64, l: f64, x_max: f64) -> Result<Spectrum, ElasticError> {
        if !(z.is_finite() && z > 0.0 && z <= 1.0 + 1e-12) {
            return Err(ElasticError::Geometry(format!("z/h = {z}: the depth must be in (0, h]")));
        }
        let z = z.min(1.0);
        if !(l.is_finite() && l >= 0.0) {
            return Err(ElasticError::Geometry(format!("l/h = {l}: the probe length must be finite and >= 0")));
        }
        let (c33, c13, c55) = medium.ratios()?;
        let kern = Kernel::new(c33, c13, c55, bottom)?;
        let (q1, q2) = (kern.q1, kern.q2);
        let qmin = q1.re.min(q2.re);
        let qabs = q1.norm().max(q2.norm());
        let k_end = 46.0 / (qmin * z);
        // Panel widths: 16-point Gauss-Legendre is exact to ~1e-15 for e^{i w t} on [-1, 1]
        // up to |w| ~ 4, so a panel may hold about a radian of cos(k x_max) per node pair: at
        // most 8/x_max, 16/l (sinc(kl/2)), 4/(|q| z) (e^{-kqz}), and, while the layer terms
        // e^{-kq(2-z)} matter (k qmin < 30), 1/|q|.
        let k_near = 30.0 / qmin;
        let mut far = 4.0 / (qabs * z);
        if x_max > 0.0 {
            far = far.min(8.0 / x_max);
        }
        if l > 0.0 {
            far = far.min(16.0 / l);
        }
        let near = far.min(1.0 / qabs);
        let n_near = (k_near.min(k_end) / near).ceil() as usize;
        let n_far = if k_end > k_near { ((k_end - k_near) / far).ceil() as usize } else { 0 };
        if n_near + n_far > MAX_PANELS {
            return Err(ElasticError::Geometry(format!(
                "z/h = {z}, x_max/h = {x_max}: the k-integral needs {} panels (more than {MAX_PANELS}); \
                 use a larger depth or a smaller x range",
                n_near + n_far
            )));
        }
        let gl = gauss_legendre(GL_NODES);
        let mut edges = Vec::with_capacity(n_near + n_far + 1);
        let k_mid = k_near.min(k_end);
        for i in 0..=n_near {
            edges.push(k_mid * i as f64 / n_near as f64);
        }
        for i in 1..=n_far {
            edges.push(k_mid + (k_end - k_mid) * i as f64 / n_far as f64);
        }
        let n = (edges.len() - 1) * GL_NODES;
        let mut sp = Spectrum {
            k: Vec::with_capacity(n),
            s: Vec::with_capacity(n),
            t: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
        };
        for e in edges.windows(2) {
            let (c, hw) = (0.5 * (e[0] + e[1]), 0.5 * (e[1] - e[0]));
            for &(t, w) in &gl {
                let k = c + hw * t;
                let f = kern.stresses(k, &[z])?[0];
                let arg = 0.5 * k * l;
                let sinc = if arg.abs() < 1e-4 { 1.0 - arg * arg / 6.0 } else { arg.sin() / arg };
                let ww = hw * w * sinc / std::f64::consts::PI;
                sp.k.push(k);
                sp.s.push(ww * f.szz);
                sp.t.push(ww * f.txz);
                sp.x.push(ww * f.sxx);
            }
        }
        Ok(sp)
    }

    /// `h sigma / F0` `(zz, xz, xx)` at `x / h = xi`.
    pub(crate) fn eval(&self, xi: f64) -> (f64, f64, f64) {
        let (mut zz, mut xz, mut xx) = (0.0, 0.0, 0.0);
        for i in 0..self.k.len() {
            let (sn, cs) = (self.k[i] * xi).sin_cos();
            zz += self.s[i] * cs;
            xx += self.x[i] * cs;
            xz -= self.t[i] * sn;
        }
        (zz, xz, xx)
    }

    /// `h sigma_zz / F0` at `x / h = xi`.
    pub(crate) fn eval_zz(&self, xi: f64) -> f64 {
        self.k.iter().zip(&self.s).map(|(k, s)| s * (k * xi).cos()).sum()
    }
}

fn check_h(h: f64) -> Result<(), ElasticError> {
    if h.is_finite() && h > 0.0 {
        Ok(())
    } else {
        Err(ElasticError::Geometry(format!("h = {h}: the layer thickness must be > 0")))
    }
}

/// Response of the layer of thickness `h` at depth `z` (`0 < z <= h`; `z = h` is the bottom),
/// smoothed by the probe length `l >= 0` (window `[x - l/2, x + l/2)`; 0 = point values), at
/// the abscissae `xs` measured from the load. `h`, `z`, `l`, `xs` share one length unit; the
/// result is `h sigma / F0`, dimensionless, compression positive.
///
/// Cost: one 4x4 solve (a few microseconds) per quadrature node, 16 nodes per panel of width
/// `min(4/(|q| z), 8/x_max, 16/l)` (and `<= 1/|q|` for `k h < 30`) up to `k h = 46 h/z`
/// (`|q| = 1` isotropic): ~600 nodes at the bottom for `|x| <= 3h`, ~6000 at `z = 0.05 h`;
/// then `nodes x xs.len()` cosines. More than 50 000 panels is refused (`z` too small).
pub fn response(medium: &Medium, bottom: Bottom, h: f64, z: f64, l: f64, xs: &[f64]) -> Result<Profiles, ElasticError> {
    check_h(h)?;
    if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
        return Err(ElasticError::Geometry(format!("x = {x}: abscissae must be finite")));
    }
    let x_max = xs.iter().fold(0.0f64, |m, x| m.max(x.abs())) / h;
    let sp = Spectrum::new(medium, bottom, z / h, l / h, x_max)?;
    let mut p = Profiles {
        x: xs.to_vec(),
        sigma_zz: Vec::with_capacity(xs.len()),
        sigma_xz: Vec::with_capacity(xs.len()),
        sigma_xx: Vec::with_capacity(xs.len()),
    };
    for &x in xs {
        let (zz, xz, xx) = sp.eval(x / h);
        p.sigma_zz.push(zz);
        p.sigma_xz.push(xz);
        p.sigma_xx.push(xx);
    }
    Ok(p)
}

/// Peak of a `sigma_zz` profile and its full width at half maximum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Peak {
    /// Largest `h sigma_zz / F0`.
    pub height: f64,
    /// Where it is, `x / h >= 0` (0 for a single central peak; the profile is even).
    pub x_over_h: f64,
    /// Full width at half maximum over h: `2 x_half / h`, `x_half` the outermost abscissa where
    /// the profile falls to `height / 2` (for a double peak this spans both).
    pub fwhm_over_h: f64,
}

/// Peak height and full width at half maximum of `h sigma_zz(x, z) / F0`, with `z` and `l` in
/// units of `h`. The profile is scanned on `x/h in [0, 6]` (step 0.01), the peak refined by
/// golden section and the half-maximum crossing by bisection (to 1e-10 h).
pub fn peak(medium: &Medium, bottom: Bottom, z_over_h: f64, l_over_h: f64) -> Result<Peak, ElasticError> {
    let x_max = 6.0;
    let sp = Spectrum::new(medium, bottom, z_over_h, l_over_h, x_max)?;
    let n = 600;
    let xs: Vec<f64> = (0..=n).map(|i| x_max * i as f64 / n as f64).collect();
    let ys: Vec<f64> = xs.iter().map(|&x| sp.eval_zz(x)).collect();
    let imax = (0..ys.len()).fold(0, |b, i| if ys[i] > ys[b] { i } else { b });
    let (mut xp, mut yp) = (xs[imax], ys[imax]);
    if imax > 0 && imax < n {
        let (x, y) = golden_max(|x| sp.eval_zz(x), xs[imax - 1], xs[imax + 1], 1e-10);
        if y > yp {
            (xp, yp) = (x, y);
        }
    }
    let half = 0.5 * yp;
    let i_out = (0..ys.len()).rev().find(|&i| ys[i] >= half).unwrap_or(0);
    if i_out == n {
        return Err(ElasticError::Geometry(format!(
            "z/h = {z_over_h}: the profile stays above half maximum up to x = {x_max} h"
        )));
    }
    let (mut a, mut b) = (xs[i_out].max(xp), xs[i_out + 1]);
    while b - a > 1e-10 {
        let m = 0.5 * (a + b);
        if sp.eval_zz(m) >= half {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Peak { height: yp, x_over_h: xp, fwhm_over_h: a + b })
}

/// Maximum of a unimodal `f` on `[a, b]`: the golden-section minimum of `-f`.
fn golden_max(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    let (x, m) = fit::golden_min(|x| -f(x), a, b, tol);
    (x, -m)
}

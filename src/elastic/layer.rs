//! The response of a layer of elastic medium on a rigid bottom to a point load on its top:
//! the Fourier spectrum per depth, inverted by Gauss-Legendre quadrature, smoothed by the
//! line probe's window; profiles and the peak with its width.

use crate::elastic::fourier::{FourierStress, Kernel};
use crate::elastic::medium::{Bottom, ElasticError, Medium};
use faer::c64;
use serde::Serialize;

/// Response profiles, as given `x` (the caller's length unit) and `h sigma / F0`
/// (dimensionless; compression positive).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Profiles {
    /// The abscissae as given (same unit as `h`).
    pub x: Vec<f64>,
    /// `h sigma_zz(x, z) / F0` (even in x for an orthotropic medium with axes x, z).
    pub sigma_zz: Vec<f64>,
    /// `h sigma_xz(x, z) / F0` (odd in x for an orthotropic medium with axes x, z; positive at
    /// x > 0: the load spreads outward).
    pub sigma_xz: Vec<f64>,
    /// `h sigma_xx(x, z) / F0` (even in x for an orthotropic medium with axes x, z).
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
    let kern = Kernel::new(&medium.stiffness()?, bottom)?;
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
/// resolution it was built for. A real profile has `f^(-k) = conj f^(k)`, so
/// `f(x) = (1/pi) int_0^K Re(f^(k) e^{ikx}) dk = (1/pi) int_0^K (Re f^ cos kx - Im f^ sin kx) dk`.
pub(crate) struct Spectrum {
    k: Vec<f64>,
    /// `w/pi * sinc * f^` for `f = sigma_zz, sigma_xz, sigma_xx` (`sigma_xz^ = i T`).
    s: Vec<c64>,
    t: Vec<c64>,
    x: Vec<c64>,
    /// The medium is orthotropic with axes x, z: the profiles are even (`sigma_xz` odd) in x.
    pub(crate) even: bool,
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
        let stiffness = medium.stiffness()?;
        let kern = Kernel::new(&stiffness, bottom)?;
        // The bottom roots have the same moduli and real parts (they are the top ones or their
        // conjugates).
        let [q1, q2] = kern.roots.top;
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
            even: stiffness.is_orthotropic(),
        };
        for e in edges.windows(2) {
            let (c, hw) = (0.5 * (e[0] + e[1]), 0.5 * (e[1] - e[0]));
            for &(t, w) in &gl {
                let k = c + hw * t;
                let f = kern.stresses(k, &[z])?[0];
                let arg = 0.5 * k * l;
                let sinc = if arg.abs() < 1e-4 { 1.0 - arg * arg / 6.0 } else { arg.sin() / arg };
                let ww = c64::new(hw * w * sinc / std::f64::consts::PI, 0.0);
                sp.k.push(k);
                sp.s.push(ww * f.szz);
                sp.t.push(ww * c64::new(-f.txz.im, f.txz.re));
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
            zz += self.s[i].re * cs - self.s[i].im * sn;
            xx += self.x[i].re * cs - self.x[i].im * sn;
            xz += self.t[i].re * cs - self.t[i].im * sn;
        }
        (zz, xz, xx)
    }

    /// `h sigma_zz / F0` at `x / h = xi` (the sine only where the spectrum is complex).
    pub(crate) fn eval_zz(&self, xi: f64) -> f64 {
        let k = self.k.iter();
        if self.even {
            k.zip(&self.s).map(|(k, s)| s.re * (k * xi).cos()).sum()
        } else {
            k.zip(&self.s).map(|(k, s)| s.re * (k * xi).cos() - s.im * (k * xi).sin()).sum()
        }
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
    /// Where it is, `x / h` (for an orthotropic medium with axes x, z the profile is even and
    /// this is `>= 0`: 0 for a single central peak).
    pub x_over_h: f64,
    /// Full width at half maximum over h: `(x_right - x_left) / h`, `x_right` (`x_left`) the
    /// outermost abscissa right (left) of the peak where the profile falls to `height / 2`
    /// (for a double peak this spans both; `x_left = -x_right` for an even profile).
    pub fwhm_over_h: f64,
}

/// Peak height and full width at half maximum of `h sigma_zz(x, z) / F0`, with `z` and `l` in
/// units of `h`. The profile is scanned on `x/h in [-6, 6]` (`[0, 6]` when it is even) with
/// step 0.01, the peak refined by golden section and the half-maximum crossings by bisection
/// (to 1e-10 h).
pub fn peak(medium: &Medium, bottom: Bottom, z_over_h: f64, l_over_h: f64) -> Result<Peak, ElasticError> {
    let x_max = 6.0;
    let sp = Spectrum::new(medium, bottom, z_over_h, l_over_h, x_max)?;
    let x_min = if sp.even { 0.0 } else { -x_max };
    let n = if sp.even { 600 } else { 1200 };
    let xs: Vec<f64> = (0..=n).map(|i| x_min + (x_max - x_min) * i as f64 / n as f64).collect();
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
    let wide = || {
        ElasticError::Geometry(format!("z/h = {z_over_h}: the profile stays above half maximum up to |x| = {x_max} h"))
    };
    // The crossing between a (above half) and b (below), by bisection.
    let crossing = |mut a: f64, mut b: f64| {
        while (b - a).abs() > 1e-10 {
            let m = 0.5 * (a + b);
            if sp.eval_zz(m) >= half {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    };
    let i_right = (0..ys.len()).rev().find(|&i| ys[i] >= half).unwrap_or(0);
    if i_right == n {
        return Err(wide());
    }
    let x_right = crossing(xs[i_right].max(xp), xs[i_right + 1]);
    let x_left = if sp.even {
        -x_right
    } else {
        let i_left = (0..ys.len()).find(|&i| ys[i] >= half).unwrap_or(n);
        if i_left == 0 {
            return Err(wide());
        }
        crossing(xs[i_left].min(xp), xs[i_left - 1])
    };
    Ok(Peak { height: yp, x_over_h: xp, fwhm_over_h: x_right - x_left })
}

/// Maximum of a unimodal `f` on `[a, b]`: the golden-section minimum of `-f`.
fn golden_max(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    let (x, m) = golden_min(|x| -f(x), a, b, tol);
    (x, -m)
}

/// Minimum of a unimodal `f` on `[a, b]` by golden section: `(x, f(x))`.
pub(crate) fn golden_min(mut f: impl FnMut(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > tol {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

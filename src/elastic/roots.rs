//! The characteristic roots of a 2D anisotropic medium: the decay rates `p` of the solutions
//! `e^{ikx} e^{-k p z}` (k > 0) of the Navier equations.
//!
//! With the stiffness of [`Stiffness`] and `p = i mu`, `p` is a root of
//! `det M(p) = 0` (see [`mod@crate::elastic::fourier`] for `M`), i.e. `mu` of the real quartic
//! `P(mu) = (c55 mu^2 - 2 c15 mu + c11)(c33 mu^2 - 2 c35 mu + c55) - (c35 mu^2 - (c13 + c55) mu + c15)^2`,
//! Lekhnitskii's characteristic equation (with `mu -> -mu`, since the modes here are
//! `f(x - mu z)`). A positive definite medium has no real root `mu` (ellipticity), so the four
//! roots are two complex conjugate pairs: two `p` with `Re p > 0` (decaying away from the top)
//! and their mirror images `-conj(p)` (decaying away from the bottom). Rotating the material
//! axes by `theta` maps the roots by the Moebius map `mu = (mu_m c + s) / (c - mu_m s)` of the
//! material roots `mu_m` (`c = cos theta`, `s = sin theta`).

use crate::elastic::medium::ElasticError;
use crate::elastic::stiffness::Stiffness;
use faer::{Mat, c64};

/// The roots of a medium: `top` the `p` with `Re p > 0` (modes `e^{-k p z}`), `bottom` the
/// `r` with `Re r > 0` of the modes `e^{+k r z}` (the roots `p = -r`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Roots {
    pub(crate) top: [c64; 2],
    pub(crate) bottom: [c64; 2],
}

fn re(x: f64) -> c64 {
    c64::new(x, 0.0)
}

/// The roots of `st` (validated positive definite by the caller).
pub(crate) fn roots(st: &Stiffness) -> Result<Roots, ElasticError> {
    let r = if st.is_orthotropic() { orthotropic(st) } else { general(st)? };
    let ok = r.top.iter().chain(&r.bottom).all(|q| q.re > 1e-9 && q.is_finite());
    if !ok {
        return Err(ElasticError::Medium(format!(
            "characteristic roots q1 = {}, q2 = {} have no positive real part (not elliptic)",
            r.top[0], r.top[1]
        )));
    }
    Ok(r)
}

/// `c15 = c35 = 0`: `p^2` solves `c33 c55 p^4 - (c11 c33 - c13^2 - 2 c13 c55) p^2 + c11 c55 = 0`
/// in closed form, the isotropic double root `p = 1` exactly; the medium is symmetric under
/// `z -> -z`, so the bottom roots are the top ones.
fn orthotropic(st: &Stiffness) -> Roots {
    let Stiffness { c11, c13, c33, c55, .. } = *st;
    let half_b = (c11 * c33 - c13 * c13 - 2.0 * c13 * c55) / (2.0 * c33 * c55);
    let cc = c11 / c33;
    let mut disc = half_b * half_b - cc;
    if disc.abs() <= 1e-13 * (half_b * half_b).max(cc) {
        disc = 0.0; // the isotropic double root, exactly
    }
    let sq = if disc >= 0.0 { re(disc.sqrt()) } else { c64::new(0.0, (-disc).sqrt()) };
    let q = [(re(half_b) + sq).sqrt(), (re(half_b) - sq).sqrt()];
    Roots { top: q, bottom: q }
}

/// Any medium: the eigenvalues of the companion matrix of the monic `P(mu)` (faer's real
/// Schur form, backward stable, so a near-double pair keeps accurate symmetric functions,
/// which is all the divided differences of [`mod@crate::elastic::fourier`] use); the top
/// roots are `p = i mu` with `Im mu < 0`, the bottom ones `conj(p)`.
fn general(st: &Stiffness) -> Result<Roots, ElasticError> {
    let Stiffness { c11, c13, c15, c33, c35, c55 } = *st;
    let c = c13 + c55;
    // Coefficients of mu^0 .. mu^4.
    let a = [
        c11 * c55 - c15 * c15,
        2.0 * (c * c15 - c15 * c55 - c11 * c35),
        c55 * c55 + c11 * c33 + 2.0 * c15 * c35 - c * c,
        2.0 * (c * c35 - c35 * c55 - c15 * c33),
        c33 * c55 - c35 * c35,
    ];
    let companion = Mat::<f64>::from_fn(4, 4, |i, j| {
        if j == 3 {
            -a[i] / a[4]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let mu = companion
        .eigenvalues()
        .map_err(|e| ElasticError::Medium(format!("characteristic roots: eigenvalues failed ({e:?})")))?;
    let top: Vec<c64> = mu.iter().filter(|m| m.im < 0.0).map(|m| c64::new(-m.im, m.re)).collect();
    if top.len() != 2 {
        return Err(ElasticError::Medium(format!(
            "characteristic roots mu = {mu:?}: not two conjugate pairs (not elliptic)"
        )));
    }
    let top = [top[0], top[1]];
    Ok(Roots { top, bottom: top.map(|p| p.conj()) })
}

//! Fitting the elastic layer's parameters to a measured response profile.
//!
//! The model has no free amplitude: the sum rule fixes `int sigma_zz dx = F0` for both the
//! grains and the elastic layer, so only the shape is fitted. The parameters are the
//! dimensionless ratios that the stresses depend on (see the parent module): `nu` for an
//! isotropic medium, `(c33/c11, c13/c11, c55/c11)` for an orthotropic one (`c11 = 1`), and
//! with the angle `theta_deg` of its axes for a rotated orthotropic one.
//! With the frictionless bottom the isotropic profile does not depend on `nu` at all (the fit
//! then reports no standard error), and the orthotropic one only through the characteristic
//! roots, so one direction of the three is flat.

use crate::elastic::layer::{Spectrum, golden_min};
use crate::elastic::medium::{Bottom, ElasticError, Medium};
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use serde::Serialize;
use std::cell::Cell;

/// Which family of media to fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MediumKind {
    /// One parameter, the 2D Poisson ratio `nu` in `(-1, 1)`.
    Isotropic,
    /// Three parameters `c33/c11`, `c13/c11`, `c55/c11` (positive definite, `c13 + c55 != 0`).
    Orthotropic,
    /// Four parameters: the orthotropic three in the medium's own axes and the angle
    /// `theta_deg` of its axis 3 from the depth axis z towards +x
    /// ([`Medium::RotatedOrthotropic`]). Turning the axes by 90 deg while exchanging `c11` and
    /// `c33` gives the same medium, and 180 deg is the identity, so the fit reports the
    /// representative with `theta_deg` in `(-45, 45]`: axis 3 is the one nearer the vertical
    /// (the stiffer one if `c33/c11 > 1`).
    RotatedOrthotropic,
}

/// One fitted parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Param {
    /// `nu`, `c33_over_c11`, `c13_over_c11`, `c55_over_c11` or `theta_deg` (degrees).
    pub name: &'static str,
    /// Best value (dimensionless).
    pub value: f64,
    /// One-sigma error from the curvature of `chi2` (`cov = 2 H^-1`, `H` the Hessian of
    /// `chi2`, by central differences with steps of 1% (0.01 for `nu`, 0.5 deg for `theta_deg`);
    /// for an unweighted fit
    /// scaled by `chi2 / (n - p)`), or None where `chi2` is flat in some direction (changes by
    /// less than `1e-8 (1 + chi2)` over the steps), the best point lies on a search bound, or the
    /// Hessian is not positive definite.
    pub stderr: Option<f64>,
}

/// Result of [`fit`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// Fitted family.
    pub kind: MediumKind,
    /// Bottom condition used.
    pub bottom: Bottom,
    /// Depth of the profile, over h.
    pub z_over_h: f64,
    /// Probe length of the model, over h.
    pub l_over_h: f64,
    /// The best medium (orthotropic constants normalised to `c11 = 1`).
    pub medium: Medium,
    /// The best parameters.
    pub params: Vec<Param>,
    /// `chi2 = sum_i ((model_i - value_i) / stderr_i)^2`, or `sum_i (model_i - value_i)^2` when
    /// unweighted.
    pub chi2: f64,
    /// `chi2 / (n - p)`.
    pub reduced_chi2: f64,
    /// `sqrt(chi2 / n)`: the weighted RMS residual (in standard errors; in `h sigma / F0` when
    /// unweighted).
    pub weighted_rms: f64,
    /// Unweighted RMS of `model - value`, in `h sigma / F0`.
    pub rms: f64,
    /// Number of points `n`.
    pub n_points: usize,
    /// True if every point had a finite, positive standard error and `chi2` is weighted by
    /// them; false if any did not (then every point has weight 1).
    pub weighted: bool,
    /// Model evaluations used by the minimiser.
    pub evaluations: usize,
    /// The measured abscissae `x / h`, as given.
    pub x_over_h: Vec<f64>,
    /// The best model `h sigma_zz / F0` at the measured abscissae.
    pub model: Vec<f64>,
}

/// The starting angles (degrees) of a rotated orthotropic fit: chi2 has several minima in
/// theta (a tilted medium and an untilted one of other constants can give nearly the same
/// bottom profile), so the fit starts on both sides of 0 and at 0.
pub const THETA_STARTS_DEG: [f64; 3] = [-30.0, 0.0, 30.0];

/// Fits the `bottom` layer of the family `kind` to `measured` = `(x/h, h sigma_zz/F0, stderr)`
/// at depth `z_over_h` with probe length `l_over_h` (use the measurement's own `l`, e.g. 0.77
/// for the paper's bottom profile), by minimising `chi2` (see [`Fit::chi2`]).
///
/// Isotropic: a scan of `nu` over 25 values in `[-0.96, 0.96]`, then golden section around the
/// best (to 1e-7). Orthotropic: Nelder-Mead on `(ln c33/c11, atanh(c13/sqrt(c11 c33)),
/// ln c55/c11)` (always positive definite), started from the best isotropic medium, within the
/// bounds (`c33/c11`, `c55/c11` in `[0.01, 100]`, roots `0.1 <= Re q`, `|q| <= 10`). Rotated
/// orthotropic: the orthotropic fit, then Nelder-Mead on the same three and `theta` (radians,
/// initial step 0.3 rad = 17 deg) started from it at each of [`THETA_STARTS_DEG`], the best
/// restarted once (step 0.1), the result mapped to `theta_deg` in `(-45, 45]` (see
/// [`MediumKind::RotatedOrthotropic`]).
pub fn fit(
    bottom: Bottom,
    kind: MediumKind,
    measured: &[(f64, f64, f64)],
    z_over_h: f64,
    l_over_h: f64,
) -> Result<Fit, ElasticError> {
    let n_par = match kind {
        MediumKind::Isotropic => 1,
        MediumKind::Orthotropic => 3,
        MediumKind::RotatedOrthotropic => 4,
    };
    if measured.len() <= n_par {
        return Err(ElasticError::Data(format!("{} points: need more than {n_par}", measured.len())));
    }
    if let Some((i, p)) = measured.iter().enumerate().find(|(_, p)| !(p.0.is_finite() && p.1.is_finite())) {
        return Err(ElasticError::Data(format!("point {i}: x/h = {}, value = {}: must be finite", p.0, p.1)));
    }
    let weighted = measured.iter().all(|p| p.2.is_finite() && p.2 > 0.0);
    let weights: Vec<f64> = measured.iter().map(|p| if weighted { 1.0 / (p.2 * p.2) } else { 1.0 }).collect();
    let x_max = measured.iter().fold(0.0f64, |m, p| m.max(p.0.abs()));
    // Validate the geometry once, with a medium that always works.
    Spectrum::new(&Medium::isotropic(0.0), bottom, z_over_h, l_over_h, x_max)?;

    let evaluations = Cell::new(0usize);
    let model_of = |m: &Medium| -> Option<Vec<f64>> {
        evaluations.set(evaluations.get() + 1);
        let sp = Spectrum::new(m, bottom, z_over_h, l_over_h, x_max).ok()?;
        Some(measured.iter().map(|p| sp.eval_zz(p.0)).collect())
    };
    let chi2_of = |model: &[f64]| -> f64 {
        measured.iter().zip(model).zip(&weights).map(|((p, m), w)| w * (m - p.1) * (m - p.1)).sum()
    };
    let objective = |m: &Medium| -> f64 {
        if !admissible(m) {
            return f64::INFINITY;
        }
        model_of(m).map_or(f64::INFINITY, |v| chi2_of(&v))
    };

    // Isotropic first (it is also the orthotropic starting point).
    let nu_grid: Vec<f64> = (0..25).map(|i| -0.96 + 0.08 * i as f64).collect();
    let f_grid: Vec<f64> = nu_grid.iter().map(|&nu| objective(&Medium::isotropic(nu))).collect();
    let ib = (0..f_grid.len()).fold(0, |b, i| if f_grid[i] < f_grid[b] { i } else { b });
    let (lo, hi) = (nu_grid[ib.saturating_sub(1)], nu_grid[(ib + 1).min(nu_grid.len() - 1)]);
    let (mut nu_best, f_best) = golden_min(|nu| objective(&Medium::isotropic(nu)), lo, hi, 1e-7);
    if f_grid[ib] < f_best {
        nu_best = nu_grid[ib];
    }
    let (medium, names, values): (Medium, Vec<&'static str>, Vec<f64>) = match kind {
        MediumKind::Isotropic => (Medium::isotropic(nu_best), vec!["nu"], vec![nu_best]),
        MediumKind::Orthotropic | MediumKind::RotatedOrthotropic => {
            let to_medium = |t: &[f64]| {
                let c33 = t[0].exp();
                let (c13, c55) = (c33.sqrt() * t[1].tanh(), t[2].exp());
                match t.get(3) {
                    None => Medium::Orthotropic { c11: 1.0, c33, c13, c55 },
                    Some(theta) => {
                        Medium::RotatedOrthotropic { c11: 1.0, c33, c13, c55, theta_deg: theta.to_degrees() }
                    }
                }
            };
            let start = [0.0, nu_best.atanh(), (0.5 * (1.0 - nu_best)).ln()];
            let (mut t, _) = nelder_mead(|t| objective(&to_medium(t)), &start, 0.3, 600, 1e-10);
            if kind == MediumKind::RotatedOrthotropic {
                // chi2 has several minima in theta: one start per angle, then a restart of the best.
                let best = THETA_STARTS_DEG
                    .iter()
                    .map(|th| {
                        let start: Vec<f64> = t.iter().copied().chain([th.to_radians()]).collect();
                        nelder_mead(|t| objective(&to_medium(t)), &start, 0.3, 800, 1e-10)
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(t, _)| t)
                    .unwrap_or_default();
                (t, _) = nelder_mead(|t| objective(&to_medium(t)), &best, 0.1, 400, 1e-10);
            }
            let m = canonical(&to_medium(&t));
            match m {
                Medium::Orthotropic { c33, c13, c55, .. } => {
                    (m, vec!["c33_over_c11", "c13_over_c11", "c55_over_c11"], vec![c33, c13, c55])
                }
                Medium::RotatedOrthotropic { c33, c13, c55, theta_deg, .. } => (
                    m,
                    vec!["c33_over_c11", "c13_over_c11", "c55_over_c11", "theta_deg"],
                    vec![c33, c13, c55, theta_deg],
                ),
                Medium::Isotropic { .. } => unreachable!("the orthotropic fits build orthotropic media"),
            }
        }
    };
    let model = model_of(&medium)
        .ok_or_else(|| ElasticError::Data(format!("the best medium {medium:?} cannot be evaluated")))?;
    let chi2 = chi2_of(&model);
    let n = measured.len();
    let dof = (n - n_par) as f64;

    // Curvature of chi2 in the reported parameters.
    let from_params = |p: &[f64]| match kind {
        MediumKind::Isotropic => Medium::isotropic(p[0]),
        MediumKind::Orthotropic => Medium::Orthotropic { c11: 1.0, c33: p[0], c13: p[1], c55: p[2] },
        MediumKind::RotatedOrthotropic => {
            Medium::RotatedOrthotropic { c11: 1.0, c33: p[0], c13: p[1], c55: p[2], theta_deg: p[3] }
        }
    };
    // Steps large enough that the chi2 differences stand well above its rounding (~1e-12 relative).
    let steps: Vec<f64> = match kind {
        MediumKind::Isotropic => vec![0.01f64.min(0.5 * (1.0 - values[0].abs()))],
        MediumKind::Orthotropic => values.iter().map(|v| 0.01 * v.abs().max(0.05)).collect(),
        MediumKind::RotatedOrthotropic => {
            values[..3].iter().map(|v| 0.01 * v.abs().max(0.05)).chain(std::iter::once(0.5)).collect()
        }
    };
    let f_at = |d: &[f64]| {
        let p: Vec<f64> = values.iter().zip(d).map(|(v, d)| v + d).collect();
        objective(&from_params(&p))
    };
    let mut hess = Mat::<f64>::zeros(n_par, n_par);
    let zero = vec![0.0; n_par];
    let f0 = f_at(&zero);
    for i in 0..n_par {
        let mut e = zero.clone();
        e[i] = steps[i];
        let fp = f_at(&e);
        e[i] = -steps[i];
        let fm = f_at(&e);
        hess[(i, i)] = (fp - 2.0 * f0 + fm) / (steps[i] * steps[i]);
        for j in 0..i {
            let mut f4 = 0.0;
            for (si, sj, sign) in [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)] {
                let mut e = zero.clone();
                e[i] = si * steps[i];
                e[j] = sj * steps[j];
                f4 += sign * f_at(&e);
            }
            hess[(i, j)] = f4 / (4.0 * steps[i] * steps[j]);
            hess[(j, i)] = hess[(i, j)];
        }
    }
    let scale = if weighted { 1.0 } else { chi2 / dof };
    // Flat if some direction changes chi2 by less than 1e-8 (1 + chi2) over the steps: the
    // smallest eigenvalue of H_ij step_i step_j (a frictionless isotropic layer has H = 0).
    let scaled = Mat::<f64>::from_fn(n_par, n_par, |i, j| hess[(i, j)] * steps[i] * steps[j]);
    let flat = match scaled.self_adjoint_eigenvalues(faer::Side::Lower) {
        Ok(ev) => !ev.iter().all(|&e| e.is_finite() && e > 1e-8 * (1.0 + chi2)),
        Err(_) => true,
    };
    let inv = hess.partial_piv_lu().inverse();
    let stderr: Vec<Option<f64>> = (0..n_par)
        .map(|i| {
            let v = 2.0 * inv[(i, i)] * scale;
            (!flat && v.is_finite() && v > 0.0).then(|| v.sqrt())
        })
        .collect();
    let rms = (measured.iter().zip(&model).map(|(p, m)| (m - p.1) * (m - p.1)).sum::<f64>() / n as f64).sqrt();
    Ok(Fit {
        kind,
        bottom,
        z_over_h,
        l_over_h,
        medium,
        params: names
            .iter()
            .zip(&values)
            .zip(stderr)
            .map(|((&name, &value), stderr)| Param { name, value, stderr })
            .collect(),
        chi2,
        reduced_chi2: chi2 / dof,
        weighted_rms: (chi2 / n as f64).sqrt(),
        rms,
        n_points: n,
        weighted,
        evaluations: evaluations.get(),
        x_over_h: measured.iter().map(|p| p.0).collect(),
        model,
    })
}

/// The representative of a rotated orthotropic medium with `theta_deg` in `(-45, 45]`: turning
/// by 180 deg changes nothing, turning by 90 deg exchanges the axes (`c11 <-> c33`, then every
/// constant divided by the new `c11` so that it stays 1). Other media are returned as they are.
fn canonical(m: &Medium) -> Medium {
    let Medium::RotatedOrthotropic { c11, c33, c13, c55, theta_deg } = *m else { return *m };
    let turns = ((theta_deg - 45.0) / 90.0).ceil();
    let theta_deg = theta_deg - 90.0 * turns;
    if turns.rem_euclid(2.0) == 0.0 {
        Medium::RotatedOrthotropic { c11, c33, c13, c55, theta_deg }
    } else {
        Medium::RotatedOrthotropic { c11: 1.0, c33: c11 / c33, c13: c13 / c33, c55: c55 / c33, theta_deg }
    }
}

/// The media a fit may visit: `c33/c11` and `c55/c11` in `[0.01, 100]` and characteristic roots
/// with `Re q >= 0.1`, `|q| <= 10` (beyond, the response spreads over more than ten
/// thicknesses or concentrates within a tenth of one, and its k-integral gets very long).
fn admissible(m: &Medium) -> bool {
    let Ok((c33, _, c55)) = m.ratios() else { return false };
    let Ok((q1, q2)) = m.roots() else { return false };
    let box_ok = (0.01..=100.0).contains(&c33) && (0.01..=100.0).contains(&c55);
    box_ok && q1.re.min(q2.re) >= 0.1 && q1.norm().max(q2.norm()) <= 10.0
}

/// Nelder-Mead minimisation (reflection 1, expansion 2, contraction 1/2, shrink 1/2) from
/// `start` with initial simplex steps `step`; stops after `max_eval` evaluations or when the
/// spread of the simplex values is below `tol (1 + |f_best|)`. Returns `(x, f(x))`.
fn nelder_mead(
    mut f: impl FnMut(&[f64]) -> f64,
    start: &[f64],
    step: f64,
    max_eval: usize,
    tol: f64,
) -> (Vec<f64>, f64) {
    let n = start.len();
    let mut pts: Vec<Vec<f64>> = (0..=n)
        .map(|i| {
            let mut p = start.to_vec();
            if i > 0 {
                p[i - 1] += step;
            }
            p
        })
        .collect();
    let mut vals: Vec<f64> = pts.iter().map(|p| f(p)).collect();
    let mut evals = n + 1;
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> { a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect() };
    while evals < max_eval {
        let mut order: Vec<usize> = (0..=n).collect();
        order.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        pts = order.iter().map(|&i| pts[i].clone()).collect();
        vals = order.iter().map(|&i| vals[i]).collect();
        if (vals[n] - vals[0]).abs() <= tol * (1.0 + vals[0].abs()) {
            break;
        }
        let centroid: Vec<f64> = (0..n).map(|d| pts[..n].iter().map(|p| p[d]).sum::<f64>() / n as f64).collect();
        let refl = lerp(&centroid, &pts[n], -1.0);
        let fr = f(&refl);
        evals += 1;
        if fr < vals[0] {
            let exp = lerp(&centroid, &pts[n], -2.0);
            let fe = f(&exp);
            evals += 1;
            (pts[n], vals[n]) = if fe < fr { (exp, fe) } else { (refl, fr) };
        } else if fr < vals[n - 1] {
            (pts[n], vals[n]) = (refl, fr);
        } else {
            let con = if fr < vals[n] { lerp(&centroid, &refl, 0.5) } else { lerp(&centroid, &pts[n], 0.5) };
            let fc = f(&con);
            evals += 1;
            if fc < vals[n].min(fr) {
                (pts[n], vals[n]) = (con, fc);
            } else {
                for i in 1..=n {
                    pts[i] = lerp(&pts[0], &pts[i], 0.5);
                    vals[i] = f(&pts[i]);
                }
                evals += n;
            }
        }
    }
    let ib = (0..=n).fold(0, |b, i| if vals[i] < vals[b] { i } else { b });
    (pts[ib].clone(), vals[ib])
}

//! Ensemble averages (SPEC section 7): `h delta_sigma / F0` over overload points and layers
//! on the common grid `x/h = k * DX_OVER_H`, each value with its standard error and count;
//! peak height and full width at half maximum of the bottom response with jackknife errors.
//! Prints nothing and writes no files: `ensemble.csv` is [`crate::io::ensemble_table`]'s.

use crate::response::overload::PointResponse;
use crate::stress::profiles::DX_OVER_H;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The stress components of the line probes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Component {
    /// Windowed vertical normal stress `sigma_zz` of the horizontal line probes (compression positive).
    SigmaZz,
    /// Windowed shear stress `sigma_xz` of the horizontal line probes.
    SigmaXz,
    /// Horizontal normal stress `sigma_xx` from vertical probes at the line's height (compression positive).
    SigmaXx,
    /// The coarse-grained fields at the probe heights.
    CgSigmaZz,
    /// Coarse-grained `sigma_xz` at the probe heights.
    CgSigmaXz,
    /// Coarse-grained `sigma_xx` at the probe heights (compression positive).
    CgSigmaXx,
}

impl Component {
    /// Every component, in the order of `ensemble.csv`.
    pub const ALL: [Component; 6] = [
        Component::SigmaZz,
        Component::SigmaXz,
        Component::SigmaXx,
        Component::CgSigmaZz,
        Component::CgSigmaXz,
        Component::CgSigmaXx,
    ];

    /// The component whose [`Component::name`] is `name`.
    pub fn from_name(name: &str) -> Option<Component> {
        Component::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Column value in `ensemble.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Component::SigmaZz => "sigma_zz",
            Component::SigmaXz => "sigma_xz",
            Component::SigmaXx => "sigma_xx",
            Component::CgSigmaZz => "cg_sigma_zz",
            Component::CgSigmaXz => "cg_sigma_xz",
            Component::CgSigmaXx => "cg_sigma_xx",
        }
    }
}

/// One averaged value.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnsembleRow {
    /// The stress component averaged.
    pub component: Component,
    /// Probe depth `z/h`, `z` down from the top surface (1 is the bottom probe).
    pub depth_over_h: f64,
    /// Horizontal position `x/h` from the overload point, on the grid `k * DX_OVER_H`.
    pub x_over_h: f64,
    /// Mean response `h delta_sigma / F0` over the points (dimensionless).
    pub mean: f64,
    /// Standard error of the mean, `sd / sqrt(count)` (NaN for a single value).
    pub stderr: f64,
    /// Number of values averaged (overload points of every layer).
    pub count: usize,
}

/// A measured point with the thickness `h` of its layer and the overload `F0`.
pub struct Sample<'a> {
    /// Thickness `h` of the point's layer (length units).
    pub h: f64,
    /// Overload `F0` of the point (force units).
    pub f0: f64,
    /// The measured profiles of the point.
    pub point: &'a PointResponse,
}

/// `h (loaded - unloaded) / F0` of every point, per (component, depth key, grid index).
fn collect(samples: &[Sample]) -> BTreeMap<(Component, i64, i32), Vec<f64>> {
    let mut m: BTreeMap<(Component, i64, i32), Vec<f64>> = BTreeMap::new();
    for s in samples {
        for d in &s.point.depths {
            let key = depth_key(d.depth_over_h);
            for (n, &k) in d.grid.iter().enumerate() {
                let scale = s.h / s.f0;
                m.entry((Component::SigmaZz, key, k)).or_default().push(scale * (d.szz_loaded[n] - d.szz_unloaded[n]));
                m.entry((Component::SigmaXz, key, k)).or_default().push(scale * (d.sxz_loaded[n] - d.sxz_unloaded[n]));
                m.entry((Component::SigmaXx, key, k)).or_default().push(scale * (d.sxx_loaded[n] - d.sxx_unloaded[n]));
                for (c, comp) in
                    [Component::CgSigmaZz, Component::CgSigmaXz, Component::CgSigmaXx].into_iter().enumerate()
                {
                    m.entry((comp, key, k)).or_default().push(scale * (d.cg_loaded[c][n] - d.cg_unloaded[c][n]));
                }
            }
        }
    }
    m
}

/// Depths are keyed in units of 1e-6 h so that equal fractions from different layers meet.
fn depth_key(depth_over_h: f64) -> i64 {
    (depth_over_h * 1e6).round() as i64
}

/// Mean and standard error of values.
pub fn mean_stderr(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, f64::NAN);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The ensemble of samples.
pub fn ensemble(samples: &[Sample]) -> Vec<EnsembleRow> {
    collect(samples)
        .into_iter()
        .map(|((component, dk, k), v)| {
            let (mean, stderr) = mean_stderr(&v);
            EnsembleRow {
                component,
                depth_over_h: dk as f64 * 1e-6,
                x_over_h: k as f64 * DX_OVER_H,
                mean,
                stderr,
                count: v.len(),
            }
        })
        .collect()
}

/// Peak height and full width at half maximum (in `x/h`) of a profile on the grid `xs`,
/// interpolating linearly where it crosses half the peak.
pub fn peak_and_fwhm(xs: &[f64], ys: &[f64]) -> (f64, f64) {
    let Some((ip, &peak)) = ys.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else {
        return (f64::NAN, f64::NAN);
    };
    let half = 0.5 * peak;
    let cross = |range: &mut dyn Iterator<Item = usize>, step: isize| -> f64 {
        for i in range {
            let j = (i as isize - step) as usize;
            if ys[i] < half {
                let t = (half - ys[i]) / (ys[j] - ys[i]);
                return xs[i] + t * (xs[j] - xs[i]);
            }
        }
        f64::NAN
    };
    let right = cross(&mut (ip + 1..ys.len()), 1);
    let left = cross(&mut (0..ip).rev(), -1);
    (peak, right - left)
}

/// Peak statistics of the mean response of a set of points at one depth (the bottom's in
/// the summaries).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeakStats {
    /// Peak of the mean `h delta sigma_zz / F0` (at the bottom in the summaries).
    pub peak: f64,
    /// Jackknife standard error of the peak over the points (dimensionless).
    pub peak_stderr: f64,
    /// Full width at half maximum over `h`.
    pub fwhm_over_h: f64,
    /// Jackknife standard error of the width over the points (in `h`).
    pub fwhm_stderr: f64,
    /// Number of overload points.
    pub points: usize,
}

/// Peak and width of the mean bottom response, with jackknife standard errors over points:
/// [`peak_at`] the bottom, `z = h`.
pub fn bottom_peak(samples: &[Sample]) -> Option<PeakStats> {
    peak_at(samples, 1.0)
}

/// Peak and width of the mean response `h delta sigma_zz / F0` at the depth `z = depth_over_h
/// h`, with jackknife standard errors over points (`None` when no sample has that depth).
///
/// The values of every sample at that depth are gathered once per grid index, in sample
/// order; the mean profile and each leave-one-out profile are sums over those values in that
/// order (the same sums, bit for bit, as [`ensemble`] of the kept samples), so the jackknife
/// costs `O(points^2 grid)` additions instead of `points` whole ensembles.
pub fn peak_at(samples: &[Sample], depth_over_h: f64) -> Option<PeakStats> {
    // Per grid index: (sample index, value) in sample order.
    let mut bottom: BTreeMap<i32, Vec<(usize, f64)>> = BTreeMap::new();
    for (i, s) in samples.iter().enumerate() {
        for d in s.point.depths.iter().filter(|d| depth_key(d.depth_over_h) == depth_key(depth_over_h)) {
            for (n, &k) in d.grid.iter().enumerate() {
                bottom.entry(k).or_default().push((i, s.h / s.f0 * (d.szz_loaded[n] - d.szz_unloaded[n])));
            }
        }
    }
    let mean_profile = |skip: Option<usize>| -> (Vec<f64>, Vec<f64>) {
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for (&k, values) in &bottom {
            let kept = values.iter().filter(|(i, _)| Some(*i) != skip);
            let count = kept.clone().count();
            if count > 0 {
                xs.push(k as f64 * DX_OVER_H);
                ys.push(kept.map(|(_, v)| v).sum::<f64>() / count as f64);
            }
        }
        (xs, ys)
    };
    let (xs, ys) = mean_profile(None);
    if xs.is_empty() {
        return None;
    }
    let (peak, fwhm) = peak_and_fwhm(&xs, &ys);
    let n = samples.len();
    let (mut pk, mut fw) = (Vec::new(), Vec::new());
    if n > 1 {
        for i in 0..n {
            let (x, y) = mean_profile(Some(i));
            let (p, f) = peak_and_fwhm(&x, &y);
            pk.push(p);
            fw.push(f);
        }
    }
    let jack = |v: &[f64]| {
        if v.len() < 2 {
            return f64::NAN;
        }
        let m = v.iter().sum::<f64>() / v.len() as f64;
        ((v.len() as f64 - 1.0) / v.len() as f64 * v.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sqrt()
    };
    Some(PeakStats { peak, peak_stderr: jack(&pk), fwhm_over_h: fwhm, fwhm_stderr: jack(&fw), points: n })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fwhm_of_a_gaussian() {
        // Gaussian of sigma 0.5: FWHM = 2 sqrt(2 ln 2) sigma = 1.17741.
        let xs: Vec<f64> = (-200..=200).map(|k| k as f64 * 0.01).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 3.0 * (-x * x / (2.0 * 0.25)).exp()).collect();
        let (p, w) = peak_and_fwhm(&xs, &ys);
        assert!((p - 3.0).abs() < 1e-12);
        assert!((w - 2.0 * (2.0f64 * 2f64.ln()).sqrt() * 0.5).abs() < 1e-4, "{w}");
    }

    #[test]
    fn mean_and_stderr() {
        let (m, e) = mean_stderr(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((e - (1.6666666666666667f64 / 4.0).sqrt()).abs() < 1e-15);
    }
}

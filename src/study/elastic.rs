//! The elastic-layer comparison as one call: the response of a 2D elastic layer on a rigid
//! bottom (given, or fitted to the bottom profile of a measured `ensemble.csv`), written as
//! `elastic.csv` and `elastic.svg/.png`, and with a fit `fit.json` and `fit.svg/.png`. The
//! solution and the fit are [`crate::elastic`]; this module selects the data and writes files.

use super::{make_out_dir, write_json, write_text};
use crate::elastic::{self, Bottom, Fit, Medium, MediumKind, Peak, Profiles};
use crate::io::ensemble_table::read_ensemble_csv;
use crate::io::figures::{Curve, profiles};
use crate::io::study_tables::ElasticLine;
use crate::io::table::to_csv;
use crate::response::ensemble::{Component, EnsembleRow};
use anyhow::{Context, Result, bail, ensure};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the elastic comparison asks for (the options of `granresp elastic`).
#[derive(Clone, Debug)]
pub struct ElasticOptions {
    /// The medium; None is allowed only with a fit (it is then fitted).
    pub medium: Option<Medium>,
    /// The kind of medium a fit adjusts.
    pub kind: MediumKind,
    /// Condition at the rigid bottom.
    pub bottom: Bottom,
    /// Depth of the profile over h, in (0, 1].
    pub z_over_h: f64,
    /// Probe length rule `l = window_over_z * z`.
    pub window_over_z: f64,
    /// Probe length over h instead of `window_over_z` (0: unsmoothed point values).
    pub window_over_h: Option<f64>,
    /// The profile covers `x/h` in `[-x_max, x_max]`.
    pub x_max_over_h: f64,
    /// Grid step of the profile over h.
    pub dx_over_h: f64,
    /// An `ensemble.csv` to fit the medium to (its `sigma_zz` at depth `z_over_h`).
    pub fit: Option<PathBuf>,
}

/// `fit.json`.
#[derive(Debug, Serialize)]
pub struct FitReport {
    /// The fitted `ensemble.csv`, and the component and depth of its profile.
    pub ensemble: String,
    /// The fitted stress component (`sigma_zz`).
    pub component: &'static str,
    /// Depth `z/h` of the fitted profile, `z` down from the top surface.
    pub depth_over_h: f64,
    /// Probe length over h of the model (the measurement's).
    pub window_over_h: f64,
    /// Measured points left out because their standard error was not finite and positive
    /// (e.g. a single sample).
    pub dropped_points: usize,
    /// Peak height and full width at half maximum of the best model (this depth and window).
    pub model_peak: Peak,
    /// The fit itself.
    pub fit: Fit,
    /// Wall seconds of the whole command.
    pub wall_s: f64,
}

/// What the comparison computed.
pub struct ElasticOutcome {
    /// The figure's title: medium, bottom, depth and probe length.
    pub title: String,
    /// Peak of the (given or fitted) medium's `h sigma_zz / F0` at this depth and window.
    pub peak: Peak,
    /// `elastic.csv`.
    pub csv: PathBuf,
    /// The fit and `fit.json`, with a fit.
    pub fit: Option<(FitReport, PathBuf)>,
}

/// Measured points `(x/h, h sigma/F0, stderr)`.
pub type Points = Vec<(f64, f64, f64)>;

/// The `sigma_zz` rows at `depth` of an ensemble (read from `src`) as `(x/h, mean, stderr)`,
/// sorted by x, and the number of rows dropped for a non-finite or non-positive standard error.
pub fn measured_profile(rows: &[EnsembleRow], depth: f64, src: &str) -> Result<(Points, usize)> {
    let mut points = Vec::new();
    let mut depths: Vec<f64> = Vec::new();
    let mut dropped = 0;
    for r in rows.iter().filter(|r| r.component == Component::SigmaZz) {
        if !depths.iter().any(|&x| (x - r.depth_over_h).abs() < 1e-6) {
            depths.push(r.depth_over_h);
        }
        if (r.depth_over_h - depth).abs() > 1e-6 {
            continue;
        }
        ensure!(r.x_over_h.is_finite() && r.mean.is_finite(), "{src}: x_over_h and mean must be finite");
        if r.stderr.is_finite() && r.stderr > 0.0 {
            points.push((r.x_over_h, r.mean, r.stderr));
        } else {
            dropped += 1;
        }
    }
    if points.len() < 5 {
        let list: Vec<String> = depths.iter().map(|d| d.to_string()).collect();
        bail!(
            "{src}: {} usable sigma_zz points at depth_over_h = {depth} (need 5); depths present: {}",
            points.len(),
            if list.is_empty() { "none".to_string() } else { list.join(", ") }
        );
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((points, dropped))
}

/// `isotropic nu = ...` or `orthotropic c33/c11 = ...` (`, axes at theta = ...` when rotated).
fn describe(m: &Medium) -> String {
    match *m {
        Medium::Isotropic { nu } => format!("isotropic nu = {nu:.4}"),
        Medium::Orthotropic { c11, c33, c13, c55 } => {
            format!("orthotropic c33/c11 = {:.4}, c13/c11 = {:.4}, c55/c11 = {:.4}", c33 / c11, c13 / c11, c55 / c11)
        }
        Medium::RotatedOrthotropic { c11, c33, c13, c55, theta_deg } => format!(
            "orthotropic c33/c11 = {:.4}, c13/c11 = {:.4}, c55/c11 = {:.4}, axes at theta = {theta_deg:.2} deg",
            c33 / c11,
            c13 / c11,
            c55 / c11
        ),
    }
}

/// `elastic.csv`: `x_over_h,sigma_zz,sigma_xz,sigma_xx`, each `h sigma / F0`.
fn profiles_csv(p: &Profiles) -> String {
    let lines: Vec<ElasticLine> = (0..p.x.len())
        .map(|i| ElasticLine {
            x_over_h: p.x[i],
            sigma_zz: p.sigma_zz[i],
            sigma_xz: p.sigma_xz[i],
            sigma_xx: p.sigma_xx[i],
        })
        .collect();
    to_csv(&lines)
}

/// The grid `k dx` for `|k dx| <= x_max` (`ceil`: at least up to `x_max`).
fn grid(x_max: f64, dx: f64, ceil: bool) -> Vec<f64> {
    let n = if ceil { (x_max / dx).ceil() } else { (x_max / dx).floor() } as i64;
    (-n..=n).map(|i| i as f64 * dx).collect()
}

/// Computes the elastic response (fitting the medium first with `opts.fit`) and writes its
/// files into `out`.
pub fn elastic_response(opts: &ElasticOptions, out: &Path) -> Result<ElasticOutcome> {
    let start = Instant::now();
    let z = opts.z_over_h;
    ensure!(z.is_finite() && z > 0.0 && z <= 1.0, "--z-over-h: must be in (0, 1], got {z}");
    ensure!(
        opts.window_over_z.is_finite() && opts.window_over_z >= 0.0,
        "--window-over-z: must be finite and >= 0, got {}",
        opts.window_over_z
    );
    let l = match opts.window_over_h {
        Some(w) => {
            ensure!(w.is_finite() && w >= 0.0, "--window-over-h: must be finite and >= 0, got {w}");
            w
        }
        None => opts.window_over_z * z,
    };
    ensure!(
        opts.x_max_over_h.is_finite() && opts.x_max_over_h > 0.0 && opts.x_max_over_h <= 100.0,
        "--x-max-over-h: must be in (0, 100], got {}",
        opts.x_max_over_h
    );
    ensure!(
        opts.dx_over_h.is_finite() && opts.dx_over_h > 0.0 && opts.x_max_over_h / opts.dx_over_h <= 50_000.0,
        "--dx-over-h: must be > 0 and give at most 100001 points, got {}",
        opts.dx_over_h
    );
    let bottom = opts.bottom;
    // Inputs are read and the medium fitted before --out is created: a refused run leaves nothing.
    let (medium, fitted) = match &opts.fit {
        None => (opts.medium.context("--medium orthotropic: give --c11 --c33 --c13 --c55 (or --fit)")?, None),
        Some(path) => {
            let src = path.display().to_string();
            let (data, dropped) = measured_profile(&read_ensemble_csv(path)?, z, &src)?;
            let f = elastic::fit(bottom, opts.kind, &data, z, l).with_context(|| format!("{src}: fitting"))?;
            (f.medium, Some((src, data, dropped, f)))
        }
    };

    make_out_dir(out)?;

    let p = elastic::response(&medium, bottom, 1.0, z, l, &grid(opts.x_max_over_h, opts.dx_over_h, false))?;
    let peak = elastic::peak(&medium, bottom, z, l)?;
    let csv = out.join("elastic.csv");
    write_text(&csv, &profiles_csv(&p))?;
    let title = format!("{}, {} bottom, z = {z} h, l = {l:.3} h", describe(&medium), bottom.name());
    let curves = [("sigma_zz", &p.sigma_zz), ("sigma_xz", &p.sigma_xz), ("sigma_xx", &p.sigma_xx)]
        .map(|(name, y)| Curve { label: name.to_string(), x: p.x.clone(), y: y.clone(), err: None });
    profiles(&out.join("elastic"), &title, "x / h", "h σ / F0", &curves)?;

    let fit = match fitted {
        None => None,
        Some((src, data, dropped, f)) => {
            let (dx, dy): (Vec<f64>, Vec<f64>) = data.iter().map(|d| (d.0, d.1)).unzip();
            let err = f.weighted.then(|| data.iter().map(|d| d.2).collect());
            let data_curve = Curve { label: "measured".into(), x: dx, y: dy, err };
            // The model over the whole measured range (at least the profile's).
            let xm = data.iter().fold(opts.x_max_over_h, |m, d| m.max(d.0.abs()));
            let model = elastic::response(&f.medium, bottom, 1.0, z, l, &grid(xm, opts.dx_over_h, true))?;
            let short: Vec<String> = f
                .params
                .iter()
                .map(|q| {
                    let name = q.name.replace("_over_", "/");
                    match q.stderr {
                        Some(e) => format!("{name} = {:.3} ± {:.3}", q.value, e),
                        None => format!("{name} = {:.3}", q.value),
                    }
                })
                .collect();
            let model_curve =
                Curve { label: format!("fit: {}", short.join(", ")), x: model.x, y: model.sigma_zz, err: None };
            let fit_title =
                format!("{} bottom, z = {z} h, l = {l:.3} h: reduced chi2 {:.3}", bottom.name(), f.reduced_chi2);
            let report = FitReport {
                ensemble: src,
                component: "sigma_zz",
                depth_over_h: z,
                window_over_h: l,
                dropped_points: dropped,
                model_peak: peak,
                fit: f,
                wall_s: start.elapsed().as_secs_f64(),
            };
            let json = out.join("fit.json");
            write_json(&json, &report)?;
            profiles(&out.join("fit"), &fit_title, "x / h", "h σ_zz / F0", &[data_curve, model_curve])?;
            Some((report, json))
        }
    };
    Ok(ElasticOutcome { title, peak, csv, fit })
}

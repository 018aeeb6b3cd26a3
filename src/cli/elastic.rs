//! `granresp elastic`: the response of a 2D elastic layer on a rigid bottom to a point load
//! (the paper's announced comparison), and its fit to a measured ensemble profile.

use anyhow::{Context, Result, bail, ensure};
use granresp::elastic::{self, Bottom, Fit, Medium, MediumKind, Peak, Profiles};
use granresp::figures::{Curve, profiles};
use granresp::io::atomic::write_atomic;
use granresp::io::summary::write_json;
use granresp::stress::profiles::DX_OVER_H;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `--medium`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MediumArg {
    /// Isotropic 2D medium (--nu).
    Isotropic,
    /// Orthotropic 2D medium with axes x, z (--c11 --c33 --c13 --c55).
    Orthotropic,
}

/// `--bottom`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BottomArg {
    /// Glued bottom: u_x = u_z = 0.
    NoSlip,
    /// Frictionless bottom: u_z = 0, sigma_xz = 0.
    Frictionless,
}

/// Options of `granresp elastic`.
///
/// Writes `elastic.csv` (`x_over_h,sigma_zz,sigma_xz,sigma_xx`, each `h sigma / F0`,
/// compression positive) and `elastic.svg/.png` into `--out`. With `--fit`, fits the medium's
/// parameters to the measured `sigma_zz` profile at depth `--z-over-h` of an `ensemble.csv`,
/// prints them with the residual, writes `fit.json` and `fit.svg/.png`, and `elastic.csv` then
/// holds the best-fit medium.
#[derive(clap::Args)]
pub struct ElasticArgs {
    /// Elastic medium (2D elasticity, i.e. the plane-stress equations with 2D constants).
    #[arg(long, value_enum, default_value_t = MediumArg::Isotropic)]
    medium: MediumArg,
    /// 2D Poisson ratio of the isotropic medium, in (-1, 1) [default: 1/3]. A plane-strain
    /// (3D) ratio nu3 corresponds to nu = nu3 / (1 - nu3).
    #[arg(long, allow_negative_numbers = true)]
    nu: Option<f64>,
    /// Orthotropic stiffness c11 (sigma_xx = c11 e_xx + c13 e_zz; any unit, only ratios matter).
    #[arg(long, allow_negative_numbers = true)]
    c11: Option<f64>,
    /// Orthotropic stiffness c33 (sigma_zz = c13 e_xx + c33 e_zz).
    #[arg(long, allow_negative_numbers = true)]
    c33: Option<f64>,
    /// Orthotropic cross stiffness c13.
    #[arg(long, allow_negative_numbers = true)]
    c13: Option<f64>,
    /// Orthotropic shear stiffness c55 (sigma_xz = 2 c55 e_xz).
    #[arg(long, allow_negative_numbers = true)]
    c55: Option<f64>,
    /// Condition at the rigid bottom z = h.
    #[arg(long, value_enum, default_value_t = BottomArg::NoSlip)]
    bottom: BottomArg,
    /// Depth of the profile over h, in (0, 1] (1 = the bottom).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    z_over_h: f64,
    /// Probe length rule l = window_over_z * z (the paper: 0.77).
    #[arg(long, default_value_t = 0.77, allow_negative_numbers = true)]
    window_over_z: f64,
    /// Probe length over h instead of --window-over-z (0: unsmoothed point values).
    #[arg(long, allow_negative_numbers = true)]
    window_over_h: Option<f64>,
    /// The profile covers x/h in [-x_max, x_max].
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    x_max_over_h: f64,
    /// Grid step of the profile over h (default: the ensemble grid).
    #[arg(long, default_value_t = DX_OVER_H, allow_negative_numbers = true)]
    dx_over_h: f64,
    /// An ensemble.csv of `granresp respond` or `sweep`: fit --medium with --bottom to its
    /// sigma_zz profile at depth --z-over-h, with the same probe length rule.
    #[arg(long)]
    fit: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// `fit.json`.
#[derive(Serialize)]
struct FitReport<'a> {
    ensemble: String,
    component: &'static str,
    depth_over_h: f64,
    window_over_h: f64,
    /// Measured points left out because their standard error was not finite and positive
    /// (e.g. a single sample).
    dropped_points: usize,
    /// Peak height and full width at half maximum of the best model (this depth and window).
    model_peak: Peak,
    fit: &'a Fit,
    wall_s: f64,
}

/// Runs `granresp elastic`.
pub fn elastic(a: ElasticArgs) -> Result<()> {
    let start = Instant::now();
    let z = a.z_over_h;
    ensure!(z.is_finite() && z > 0.0 && z <= 1.0, "--z-over-h: must be in (0, 1], got {z}");
    ensure!(
        a.window_over_z.is_finite() && a.window_over_z >= 0.0,
        "--window-over-z: must be finite and >= 0, got {}",
        a.window_over_z
    );
    let l = match a.window_over_h {
        Some(w) => {
            ensure!(w.is_finite() && w >= 0.0, "--window-over-h: must be finite and >= 0, got {w}");
            w
        }
        None => a.window_over_z * z,
    };
    ensure!(
        a.x_max_over_h.is_finite() && a.x_max_over_h > 0.0 && a.x_max_over_h <= 100.0,
        "--x-max-over-h: must be in (0, 100], got {}",
        a.x_max_over_h
    );
    ensure!(
        a.dx_over_h.is_finite() && a.dx_over_h > 0.0 && a.x_max_over_h / a.dx_over_h <= 50_000.0,
        "--dx-over-h: must be > 0 and give at most 100001 points, got {}",
        a.dx_over_h
    );
    let bottom = match a.bottom {
        BottomArg::NoSlip => Bottom::NoSlip,
        BottomArg::Frictionless => Bottom::Frictionless,
    };
    let given = given_medium(&a)?;
    super::make_out_dir(&a.out)?;

    let (medium, fitted) = match &a.fit {
        None => (given.context("--medium orthotropic: give --c11 --c33 --c13 --c55 (or --fit)")?, None),
        Some(path) => {
            let (data, dropped) = read_profile(path, z)?;
            let kind = match a.medium {
                MediumArg::Isotropic => MediumKind::Isotropic,
                MediumArg::Orthotropic => MediumKind::Orthotropic,
            };
            let f = elastic::fit(bottom, kind, &data, z, l).with_context(|| format!("{}: fitting", path.display()))?;
            (f.medium, Some((path, data, dropped, f)))
        }
    };

    let n = (a.x_max_over_h / a.dx_over_h).floor() as i64;
    let xs: Vec<f64> = (-n..=n).map(|i| i as f64 * a.dx_over_h).collect();
    let p = elastic::response(&medium, bottom, 1.0, z, l, &xs)?;
    let pk = elastic::peak(&medium, bottom, z, l)?;
    let csv_path = a.out.join("elastic.csv");
    write_atomic(&csv_path, profiles_csv(&p).as_bytes())
        .with_context(|| format!("{}: cannot write", csv_path.display()))?;
    let title = format!("{}, {} bottom, z = {z} h, l = {l:.3} h", describe(&medium), bottom.name());
    let curves = [("sigma_zz", &p.sigma_zz), ("sigma_xz", &p.sigma_xz), ("sigma_xx", &p.sigma_xx)]
        .map(|(name, y)| Curve { label: name.to_string(), x: p.x.clone(), y: y.clone(), err: None });
    profiles(&a.out.join("elastic"), &title, "x / h", "h sigma / F0", &curves)?;
    println!("elastic layer: {title}");
    println!(
        "  h sigma_zz / F0: peak {:.4} at x = {:.3} h, full width at half maximum {:.4} h",
        pk.height, pk.x_over_h, pk.fwhm_over_h
    );
    println!("  wrote {} and elastic.svg/.png", csv_path.display());

    if let Some((path, data, dropped, f)) = fitted {
        let params: Vec<String> = f
            .params
            .iter()
            .map(|q| match q.stderr {
                Some(e) => format!("{} = {:.4} +- {:.4}", q.name, q.value, e),
                None => format!("{} = {:.4} (no error bar: chi2 flat, or at a search bound)", q.name, q.value),
            })
            .collect();
        println!("fit of {} (sigma_zz at z = {z} h, {} points, {dropped} dropped):", path.display(), f.n_points);
        println!("  {}", params.join(", "));
        println!(
            "  chi2 {:.4} ({}), reduced chi2 {:.4}, weighted RMS {:.4}, RMS {:.5} (h sigma / F0), {} evaluations",
            f.chi2,
            if f.weighted { "weighted by the standard errors" } else { "unweighted" },
            f.reduced_chi2,
            f.weighted_rms,
            f.rms,
            f.evaluations
        );
        let report = FitReport {
            ensemble: path.display().to_string(),
            component: "sigma_zz",
            depth_over_h: z,
            window_over_h: l,
            dropped_points: dropped,
            model_peak: pk,
            fit: &f,
            wall_s: start.elapsed().as_secs_f64(),
        };
        let json = a.out.join("fit.json");
        write_json(&json, &report).with_context(|| format!("{}: cannot write", json.display()))?;
        let (dx, dy): (Vec<f64>, Vec<f64>) = data.iter().map(|d| (d.0, d.1)).unzip();
        let err = f.weighted.then(|| data.iter().map(|d| d.2).collect());
        let data_curve = Curve { label: "measured".into(), x: dx, y: dy, err };
        // The model over the whole measured range (at least the profile's).
        let xm = data.iter().fold(a.x_max_over_h, |m, d| m.max(d.0.abs()));
        let nm = (xm / a.dx_over_h).ceil() as i64;
        let mx: Vec<f64> = (-nm..=nm).map(|i| i as f64 * a.dx_over_h).collect();
        let model = elastic::response(&f.medium, bottom, 1.0, z, l, &mx)?;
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
        let model_curve = Curve { label: format!("fit: {}", short.join(", ")), x: mx, y: model.sigma_zz, err: None };
        let fit_title =
            format!("{} bottom, z = {z} h, l = {l:.3} h: reduced chi2 {:.3}", bottom.name(), f.reduced_chi2);
        profiles(&a.out.join("fit"), &fit_title, "x / h", "h sigma_zz / F0", &[data_curve, model_curve])?;
        println!("  wrote {} and fit.svg/.png", json.display());
    }
    Ok(())
}

/// The medium of the command line, or None for an orthotropic medium without constants.
fn given_medium(a: &ElasticArgs) -> Result<Option<Medium>> {
    let cs = [("--c11", a.c11), ("--c33", a.c33), ("--c13", a.c13), ("--c55", a.c55)];
    match a.medium {
        MediumArg::Isotropic => {
            if let Some((name, _)) = cs.iter().find(|(_, v)| v.is_some()) {
                bail!("{name}: only with --medium orthotropic");
            }
            let nu = a.nu.unwrap_or(1.0 / 3.0);
            let m = Medium::isotropic(nu);
            m.ratios().map_err(|e| anyhow::anyhow!("--nu: {e}"))?;
            Ok(Some(m))
        }
        MediumArg::Orthotropic => {
            ensure!(a.nu.is_none(), "--nu: only with --medium isotropic");
            if cs.iter().all(|(_, v)| v.is_none()) {
                return Ok(None);
            }
            if let Some((name, _)) = cs.iter().find(|(_, v)| v.is_none()) {
                bail!("{name}: required with --medium orthotropic (give all of --c11 --c33 --c13 --c55)");
            }
            let [c11, c33, c13, c55] = cs.map(|(_, v)| v.unwrap_or_default());
            let m = Medium::Orthotropic { c11, c33, c13, c55 };
            m.ratios().map_err(|e| anyhow::anyhow!("--c11/--c33/--c13/--c55: {e}"))?;
            Ok(Some(m))
        }
    }
}

/// `isotropic nu = ...` or `orthotropic c33/c11 = ...`.
fn describe(m: &Medium) -> String {
    match *m {
        Medium::Isotropic { nu } => format!("isotropic nu = {nu:.4}"),
        Medium::Orthotropic { c11, c33, c13, c55 } => {
            format!("orthotropic c33/c11 = {:.4}, c13/c11 = {:.4}, c55/c11 = {:.4}", c33 / c11, c13 / c11, c55 / c11)
        }
    }
}

/// `elastic.csv`.
fn profiles_csv(p: &Profiles) -> String {
    let mut s = String::from("x_over_h,sigma_zz,sigma_xz,sigma_xx\n");
    for i in 0..p.x.len() {
        s.push_str(&format!("{},{},{},{}\n", p.x[i], p.sigma_zz[i], p.sigma_xz[i], p.sigma_xx[i]));
    }
    s
}

/// Measured points `(x/h, h sigma/F0, stderr)`.
type Points = Vec<(f64, f64, f64)>;

/// The `sigma_zz` rows at `depth_over_h` of an ensemble.csv as `(x/h, mean, stderr)`, sorted
/// by x, and the number of rows dropped for a non-finite or non-positive standard error.
fn read_profile(path: &Path, depth: f64) -> Result<(Points, usize)> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|(_, h)| h.trim()).unwrap_or("");
    let want = ["component", "depth_over_h", "x_over_h", "mean", "stderr", "count"];
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    ensure!(
        cols.len() >= want.len() && cols[..want.len()] == want,
        "{}:1: expected the header {}, got '{header}'",
        path.display(),
        want.join(",")
    );
    let mut rows = Vec::new();
    let mut depths: Vec<f64> = Vec::new();
    let mut dropped = 0;
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let at = |c: usize| -> Result<f64> {
            let v = f.get(c).with_context(|| format!("{}:{}: missing column {}", path.display(), i + 1, want[c]))?;
            v.parse::<f64>().with_context(|| format!("{}:{}: bad {} '{v}'", path.display(), i + 1, want[c]))
        };
        let d = at(1)?;
        if f[0] != "sigma_zz" {
            ensure!(
                ["sigma_xz", "sigma_xx"].contains(&f[0]),
                "{}:{}: unknown component '{}' (sigma_zz, sigma_xz or sigma_xx)",
                path.display(),
                i + 1,
                f[0]
            );
            continue;
        }
        if !depths.iter().any(|&x| (x - d).abs() < 1e-6) {
            depths.push(d);
        }
        if (d - depth).abs() > 1e-6 {
            continue;
        }
        let (x, mean, se) = (at(2)?, at(3)?, at(4)?);
        ensure!(x.is_finite() && mean.is_finite(), "{}:{}: x_over_h and mean must be finite", path.display(), i + 1);
        if se.is_finite() && se > 0.0 {
            rows.push((x, mean, se));
        } else {
            dropped += 1;
        }
    }
    if rows.len() < 5 {
        let list: Vec<String> = depths.iter().map(|d| d.to_string()).collect();
        bail!(
            "{}: {} usable sigma_zz points at depth_over_h = {depth} (need 5); depths present: {}",
            path.display(),
            rows.len(),
            if list.is_empty() { "none".to_string() } else { list.join(", ") }
        );
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((rows, dropped))
}

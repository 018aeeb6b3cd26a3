//! `granresp elastic`: the response of a 2D elastic layer on a rigid bottom to a point load,
//! and its fit to a measured ensemble profile (the study is [`granresp::study::elastic`]).

use super::args::OutDir;
use anyhow::{Result, bail, ensure};
use granresp::elastic::{Bottom, Medium, MediumKind};
use granresp::stress::profiles::{DX_OVER_H, PAPER_WINDOW_OVER_Z};
use granresp::study::elastic::{ElasticOptions, elastic_response};
use std::path::PathBuf;

/// `--medium`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MediumArg {
    /// Isotropic 2D medium (--nu).
    Isotropic,
    /// Orthotropic 2D medium (--c11 --c33 --c13 --c55 in its own axes), axes x, z or turned
    /// by --theta.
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
/// holds the best-fit medium. `--theta` turns the orthotropic medium's axes; `--fit-theta`
/// fits the angle with the constants.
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
    /// Angle of the orthotropic medium's axis 3 (the c33 axis) from the depth axis z towards
    /// +x, degrees in [-180, 180], like the fabric's angle_deg [default: 0, axes x and z].
    #[arg(long, allow_negative_numbers = true)]
    theta: Option<f64>,
    /// With --fit and --medium orthotropic: fit the angle theta of the axes too (reported in
    /// (-45, 45]: axis 3 is the one nearer the vertical).
    #[arg(long)]
    fit_theta: bool,
    /// Condition at the rigid bottom z = h.
    #[arg(long, value_enum, default_value_t = BottomArg::NoSlip)]
    bottom: BottomArg,
    /// Depth of the profile over h, in (0, 1] (1 = the bottom).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    z_over_h: f64,
    /// Probe length rule l = window_over_z * z (the paper: 0.77).
    #[arg(long, default_value_t = PAPER_WINDOW_OVER_Z, allow_negative_numbers = true)]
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
    #[command(flatten)]
    out: OutDir,
}

/// Runs `granresp elastic`.
pub fn elastic(a: ElasticArgs) -> Result<()> {
    let opts = ElasticOptions {
        medium: given_medium(&a)?,
        kind: match (a.medium, a.fit_theta) {
            (MediumArg::Isotropic, _) => MediumKind::Isotropic,
            (MediumArg::Orthotropic, false) => MediumKind::Orthotropic,
            (MediumArg::Orthotropic, true) => MediumKind::RotatedOrthotropic,
        },
        bottom: match a.bottom {
            BottomArg::NoSlip => Bottom::NoSlip,
            BottomArg::Frictionless => Bottom::Frictionless,
        },
        z_over_h: a.z_over_h,
        window_over_z: a.window_over_z,
        window_over_h: a.window_over_h,
        x_max_over_h: a.x_max_over_h,
        dx_over_h: a.dx_over_h,
        fit: a.fit.clone(),
    };
    let e = elastic_response(&opts, &a.out.out)?;
    outln!("elastic layer: {}", e.title);
    outln!(
        "  h sigma_zz / F0: peak {:.4} at x = {:.3} h, full width at half maximum {:.4} h",
        e.peak.height,
        e.peak.x_over_h,
        e.peak.fwhm_over_h
    );
    outln!("  wrote {} and elastic.svg/.png", e.csv.display());
    if let Some((r, json)) = &e.fit {
        let f = &r.fit;
        let params: Vec<String> = f
            .params
            .iter()
            .map(|q| match q.stderr {
                Some(e) => format!("{} = {:.4} +- {:.4}", q.name, q.value, e),
                None => format!("{} = {:.4} (no error bar: chi2 flat, or at a search bound)", q.name, q.value),
            })
            .collect();
        outln!(
            "fit of {} (sigma_zz at z = {} h, {} points, {} dropped):",
            r.ensemble,
            r.depth_over_h,
            f.n_points,
            r.dropped_points
        );
        outln!("  {}", params.join(", "));
        outln!(
            "  chi2 {:.4} ({}), reduced chi2 {:.4}, weighted RMS {:.4}, RMS {:.5} (h sigma / F0), {} evaluations",
            f.chi2,
            if f.weighted { "weighted by the standard errors" } else { "unweighted" },
            f.reduced_chi2,
            f.weighted_rms,
            f.rms,
            f.evaluations
        );
        outln!("  wrote {} and fit.svg/.png", json.display());
    }
    Ok(())
}

/// The medium of the command line, or None for an orthotropic medium without constants.
fn given_medium(a: &ElasticArgs) -> Result<Option<Medium>> {
    let cs = [("--c11", a.c11), ("--c33", a.c33), ("--c13", a.c13), ("--c55", a.c55), ("--theta", a.theta)];
    ensure!(!a.fit_theta || a.fit.is_some(), "--fit-theta: only with --fit");
    ensure!(
        a.theta.is_none() || a.fit.is_none(),
        "--theta: not with --fit (the fitted axes are x, z, or with --fit-theta the angle is fitted)"
    );
    match a.medium {
        MediumArg::Isotropic => {
            ensure!(!a.fit_theta, "--fit-theta: only with --medium orthotropic");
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
            let constants = &cs[..4];
            if constants.iter().all(|(_, v)| v.is_none()) {
                ensure!(a.theta.is_none(), "--theta: give the constants too (--c11 --c33 --c13 --c55)");
                return Ok(None);
            }
            if let Some((name, _)) = constants.iter().find(|(_, v)| v.is_none()) {
                bail!("{name}: required with --medium orthotropic (give all of --c11 --c33 --c13 --c55)");
            }
            let [c11, c33, c13, c55] = [0, 1, 2, 3].map(|i| cs[i].1.unwrap_or_default());
            Medium::Orthotropic { c11, c33, c13, c55 }
                .ratios()
                .map_err(|e| anyhow::anyhow!("--c11/--c33/--c13/--c55: {e}"))?;
            let Some(theta_deg) = a.theta else { return Ok(Some(Medium::Orthotropic { c11, c33, c13, c55 })) };
            let m = Medium::RotatedOrthotropic { c11, c33, c13, c55, theta_deg };
            m.ratios().map_err(|e| anyhow::anyhow!("--theta: {e}"))?;
            Ok(Some(m))
        }
    }
}

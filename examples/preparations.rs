//! Compares preparation histories from their sweep folders: the contact fabric of every
//! layer, the bottom response (peak, FWHM, peak position), the bulk response at `z = h/2`
//! (peak and FWHM with jackknife errors over the points) and one figure with the mean bottom
//! profile of each preparation and one with the bulk profiles.
//!
//! `cargo run --release --example preparations -- OUT_DIR S1 S2 ...`, each `S` the `--out`
//! of a `granresp sweep` of one size (its `N<size>/seed-*/layer.ckpt`, `N<size>/ensemble.csv`,
//! `N<size>/points.csv`, `N<size>/summary.json` and `sweep.json`), labelled by its folder name. Prints one markdown row per sweep and
//! writes `OUT_DIR/bottom_profiles.svg/.png` and `OUT_DIR/bulk_profiles.svg/.png`.

use anyhow::{Context, Result};
use granresp::io::checkpoint;
use granresp::io::ensemble_table::read_ensemble_csv;
use granresp::io::figures::profile::{Curve, profiles};
use granresp::io::points_table::parse_points_csv;
use granresp::response::ensemble::{Component, Sample, peak_at};
use granresp::stress::fabric::fabric;
use granresp::with_world;
use std::path::{Path, PathBuf};

/// Mean and standard error `sd / sqrt(n)` of `v`.
fn mean_err(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, (var / n).sqrt())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(args.len() >= 2, "usage: preparations OUT_DIR SWEEP_DIR...");
    let out = PathBuf::from(&args[0]);
    std::fs::create_dir_all(&out)?;
    let (mut curves, mut bulk_curves) = (Vec::new(), Vec::new());
    println!(
        "| preparation | layers | h/<D> | fabric anisotropy | fabric angle (deg) | peak h dsigma_zz/F0 | FWHM / h | peak position x/h | bulk (z = h/2) peak | bulk FWHM / h |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for dir in &args[1..] {
        let dir = Path::new(dir);
        let label = dir.file_name().context("a sweep folder")?.to_string_lossy().to_string();
        let sweep: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json"))?)?;
        let size = &sweep["sizes"][0];
        let n = size["n_grains"].as_u64().context("sweep.json: n_grains")?;
        let size_dir = dir.join(format!("N{n}"));
        let mut seeds: Vec<PathBuf> = std::fs::read_dir(&size_dir)?
            .filter_map(|e| e.ok().map(|e| e.path().join("layer.ckpt")))
            .filter(|p| p.exists())
            .collect();
        seeds.sort();
        let (mut aniso, mut angle) = (Vec::new(), Vec::new());
        for ckpt in &seeds {
            let layer = checkpoint::load(ckpt)?;
            let f = with_world!(&layer.world, w => fabric(&w.contacts())).context("a layer without contacts")?;
            aniso.push(f.contacts.anisotropy);
            angle.push(f.contacts.angle_deg);
        }
        let rows = read_ensemble_csv(&size_dir.join("ensemble.csv"))?;
        let at = |depth: f64| -> Vec<_> {
            rows.iter().filter(|r| r.component == Component::SigmaZz && (r.depth_over_h - depth).abs() < 1e-9).collect()
        };
        let bottom = at(1.0);
        let top = bottom.iter().max_by(|a, b| a.mean.total_cmp(&b.mean)).context("no bottom sigma_zz rows")?;
        let peak = &size["bottom_peak"];
        let (a, ae) = mean_err(&aniso);
        let (t, te) = mean_err(&angle);
        let points_path = size_dir.join("points.csv");
        let points = parse_points_csv(&std::fs::read_to_string(&points_path)?, &points_path.display().to_string())
            .map_err(anyhow::Error::msg)?;
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(size_dir.join("summary.json"))?)?;
        let f0 = summary["f0"].as_f64().context("summary.json: f0")?;
        let h: Vec<f64> =
            summary["h"].as_array().context("summary.json: h")?.iter().filter_map(|v| v.as_f64()).collect();
        let samples: Vec<Sample> = points.iter().map(|(l, p)| Sample { h: h[*l], f0, point: p }).collect();
        let bulk = peak_at(&samples, 0.5).context("no point measured at z = h/2")?;
        println!(
            "| {label} | {} | {:.2} | {a:.3} ± {ae:.3} | {t:+.1} ± {te:.1} | {:.3} ± {:.3} | {:.2} ± {:.2} | {:+.2} | {:.3} ± {:.3} | {:.2} ± {:.2} |",
            seeds.len(),
            size["h_over_mean_d"].as_f64().unwrap_or(f64::NAN),
            peak["peak"].as_f64().unwrap_or(f64::NAN),
            peak["peak_stderr"].as_f64().unwrap_or(f64::NAN),
            peak["fwhm_over_h"].as_f64().unwrap_or(f64::NAN),
            peak["fwhm_stderr"].as_f64().unwrap_or(f64::NAN),
            top.x_over_h,
            bulk.peak,
            bulk.peak_stderr,
            bulk.fwhm_over_h,
            bulk.fwhm_stderr,
        );
        let bulk_rows = at(0.5);
        bulk_curves.push(Curve {
            label: label.clone(),
            x: bulk_rows.iter().map(|r| r.x_over_h).collect(),
            y: bulk_rows.iter().map(|r| r.mean).collect(),
            err: None,
        });
        curves.push(Curve {
            label,
            x: bottom.iter().map(|r| r.x_over_h).collect(),
            y: bottom.iter().map(|r| r.mean).collect(),
            err: None,
        });
    }
    let files = profiles(
        &out.join("bottom_profiles"),
        "bottom response per preparation",
        "x / h",
        "h dsigma_zz / F0 (bottom)",
        &curves,
    )?;
    eprintln!("wrote {} and {}", files[0].display(), files[1].display());
    let files = profiles(
        &out.join("bulk_profiles"),
        "bulk response (z = h/2) per preparation",
        "x / h",
        "h dsigma_zz / F0 (z = h/2)",
        &bulk_curves,
    )?;
    eprintln!("wrote {} and {}", files[0].display(), files[1].display());
    Ok(())
}

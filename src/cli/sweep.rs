//! `granresp sweep`: the paper's study as one command. Deposits every realization of every
//! size (reusing checkpoints already present), responds them, averages per size, and writes
//! the collapse of the bottom and bulk profiles (paper Fig. 4).

use super::respond::{ResponseOpts, finish, respond_layers, summary_matches};
use super::{make_out_dir, thread_pool};
use anyhow::{Context, Result, bail};
use granresp::figures::{Curve, profiles};
use granresp::io::atomic::write_atomic;
use granresp::io::checkpoint;
use granresp::io::summary::write_json;
use granresp::protocol::layer::Layer;
use granresp::response::ensemble::{Component, EnsembleRow, PeakStats};
use granresp::response::report::ResponseSummary;
use granresp::scene::Scene;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A sweep file (TOML).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Format version, 1.
    pub version: u32,
    /// Numbers of mobile grains; each must be `4 n_rows^2` (the paper's 1:4 grid).
    pub sizes: Vec<usize>,
    /// Realizations of each size (same length as `sizes`).
    pub realizations: Vec<usize>,
    /// Seeds `first_seed, first_seed + 1, ...` of each size.
    #[serde(default = "one")]
    pub first_seed: u64,
    /// Optional base scene file (its grid size is replaced by each size).
    #[serde(default)]
    pub scene: Option<PathBuf>,
}

fn one() -> u64 {
    1
}

impl SweepSpec {
    /// The paper's sweep: N = 100 ... 6400 with 10, 5, 5, 4, 4 realizations.
    pub fn paper() -> SweepSpec {
        SweepSpec {
            version: 1,
            sizes: vec![100, 400, 1600, 3600, 6400],
            realizations: vec![10, 5, 5, 4, 4],
            first_seed: 1,
            scene: None,
        }
    }

    fn check(&self, src: &str) -> Result<()> {
        anyhow::ensure!(self.version == 1, "{src}: version: must be 1, got {}", self.version);
        anyhow::ensure!(!self.sizes.is_empty(), "{src}: sizes: give at least one size");
        anyhow::ensure!(
            self.sizes.len() == self.realizations.len(),
            "{src}: realizations: {} values for {} sizes",
            self.realizations.len(),
            self.sizes.len()
        );
        for &n in &self.sizes {
            anyhow::ensure!(rows_of(n).is_some(), "{src}: sizes: {n} is not 4 n_rows^2 (e.g. 100, 400, 1600)");
        }
        anyhow::ensure!(self.realizations.iter().all(|&r| r > 0), "{src}: realizations: each must be at least 1");
        Ok(())
    }
}

fn rows_of(n: usize) -> Option<usize> {
    let r = ((n / 4) as f64).sqrt().round() as usize;
    (r > 0 && 4 * r * r == n).then_some(r)
}

#[derive(clap::Args)]
pub struct SweepArgs {
    /// `paper`: N = 100, 400, 1600, 3600, 6400 with 10, 5, 5, 4, 4 realizations.
    #[arg(long, conflicts_with = "sweep")]
    preset: Option<String>,
    /// A sweep TOML: version, sizes, realizations, first_seed, scene.
    #[arg(long)]
    sweep: Option<PathBuf>,
    /// Only these sizes of the preset or file.
    #[arg(long, value_delimiter = ',')]
    sizes: Option<Vec<usize>>,
    /// Output directory: N<size>/seed-<s>/ layers, N<size>/ responses, collapse figures.
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = 2)]
    threads: usize,
    #[command(flatten)]
    opts: ResponseOpts,
}

/// One size in `sweep.json`.
#[derive(Serialize)]
struct SizeReport {
    n_grains: usize,
    realizations: usize,
    seeds: Vec<u64>,
    points: usize,
    h_over_mean_d: f64,
    bottom_peak: Option<PeakStats>,
    max_sum_rule_residual: f64,
    deposit_wall_s: f64,
    respond_wall_s: f64,
}

pub fn sweep(a: SweepArgs) -> Result<()> {
    let start = Instant::now();
    let mut spec = match (&a.preset, &a.sweep) {
        (Some(p), None) if p == "paper" => SweepSpec::paper(),
        (Some(p), None) => bail!("--preset: unknown sweep preset '{p}' (known: paper)"),
        (None, Some(f)) => {
            let text = std::fs::read_to_string(f).with_context(|| format!("{}: cannot read", f.display()))?;
            let s: SweepSpec = toml::from_str(&text)
                .map_err(|e| anyhow::anyhow!("{}: {}", f.display(), e.message().replace('\n', " ")))?;
            s.check(&f.display().to_string())?;
            s
        }
        _ => bail!("sweep: give --preset paper or --sweep FILE.toml"),
    };
    if let Some(only) = &a.sizes {
        let keep: Vec<usize> = (0..spec.sizes.len()).filter(|&i| only.contains(&spec.sizes[i])).collect();
        anyhow::ensure!(
            keep.len() == only.len(),
            "--sizes: {only:?} are not all in the sweep's sizes {:?}",
            spec.sizes
        );
        spec.realizations = keep.iter().map(|&i| spec.realizations[i]).collect();
        spec.sizes = keep.iter().map(|&i| spec.sizes[i]).collect();
    }
    let base = match &spec.scene {
        Some(p) => super::read_scene(p)?,
        None => Scene::default(),
    };
    make_out_dir(&a.out)?;
    let pool = thread_pool(a.threads)?;
    let mut reports = Vec::new();
    let mut bottoms: Vec<(usize, Vec<EnsembleRow>)> = Vec::new();
    for (&n, &reals) in spec.sizes.iter().zip(&spec.realizations) {
        let mut scene = base.clone();
        let rows = rows_of(n).expect("checked");
        scene.layer.n_rows = rows;
        scene.layer.n_cols = 4 * rows;
        scene.layer.width = 0.0;
        scene.validate().with_context(|| format!("size {n}"))?;
        let dir = a.out.join(format!("N{n}"));
        make_out_dir(&dir)?;
        let seeds: Vec<u64> = (0..reals as u64).map(|k| spec.first_seed + k).collect();
        let t0 = Instant::now();
        let layers = pool.install(|| {
            seeds
                .par_iter()
                .map(|&seed| layer_of(&scene, seed, &dir.join(format!("seed-{seed}"))))
                .collect::<Result<Vec<_>>>()
        })?;
        let deposit_wall_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let cmd = format!("sweep N = {n}");
        // A size whose responses are already in its directory (same layers, same options)
        // is not responded again: a long sweep resumes where it stopped.
        let previous: Option<ResponseSummary> = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .filter(|s| summary_matches(s, &layers, &a.opts) && dir.join("ensemble.csv").exists());
        let (summary, respond_wall_s) = match previous {
            Some(s) => {
                println!("  N = {n}: responses reused from {}/summary.json", dir.display());
                let wall = s.wall_s;
                (s, wall)
            }
            None => {
                let s = pool.install(|| respond_layers(&layers, &a.opts, &dir, &cmd, a.threads))?;
                (s, t1.elapsed().as_secs_f64())
            }
        };
        finish(&summary)?;
        let ensemble = read_bottom_and_bulk(&dir.join("ensemble.csv"))?;
        bottoms.push((n, ensemble));
        reports.push(SizeReport {
            n_grains: n,
            realizations: reals,
            seeds,
            points: summary.points.len(),
            h_over_mean_d: summary.h_over_mean_d.iter().sum::<f64>() / summary.h_over_mean_d.len() as f64,
            bottom_peak: summary.bottom_peak,
            max_sum_rule_residual: summary.max_sum_rule_residual,
            deposit_wall_s,
            respond_wall_s,
        });
    }
    if !a.opts.no_figures {
        collapse_figures(&a.out, &bottoms)?;
    }
    let mut csv = String::from(
        "n_grains,realizations,points,h_over_mean_d,peak,peak_stderr,fwhm_over_h,fwhm_stderr,max_sum_rule_residual,deposit_wall_s,respond_wall_s\n",
    );
    println!("sweep: {:.1} s wall on {} threads", start.elapsed().as_secs_f64(), a.threads);
    println!(
        "  {:>6} {:>5} {:>6} {:>8} {:>16} {:>16} {:>9} {:>9}",
        "N", "real.", "points", "h/<D>", "peak h ds/F0", "FWHM/h", "dep. s", "resp. s"
    );
    for r in &reports {
        let p = r.bottom_peak.unwrap_or(PeakStats {
            peak: f64::NAN,
            peak_stderr: f64::NAN,
            fwhm_over_h: f64::NAN,
            fwhm_stderr: f64::NAN,
            points: 0,
        });
        csv.push_str(&format!(
            "{},{},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            r.n_grains,
            r.realizations,
            r.points,
            r.h_over_mean_d,
            p.peak,
            p.peak_stderr,
            p.fwhm_over_h,
            p.fwhm_stderr,
            r.max_sum_rule_residual,
            r.deposit_wall_s,
            r.respond_wall_s
        ));
        println!(
            "  {:>6} {:>5} {:>6} {:>8.2} {:>7.3} +- {:<6.3} {:>7.3} +- {:<6.3} {:>9.1} {:>9.1}",
            r.n_grains,
            r.realizations,
            r.points,
            r.h_over_mean_d,
            p.peak,
            p.peak_stderr,
            p.fwhm_over_h,
            p.fwhm_stderr,
            r.deposit_wall_s,
            r.respond_wall_s
        );
    }
    let p = a.out.join("sweep.csv");
    write_atomic(&p, csv.as_bytes()).with_context(|| format!("{}: cannot write", p.display()))?;
    let p = a.out.join("sweep.json");
    write_json(&p, &reports).with_context(|| format!("{}: cannot write", p.display()))?;
    Ok(())
}

/// The static layer of one realization: the checkpoint in `dir` if present, else deposited
/// and written there.
fn layer_of(scene: &Scene, seed: u64, dir: &Path) -> Result<(String, Layer)> {
    let path = dir.join("layer.ckpt");
    let name = path.display().to_string();
    if path.exists() {
        let layer = checkpoint::load(&path)?;
        anyhow::ensure!(
            layer.scene == *scene && layer.seed == seed,
            "{name}: the checkpoint holds another scene or seed than this sweep asks for; remove it or use another --out"
        );
        return Ok((name, layer));
    }
    let mut layer = Layer::prepare(scene, seed)?;
    layer.deposit(&mut |_| {}).with_context(|| format!("depositing {name}"))?;
    make_out_dir(dir)?;
    checkpoint::save(&layer, &path).with_context(|| format!("{name}: cannot write"))?;
    Ok((name, layer))
}

/// The sigma_zz rows of an ensemble.csv.
fn read_bottom_and_bulk(path: &Path) -> Result<Vec<EnsembleRow>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let mut rows = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.first() != Some(&"sigma_zz") {
            continue;
        }
        let num = |k: usize| f[k].parse::<f64>().with_context(|| format!("{}: bad number in '{line}'", path.display()));
        rows.push(EnsembleRow {
            component: Component::SigmaZz,
            depth_over_h: num(1)?,
            x_over_h: num(2)?,
            mean: num(3)?,
            stderr: num(4)?,
            count: f[5].parse().with_context(|| format!("{}: bad count in '{line}'", path.display()))?,
        });
    }
    Ok(rows)
}

/// Paper Fig. 4: bottom profiles of every size rescaled by h, and bulk profiles at z = h/2.
fn collapse_figures(out: &Path, sizes: &[(usize, Vec<EnsembleRow>)]) -> Result<()> {
    for (depth, stem, what) in [(1.0, "collapse_bottom", "bottom (z = h)"), (0.5, "collapse_bulk", "bulk (z = h/2)")] {
        let curves: Vec<Curve> = sizes
            .iter()
            .filter_map(|(n, rows)| {
                let pts: Vec<&EnsembleRow> =
                    rows.iter().filter(|r| (r.depth_over_h - depth).abs() < 1e-9 && r.mean.is_finite()).collect();
                (!pts.is_empty()).then(|| Curve {
                    label: format!("N = {n}"),
                    x: pts.iter().map(|r| r.x_over_h).collect(),
                    y: pts.iter().map(|r| r.mean).collect(),
                    err: Some(pts.iter().map(|r| if r.stderr.is_finite() { r.stderr } else { 0.0 }).collect()),
                })
            })
            .collect();
        if curves.is_empty() {
            continue;
        }
        profiles(
            &out.join(stem),
            &format!("response at the {what}, rescaled by h, all sizes (mean +- standard error)"),
            "x / h",
            "h dsigma_zz / F0",
            &curves,
        )?;
    }
    Ok(())
}

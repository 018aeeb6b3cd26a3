//! `granresp convergence`: error of the bottom response against wall time over time steps and
//! equilibrium tolerances (the library side is `granresp::response::convergence`).

use super::progress::Progress;
use super::respond::point_bar;
use super::{make_out_dir, thread_pool};
use anyhow::{Context, Result, ensure};
use granresp::io::atomic::write_atomic;
use granresp::io::checkpoint;
use granresp::io::summary::write_json;
use granresp::process::cpu_seconds;
use granresp::protocol::layer::Layer;
use granresp::response::convergence::{
    ConvergenceError, ConvergenceReport, convergence, convergence_csv, convergence_figure, sorted_unique, spread_points,
};
use granresp::response::overload::ResponseSetup;
use granresp::scene::Scene;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Preset and seed of the layer deposited when no `--layer` is given.
const DEFAULT_PRESET: &str = "paper-100";
const DEFAULT_SEED: u64 = 1;

#[derive(clap::Args)]
pub struct ConvergenceArgs {
    /// A layer checkpoint written by `granresp deposit`; default: deposit paper-100, seed 1
    /// (saved as --out/layer.ckpt).
    #[arg(long)]
    layer: Option<PathBuf>,
    /// Output directory (convergence.csv, convergence.json, convergence.svg/.png).
    #[arg(long, default_value = "convergence-out")]
    out: PathBuf,
    /// Time steps as t_c / dt; the largest is the reference.
    #[arg(long, value_delimiter = ',', default_value = "12.5,25,50,100,200")]
    steps_per_contact: Vec<f64>,
    /// Factors on the response's equilibrium tolerances (bottom force, sum rule, kinetic
    /// energy); the smallest is the reference.
    #[arg(long, value_delimiter = ',', default_value = "10,1,0.1")]
    tolerances: Vec<f64>,
    /// Number of overloaded surface grains, at least W / (points + 1) apart.
    #[arg(long, default_value_t = 3)]
    points: usize,
    /// Overload F0 in mean grain weights (default: the scene's overload.f0).
    #[arg(long)]
    f0: Option<f64>,
    /// Worker threads (over the points of a case; results do not depend on it).
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
}

/// `convergence.json`.
#[derive(Serialize)]
struct Summary<'a> {
    command: String,
    version: &'static str,
    layer: String,
    seed: u64,
    n_grains: usize,
    f0_weights: f64,
    threads: usize,
    wall_s: f64,
    cpu_s: Option<f64>,
    #[serde(flatten)]
    report: &'a ConvergenceReport,
    scene: &'a Scene,
}

fn check_list(name: &str, v: &[f64]) -> Result<()> {
    ensure!(!v.is_empty(), "{name}: give at least one value");
    for &x in v {
        ensure!(x.is_finite() && x > 0.0, "{name}: every value must be a number > 0, got {x}");
    }
    Ok(())
}

/// The layer of `--layer`, or the default one deposited here.
fn layer_of(a: &ConvergenceArgs) -> Result<(Layer, String)> {
    if let Some(p) = &a.layer {
        return Ok((checkpoint::load(p)?, p.display().to_string()));
    }
    let mut layer = Layer::prepare(&Scene::preset(DEFAULT_PRESET)?, DEFAULT_SEED)?;
    let label = format!("deposit {DEFAULT_PRESET} seed {DEFAULT_SEED}");
    let mut progress = Progress::new(&label, a.quiet);
    layer.deposit(&mut |s| progress.update(s))?;
    progress.finish();
    let path = a.out.join("layer.ckpt");
    checkpoint::save(&layer, &path).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok((layer, format!("{label} (saved as {})", path.display())))
}

pub fn convergence_cmd(a: ConvergenceArgs) -> Result<()> {
    check_list("--steps-per-contact", &a.steps_per_contact)?;
    let n_steps = sorted_unique(&a.steps_per_contact).len();
    ensure!(n_steps >= 2, "--steps-per-contact: give at least two different values (the largest is the reference)");
    check_list("--tolerances", &a.tolerances)?;
    ensure!(a.points >= 1, "--points: must be at least 1, got 0");
    if let Some(f) = a.f0 {
        ensure!(f.is_finite() && f > 0.0, "--f0: must be a number > 0, got {f}");
    }
    let pool = thread_pool(a.threads)?;
    make_out_dir(&a.out)?;
    let start = Instant::now();
    let (layer, layer_name) = pool.install(|| layer_of(&a))?;
    let f0_weights = a.f0.unwrap_or(layer.scene.overload.f0);
    let setup =
        ResponseSetup { f0: f0_weights * layer.scene.mean_weight(), depths_over_h: vec![1.0], window_over_z: 0.77 };
    let tags = spread_points(&layer, a.points);
    ensure!(!tags.is_empty(), "{layer_name}: no surface grain to overload");
    let bar = point_bar((n_steps * sorted_unique(&a.tolerances).len() * tags.len()) as u64, a.quiet, "convergence");
    let report = pool
        .install(|| convergence(&layer, &setup, &tags, &a.steps_per_contact, &a.tolerances, &|| bar.inc(1)))
        .map_err(|e| match e {
            e @ ConvergenceError::Scene { .. } => anyhow::anyhow!("--steps-per-contact: {e}"),
            e => e.into(),
        })?;
    bar.finish_and_clear();

    let csv = a.out.join("convergence.csv");
    write_atomic(&csv, convergence_csv(&report).as_bytes())
        .with_context(|| format!("{}: cannot write", csv.display()))?;
    let label = format!("N = {}, {} points", layer.scene.n_mobile(), tags.len());
    let figure = convergence_figure(&report, &a.out.join("convergence"), &label)?;
    let summary = Summary {
        command: format!("convergence --layer {layer_name}"),
        version: env!("CARGO_PKG_VERSION"),
        layer: layer_name,
        seed: layer.seed,
        n_grains: layer.scene.n_mobile(),
        f0_weights,
        threads: a.threads,
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: cpu_seconds(),
        report: &report,
        scene: &layer.scene,
    };
    let jp = a.out.join("convergence.json");
    write_json(&jp, &summary).with_context(|| format!("{}: cannot write", jp.display()))?;

    println!(
        "convergence {}: N = {}, {} points {:?}, F0 = {f0_weights} <m>g, reference t_c/dt = {} at tolerances x {}",
        summary.layer,
        summary.n_grains,
        report.points.len(),
        report.points,
        report.reference_steps_per_contact,
        report.reference_tol_factor
    );
    println!(
        "  {:>8} {:>11} {:>6} {:>10} {:>8} {:>8} {:>10}",
        "t_c/dt", "dt", "tol x", "error", "wall s", "cpu s", "steps"
    );
    for c in &report.cases {
        println!(
            "  {:>8} {:>11.4e} {:>6} {:>10.3e} {:>8.2} {:>8} {:>10}",
            c.steps_per_contact,
            c.dt,
            c.tol_factor,
            c.error,
            c.wall_s,
            c.cpu_s.map_or("-".into(), |t| format!("{t:.2}")),
            c.steps
        );
    }
    let show = |p: Option<f64>| p.map_or("-".to_string(), |p| format!("{p:.2}"));
    for o in &report.orders {
        println!(
            "  order in dt, tolerances x {}, t_c/dt {} -> {}: {} against the reference, {} from successive differences",
            o.tol_factor,
            o.from_steps_per_contact,
            o.to_steps_per_contact,
            show(o.against_reference),
            show(o.successive)
        );
    }
    let fig = if figure.is_some() { ", convergence.svg, convergence.png" } else { "" };
    println!("  wrote {}/{{convergence.csv, convergence.json{fig}}}", a.out.display());
    Ok(())
}

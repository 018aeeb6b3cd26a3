//! `granresp respond`: overload responses of deposited layers, measured with line probes.

use super::progress::Progress;
use super::{make_out_dir, thread_pool};
use anyhow::{Context, Result, bail};
use granresp::engine::AnyWorld;
use granresp::io::atomic::write_atomic;
use granresp::io::checkpoint;
use granresp::io::summary::write_json;
use granresp::process::cpu_seconds;
use granresp::protocol::layer::Layer;
use granresp::response::ensemble::ensemble_csv;
use granresp::response::overload::ResponseSetup;
use granresp::response::plots::{ensemble_profiles, layer_network, response_network_of};
use granresp::response::report::{POINTS_HEADER, PointSummary, ResponseSummary, append_point_rows};
use granresp::response::study::{AnyReference, Method, PointChoice, reference_of, run_study};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options shared by `respond` and `sweep`.
#[derive(clap::Args, Clone)]
pub struct ResponseOpts {
    /// Overload F0 in mean grain weights (default: the scene's overload.f0, 5).
    #[arg(long)]
    pub f0: Option<f64>,
    /// Depths z/h of the line probes (1 = the bottom).
    #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,0.75,1")]
    pub depths: Vec<f64>,
    /// Probe length rule l = window_over_z * z (the paper: 0.77).
    #[arg(long, default_value_t = 0.77)]
    pub window_over_z: f64,
    /// Overload points: surface grains about this many mean diameters apart.
    #[arg(long, default_value_t = 6.0)]
    pub spacing: f64,
    /// Overload exactly these grain tags instead (comma separated).
    #[arg(long, value_delimiter = ',')]
    pub points: Option<Vec<u32>>,
    /// md: ramp F0 and relax (the paper's method); linear: the exact linear response of the
    /// contact network for every surface grain at once (stiffness matrix, sparse Cholesky).
    #[arg(long, value_enum, default_value_t = MethodArg::Md)]
    pub method: MethodArg,
    /// Relax every response run by MD to the end (the paper's method), without the static
    /// solve that otherwise finishes each relaxation once contacts stop changing and slipping.
    #[arg(long)]
    pub md_to_rest: bool,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
}

impl ResponseOpts {
    /// The layer's scene with the relaxation these options ask for.
    fn scene_for(&self, scene: &granresp::scene::Scene) -> granresp::scene::Scene {
        let mut s = scene.clone();
        if self.md_to_rest {
            s.overload.static_solve_quiet_tests = 0;
        }
        s
    }
}

/// `--method`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    Md,
    Linear,
}

#[derive(clap::Args)]
pub struct RespondArgs {
    /// A layer checkpoint written by `granresp deposit` (DIR/layer.ckpt).
    #[arg(long)]
    layer: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = 2)]
    threads: usize,
    #[command(flatten)]
    opts: ResponseOpts,
}

impl RespondArgs {
    /// The response part of `granresp demo`: the layer deposited into `out/layer`.
    pub fn demo(out: &Path, threads: usize) -> RespondArgs {
        RespondArgs {
            layer: out.join("layer").join("layer.ckpt"),
            out: out.join("response"),
            threads,
            opts: ResponseOpts {
                f0: None,
                depths: vec![0.25, 0.5, 0.75, 1.0],
                window_over_z: 0.77,
                spacing: 6.0,
                points: None,
                method: MethodArg::Md,
                md_to_rest: false,
                no_figures: false,
                quiet: false,
            },
        }
    }
}

pub fn respond(a: RespondArgs) -> Result<()> {
    let layer = checkpoint::load(&a.layer)?;
    make_out_dir(&a.out)?;
    let pool = thread_pool(a.threads)?;
    let cmd = format!("respond --layer {}", a.layer.display());
    let summary =
        pool.install(|| respond_layers(&[(a.layer.display().to_string(), layer)], &a.opts, &a.out, &cmd, a.threads))?;
    finish(&summary)
}

/// Prints the summary and fails the command when the sum rule was violated.
pub fn finish(summary: &ResponseSummary) -> Result<()> {
    for line in summary.terminal_lines() {
        println!("{line}");
    }
    if !summary.sum_rule_ok {
        bail!(
            "sum rule violated: residual {:.2e} above overload.sum_rule_tol = {:.0e} (see summary.json, points)",
            summary.max_sum_rule_residual.max(summary.max_horizontal_residual),
            summary.sum_rule_tol
        );
    }
    Ok(())
}

/// True when `s` (a `summary.json` read back) is what `respond_layers` would produce for these
/// layers and options: the same scene, seeds, method, F0, depths, window and points.
pub fn summary_matches(s: &ResponseSummary, layers: &[(String, Layer)], opts: &ResponseOpts) -> bool {
    let Some(first) = layers.first() else { return false };
    s.scene == opts.scene_for(&first.1.scene)
        && s.seeds == layers.iter().map(|l| l.1.seed).collect::<Vec<_>>()
        && s.method == format!("{:?}", opts.method).to_lowercase()
        && s.f0_weights == opts.f0.unwrap_or(first.1.scene.overload.f0)
        && s.depths_over_h == opts.depths
        && s.window_over_z == opts.window_over_z
        && s.spacing_over_mean_d == opts.spacing
        && s.requested_points == opts.points
}

fn setup_of(opts: &ResponseOpts, layer: &Layer) -> Result<(ResponseSetup, f64)> {
    let f0_weights = opts.f0.unwrap_or(layer.scene.overload.f0);
    anyhow::ensure!(f0_weights.is_finite() && f0_weights > 0.0, "--f0: must be a number > 0, got {f0_weights}");
    anyhow::ensure!(
        opts.window_over_z.is_finite() && opts.window_over_z > 0.0,
        "--window-over-z: must be > 0, got {}",
        opts.window_over_z
    );
    for &d in &opts.depths {
        anyhow::ensure!(d > 0.0 && d <= 1.0, "--depths: each z/h must be in (0, 1], got {d}");
    }
    anyhow::ensure!(opts.spacing > 0.0, "--spacing: must be > 0, got {}", opts.spacing);
    let setup = ResponseSetup {
        f0: f0_weights * layer.scene.mean_weight(),
        depths_over_h: opts.depths.clone(),
        window_over_z: opts.window_over_z,
    };
    Ok((setup, f0_weights))
}

/// A point counter on a terminal.
pub(super) fn point_bar(n: u64, quiet: bool, label: &str) -> ProgressBar {
    // Counts MD points, or layers for the linear method.
    let target = if quiet || !std::io::stderr().is_terminal() {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(n), target);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} points, eta {eta}")
            .expect("valid template"),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// The force-chain network of the unloaded layer and the response network of one point.
fn networks<F: granresp::engine::Friction>(
    reference: &granresp::engine::World<F>,
    loaded: &granresp::engine::World<F>,
    tag: u32,
    out: &Path,
    title: &str,
) -> Result<()> {
    layer_network(reference, &out.join("force_network"), "force-chain network of the unloaded layer")?;
    response_network_of(reference, loaded, tag, &out.join("response_network"), title)?;
    Ok(())
}

/// Responds every layer (same scene), writes `points.csv`, `ensemble.csv`, `summary.json`
/// and the figures into `out`, and returns the summary.
pub fn respond_layers(
    layers: &[(String, Layer)],
    opts: &ResponseOpts,
    out: &Path,
    command: &str,
    threads: usize,
) -> Result<ResponseSummary> {
    let start = Instant::now();
    let layers: Vec<(String, Layer)> = layers
        .iter()
        .map(|(name, l)| {
            let mut l = l.clone();
            l.scene = opts.scene_for(&l.scene);
            (name.clone(), l)
        })
        .collect();
    let layers = &layers[..];
    let first = &layers.first().context("no layer to respond")?.1;
    let (setup, f0_weights) = setup_of(opts, first)?;
    let references: Vec<AnyReference> = layers
        .par_iter()
        .enumerate()
        .map(|(k, (name, l))| {
            // One line on the terminal: the first layer's relaxation stands for all of them.
            let label = format!("relaxing the unloaded layer{}", if layers.len() > 1 { "s" } else { "" });
            let mut display = Progress::new(&label, opts.quiet || k > 0);
            let r = reference_of(l, &setup, &mut |s| display.update(s));
            display.finish();
            r.with_context(|| format!("{name}: relaxing the unloaded layer"))
        })
        .collect::<Result<_>>()?;
    let choice = match &opts.points {
        Some(t) => {
            for (name, l) in layers {
                let n = granresp::with_world!(&l.world, w => w.grains().len());
                let mobile = l.scene.n_mobile();
                if let Some(bad) = t.iter().find(|&&t| t as usize >= mobile.min(n)) {
                    bail!("--points: {name}: tag {bad} is not a mobile grain (tags 0..{mobile})");
                }
            }
            PointChoice::Tags(t.clone())
        }
        None if opts.method == MethodArg::Linear => PointChoice::AllSurface,
        None => PointChoice::Spacing(opts.spacing * first.scene.mean_diameter()),
    };
    let method = match opts.method {
        MethodArg::Md => Method::Md,
        MethodArg::Linear => Method::Linear,
    };
    let n_items = match method {
        Method::Md => references.iter().map(|r| r.points(&choice).len()).sum::<usize>(),
        Method::Linear => references.len(),
    };
    let bar = point_bar(n_items as u64, opts.quiet, command);
    let (study, linear_costs) = run_study(&references, &setup, &choice, method, &|| bar.inc(1))?;
    bar.finish_and_clear();

    let mut points_csv = String::from(POINTS_HEADER);
    points_csv.push('\n');
    for (n, (l, p)) in study.points.iter().enumerate() {
        append_point_rows(&mut points_csv, *l, n, references[*l].h(), p);
    }
    let write = |name: &str, text: &str| -> Result<()> {
        let p = out.join(name);
        write_atomic(&p, text.as_bytes()).with_context(|| format!("{}: cannot write", p.display()))
    };
    write("points.csv", &points_csv)?;
    write("ensemble.csv", &ensemble_csv(&study.ensemble))?;

    if !opts.no_figures {
        let label = format!("N = {}, {} points", first.scene.n_mobile(), study.points.len());
        ensemble_profiles(&study.ensemble, out, &label)?;
        let tag = study.points.first().map(|p| p.1.tag);
        let title = |tag| format!("response to F0 = {f0_weights} <m>g on grain {tag}: black increased, grey decreased");
        match (&study.first_loaded, references.first(), tag) {
            (Some(AnyWorld::Frictional(lw)), Some(AnyReference::Frictional(r)), Some(t)) => {
                networks(&r.world, lw, t, out, &title(t))?
            }
            (Some(AnyWorld::Frictionless(lw)), Some(AnyReference::Frictionless(r)), Some(t)) => {
                networks(&r.world, lw, t, out, &title(t))?
            }
            _ => {}
        }
    }

    let mut summary = ResponseSummary {
        command: command.to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        method: format!("{:?}", opts.method).to_lowercase(),
        linear: linear_costs,
        layers: layers.iter().map(|l| l.0.clone()).collect(),
        seeds: layers.iter().map(|l| l.1.seed).collect(),
        n_grains: first.scene.n_mobile(),
        h: references.iter().map(|r| r.h()).collect(),
        h_over_mean_d: references.iter().map(|r| r.h() / first.scene.mean_diameter()).collect(),
        width: first.scene.width(),
        f0_weights,
        f0: setup.f0,
        depths_over_h: setup.depths_over_h.clone(),
        window_over_z: setup.window_over_z,
        spacing_over_mean_d: opts.spacing,
        requested_points: opts.points.clone(),
        reference_steps: references.iter().map(|r| r.steps()).collect(),
        points: study.points.iter().map(|(l, p)| PointSummary::of(*l, p)).collect(),
        max_sum_rule_residual: 0.0,
        max_horizontal_residual: 0.0,
        sum_rule_tol: first.scene.overload.sum_rule_tol,
        sum_rule_ok: true,
        bottom_peak: study.bottom_peak,
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: cpu_seconds(),
        threads,
        scene: first.scene.clone(),
    };
    summary.judge();
    let sp = out.join("summary.json");
    write_json(&sp, &summary).with_context(|| format!("{}: cannot write", sp.display()))?;
    Ok(summary)
}

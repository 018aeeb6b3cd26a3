//! `granresp respond`: overload responses of a deposited layer, measured with line probes.

use super::args::{CheckpointEvery, Dump, OutDir, OutputOpts, TwoThreads};
use super::progress::Observer;
use anyhow::Result;
use granresp::io::provenance::Provenance;
use granresp::response::report::ResponseSummary;
use granresp::response::study::Method;
use granresp::stress::profiles::PAPER_WINDOW_OVER_Z;
use granresp::study::CheckpointPolicy;
use granresp::study::respond::{ResponseOptions, check_sum_rule, respond_checkpoint};
use std::path::{Path, PathBuf};

/// Options shared by `respond` and `sweep`.
#[derive(clap::Args, Clone)]
pub struct ResponseArgs {
    /// Overload F0 in mean grain weights (default: the scene's overload.f0, 5).
    #[arg(long, allow_negative_numbers = true)]
    f0: Option<f64>,
    /// Depths z/h of the line probes (1 = the bottom).
    #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,0.75,1", allow_negative_numbers = true)]
    depths: Vec<f64>,
    /// Probe length rule l = window_over_z * z (the paper: 0.77).
    #[arg(long, default_value_t = PAPER_WINDOW_OVER_Z, allow_negative_numbers = true)]
    window_over_z: f64,
    /// Overload points: surface grains about this many mean diameters apart.
    #[arg(long, default_value_t = 6.0, allow_negative_numbers = true)]
    spacing: f64,
    /// Overload exactly these grain tags instead (comma separated).
    #[arg(long, value_delimiter = ',')]
    points: Option<Vec<u32>>,
    /// md: ramp F0 and relax (the paper's method); linear: the exact linear response of the
    /// contact network for every surface grain at once (stiffness matrix, sparse Cholesky).
    #[arg(long, value_enum, default_value_t = MethodArg::Md)]
    method: MethodArg,
    /// Relax every response run by MD to the end (the paper's method), without the static
    /// solve that otherwise finishes each relaxation once contacts stop changing and slipping.
    #[arg(long)]
    md_to_rest: bool,
    /// Let the static solves finish contacts creeping at the Coulomb limit
    /// (equilibrium.static_solve_creep = true for the response runs, whatever the layer's scene says).
    #[arg(long, conflicts_with = "md_to_rest")]
    static_solve_creep: bool,
    /// The overload runs step at this multiple of the layer's time step, their ramp and test
    /// interval divided by it (overload.time_step_factor for the response runs, whatever the
    /// layer's scene says; default the scene's, 4: dt = t_c/12.5; 1 is the protocol before
    /// session 9).
    #[arg(long, allow_negative_numbers = true)]
    time_step_factor: Option<f64>,
    #[command(flatten)]
    pub output: OutputOpts,
}

impl ResponseArgs {
    /// The library's options.
    pub fn options(&self) -> ResponseOptions {
        ResponseOptions {
            f0_weights: self.f0,
            depths_over_h: self.depths.clone(),
            window_over_z: self.window_over_z,
            spacing_over_mean_d: self.spacing,
            points: self.points.clone(),
            method: match self.method {
                MethodArg::Md => Method::Md,
                MethodArg::Linear => Method::Linear,
            },
            md_to_rest: self.md_to_rest,
            static_solve_creep: self.static_solve_creep,
            time_step_factor: self.time_step_factor,
            figures: !self.output.no_figures,
        }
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
    #[command(flatten)]
    out: OutDir,
    #[command(flatten)]
    threads: TwoThreads,
    #[command(flatten)]
    checkpoints: CheckpointEvery,
    #[command(flatten)]
    opts: ResponseArgs,
    /// Frames of the first point's loaded run (see the README, Visualisation).
    #[command(flatten)]
    dump: Dump,
}

/// Runs `granresp respond`.
pub fn respond(a: RespondArgs) -> Result<()> {
    let observer = Observer::new(a.opts.output.display.quiet);
    let policy = a.checkpoints.policy()?;
    let dump = a.dump.options()?;
    super::progress::catch_signals();
    let provenance = Provenance::start(a.threads.threads).with_input("checkpoint", &a.layer);
    finish(&respond_checkpoint(
        &a.layer,
        &a.opts.options(),
        policy,
        &dump,
        &a.out.out,
        a.threads.threads,
        &provenance,
        &observer,
    )?)
}

/// The response part of `granresp demo`: the paper's options on the layer in `out/layer`.
pub fn demo(out: &Path, threads: usize) -> Result<()> {
    let layer = out.join("layer").join("layer.ckpt");
    finish(&respond_checkpoint(
        &layer,
        &ResponseOptions::default(),
        CheckpointPolicy::default(),
        &Default::default(),
        &out.join("response"),
        threads,
        &Provenance::start(threads).with_input("checkpoint", &layer),
        &Observer::new(false),
    )?)
}

/// Prints the summary and fails the command when the sum rule was violated.
fn finish(summary: &ResponseSummary) -> Result<()> {
    for line in summary.terminal_lines() {
        outln!("{line}");
    }
    check_sum_rule(summary)
}

//! `granresp deposit` (and the first half of `demo`): rain a layer until static and write it
//! (the run is [`granresp::study::deposit`]).

use super::args::{OutDir, Relaxation};
use super::print_run;
use super::progress::Observer;
use anyhow::{Result, bail};
use granresp::io::dump::DumpOptions;
use granresp::io::provenance::Provenance;
use granresp::study::CheckpointPolicy;
use granresp::study::deposit::{DepositSource, deposit as run_deposit};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct DepositArgs {
    /// A preset scene: paper-N (N = 100, 400, 1600, 3600, 6400), or another preparation of those sizes:
    /// paper-N-oblique (oblique rain), paper-N-sheared, crystal-N, crystal-N-frictionless, crystal-N-disordered,
    /// crystal-N-disordered-frictionless (README, Preparation histories).
    #[arg(long, conflicts_with_all = ["scene", "resume"])]
    preset: Option<String>,
    /// A scene TOML file (see `granresp scene --preset paper-400`).
    #[arg(long, conflicts_with = "resume")]
    scene: Option<PathBuf>,
    /// Continue an unfinished deposition from its partial checkpoint (DIR/partial.ckpt; its
    /// scene, seed and run state are used). A finished layer is refused.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Seed of the realization.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    out: OutDir,
    #[command(flatten)]
    run: Relaxation,
}

/// Runs `granresp deposit`.
pub fn deposit(a: DepositArgs) -> Result<()> {
    let source = match (a.preset, a.scene, a.resume) {
        (Some(p), None, None) => DepositSource::Preset(p, a.seed),
        (None, Some(f), None) => DepositSource::Scene(f, a.seed),
        (None, None, Some(c)) => DepositSource::Resume(c),
        _ => bail!("deposit: give exactly one of --preset, --scene or --resume"),
    };
    let r = &a.run;
    let (policy, dump) = (r.checkpoints.policy()?, r.dump.options()?);
    super::progress::catch_signals();
    deposit_and_print(&source, r.max_steps, policy, &dump, &a.out.out, r.threads.threads, r.display.quiet)
}

/// The deposition of `granresp demo`: paper-400, seed 1, into `out`.
pub fn demo(out: &Path, threads: usize) -> Result<()> {
    deposit_and_print(
        &DepositSource::Preset("paper-400".into(), 1),
        None,
        CheckpointPolicy::default(),
        &DumpOptions::default(),
        out,
        threads,
        false,
    )
}

fn deposit_and_print(
    source: &DepositSource,
    max_steps: Option<u64>,
    policy: CheckpointPolicy,
    dump: &DumpOptions,
    out: &Path,
    threads: usize,
    quiet: bool,
) -> Result<()> {
    let provenance = match source {
        DepositSource::Preset(..) => Provenance::start(threads),
        DepositSource::Scene(f, _) => Provenance::start(threads).with_input("scene", f),
        DepositSource::Resume(c) => Provenance::start(threads).with_input("checkpoint", c),
        DepositSource::Layer(..) => Provenance::start(threads),
    };
    let run = run_deposit(source, max_steps, policy, dump, out, threads, &provenance, &Observer::new(quiet))?;
    outln!("  wrote {}", out.join("layer.ckpt").display());
    print_run(out, &run);
    Ok(())
}

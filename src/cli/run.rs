//! `granresp run`: plain dynamics of explicit grains (a grain table) for a fixed number of
//! steps (the run is [`granresp::study::deposit::run_grains`]).

use super::args::{CheckpointEvery, Dump, OneThread, OutDir, Quiet};
use super::print_run;
use super::progress::Observer;
use anyhow::{Result, bail};
use granresp::io::provenance::Provenance;
use granresp::study::deposit::{RunSource, run_grains};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene TOML (physics and numerics; `layer.width` must be set for explicit grains).
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    scene: Option<PathBuf>,
    /// Grain table CSV with header id,x,y,r,vx,vy,omega,fixed.
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    grains: Option<PathBuf>,
    /// Steps to run.
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    steps: Option<u64>,
    /// Continue a stopped run from its partial checkpoint (DIR/partial.ckpt; its scene,
    /// grains and step budget are used).
    #[arg(long)]
    resume: Option<PathBuf>,
    #[command(flatten)]
    out: OutDir,
    /// Write a line of energy.csv and log.csv every this many steps.
    #[arg(long, default_value_t = 100, conflicts_with = "resume")]
    energy_every: u64,
    #[command(flatten)]
    threads: OneThread,
    #[command(flatten)]
    checkpoints: CheckpointEvery,
    #[command(flatten)]
    quiet: Quiet,
    #[command(flatten)]
    dump: Dump,
}

/// Runs `granresp run`.
pub fn run(a: RunArgs) -> Result<()> {
    let policy = a.checkpoints.policy()?;
    let dump = a.dump.options()?;
    let (source, provenance) = match (a.resume, a.scene, a.grains, a.steps) {
        (Some(r), ..) => {
            let p = Provenance::start(a.threads.threads).with_input("checkpoint", &r);
            (RunSource::Resume(r), p)
        }
        (None, Some(scene), Some(grains), Some(steps)) => {
            let p = Provenance::start(a.threads.threads).with_input("scene", &scene).with_input("grains", &grains);
            (RunSource::Grains { scene, grains, steps, energy_every: a.energy_every }, p)
        }
        _ => bail!("run: give --scene, --grains and --steps, or --resume"),
    };
    super::progress::catch_signals();
    let observer = Observer::new(a.quiet.quiet);
    let run = run_grains(&source, policy, &dump, &a.out.out, a.threads.threads, &provenance, &observer)?;
    print_run(&a.out.out, &run);
    Ok(())
}

//! `granresp run`: plain dynamics of explicit grains (a grain table) for a fixed number of
//! steps (the run is [`granresp::study::deposit::run_grains`]).

use super::args::{Dump, OneThread, OutDir};
use super::print_run;
use anyhow::Result;
use granresp::io::provenance::Provenance;
use granresp::study::deposit::run_grains;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene TOML (physics and numerics; `layer.width` must be set for explicit grains).
    #[arg(long)]
    scene: PathBuf,
    /// Grain table CSV with header id,x,y,r,vx,vy,omega,fixed.
    #[arg(long)]
    grains: PathBuf,
    /// Steps to run.
    #[arg(long)]
    steps: u64,
    #[command(flatten)]
    out: OutDir,
    /// Write a line of energy.csv every this many steps.
    #[arg(long, default_value_t = 100)]
    energy_every: u64,
    #[command(flatten)]
    threads: OneThread,
    #[command(flatten)]
    dump: Dump,
}

/// Runs `granresp run`.
pub fn run(a: RunArgs) -> Result<()> {
    let provenance = Provenance::start(a.threads.threads).with_input("scene", &a.scene).with_input("grains", &a.grains);
    let dump = a.dump.options()?;
    let run =
        run_grains(&a.scene, &a.grains, a.steps, a.energy_every, &dump, &a.out.out, a.threads.threads, &provenance)?;
    print_run(&a.out.out, &run);
    Ok(())
}

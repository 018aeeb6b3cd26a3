//! `granresp import`: a LAMMPS data file relaxed into a layer folder (the run is
//! [`granresp::study::lammps::import_lammps`]).

use super::args::{CheckpointEvery, Dump, OneThread, OutDir, Quiet};
use super::print_run;
use super::progress::Observer;
use anyhow::Result;
use granresp::io::provenance::Provenance;
use granresp::study::lammps::{ImportRequest, import_lammps};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ImportArgs {
    /// A 2D LAMMPS/LIGGGHTS data file, atom style sphere (id type diameter density x y z).
    #[arg(long)]
    lammps_data: PathBuf,
    /// The scene: contact law, radii range, numerics, criteria (default: the paper's scene;
    /// its layer.width becomes the data file's box width).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Atom types that are fixed (bottom) grains, comma separated; the others are mobile.
    #[arg(long, value_delimiter = ',', default_value = "2")]
    fixed_types: Vec<u32>,
    #[command(flatten)]
    out: OutDir,
    #[command(flatten)]
    threads: OneThread,
    /// Override equilibrium.max_steps for this run.
    #[arg(long)]
    max_steps: Option<u64>,
    #[command(flatten)]
    checkpoints: CheckpointEvery,
    #[command(flatten)]
    display: Quiet,
    #[command(flatten)]
    dump: Dump,
}

/// Runs `granresp import`.
pub fn import(a: ImportArgs) -> Result<()> {
    let policy = a.checkpoints.policy()?;
    let dump = a.dump.options()?;
    let req = ImportRequest { data: a.lammps_data.clone(), scene: a.scene.clone(), fixed_types: a.fixed_types };
    let mut provenance = Provenance::start(a.threads.threads).with_input("lammps-data", &a.lammps_data);
    if let Some(s) = &a.scene {
        provenance = provenance.with_input("scene", s);
    }
    super::progress::catch_signals();
    let (out, threads) = (&a.out.out, a.threads.threads);
    let run =
        import_lammps(&req, a.max_steps, policy, &dump, out, threads, &provenance, &Observer::new(a.display.quiet))?;
    outln!("  wrote {}", out.join("layer.ckpt").display());
    print_run(out, &run);
    Ok(())
}

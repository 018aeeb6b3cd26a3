//! `granresp import`: a LAMMPS data file relaxed into a layer folder (the run is
//! [`granresp::study::lammps::import_lammps`]).

use super::args::{OutDir, Relaxation};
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
    run: Relaxation,
}

/// Runs `granresp import`.
pub fn import(a: ImportArgs) -> Result<()> {
    let r = &a.run;
    let (policy, dump) = (r.checkpoints.policy()?, r.dump.options()?);
    let req = ImportRequest { data: a.lammps_data.clone(), scene: a.scene.clone(), fixed_types: a.fixed_types };
    let mut provenance = Provenance::start(r.threads.threads).with_input("lammps-data", &a.lammps_data);
    if let Some(s) = &a.scene {
        provenance = provenance.with_input("scene", s);
    }
    super::progress::catch_signals();
    let (out, threads) = (&a.out.out, r.threads.threads);
    let observer = Observer::new(r.display.quiet);
    let run = import_lammps(&req, r.max_steps, policy, &dump, out, threads, &provenance, &observer)?;
    outln!("  wrote {}", out.join("layer.ckpt").display());
    print_run(out, &run);
    Ok(())
}

//! `granresp export`: a layer (or a scene and grain table) as a LAMMPS data file and input
//! script (the export is [`granresp::study::lammps::export_lammps`]).

use super::args::OutDir;
use anyhow::{Result, bail};
use granresp::io::lammps::LammpsPair;
use granresp::study::lammps::{EXPORT_FILES, ExportSource, export_lammps};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ExportArgs {
    /// A layer checkpoint (DIR/layer.ckpt) to export for LAMMPS.
    #[arg(long, conflicts_with_all = ["scene", "grains"])]
    lammps: Option<PathBuf>,
    /// Or a scene TOML (layer.width set) ...
    #[arg(long, requires = "grains")]
    scene: Option<PathBuf>,
    /// ... and a grain table, as `granresp run` takes them.
    #[arg(long, requires = "scene")]
    grains: Option<PathBuf>,
    /// LAMMPS pair style: hooke (gran/hooke/history, one damping constant for all pairs,
    /// matched for two mean grains) or granular (hooke + damping tsuji: granresp's per-pair
    /// damping exactly, contact.zeta <= 0.636 only).
    #[arg(long, value_enum, default_value_t = PairArg::Hooke)]
    pair: PairArg,
    #[command(flatten)]
    out: OutDir,
}

/// `--pair`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairArg {
    Hooke,
    Granular,
}

/// Runs `granresp export`.
pub fn export(a: ExportArgs) -> Result<()> {
    let source = match (a.lammps, a.scene, a.grains) {
        (Some(c), None, None) => ExportSource::Checkpoint(c),
        (None, Some(scene), Some(grains)) => ExportSource::Grains { scene, grains },
        _ => bail!("export: give --lammps LAYER.ckpt, or --scene and --grains"),
    };
    let pair = match a.pair {
        PairArg::Hooke => LammpsPair::Hooke,
        PairArg::Granular => LammpsPair::Granular,
    };
    export_lammps(&source, pair, &a.out.out)?;
    outln!("  wrote {}/{{{}}}", a.out.out.display(), EXPORT_FILES.join(", "));
    outln!("  run it with: cd {} && lmp -in in.granresp -var steps 1000", a.out.out.display());
    Ok(())
}

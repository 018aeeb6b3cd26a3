//! Argument groups shared by the subcommands, flattened into each (`#[command(flatten)]`).

use std::path::PathBuf;

/// `--out`.
#[derive(clap::Args, Clone)]
pub struct OutDir {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// `--threads`, with the subcommand's default `D`.
#[derive(clap::Args, Clone)]
pub struct Threads<const D: usize> {
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = D)]
    pub threads: usize,
}

/// `--quiet`.
#[derive(clap::Args, Clone)]
pub struct Quiet {
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
}

/// `--no-figures` and `--quiet`.
#[derive(clap::Args, Clone)]
pub struct OutputOpts {
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    #[command(flatten)]
    pub display: Quiet,
}

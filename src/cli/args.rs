//! Argument groups shared by the subcommands, flattened into each (`#[command(flatten)]`).

use std::path::PathBuf;

/// `--out`.
#[derive(clap::Args, Clone)]
pub struct OutDir {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// Defines a `--threads` group with its default (one type per default: clap keeps one default
/// per type, so a const-generic group would share the first instance's default).
macro_rules! threads_group {
    ($name:ident, $default:literal) => {
        #[doc = concat!("`--threads`, default ", stringify!($default), ".")]
        #[derive(clap::Args, Clone)]
        pub struct $name {
            /// Worker threads (results do not depend on it).
            #[arg(long, default_value_t = $default)]
            pub threads: usize,
        }
    };
}

threads_group!(OneThread, 1);
threads_group!(TwoThreads, 2);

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

/// `--checkpoint-every`.
#[derive(clap::Args, Clone)]
pub struct CheckpointEvery {
    /// Write a partial checkpoint every this many seconds of wall time (at the next test of
    /// the equilibrium criteria), so that a killed run loses at most that much.
    #[arg(long, default_value_t = 300.0, allow_negative_numbers = true)]
    pub checkpoint_every: f64,
}

impl CheckpointEvery {
    /// The library's policy (checked).
    pub fn policy(&self) -> anyhow::Result<granresp::study::CheckpointPolicy> {
        granresp::study::CheckpointPolicy::every(self.checkpoint_every)
    }
}

/// `--dump-every` and `--dump`.
#[derive(clap::Args, Clone)]
pub struct Dump {
    /// Write a visualisation frame every this many steps (and at the start and the end) into
    /// OUT/dump/: VTK .vtp files with a series.pvd for ParaView, extended .xyz for OVITO.
    #[arg(long)]
    pub dump_every: Option<u64>,
    /// Formats of the frames, a comma list of vtk, xyz (default both); needs --dump-every.
    #[arg(long)]
    pub dump: Option<String>,
}

impl Dump {
    /// The library's options (checked).
    pub fn options(&self) -> anyhow::Result<granresp::io::dump::DumpOptions> {
        Ok(granresp::io::dump::DumpOptions::parse(self.dump_every, self.dump.as_deref())?)
    }
}

/// The options of a run to the deposition criteria (`deposit`, `import`): `--threads`,
/// `--max-steps`, `--checkpoint-every`, `--quiet`, `--dump-every`, `--dump`.
#[derive(clap::Args, Clone)]
pub struct Relaxation {
    #[command(flatten)]
    pub threads: OneThread,
    /// Override equilibrium.max_steps for this run.
    #[arg(long)]
    pub max_steps: Option<u64>,
    #[command(flatten)]
    pub checkpoints: CheckpointEvery,
    #[command(flatten)]
    pub display: Quiet,
    #[command(flatten)]
    pub dump: Dump,
}

//! Subcommands of `granresp` (SPEC section 9): each parses its arguments, calls one library
//! function (mostly in [`granresp::study`]) and prints what it returns. No study logic here.

/// `print!` to stdout that returns quietly when stdout is closed (`granresp ... | head`, or a
/// reader that has gone): the run's files are written either way, and a closed pipe is no
/// reason to panic.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

/// `println!` to stdout that returns quietly when stdout is closed (see `out!`).
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

mod args;
mod bench;
mod compare;
mod convergence;
mod deposit;
mod elastic;
mod export;
mod import;
mod progress;
mod respond;
mod run;
mod stability;
mod study;
mod sweep;
mod validate;
mod verify;

use anyhow::Result;
use clap::{Parser, Subcommand};
use granresp::scene::Scene;
use granresp::study::deposit::RunOutputs;
use std::path::{Path, PathBuf};

/// Stress response functions of static 2D granular layers (Atman & Claudin) by DEM.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Rain a layer onto the fixed bottom until static; writes layer.ckpt, summary.json,
    /// grains.csv and contacts.csv into --out.
    Deposit(deposit::DepositArgs),
    /// Plain dynamics of explicit grains for --steps steps; writes final.csv, energy.csv,
    /// summary.json into --out.
    Run(run::RunArgs),
    /// Overload surface grains of a deposited layer one at a time and measure the response
    /// with line probes: points.csv, ensemble.csv, summary.json and figures into --out.
    Respond(respond::RespondArgs),
    /// The paper's study as one command: deposit every realization of every size (reusing
    /// checkpoints), respond, average per size, and plot the collapse (Fig. 4).
    Sweep(sweep::SweepArgs),
    /// Production studies from a study file with parameter grids: plan, run (per task,
    /// resumable), status, merge, and SLURM job arrays.
    #[command(subcommand)]
    Study(study::StudyCommand),
    /// Response of a 2D elastic layer on a rigid bottom to a point load (Fourier solution),
    /// and its fit to a measured ensemble: elastic.csv, figures and fit.json into --out.
    Elastic(elastic::ElasticArgs),
    /// MD and linear responses of the same points of a layer, and how their difference
    /// grows with F0: compare.json, compare.svg/.png.
    Compare(compare::CompareArgs),
    /// The paper's validity tests of the overload on a layer: linearity in F0,
    /// reversibility (load, unload), additivity (two overloads).
    Validate(validate::ValidateArgs),
    /// Error of the ensemble bottom peak, FWHM and profiles against wall time over the time
    /// step, the ramp length and the static solve's tolerance, against a finer reference:
    /// convergence.csv, summary.json, convergence_peak/_fwhm.svg/.png into --out.
    Convergence(convergence::ConvergenceArgs),
    /// The stability matrix: deposition and one response of paper-100 (or paper-400) with kn,
    /// Rmax/Rmin, mu, zeta and F0 pushed to their extremes; stability.csv, summary.json and a
    /// heat map into --out
    Stability(stability::StabilityArgs),
    /// Performance tracking table (markdown, for PERF.md): particle-steps/s, neighbour
    /// rebuilds, linear-response assembly/factorization/solve, memory per grain.
    Bench(bench::BenchArgs),
    /// Read a 2D LAMMPS/LIGGGHTS data file (atom style sphere), relax it to the deposition
    /// criteria and write a layer folder as deposit does (layer.ckpt, grains.csv, ...).
    Import(import::ImportArgs),
    /// Write a layer as a LAMMPS data file (data.lmp) and input script (in.granresp) that
    /// reproduce its scene in LAMMPS, with scene.toml and grains.csv for granresp run.
    Export(export::ExportArgs),
    /// Check that an output folder holds the complete set of files its last run committed
    /// (manifest.json, written last): one line, or exit 2 naming the first missing or
    /// changed file, or the run that did not finish.
    Verify(verify::VerifyArgs),
    /// Print the complete, commented scene TOML of a preset.
    Scene {
        /// paper-N (N = 100, 400, 1600, 3600, 6400), or another preparation of those sizes:
        /// paper-N-oblique (oblique rain), paper-N-sheared, crystal-N, crystal-N-frictionless, crystal-N-disordered,
        /// crystal-N-disordered-frictionless (README, Preparation histories).
        #[arg(long)]
        preset: String,
    },
    /// The main job on a built-in default: deposit a paper-400 layer (seed 1) into
    /// --out/layer, then respond it (every overload point, four depths, figures) into
    /// --out/response.
    Demo {
        /// Output directory.
        #[arg(long, default_value = "demo-out")]
        out: PathBuf,
        #[command(flatten)]
        threads: args::TwoThreads,
    },
}

/// Parses the command line and runs the subcommand.
pub fn run() -> Result<()> {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print to stdout and exit 0; no subcommand prints the help.
        Err(e) if !e.use_stderr() || e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            e.exit()
        }
        Err(e) => return Err(usage_error(&e)),
    };
    // Parallelism is across work items (points, realizations) and force chunks; faer stays
    // sequential inside so that the two cores are not oversubscribed.
    faer::set_global_parallelism(faer::Par::Seq);
    match cli.command {
        Command::Deposit(a) => deposit::deposit(a),
        Command::Run(a) => run::run(a),
        Command::Respond(a) => respond::respond(a),
        Command::Validate(a) => validate::validate(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Study(c) => study::study(c),
        Command::Compare(a) => compare::compare(a),
        Command::Elastic(a) => elastic::elastic(a),
        Command::Convergence(a) => convergence::convergence(a),
        Command::Stability(a) => stability::stability(a),
        Command::Bench(a) => bench::bench(a),
        Command::Import(a) => import::import(a),
        Command::Verify(a) => verify::verify(a),
        Command::Export(a) => export::export(a),
        Command::Scene { preset } => {
            let scene = Scene::preset(&preset)?;
            out!("{}", scene.to_commented_toml(&preset));
            Ok(())
        }
        Command::Demo { out, threads } => {
            deposit::demo(&out.join("layer"), threads.threads)?;
            respond::demo(&out, threads.threads)
        }
    }
}

/// A command-line error of clap as one line: its first line without the `error:` prefix,
/// then its tip and the usage line, if any (clap's own rendering spans several lines).
fn usage_error(e: &clap::Error) -> anyhow::Error {
    let text = e.render().to_string();
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines.next().unwrap_or("invalid command line");
    let first = first.strip_prefix("error: ").unwrap_or(first);
    let rest: Vec<&str> = lines.filter(|l| !l.starts_with("For more information")).collect();
    if rest.is_empty() { anyhow::anyhow!("{first}") } else { anyhow::anyhow!("{first} ({})", rest.join("; ")) }
}

/// Prints a finished run's summary and the files it wrote into `out`.
fn print_run(out: &Path, run: &RunOutputs) {
    for line in run.summary.terminal_lines() {
        outln!("{line}");
    }
    outln!("  wrote {}/{{{}}}", out.display(), run.files.join(", "));
}

//! Subcommands of `granresp` (SPEC section 9).

mod args;
mod bench;
mod compare;
mod convergence;
mod deposit;
mod elastic;
mod progress;
mod respond;
mod run;
mod sweep;
mod validate;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use granresp::scene::Scene;
use granresp::study::{make_out_dir, read_scene, thread_pool};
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
    /// Response of a 2D elastic layer on a rigid bottom to a point load (Fourier solution),
    /// and its fit to a measured ensemble: elastic.csv, figures and fit.json into --out.
    Elastic(elastic::ElasticArgs),
    /// MD and linear responses of the same points of a layer, and how their difference
    /// grows with F0: compare.json, compare.svg/.png.
    Compare(compare::CompareArgs),
    /// The paper's validity tests of the overload on a layer: linearity in F0,
    /// reversibility (load, unload), additivity (two overloads).
    Validate(validate::ValidateArgs),
    /// Error of the bottom response against wall time over time steps and equilibrium
    /// tolerances: convergence.csv, convergence.json, convergence.svg/.png into --out.
    Convergence(convergence::ConvergenceArgs),
    /// Performance tracking table (markdown, for PERF.md): particle-steps/s, neighbour
    /// rebuilds, linear-response assembly/factorization/solve, memory per grain.
    Bench(bench::BenchArgs),
    /// Print the complete, commented scene TOML of a preset.
    Scene {
        /// paper-100, paper-400, paper-1600, paper-3600 or paper-6400.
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
        /// Worker threads (results do not depend on it).
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
}

/// Parses the command line and runs the subcommand.
pub fn run() -> Result<()> {
    let cli = Cli::parse();
    // Parallelism is across work items (points, realizations) and force chunks; faer stays
    // sequential inside so that the two cores are not oversubscribed.
    faer::set_global_parallelism(faer::Par::Seq);
    match cli.command {
        Command::Deposit(a) => deposit::deposit(a),
        Command::Run(a) => run::run(a),
        Command::Respond(a) => respond::respond(a),
        Command::Validate(a) => validate::validate(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Compare(a) => compare::compare(a),
        Command::Elastic(a) => elastic::elastic(a),
        Command::Convergence(a) => convergence::convergence(a),
        Command::Bench(a) => bench::bench(a),
        Command::Scene { preset } => {
            let scene = Scene::preset(&preset)?;
            print!("{}", scene.to_commented_toml(&preset));
            Ok(())
        }
        Command::Demo { out, threads } => {
            deposit::deposit(deposit::DepositArgs::demo(out.join("layer"), threads))?;
            respond::demo(&out, threads)
        }
    }
}

/// Writes the text files of a run atomically into `out`, then its summary, and prints it.
fn write_run_outputs(out: &Path, files: &[(&str, String)], summary: &granresp::io::summary::RunSummary) -> Result<()> {
    for (name, text) in files {
        let p = out.join(name);
        granresp::io::atomic::write_atomic(&p, text.as_bytes())
            .with_context(|| format!("{}: cannot write", p.display()))?;
    }
    let sp = out.join("summary.json");
    granresp::io::summary::write_json(&sp, summary).with_context(|| format!("{}: cannot write", sp.display()))?;
    for line in summary.terminal_lines() {
        println!("{line}");
    }
    let names: Vec<&str> = files.iter().map(|f| f.0).chain(["summary.json"]).collect();
    println!("  wrote {}/{{{}}}", out.display(), names.join(", "));
    Ok(())
}

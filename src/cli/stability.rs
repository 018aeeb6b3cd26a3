//! `granresp stability`: the stability matrix of stiff and extreme cases on a preset layer
//! (the study is [`granresp::study::stability`]); prints the table.

use super::args::Quiet;
use super::progress::Observer;
use anyhow::Result;
use granresp::study::stability::run_stability;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct StabilityArgs {
    /// Output directory (stability.csv, summary.json, stability.svg/.png).
    #[arg(long, default_value = "stability-out")]
    out: PathBuf,
    /// The layer the cells vary (paper-100 or paper-400).
    #[arg(long, default_value = "paper-100", value_parser = ["paper-100", "paper-400"])]
    preset: String,
    /// The smallest grid (paper point, kn = 1e2, F0 = 1000, numerics.dt = 1), for CI.
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    display: Quiet,
}

/// Runs `granresp stability`.
pub fn stability(a: StabilityArgs) -> Result<()> {
    let s = run_stability(&a.preset, a.quick, &a.out, &Observer::new(a.display.quiet))?;
    outln!(
        "stability {}: {} cells, {} stable, {} not static, {} blew up, {} refused, {:.0} s",
        s.preset,
        s.cells.len(),
        s.stable,
        s.not_static,
        s.blew_up,
        s.refused,
        s.wall_s
    );
    for r in &s.cells {
        let c = &r.cell;
        let cause = if r.deposit.cause.is_empty() { &r.response.cause } else { &r.deposit.cause };
        outln!(
            "  {:<8} kn {:>7.0e} ratio {:>4} mu {:>4} zeta {:>3} F0 {:>6} dt {:>3}: deposit {} ({} steps), response {} ({} steps){}",
            c.block,
            c.kn,
            c.r_ratio,
            c.mu,
            c.zeta,
            c.f0_weights,
            c.dt,
            r.deposit.status,
            r.deposit.steps,
            r.response.status,
            r.response.steps,
            if cause.is_empty() { String::new() } else { format!(": {}", cause.chars().take(120).collect::<String>()) }
        );
    }
    outln!("  wrote {}/{{stability.csv, summary.json, stability.svg, stability.png}}", a.out.display());
    Ok(())
}

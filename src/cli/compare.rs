//! `granresp compare`: MD and linear responses of the same points of the same layer (the
//! study is [`granresp::study::compare`]); prints one line per `F0`.

use super::args::{OutDir, TwoThreads};
use anyhow::Result;
use granresp::study::compare::{CompareOptions, compare as run_compare};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CompareArgs {
    /// A layer checkpoint written by `granresp deposit`.
    #[arg(long)]
    layer: PathBuf,
    // --out receives compare.json, compare.svg/.png.
    #[command(flatten)]
    out: OutDir,
    /// Overloads in mean grain weights, ascending.
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.2,1,5", allow_negative_numbers = true)]
    f0_list: Vec<f64>,
    /// Overload points (tags); default: surface grains 6 <D> apart.
    #[arg(long, value_delimiter = ',')]
    points: Option<Vec<u32>>,
    /// Depths z/h of the probes (1 = bottom).
    #[arg(long, value_delimiter = ',', default_value = "0.5,1", allow_negative_numbers = true)]
    depths: Vec<f64>,
    #[command(flatten)]
    threads: TwoThreads,
}

/// Runs `granresp compare`.
pub fn compare(a: CompareArgs) -> Result<()> {
    let opts = CompareOptions { f0_list: a.f0_list, points: a.points, depths_over_h: a.depths };
    let rows = run_compare(&a.layer, &opts, &a.out.out, a.threads.threads)?;
    outln!("compare {}: MD against linear response of the same points", a.layer.display());
    for r in &rows {
        let per: Vec<String> = r
            .depth_over_h
            .iter()
            .zip(r.mean_rel_l2.iter().zip(&r.max_rel_l2))
            .map(|(z, (m, x))| format!("z/h = {z}: mean {m:.3e}, max {x:.3e}"))
            .collect();
        outln!(
            "  F0 = {:>6} <m>g: {} (MD {:.1} s, linear {:.3} s)",
            r.f0_weights,
            per.join("; "),
            r.md_wall_s,
            r.linear_wall_s
        );
    }
    outln!("  wrote {}/{{compare.json, compare.svg, compare.png}}", a.out.out.display());
    Ok(())
}

//! A whole response study from library code, without the `granresp` binary: deposit a
//! paper-100 layer, respond it with the paper's options, and print the bottom peak.
//!
//! `cargo run --release --example study [OUT_DIR]` (default `study-out`): writes
//! `OUT_DIR/layer/` (the deposition) and `OUT_DIR/response/` (points.csv, ensemble.csv,
//! summary.json, figures).

use granresp::io::provenance::Provenance;
use granresp::study::deposit::{DepositSource, deposit};
use granresp::study::respond::{ResponseOptions, check_sum_rule, respond_checkpoint};
use granresp::study::{CheckpointPolicy, Silent};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "study-out".into()));
    let threads = 2;
    let layer = out.join("layer");
    deposit(
        &DepositSource::Preset("paper-100".into(), 1),
        None,
        CheckpointPolicy::default(),
        &Default::default(), // no visualisation dumps
        &layer,
        threads,
        &Provenance::start(threads),
        &Silent,
    )?;
    let summary = respond_checkpoint(
        &layer.join("layer.ckpt"),
        &ResponseOptions::default(),
        CheckpointPolicy::default(),
        &Default::default(),
        &out.join("response"),
        threads,
        &Provenance::start(threads).with_input("checkpoint", &layer.join("layer.ckpt")),
        &Silent,
    )?;
    check_sum_rule(&summary)?;
    match summary.bottom_peak {
        Some(p) => println!(
            "bottom response h dsigma_zz/F0 of {} points: peak {:.3} +- {:.3}, FWHM {:.3} +- {:.3} h",
            p.points, p.peak, p.peak_stderr, p.fwhm_over_h, p.fwhm_stderr
        ),
        None => println!("no bottom response (no bottom probe)"),
    }
    Ok(())
}

//! `granresp verify DIR`: whether an output folder holds the complete set of files its last
//! run committed (`manifest.json`, see [`granresp::io::output_set`]).

use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct VerifyArgs {
    /// The output folder of a deposit, run, respond, sweep or stability run.
    dir: PathBuf,
}

/// Runs `granresp verify`: one line naming the set, or the first file that is missing or
/// differs from the manifest (exit 2).
pub fn verify(a: VerifyArgs) -> Result<()> {
    let m = granresp::io::output_set::verify(&a.dir)?;
    let bytes: u64 = m.files.iter().map(|e| e.bytes).sum();
    outln!(
        "{}: complete: {} files ({bytes} bytes) written by {}, committed {}",
        a.dir.display(),
        m.files.len(),
        m.verb,
        m.committed_utc
    );
    Ok(())
}

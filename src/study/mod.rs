//! Whole studies as library calls: respond layers and write their outputs, sweep sizes, and
//! the comparison, validity and convergence studies, each writing its files into one output
//! directory and returning what it measured.
//!
//! This folder drives `response`, `elastic` and `io`; it may not print, parse command-line
//! arguments or draw progress bars. Progress goes to a [`StudyObserver`] (the command line
//! shows it; [`Silent`] ignores it), and the caller prints the returned summaries.

mod checkpointed;
pub mod compare;
pub mod convergence;
pub mod deposit;
pub mod dumps;
pub mod elastic;
pub mod lammps;
pub mod merge;
pub mod plan;
pub mod respond;
pub mod run;
pub mod slurm;
pub mod stability;
pub mod sweep;
pub mod validate;

use crate::io::input_file::read_toml_text;
use crate::protocol::Status;
use crate::scene::Scene;
use anyhow::{Context, Result};
use std::path::Path;

/// What a study reports while it runs. Every method has an empty default.
pub trait StudyObserver: Sync {
    /// The live status of a run to equilibrium of layer `layer` (of a study's layers);
    /// `label` says which run.
    fn relaxing(&self, _label: &str, _layer: usize, _status: &Status) {}
    /// The runs reported through [`StudyObserver::relaxing`] have ended.
    fn relaxed(&self) {}
    /// `n` independent work items (overload points, or layers) start; `label` names the job.
    fn items(&self, _label: &str, _n: u64) {}
    /// One work item of the last [`StudyObserver::items`] is done.
    fn item_done(&self) {}
    /// Every work item of the last [`StudyObserver::items`] is done.
    fn items_done(&self) {}
    /// A line for the user about the results (what was reused, a per-size summary).
    fn note(&self, _line: &str) {}
    /// A line for the user about the run itself, apart from its results (e.g. that a missing
    /// input is being made first).
    fn aside(&self, _line: &str) {}
    /// True once the user asked the run to stop (a signal): the run then writes a partial
    /// checkpoint at its next test boundary and fails with [`Interrupted`].
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An error and its causes as one line, `context: cause: deeper cause`, each cause said
/// once: a cause whose text the line already holds (an error whose message prints its source
/// and also exposes it as its source, as `{path}: cannot read: {source}` does) is not
/// repeated. Newlines become spaces.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line.replace('\n', " ")
}

/// A run stopped on request at a test boundary, after writing its partial checkpoint.
#[derive(Debug, thiserror::Error)]
#[error("interrupted: state saved in {}; continue with: {}", saved.display(), resume.as_deref().unwrap_or("the same command"))]
pub struct Interrupted {
    /// The partial checkpoint (or folder of them) written.
    pub saved: std::path::PathBuf,
    /// The command that continues the run (None: the same command again).
    pub resume: Option<String>,
}

/// When long runs write partial checkpoints: after `every_s` seconds of wall time since the
/// last one, at a test boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckpointPolicy {
    /// Wall seconds between checkpoints.
    pub every_s: f64,
}

impl Default for CheckpointPolicy {
    /// Every 300 s.
    fn default() -> CheckpointPolicy {
        CheckpointPolicy { every_s: 300.0 }
    }
}

impl CheckpointPolicy {
    /// A policy of `every_s` seconds, checked (`--checkpoint-every`).
    pub fn every(every_s: f64) -> Result<CheckpointPolicy> {
        anyhow::ensure!(
            every_s.is_finite() && every_s > 0.0,
            "--checkpoint-every: must be a number of seconds > 0, got {every_s}"
        );
        Ok(CheckpointPolicy { every_s })
    }
}

/// An observer that ignores everything.
pub struct Silent;

impl StudyObserver for Silent {}

/// A rayon pool of `threads` workers; a study runs inside it.
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    anyhow::ensure!(threads >= 1, "--threads: must be at least 1, got {threads}");
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the thread pool")
}

/// Creates the output directory.
pub fn make_out_dir(out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create output directory", out.display()))
}

/// An output folder claimed by one run: its lock (see [`crate::io::out_lock`]) and the set
/// of outputs the run commits when it has written them all (see [`crate::io::output_set`]).
/// Dropped without [`Claim::commit`] (a failure, a stop), the folder stays uncommitted.
pub struct Claim {
    set: crate::io::output_set::OutputSet,
    _lock: crate::io::out_lock::OutLock,
}

impl Claim {
    /// Commits the run's outputs as one set (`manifest.json`, written last), then releases
    /// the folder.
    pub fn commit(self, verb: &str) -> Result<()> {
        self.set.commit(verb)?;
        Ok(())
    }
}

/// Creates the output directory, locks it for this run and begins its output set (`carry`:
/// the files of the previous committed set that stay byte-identical remain in it, for a
/// study that reuses its finished parts); keep the claim alive while writing and commit it
/// after the last output.
pub fn claim_out_dir(out: &Path, carry: bool) -> Result<Claim> {
    make_out_dir(out)?;
    let lock = crate::io::out_lock::OutLock::acquire(out)?;
    let set = crate::io::output_set::OutputSet::begin(out, carry)?;
    Ok(Claim { set, _lock: lock })
}

/// Reads and validates a scene file.
pub fn read_scene(path: &Path) -> Result<Scene> {
    let text = read_toml_text(path).with_context(|| format!("{}: cannot read scene", path.display()))?;
    let params = Scene::from_toml(&text).with_context(|| format!("{}", path.display()))?;
    Ok(params.scene)
}

/// Writes `text` to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    crate::io::atomic::write_atomic(path, text.as_bytes()).with_context(|| format!("{}: cannot write", path.display()))
}

/// Writes `value` as pretty JSON to `path` atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    crate::io::summary::write_json(path, value).with_context(|| format!("{}: cannot write", path.display()))
}

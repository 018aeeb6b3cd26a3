//! Runs to equilibrium that survive a kill: the run's criteria go to its `log.csv` as it
//! goes, and every `--checkpoint-every` seconds (and when the user asks it to stop, or its
//! step budget runs out) its whole state goes atomically to a partial checkpoint, from which
//! the same call continues bit-identically. Used by depositions, reference relaxations and
//! plain runs alike.

use super::{CheckpointPolicy, Interrupted, StudyObserver};
use crate::engine::{Friction, World};
use crate::io::checkpoint::Realization;
use crate::io::dump::Dumper;
use crate::io::partial;
use crate::io::run_log::RunLog;
use crate::protocol::layer::Layer;
use crate::protocol::{Outcome, RunError, RunState, Status, Tolerances};
use anyhow::{Context, Result};
use std::cell::RefCell;
use std::path::Path;
use std::time::Duration;

/// Where a checkpointed run keeps its state.
#[derive(Clone, Copy)]
pub(super) struct RunFiles<'a> {
    /// The partial checkpoint.
    pub partial: &'a Path,
    /// The run's kind recorded in it (`deposit`, `reference`).
    pub kind: &'static str,
    /// The run's `log.csv`.
    pub log: &'a Path,
}

/// Opens the log at `files.log`: cut back to `resumed` bytes (its length at the checkpoint)
/// when the run continues, new otherwise. A log that does not fit the checkpoint (missing or
/// shorter) restarts at `step`, and the user is told.
pub(super) fn open_log(
    files: RunFiles,
    resumed: Option<u64>,
    step: u64,
    observer: &dyn StudyObserver,
) -> Result<RunLog> {
    let path = files.log;
    let cannot = || format!("{}: cannot write", path.display());
    match resumed {
        None => RunLog::create(path).with_context(cannot),
        Some(len) => {
            let (log, kept) = RunLog::resume(path, len).with_context(cannot)?;
            if !kept {
                observer.aside(&format!(
                    "{}: not the log of this run (missing or shorter); it restarts at step {step}",
                    path.display()
                ));
            }
            Ok(log)
        }
    }
}

/// Relaxes `layer` with `run` to the criteria of `tol` (the bottom carrying the weight plus
/// `load`), each test reported to `progress` and logged, the state saved to
/// `files.partial` every `ckpt.every_s` seconds, the steps run through `dumper` (its frames). When `stop` turns true the state is saved
/// and the run fails with [`Interrupted`] (its `resume` left to the caller); when the step
/// budget runs out the state is saved and the [`RunError::NotStatic`] returned. A blow-up
/// saves nothing (the state is not worth continuing).
#[allow(clippy::too_many_arguments)] // the run, its files, and its two reports and controls
pub(super) fn relax_saving(
    layer: &mut Layer,
    run: &mut RunState,
    tol: &Tolerances,
    load: f64,
    files: RunFiles,
    log: &mut RunLog,
    ckpt: CheckpointPolicy,
    dumper: &mut Dumper,
    progress: &mut dyn FnMut(&Status),
    stop: &dyn Fn() -> bool,
) -> Result<Outcome> {
    let Layer { scene, seed, rng, world } = layer;
    let real = Realization { scene, seed: *seed, rng };
    let log = RefCell::new(log);
    let dumper = RefCell::new(dumper);
    let mut log_error = None;
    let every = Duration::from_secs_f64(ckpt.every_s);
    let result: Result<Outcome> = crate::with_world!(&mut *world, w => run.run_saving(
        w,
        tol,
        load,
        &mut |s| {
            progress(s);
            if let Err(e) = log.borrow_mut().line(s) {
                log_error.get_or_insert(e);
            }
        },
        every,
        stop,
        &mut |w, run| {
            // The collection first: a resumed run takes the times of its earlier frames from it.
            dumper.borrow_mut().sync_collection();
            save(files, real, w, run, &mut log.borrow_mut())
        },
        |w, n| dumper.borrow_mut().run(w, n),
    ));
    let dumper = dumper.into_inner();
    let log = log.into_inner();
    if let Some(e) = log_error {
        return Err(e).with_context(|| format!("{}: cannot write", files.log.display()));
    }
    match result {
        Ok(o) => {
            log.sync().with_context(|| format!("{}: cannot write", files.log.display()))?;
            Ok(o)
        }
        Err(e) => match e.downcast_ref::<RunError>() {
            Some(RunError::Stopped { .. }) => {
                Err(Interrupted { saved: files.partial.to_path_buf(), resume: None }.into())
            }
            Some(RunError::NotStatic { .. }) => {
                dumper.sync_collection();
                crate::with_world!(&*world, w => save(files, real, w, run, log))?;
                Err(e)
            }
            _ => Err(e),
        },
    }
}

/// Writes the partial checkpoint of a run, after the log lines it counts.
fn save<F: Friction>(files: RunFiles, real: Realization, w: &World<F>, run: &RunState, log: &mut RunLog) -> Result<()> {
    let len = log.sync().with_context(|| format!("{}: cannot write", files.log.display()))?;
    partial::save_run_of(files.partial, files.kind, real, w, run, len)
        .with_context(|| format!("{}: cannot write", files.partial.display()))
}

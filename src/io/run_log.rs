//! `log.csv`: the five criteria at every test of a run to equilibrium, one line per test,
//! floats printed to round-trip. Appended as the run goes; a resumed run cuts the file back
//! to its length at the checkpoint and appends, so the log equals an uninterrupted run's.

use crate::io::append_log::AppendLog;
use crate::protocol::Status;
use std::path::Path;

/// Header of `log.csv`.
pub const LOG_HEADER: &str =
    "step,time,kinetic_energy_per_grain,contacts_changed,sliding_contacts,bottom_force_rel_error,min_contacts";

/// An open `log.csv`.
pub struct RunLog {
    log: AppendLog,
    dt: f64,
}

impl RunLog {
    /// A new log at `path` (replacing any older one) of a run of time step `dt`.
    pub fn create(path: &Path, dt: f64) -> std::io::Result<RunLog> {
        Ok(RunLog { log: AppendLog::create(path, LOG_HEADER)?, dt })
    }

    /// The log at `path` cut back to `len` bytes (its length at a checkpoint), to append to;
    /// a new log when the file is missing or shorter (the lines before are then lost, and the
    /// second value is false).
    pub fn resume(path: &Path, len: u64, dt: f64) -> std::io::Result<(RunLog, bool)> {
        let (log, kept) = AppendLog::resume(path, len, LOG_HEADER)?;
        Ok((RunLog { log, dt }, kept))
    }

    /// Appends the line of one test.
    pub fn line(&mut self, s: &Status) -> std::io::Result<()> {
        let c = &s.criteria;
        self.log.line(&format!(
            "{},{:?},{:?},{},{},{:?},{}",
            s.step,
            s.step as f64 * self.dt,
            c.kinetic_energy_per_grain,
            c.contacts_changed,
            c.sliding_contacts,
            c.bottom_force_rel_error,
            c.min_contacts
        ))
    }

    /// Writes the buffered lines and syncs the file (before a checkpoint records
    /// [`RunLog::len`]); returns the length.
    pub fn sync(&mut self) -> std::io::Result<u64> {
        self.log.sync()
    }

    /// Bytes written so far.
    pub fn len(&self) -> u64 {
        self.log.len()
    }

    /// True when nothing at all was written (never: the header is written first).
    pub fn is_empty(&self) -> bool {
        self.log.is_empty()
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        self.log.path()
    }
}

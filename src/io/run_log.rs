//! `log.csv`: the five criteria at every test of a run to equilibrium, one line per test,
//! floats printed to round-trip. Appended as the run goes; a resumed run cuts the file back
//! to its length at the checkpoint and appends, so the log equals an uninterrupted run's.

use crate::protocol::Status;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Header of `log.csv`.
pub const LOG_HEADER: &str =
    "step,time,kinetic_energy_per_grain,contacts_changed,sliding_contacts,bottom_force_rel_error,min_contacts";

/// An open `log.csv`.
pub struct RunLog {
    path: PathBuf,
    file: BufWriter<File>,
    len: u64,
    dt: f64,
}

impl RunLog {
    /// A new log at `path` (replacing any older one) of a run of time step `dt`.
    pub fn create(path: &Path, dt: f64) -> std::io::Result<RunLog> {
        let mut file = BufWriter::new(File::create(path)?);
        let header = format!("{LOG_HEADER}\n");
        file.write_all(header.as_bytes())?;
        Ok(RunLog { path: path.to_path_buf(), file, len: header.len() as u64, dt })
    }

    /// The log at `path` cut back to `len` bytes (its length at a checkpoint), to append to;
    /// a new log when the file is missing or shorter (the lines before are then lost, and the
    /// second value is false).
    pub fn resume(path: &Path, len: u64, dt: f64) -> std::io::Result<(RunLog, bool)> {
        match std::fs::metadata(path) {
            Ok(m) if m.len() >= len && len > 0 => {
                let f = OpenOptions::new().write(true).open(path)?;
                f.set_len(len)?;
                let mut file = BufWriter::new(f);
                use std::io::Seek;
                file.seek(std::io::SeekFrom::Start(len))?;
                Ok((RunLog { path: path.to_path_buf(), file, len, dt }, true))
            }
            _ => Ok((RunLog::create(path, dt)?, false)),
        }
    }

    /// Appends the line of one test.
    pub fn line(&mut self, s: &Status) -> std::io::Result<()> {
        let c = &s.criteria;
        let line = format!(
            "{},{:?},{:?},{},{},{:?},{}\n",
            s.step,
            s.step as f64 * self.dt,
            c.kinetic_energy_per_grain,
            c.contacts_changed,
            c.sliding_contacts,
            c.bottom_force_rel_error,
            c.min_contacts
        );
        self.file.write_all(line.as_bytes())?;
        self.len += line.len() as u64;
        Ok(())
    }

    /// Writes the buffered lines and syncs the file (before a checkpoint records
    /// [`RunLog::len`]); returns the length.
    pub fn sync(&mut self) -> std::io::Result<u64> {
        self.file.flush()?;
        self.file.get_ref().sync_data()?;
        Ok(self.len)
    }

    /// Bytes written so far.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// True when nothing at all was written (never: the header is written first).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

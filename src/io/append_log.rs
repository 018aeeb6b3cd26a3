//! Append-only text files that a resumed run continues exactly: the length at a checkpoint
//! is recorded in it, and a resumed run cuts the file back to that length and appends, so
//! the file equals an uninterrupted run's. `log.csv` and `energy.csv` are such files.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// An open append-only file.
pub struct AppendLog {
    path: PathBuf,
    file: BufWriter<File>,
    len: u64,
}

impl AppendLog {
    /// A new file at `path` (replacing any older one) starting with the line `header`.
    pub fn create(path: &Path, header: &str) -> std::io::Result<AppendLog> {
        let mut log = AppendLog { path: path.to_path_buf(), file: BufWriter::new(File::create(path)?), len: 0 };
        log.line(header)?;
        Ok(log)
    }

    /// The file at `path` cut back to `len` bytes (its length at a checkpoint), to append
    /// to; a new file with `header` when it is missing or shorter (the lines before are then
    /// lost, and the second value is false).
    pub fn resume(path: &Path, len: u64, header: &str) -> std::io::Result<(AppendLog, bool)> {
        match std::fs::metadata(path) {
            Ok(m) if m.len() >= len && len > 0 => {
                let f = OpenOptions::new().write(true).open(path)?;
                f.set_len(len)?;
                let mut file = BufWriter::new(f);
                file.seek(std::io::SeekFrom::Start(len))?;
                Ok((AppendLog { path: path.to_path_buf(), file, len }, true))
            }
            _ => Ok((AppendLog::create(path, header)?, false)),
        }
    }

    /// Appends `text` and a newline.
    pub fn line(&mut self, text: &str) -> std::io::Result<()> {
        self.file.write_all(text.as_bytes())?;
        self.file.write_all(b"\n")?;
        self.len += text.len() as u64 + 1;
        Ok(())
    }

    /// Writes the buffered lines and syncs the file (before a checkpoint records the
    /// length); returns the length in bytes.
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

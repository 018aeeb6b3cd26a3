//! A run's outputs committed as one set: `manifest.json`, written last, names every file the
//! run wrote into its output folder with its length and SHA-256; a reader trusts the folder's
//! files only as far as the manifest lists them with those bytes ([`verify`]).
//!
//! # Protocol
//! [`OutputSet::begin`] removes the folder's previous `manifest.json` (from then on the folder
//! reads as incomplete) and writes the hidden marker `.granresp-writing.json`, whose
//! modification time is the moment the job started. Every file is still written atomically
//! (temporary file, then rename: [`crate::io::atomic`]). [`OutputSet::commit`] lists every
//! file of the folder tree modified since that moment, plus, when asked, the files of the
//! previous manifest that are still byte-identical (a study that reuses finished results),
//! writes the manifest atomically, and removes the marker.
//!
//! A killed run leaves its marker: the run that continues it keeps the first one's start time,
//! so the files the killed run wrote before it died belong to the continued run's set, and a
//! file older than the job (another, earlier run's output that this job did not rewrite) does
//! not. A run that fails in the middle of writing its outputs leaves no manifest, whatever
//! mix of new and old files the folder holds.
//!
//! Hidden files (the lock, the marker, temporaries `.<name>.<random>.tmp`) are never listed.

use crate::io::atomic::write_atomic;
use crate::io::provenance::iso8601_utc;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// The manifest's file name inside an output folder.
pub const MANIFEST: &str = "manifest.json";

/// The hidden marker of a job that has begun writing a folder and not yet committed it.
pub const MARKER: &str = ".granresp-writing.json";

/// The format tag of a manifest.
const FORMAT: &str = "granresp-output-set/1";

/// One file of a committed set.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Entry {
    /// Path relative to the folder, `/`-separated.
    pub path: String,
    /// Length in bytes.
    pub bytes: u64,
    /// SHA-256 of the contents, lower-case hex (what `sha256sum` prints).
    pub sha256: String,
}

/// The committed set of one run's outputs (`manifest.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// `granresp-output-set/1`.
    pub format: String,
    /// The verb that wrote the set (`deposit`, `respond`, ...).
    pub verb: String,
    /// When the set was committed, UTC, ISO 8601.
    pub committed_utc: String,
    /// Every file of the set, sorted by path.
    pub files: Vec<Entry>,
}

/// What the marker of an unfinished job holds.
#[derive(Debug, Default, Serialize, Deserialize)]
struct Marker {
    /// The process that began the job.
    pid: u32,
    /// The previous manifest's files, for a job that carries reused results over.
    carried: Vec<Entry>,
}

/// Why a folder's files are not a complete committed set.
#[derive(Debug, thiserror::Error)]
pub enum SetError {
    /// No manifest: no run has committed the folder, or the last one did not finish.
    #[error("{}: no {MANIFEST}: {why}", .dir.display())]
    Uncommitted {
        /// The folder.
        dir: PathBuf,
        /// What the folder shows instead (an unfinished run's marker, or nothing).
        why: String,
    },
    /// The manifest cannot be parsed.
    #[error("{}: not a granresp manifest: {why}", .path.display())]
    Malformed {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
    /// A listed file is missing or differs from its listed bytes.
    #[error("{}: {why} (the folder no longer holds the set its {MANIFEST} lists)", .path.display())]
    Changed {
        /// The file.
        path: PathBuf,
        /// Missing, other length, other hash.
        why: String,
    },
    /// A file or the folder cannot be read or written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
}

fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> SetError + '_ {
    move |source| SetError::Io { path: path.to_path_buf(), source }
}

/// A job writing one output folder: begun before its first output, committed after its last.
#[derive(Debug)]
pub struct OutputSet {
    dir: PathBuf,
    /// The marker's modification time: files modified at or after it are this job's.
    since: SystemTime,
    carried: Vec<Entry>,
}

impl OutputSet {
    /// Begins (or, after a killed run, continues) the job writing `dir`. With `carry`, the
    /// files of the folder's previous manifest that are still byte-identical at commit stay
    /// in the set (a study that reuses its finished parts); without, the set is what this
    /// job writes.
    pub fn begin(dir: &Path, carry: bool) -> Result<OutputSet, SetError> {
        let marker = dir.join(MARKER);
        if let Some(m) = read_marker(&marker) {
            let since = std::fs::metadata(&marker).and_then(|md| md.modified()).map_err(io_at(&marker))?;
            return Ok(OutputSet { dir: dir.to_path_buf(), since, carried: m.carried });
        }
        let manifest = dir.join(MANIFEST);
        let carried = match (carry, read_manifest(dir)) {
            (true, Ok(m)) => m.files,
            _ => Vec::new(),
        };
        let m = Marker { pid: std::process::id(), carried };
        let text = serde_json::to_string(&m).expect("a marker serializes");
        // The marker first: from its rename on, the folder reads as being written.
        write_atomic(&marker, text.as_bytes()).map_err(io_at(&marker))?;
        match std::fs::remove_file(&manifest) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(SetError::Io { path: manifest, source: e }),
        }
        let since = std::fs::metadata(&marker).and_then(|md| md.modified()).map_err(io_at(&marker))?;
        Ok(OutputSet { dir: dir.to_path_buf(), since, carried: m.carried })
    }

    /// Commits the set written by `verb`: `manifest.json` (written atomically, last), then
    /// the marker removed.
    pub fn commit(self, verb: &str) -> Result<Manifest, SetError> {
        let mut files: BTreeMap<String, Entry> = BTreeMap::new();
        for old in self.carried {
            let p = self.dir.join(&old.path);
            if entry_of(&p, &old.path).is_ok_and(|now| now == old) {
                files.insert(old.path.clone(), old);
            }
        }
        for (rel, path) in tree(&self.dir)? {
            let modified = std::fs::metadata(&path).and_then(|m| m.modified()).map_err(io_at(&path))?;
            if modified >= self.since {
                files.insert(rel.clone(), entry_of(&path, &rel)?);
            }
        }
        let manifest = Manifest {
            format: FORMAT.to_string(),
            verb: verb.to_string(),
            committed_utc: iso8601_utc(SystemTime::now()),
            files: files.into_values().collect(),
        };
        let path = self.dir.join(MANIFEST);
        let text = serde_json::to_string_pretty(&manifest).expect("a manifest serializes") + "\n";
        write_atomic(&path, text.as_bytes()).map_err(io_at(&path))?;
        let marker = self.dir.join(MARKER);
        std::fs::remove_file(&marker).map_err(io_at(&marker))?;
        Ok(manifest)
    }
}

/// The marker of an unfinished job, if `path` holds one.
fn read_marker(path: &Path) -> Option<Marker> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// The manifest of `dir` as written (not checked against the files).
pub fn read_manifest(dir: &Path) -> Result<Manifest, SetError> {
    let path = dir.join(MANIFEST);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let why = match read_marker(&dir.join(MARKER)) {
                Some(m) => format!(
                    "a run (pid {}) began writing this folder and has not finished (still running, killed or failed)",
                    m.pid
                ),
                None => "no granresp run has committed this folder".to_string(),
            };
            return Err(SetError::Uncommitted { dir: dir.to_path_buf(), why });
        }
        Err(e) => return Err(SetError::Io { path, source: e }),
    };
    let m: Manifest =
        serde_json::from_str(&text).map_err(|e| SetError::Malformed { path: path.clone(), why: e.to_string() })?;
    if m.format != FORMAT {
        return Err(SetError::Malformed { path, why: format!("format {:?}, expected {FORMAT:?}", m.format) });
    }
    Ok(m)
}

/// The committed set of `dir`, checked: every listed file is there with its listed length
/// and SHA-256. The first difference is the error.
pub fn verify(dir: &Path) -> Result<Manifest, SetError> {
    let m = read_manifest(dir)?;
    for e in &m.files {
        let path = dir.join(&e.path);
        let now = match entry_of(&path, &e.path) {
            Ok(now) => now,
            Err(SetError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
                return Err(SetError::Changed { path, why: "listed but missing".into() });
            }
            Err(other) => return Err(other),
        };
        if now.bytes != e.bytes {
            return Err(SetError::Changed { path, why: format!("{} bytes, listed with {}", now.bytes, e.bytes) });
        }
        if now.sha256 != e.sha256 {
            return Err(SetError::Changed { path, why: "contents differ from the listed SHA-256".into() });
        }
    }
    Ok(m)
}

/// Length and SHA-256 of the file `path`, listed as `rel`.
fn entry_of(path: &Path, rel: &str) -> Result<Entry, SetError> {
    let mut f = std::fs::File::open(path).map_err(io_at(path))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = f.read(&mut buf).map_err(io_at(path))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        bytes += n as u64;
    }
    let sha256 = hasher.finalize().iter().map(|b| format!("{b:02x}")).collect();
    Ok(Entry { path: rel.to_string(), bytes, sha256 })
}

/// Every regular file under `dir` (not following links, hidden names skipped, the manifest
/// itself skipped), as (relative `/`-separated path, full path), sorted.
fn tree(dir: &Path) -> Result<Vec<(String, PathBuf)>, SetError> {
    let mut out = Vec::new();
    let mut todo = vec![(String::new(), dir.to_path_buf())];
    while let Some((prefix, d)) = todo.pop() {
        for item in std::fs::read_dir(&d).map_err(io_at(&d))? {
            let item = item.map_err(io_at(&d))?;
            let name = item.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') || (prefix.is_empty() && name == MANIFEST) {
                continue;
            }
            let rel = if prefix.is_empty() { name } else { format!("{prefix}/{name}") };
            let kind = item.file_type().map_err(io_at(&item.path()))?;
            if kind.is_dir() {
                todo.push((rel, item.path()));
            } else if kind.is_file() {
                out.push((rel, item.path()));
            }
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// Writes `text` to `dir/name` with a modification time `age` in the past.
    fn old_file(dir: &Path, name: &str, text: &str, age: Duration) {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let f = std::fs::File::options().write(true).open(&p).unwrap();
        f.set_modified(SystemTime::now() - age).unwrap();
    }

    #[test]
    fn the_set_is_what_the_job_wrote_not_an_older_runs_files() {
        let d = tempfile::tempdir().unwrap();
        old_file(d.path(), "stale.csv", "older run\n", Duration::from_secs(60));
        let set = OutputSet::begin(d.path(), false).unwrap();
        std::fs::create_dir(d.path().join("logs")).unwrap();
        std::fs::write(d.path().join("logs/point-1.csv"), "a\n").unwrap();
        std::fs::write(d.path().join("points.csv"), "b\n").unwrap();
        let m = set.commit("respond").unwrap();
        let names: Vec<&str> = m.files.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(names, ["logs/point-1.csv", "points.csv"]);
        // sha256("b\n"), as `printf 'b\n' | sha256sum` prints it.
        assert_eq!(m.files[1].sha256, "0263829989b6fd954f72baaf2fc64bc2e2f01d692d4de72986ea808f6e99813f");
        assert_eq!(m.files[1].bytes, 2);
        assert!(!d.path().join(MARKER).exists());
        assert_eq!(verify(d.path()).unwrap(), m);
    }

    #[test]
    fn a_job_that_never_commits_leaves_the_folder_uncommitted_and_its_continuation_keeps_its_files() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("a.csv"), "first\n").unwrap();
        OutputSet::begin(d.path(), false).unwrap().commit("deposit").unwrap();
        // A second job starts, writes one file and dies (the set is dropped uncommitted).
        let set = OutputSet::begin(d.path(), false).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        std::fs::write(d.path().join("b.csv"), "killed run\n").unwrap();
        drop(set);
        let e = verify(d.path()).unwrap_err().to_string();
        assert!(e.contains("no manifest.json") && e.contains("has not finished"), "{e}");
        // The continued job keeps the killed one's start: b.csv is part of its set.
        let set = OutputSet::begin(d.path(), false).unwrap();
        std::fs::write(d.path().join("c.csv"), "continued\n").unwrap();
        let m = set.commit("deposit").unwrap();
        let names: Vec<&str> = m.files.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(names, ["b.csv", "c.csv"]);
    }

    #[test]
    fn carried_files_stay_only_while_unchanged() {
        let d = tempfile::tempdir().unwrap();
        let first = OutputSet::begin(d.path(), false).unwrap();
        std::fs::write(d.path().join("kept.csv"), "reused\n").unwrap();
        std::fs::write(d.path().join("edited.csv"), "v1\n").unwrap();
        first.commit("sweep").unwrap();
        // Both files now date from before the next job.
        for n in ["kept.csv", "edited.csv"] {
            let f = std::fs::File::options().write(true).open(d.path().join(n)).unwrap();
            f.set_modified(SystemTime::now() - Duration::from_secs(30)).unwrap();
        }
        let set = OutputSet::begin(d.path(), true).unwrap();
        // Changed behind the job's back (and dated before it): neither carried nor the job's.
        old_file(d.path(), "edited.csv", "v2\n", Duration::from_secs(30));
        let m = set.commit("sweep").unwrap();
        let names: Vec<&str> = m.files.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(names, ["kept.csv"]);
    }

    #[test]
    fn verify_names_a_missing_or_altered_file() {
        let d = tempfile::tempdir().unwrap();
        let set = OutputSet::begin(d.path(), false).unwrap();
        std::fs::write(d.path().join("x.csv"), "12345\n").unwrap();
        std::fs::write(d.path().join("y.csv"), "abc\n").unwrap();
        set.commit("run").unwrap();
        std::fs::write(d.path().join("x.csv"), "12346\n").unwrap();
        let e = verify(d.path()).unwrap_err().to_string();
        assert!(e.contains("x.csv") && e.contains("SHA-256"), "{e}");
        std::fs::write(d.path().join("x.csv"), "12345\n").unwrap();
        std::fs::remove_file(d.path().join("y.csv")).unwrap();
        let e = verify(d.path()).unwrap_err().to_string();
        assert!(e.contains("y.csv") && e.contains("missing"), "{e}");
    }
}

//! Where a result came from: the build (version, git commit, compiler, target CPU features)
//! and the invocation (command line, start time, threads, host, the hashes of the input
//! files), recorded as the `provenance` object of every `summary.json` and `sweep.json`.
//!
//! The build facts are embedded by `build.rs`; the run-time ones are read here without
//! spawning any process.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// One input file of a command and its content hash.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// What the file is: `scene`, `grains`, `checkpoint` or `sweep`.
    pub role: String,
    /// The path as given.
    pub path: String,
    /// Lower-case hex SHA-256 of the bytes, or `unreadable: <reason>` when it cannot be read
    /// (the command then fails on its own with that file's name).
    pub sha256: String,
}

/// The provenance of one command's outputs; built once when the command starts.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// `CARGO_PKG_VERSION` of the build.
    pub granresp_version: String,
    /// The git commit the binary was built from, `unknown` outside a git checkout.
    pub git_commit: String,
    /// Whether tracked files differed from that commit at build time (absent when unknown).
    pub git_dirty: Option<bool>,
    /// `rustc -V` of the compiler that built the binary.
    pub rustc_version: String,
    /// The compiler flags of the build (e.g. `-C target-cpu=native`).
    pub rustflags: String,
    /// The target architecture (`x86_64`, ...).
    pub target_arch: String,
    /// The SIMD and bit-manipulation target features the binary was compiled for.
    pub target_features: Vec<String>,
    /// The program's arguments, the program name first.
    pub command_line: Vec<String>,
    /// When the command started, UTC, ISO 8601 to the second (`YYYY-MM-DDThh:mm:ssZ`).
    pub start_utc: String,
    /// The `--threads` the command was given.
    pub threads: usize,
    /// The host name of the machine that ran it.
    pub host: String,
    /// The input files, in the order the command names them.
    pub inputs: Vec<InputFile>,
}

impl Provenance {
    /// The provenance of a command started now with `threads` workers and no input files yet;
    /// the command line is this process's.
    pub fn start(threads: usize) -> Provenance {
        let dirty = match env!("GRANRESP_GIT_DIRTY") {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        };
        Provenance {
            granresp_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: env!("GRANRESP_GIT_COMMIT").to_string(),
            git_dirty: dirty,
            rustc_version: env!("GRANRESP_RUSTC_VERSION").to_string(),
            rustflags: env!("GRANRESP_RUSTFLAGS").to_string(),
            target_arch: std::env::consts::ARCH.to_string(),
            target_features: crate::cpu::built_features().iter().map(|f| f.to_string()).collect(),
            command_line: std::env::args_os().map(|a| a.to_string_lossy().into_owned()).collect(),
            start_utc: iso8601_utc(SystemTime::now()),
            threads,
            host: host_name(),
            inputs: Vec::new(),
        }
    }

    /// Adds the input file `path` in the role `role`, with its SHA-256.
    pub fn with_input(mut self, role: &str, path: &Path) -> Provenance {
        let sha256 = sha256_file(path).unwrap_or_else(|e| format!("unreadable: {e}"));
        self.inputs.push(InputFile { role: role.to_string(), path: path.display().to_string(), sha256 });
        self
    }
}

/// A document `body` (a struct) written with a `provenance` field added beside its own.
#[derive(Serialize)]
pub struct WithProvenance<'a, T: Serialize> {
    /// The document's own fields.
    #[serde(flatten)]
    pub body: &'a T,
    /// The build and the invocation that produced it.
    pub provenance: &'a Provenance,
}

/// The lower-case hex SHA-256 of a file's bytes; an error for what is not a regular file
/// (a device such as `/dev/zero` or a FIFO never ends: the reading of the input refuses it).
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let mut f = std::fs::File::open(path)?;
    if !f.metadata()?.is_file() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"));
    }
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The host name (from `/proc/sys/kernel/hostname`, else `$HOSTNAME`), `unknown` if neither.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".to_string())
}

/// `t` as UTC in ISO 8601 to the second, `YYYY-MM-DDThh:mm:ssZ` (times before 1970 clamp to
/// the epoch).
pub fn iso8601_utc(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// The proleptic Gregorian date `(year, month, day)` of `z` days after 1970-01-01
/// (H. Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn at(secs: u64) -> String {
        iso8601_utc(UNIX_EPOCH + Duration::from_secs(secs))
    }

    #[test]
    fn utc_dates_match_known_instants() {
        // Reference instants from `date -u -d @S` (GNU coreutils).
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_000_000_000), "2001-09-09T01:46:40Z");
        assert_eq!(at(1_709_251_199), "2024-02-29T23:59:59Z");
        assert_eq!(at(4_102_444_800), "2100-01-01T00:00:00Z");
    }

    #[test]
    fn sha256_of_known_bytes() {
        // FIPS 180-2 test vector for "abc".
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("abc");
        std::fs::write(&p, b"abc").unwrap();
        assert_eq!(sha256_file(&p).unwrap(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        let prov = Provenance::start(3).with_input("scene", &p).with_input("grains", &dir.path().join("none"));
        assert_eq!(prov.inputs[0].sha256, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        assert!(prov.inputs[1].sha256.starts_with("unreadable: "), "{}", prov.inputs[1].sha256);
        assert_eq!(prov.threads, 3);
    }
}

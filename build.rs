//! Embeds the build facts that `summary.json` records (see `src/io/provenance.rs`): the git
//! commit and dirty flag of the checkout, and the rustc version. Outside a git checkout (a
//! crates.io tarball) the commit is "unknown" and the dirty flag empty.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `git` in `dir` and returns its trimmed stdout, or None when it fails.
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git").arg("-C").arg(dir).args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    // The sources whose edits change the dirty flag (once a build script names any file,
    // cargo reruns it only when a named file changes).
    for p in ["build.rs", "Cargo.toml", "Cargo.lock", "src", "tests", "benches"] {
        if manifest.join(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
    // Only this crate's own checkout counts: a tarball unpacked inside another repository
    // must not report that repository's commit.
    let top = git(&manifest, &["rev-parse", "--show-toplevel"]).map(PathBuf::from);
    let own = match (&top, manifest.canonicalize()) {
        (Some(t), Ok(m)) => t.canonicalize().map(|t| t == m).unwrap_or(false),
        _ => false,
    };
    let (commit, dirty) = if own {
        let commit = git(&manifest, &["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
        // --no-optional-locks: do not refresh (rewrite) the index, which would rerun this script.
        let dirty = git(&manifest, &["--no-optional-locks", "status", "--porcelain", "--untracked-files=no"])
            .map(|s| if s.is_empty() { "false" } else { "true" }.to_string())
            .unwrap_or_default();
        // HEAD, the index and the checked-out branch's ref (a worktree keeps them apart).
        let mut watch = vec!["HEAD".to_string(), "index".to_string(), "packed-refs".to_string()];
        if let Some(r) = git(&manifest, &["symbolic-ref", "-q", "HEAD"]) {
            watch.push(r);
        }
        for w in watch {
            if let Some(p) = git(&manifest, &["rev-parse", "--git-path", &w]) {
                let p = if Path::new(&p).is_absolute() { PathBuf::from(p) } else { manifest.join(p) };
                if p.exists() {
                    println!("cargo:rerun-if-changed={}", p.display());
                }
            }
        }
        (commit, dirty)
    } else {
        ("unknown".to_string(), String::new())
    };
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let rustc_version = Command::new(rustc)
        .arg("-V")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    // The flags the crate is compiled with (e.g. -C target-cpu=native), one string.
    let rustflags = std::env::var("CARGO_ENCODED_RUSTFLAGS").unwrap_or_default().replace('\x1f', " ");
    println!("cargo:rerun-if-env-changed=CARGO_ENCODED_RUSTFLAGS");
    println!("cargo:rustc-env=GRANRESP_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=GRANRESP_GIT_DIRTY={dirty}");
    println!("cargo:rustc-env=GRANRESP_RUSTC_VERSION={rustc_version}");
    println!("cargo:rustc-env=GRANRESP_RUSTFLAGS={rustflags}");
}

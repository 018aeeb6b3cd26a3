//! Safe output folders: one run at a time per folder (a second is refused with the holder's
//! pid), a closed stdout neither panics nor stops the files being written, and a run's
//! outputs are committed as one set (`manifest.json`, written last, checked by `granresp
//! verify`).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granresp"))
}

fn check_complete_deposit(out: &Path) {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["criteria"]["all_hold"], true);
    assert!(std::fs::metadata(out.join("layer.ckpt")).unwrap().len() > 0);
    for e in std::fs::read_dir(out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp") && !name.contains(".lock"), "{name} left behind in {}", out.display());
    }
    let v = bin().args(["verify", out.to_str().unwrap()]).output().unwrap();
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
}

/// `sha256sum` of `path` (coreutils: a hash not computed by the code under test).
fn sha256sum(path: &Path) -> String {
    let o = Command::new("sha256sum").arg(path).output().expect("sha256sum runs");
    String::from_utf8_lossy(&o.stdout).split_whitespace().next().unwrap().to_string()
}

/// The manifest of `dir` as (path, bytes, sha256) rows.
fn manifest_rows(dir: &Path) -> Vec<(String, u64, String)> {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["path"].as_str().unwrap().to_string(),
                e["bytes"].as_u64().unwrap(),
                e["sha256"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

#[test]
fn a_deposit_commits_its_files_as_one_set_and_a_failure_midway_leaves_the_folder_uncommitted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("L");
    std::fs::create_dir(&out).unwrap();
    // A file of an older run that this one does not write: not part of its set.
    std::fs::write(out.join("notes-of-an-older-run.txt"), "x\n").unwrap();
    let f = std::fs::File::options().write(true).open(out.join("notes-of-an-older-run.txt")).unwrap();
    f.set_modified(std::time::SystemTime::now() - Duration::from_secs(3600)).unwrap();
    let out_s = out.to_str().unwrap();
    let first =
        bin().args(["deposit", "--preset", "paper-100", "--seed", "1", "--out", out_s, "--quiet"]).output().unwrap();
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let rows = manifest_rows(&out);
    let names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(names, ["contacts.csv", "grains.csv", "layer.ckpt", "log.csv", "summary.json"]);
    for (name, bytes, sha) in &rows {
        assert_eq!(*bytes, std::fs::metadata(out.join(name)).unwrap().len(), "{name}");
        assert_eq!(*sha, sha256sum(&out.join(name)), "{name}");
    }
    check_complete_deposit(&out);

    // A second run (seed 2) fails while writing its tables: contacts.csv cannot be replaced
    // (a non-empty folder of that name), after layer.ckpt and grains.csv were written.
    std::fs::remove_file(out.join("contacts.csv")).unwrap();
    std::fs::create_dir_all(out.join("contacts.csv/blocker")).unwrap();
    let second =
        bin().args(["deposit", "--preset", "paper-100", "--seed", "2", "--out", out_s, "--quiet"]).output().unwrap();
    assert_eq!(second.status.code(), Some(2), "{}", String::from_utf8_lossy(&second.stderr));
    assert!(!out.join("manifest.json").exists(), "a failed run must not leave the older run's manifest");
    let v = bin().args(["verify", out_s]).output().unwrap();
    let err = String::from_utf8_lossy(&v.stderr);
    assert_eq!(v.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("no manifest.json") && err.contains("has not finished"), "{err}");

    // The same run again, unblocked: a complete set of seed 2, the older notes still unlisted.
    std::fs::remove_dir_all(out.join("contacts.csv")).unwrap();
    let third =
        bin().args(["deposit", "--preset", "paper-100", "--seed", "2", "--out", out_s, "--quiet"]).output().unwrap();
    assert!(third.status.success(), "{}", String::from_utf8_lossy(&third.stderr));
    assert_eq!(manifest_rows(&out).len(), 5);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["seed"], 2);
    check_complete_deposit(&out);

    // A file changed after the commit is named.
    std::fs::write(out.join("grains.csv"), "tag,x\n").unwrap();
    let v = bin().args(["verify", out_s]).output().unwrap();
    let err = String::from_utf8_lossy(&v.stderr);
    assert_eq!(v.status.code(), Some(2), "{err}");
    assert!(err.contains("grains.csv") && err.contains("bytes"), "{err}");
}

#[test]
fn a_second_run_on_a_folder_in_use_is_refused_naming_the_holder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("L");
    let out_s = out.to_str().unwrap();
    let mut first = bin()
        .args(["deposit", "--preset", "paper-400", "--out", out_s, "--quiet"])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let lock = out.join(".granresp.lock");
    let t0 = Instant::now();
    while !std::fs::read_to_string(&lock).map(|s| s.ends_with('\n')).unwrap_or(false) {
        assert!(t0.elapsed() < Duration::from_secs(60), "the first run never locked its folder");
        assert!(first.try_wait().unwrap().is_none(), "the first run ended before the check");
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = bin().args(["deposit", "--preset", "paper-100", "--out", out_s, "--quiet"]).output().unwrap();
    let still_running = first.try_wait().unwrap().is_none();
    let err = String::from_utf8_lossy(&second.stderr).to_string();
    assert!(first.wait().unwrap().success());
    assert!(still_running, "the first run ended during the check; use a longer first run");
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(&format!("pid {}", first.id())) && err.contains("another granresp run"), "{err}");
    // The refused run touched nothing: the folder holds the first run's paper-400 layer.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["n_grains"], 400);
    check_complete_deposit(&out);
    // Once the holder is gone the folder is free again.
    let again = bin().args(["deposit", "--preset", "paper-100", "--out", out_s, "--quiet"]).output().unwrap();
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
}

#[test]
fn a_closed_stdout_does_not_stop_or_crash_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("L");
    // stdout is a pipe whose reading end is closed at once, as in `granresp deposit ... | true`.
    let mut child = bin()
        .args(["deposit", "--preset", "paper-100", "--out", out.to_str().unwrap(), "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    assert!(!err.contains("panicked"), "{err}");
    check_complete_deposit(&out);
}

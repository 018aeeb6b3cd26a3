//! Safe output folders: one run at a time per folder (a second is refused with the holder's
//! pid), and a closed stdout neither panics nor stops the files being written.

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

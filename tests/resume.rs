//! Kill and resume: a `deposit`, a `respond` (also inside a point's run) and a plain `run`
//! killed with SIGKILL at seeded random moments and resumed until done write the same bytes
//! as uninterrupted runs; SIGINT stops a run at a
//! test boundary with exit 130 and one line naming the resume command; damaged partial
//! checkpoints and finished layers are refused with one line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granresp"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

/// A fresh directory under the system temp dir, removed with everything in it when the
/// returned guard is dropped (at the end of the test, passed or failed).
fn tmp(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("granresp-resume-{name}-")).tempdir().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Delays in seconds from a fixed-seed LCG, uniform in `[lo, hi)`.
fn delays(seed: u64, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

/// Starts `args`, kills it with SIGKILL after `delay` seconds (if still running); true when
/// it had already finished successfully.
fn kill_after(args: &[String], delay: f64) -> bool {
    let mut child = bin().args(args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("spawn");
    let deadline = std::time::Instant::now() + Duration::from_secs_f64(delay);
    while std::time::Instant::now() < deadline {
        if let Some(status) = child.try_wait().unwrap() {
            return status.success();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    false
}

/// Starts `args` and kills it with SIGKILL `delay` seconds after it has written the partial
/// checkpoint `partial` (so every kill lands after some state was saved, however fast the
/// machine); true when it finished successfully first.
fn kill_after_checkpoint(args: &[String], partial: &Path, delay: f64) -> bool {
    let start = std::time::SystemTime::now();
    let mut child = bin().args(args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("spawn");
    let written = || std::fs::metadata(partial).and_then(|m| m.modified()).is_ok_and(|t| t >= start);
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    while !written() {
        if let Some(status) = child.try_wait().unwrap() {
            return status.success();
        }
        assert!(std::time::Instant::now() < deadline, "no partial checkpoint after 120 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_secs_f64(delay));
    if let Some(status) = child.try_wait().unwrap() {
        return status.success();
    }
    child.kill().unwrap();
    child.wait().unwrap();
    false
}

fn same(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let x = std::fs::read(a.join(f)).unwrap_or_else(|e| panic!("{}: {e}", a.join(f).display()));
        let y = std::fs::read(b.join(f)).unwrap_or_else(|e| panic!("{}: {e}", b.join(f).display()));
        assert!(x == y, "{f} differs between {} and {}", a.display(), b.display());
    }
}

fn one_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(err.trim_end().lines().count(), 1, "one stderr line expected, got: {err}");
    err
}

const DEPOSIT_FILES: [&str; 4] = ["layer.ckpt", "grains.csv", "contacts.csv", "log.csv"];

#[test]
fn killed_deposition_resumes_bit_identically() {
    let dir = tmp("deposit");
    let d = dir.path().to_path_buf();
    let reference = d.join("reference");
    let out = run(&["deposit", "--preset", "paper-400", "--seed", "1", "--out", s(&reference), "--quiet"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!reference.join("partial.ckpt").exists(), "a finished run removes its partial checkpoint");

    let k = d.join("killed");
    let fresh: Vec<String> = ["deposit", "--preset", "paper-400", "--seed", "1", "--checkpoint-every", "0.05"]
        .iter()
        .map(|a| a.to_string())
        .chain(["--out".into(), s(&k).into(), "--quiet".into()])
        .collect();
    let partial = k.join("partial.ckpt");
    let resume: Vec<String> =
        ["deposit", "--resume", s(&partial), "--out", s(&k), "--quiet", "--checkpoint-every", "0.05"]
            .iter()
            .map(|a| a.to_string())
            .collect();
    // Kills inside the run, each at a seeded moment after the run's latest checkpoint. The
    // whole deposition takes a few tenths of a second, so a run may end before its first kill;
    // it is then started again from scratch with the kills four times sooner.
    let mut kills = 0;
    for sooner in [1.0, 0.25, 0.0625] {
        for delay in delays(11, 3, 0.0, 0.15 * sooner) {
            let args = if partial.exists() { &resume } else { &fresh };
            if kill_after_checkpoint(args, &partial, delay) && !partial.exists() {
                break;
            }
            kills += 1;
        }
        if kills > 0 {
            break;
        }
        std::fs::remove_dir_all(&k).unwrap();
    }
    assert!(kills > 0);
    loop {
        let args = if partial.exists() { &resume } else { &fresh };
        let out = bin().args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        if !partial.exists() {
            break;
        }
    }
    same(&reference, &k, &DEPOSIT_FILES);
    assert!(!partial.exists());

    // A step budget given on the command line is this invocation's only.
    let m = d.join("max-steps");
    let out =
        run(&["deposit", "--preset", "paper-400", "--seed", "1", "--out", s(&m), "--max-steps", "10000", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let err = one_line(&out);
    assert!(err.contains("granresp deposit --resume"), "{err}");
    let mp = m.join("partial.ckpt");
    let out = run(&["deposit", "--resume", s(&mp), "--out", s(&m), "--quiet"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    same(&reference, &m, &DEPOSIT_FILES);

    // A finished layer is not resumed.
    let again = d.join("again");
    let out = run(&["deposit", "--resume", s(&reference.join("layer.ckpt")), "--out", s(&again), "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(one_line(&out).contains("finished layer"));
    assert!(!again.join("layer.ckpt").exists());
}

/// A deposition that settles at up to 4 dt (`equilibrium.settle_time_step_factor = 4`, the default)
/// stopped by its step budget inside the settling stage resumes from its checkpoint at the
/// settling step and ends with the files of a run that was not stopped; its simulated time
/// counts both steps. paper-400 seed 1 settles at 4 dt from step 12,000 and is stopped at
/// 15,000; the disordered frictionless crystal, whose contact network allows only 2.25 dt,
/// settles at that step from step 1,000 and is stopped at 2,000 (its checkpoint holds a
/// step that is not the scene's factor).
#[test]
fn a_deposition_stopped_while_settling_resumes_bit_identically() {
    for (preset, stop) in [("paper-400", "15000"), ("crystal-100-disordered-frictionless", "2000")] {
        let dir = tmp(&format!("settle-{preset}"));
        let d = dir.path().to_path_buf();
        let scene = d.join("settle.toml");
        let text = String::from_utf8(run(&["scene", "--preset", preset]).stdout).unwrap();
        assert!(text.contains("settle_time_step_factor = 4.0 "), "the default settles at up to 4 dt");
        std::fs::write(&scene, text).unwrap();
        let (whole, stopped) = (d.join("whole"), d.join("stopped"));
        let out = run(&["deposit", "--scene", s(&scene), "--seed", "1", "--out", s(&whole), "--quiet"]);
        assert!(out.status.success(), "{preset}: {}", String::from_utf8_lossy(&out.stderr));
        let out = run(&[
            "deposit",
            "--scene",
            s(&scene),
            "--seed",
            "1",
            "--out",
            s(&stopped),
            "--max-steps",
            stop,
            "--quiet",
        ]);
        assert_eq!(out.status.code(), Some(2), "{preset}: {}", String::from_utf8_lossy(&out.stderr));
        let partial = stopped.join("partial.ckpt");
        let out = run(&["deposit", "--resume", s(&partial), "--out", s(&stopped), "--quiet"]);
        assert!(out.status.success(), "{preset}: {}", String::from_utf8_lossy(&out.stderr));
        same(&whole, &stopped, &DEPOSIT_FILES);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(whole.join("summary.json")).unwrap()).unwrap();
        let (steps, dt, time) = (
            summary["total_steps"].as_f64().unwrap(),
            summary["dt"].as_f64().unwrap(),
            summary["simulated_time"].as_f64().unwrap(),
        );
        assert!((summary["settle_dt"].as_f64().unwrap() / dt - 4.0).abs() < 1e-12, "{summary}");
        assert!(time > 1.5 * steps * dt && time < 4.0 * steps * dt, "{preset}: time {time}, steps x dt {}", steps * dt);
    }
}

/// A sheared or compressed deposition killed inside its preparation stage (the shear, the
/// compression, which save no partial checkpoint) starts again from step 0 when rerun;
/// killed in its final relaxation, it resumes from the partial checkpoint (the compressed
/// layer's carries its narrower box); either way it ends with the uninterrupted run's bytes.
#[test]
fn killed_deposition_restarts_its_preparation_stage_and_resumes_its_relaxation() {
    // paper-400: paper-100's final relaxation (~0.05 s) may end before its first checkpoint.
    for preset in ["paper-400-sheared", "paper-400-compressed"] {
        let dir = tmp(preset);
        let d = dir.path().to_path_buf();
        let reference = d.join("reference");
        let base = ["deposit", "--preset", preset, "--seed", "1", "--quiet"];
        let mut args: Vec<String> = base.iter().map(|a| a.to_string()).collect();
        args.extend(["--out".into(), s(&reference).into()]);
        let out = bin().args(&args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

        let k = d.join("killed");
        let partial = k.join("partial.ckpt");
        let mut fresh: Vec<String> = base.iter().map(|a| a.to_string()).collect();
        fresh.extend(["--out".into(), s(&k).into(), "--checkpoint-every".into(), "0.05".into()]);
        // The shear and the compression take about a second: this kill lands in them.
        assert!(!kill_after(&fresh, 0.5), "{preset}: the deposition finished within 0.5 s");
        assert!(!partial.exists(), "{preset}: the preparation stage writes no partial checkpoint");
        // Rerun from the start, killed in the final relaxation after a checkpoint, then resumed.
        let resume: Vec<String> =
            ["deposit", "--resume", s(&partial), "--out", s(&k), "--quiet"].iter().map(|a| a.to_string()).collect();
        assert!(!kill_after_checkpoint(&fresh, &partial, 0.0), "{preset}: finished before its first checkpoint");
        let out = bin().args(&resume).output().unwrap();
        assert!(out.status.success(), "{preset}: {}", String::from_utf8_lossy(&out.stderr));
        same(&reference, &k, &DEPOSIT_FILES);
        assert!(!partial.exists());
    }
}

#[test]
fn sigint_stops_at_a_test_boundary_and_resumes() {
    let dir = tmp("sigint");
    let d = dir.path().to_path_buf();
    let reference = d.join("reference");
    // paper-1600: its deposition takes seconds, so the signal at 0.4 s lands inside it.
    let out = run(&["deposit", "--preset", "paper-1600", "--seed", "1", "--out", s(&reference), "--quiet"]);
    assert!(out.status.success());
    let k = d.join("interrupted");
    let child = bin()
        .args(["deposit", "--preset", "paper-1600", "--seed", "1", "--out", s(&k), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(400));
    let sent = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let err = one_line(&out);
    let cmd = err.trim_end().split("resume with: ").nth(1).unwrap_or_else(|| panic!("no resume command in: {err}"));
    let words: Vec<&str> = cmd.split(' ').collect();
    assert_eq!(words[0], "granresp");
    assert!(k.join("partial.ckpt").exists());
    let out = run(&words[1..]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    same(&reference, &k, &DEPOSIT_FILES);
}

#[test]
fn damaged_partial_checkpoints_are_refused() {
    let dir = tmp("damaged");
    let d = dir.path().to_path_buf();
    let out =
        run(&["deposit", "--preset", "paper-100", "--seed", "2", "--out", s(&d), "--max-steps", "3000", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let bytes = std::fs::read(d.join("partial.ckpt")).unwrap();
    let cases = [
        ("truncated.ckpt", bytes[..bytes.len() - 100].to_vec(), "truncated"),
        (
            "corrupted.ckpt",
            {
                let mut b = bytes.clone();
                let k = b.len() / 2;
                b[k] ^= 0x40;
                b
            },
            "corrupted",
        ),
        ("foreign.ckpt", b"step,time\n1,2\n".to_vec(), "not a granresp checkpoint"),
    ];
    for (name, b, what) in cases {
        let p = d.join(name);
        std::fs::write(&p, b).unwrap();
        let o = d.join(format!("out-{name}"));
        let out = run(&["deposit", "--resume", s(&p), "--out", s(&o), "--quiet"]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = one_line(&out);
        assert!(err.contains(what) && err.contains(name), "{name}: {err}");
        assert!(!o.exists(), "a refused resume writes nothing");
    }
}

#[test]
fn killed_respond_resumes_bit_identically() {
    let dir = tmp("respond");
    let d = dir.path().to_path_buf();
    let layer = d.join("layer");
    let out = run(&["deposit", "--preset", "paper-100", "--seed", "1", "--out", s(&layer), "--quiet"]);
    assert!(out.status.success());
    let ckpt = layer.join("layer.ckpt");
    // MD to rest on 1 thread: 11 points in about 2.4 s, long enough to be killed inside.
    let args = |out: &Path, threads: &str| -> Vec<String> {
        let a = ["respond", "--layer", s(&ckpt), "--md-to-rest", "--spacing", "2", "--no-figures", "--quiet"];
        a.iter()
            .map(|x| x.to_string())
            .chain(["--threads".into(), threads.into(), "--checkpoint-every".into(), "0.2".into()])
            .chain(["--out".into(), s(out).into()])
            .collect()
    };
    let reference = d.join("reference");
    let out = bin().args(args(&reference, "1")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!reference.join("partial").exists());

    let k = d.join("killed");
    let a = args(&k, "2");
    // A kill inside a point's run, after it saved itself part way: the point continues from
    // that state (its saved run is there when the study resumes).
    let paused = k.join("partial/point-0.partial.ckpt");
    let fine: Vec<String> = a.iter().map(|x| if x == "0.2" { "0.02".to_string() } else { x.clone() }).collect();
    if !kill_after_checkpoint(&fine, &paused, 0.0) {
        assert!(paused.exists() || k.join("partial/point-0.ckpt").exists());
    }
    for delay in delays(5, 3, 0.3, 1.2) {
        if kill_after(&a, delay) {
            break;
        }
    }
    // SIGINT: exit 130 and one line naming the command, which is the same command.
    let child = bin().args(&a).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let out = child.wait_with_output().unwrap();
    if out.status.code() == Some(130) {
        let err = one_line(&out);
        assert!(err.contains("resume with: granresp respond --layer"), "{err}");
    } else {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    loop {
        let out = bin().args(&a).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        if !k.join("partial").exists() {
            break;
        }
    }
    same(&reference, &k, &["points.csv", "ensemble.csv", "logs/reference-0.log.csv", "logs/point-0.log.csv"]);
}

/// A settling gas of 320 frictional disks above a fixed bottom row (24 grains), seeded.
fn settling_gas(dir: &Path) -> (PathBuf, PathBuf) {
    let mut rows = vec!["id,x,y,r,vx,vy,omega,fixed".to_string()];
    for i in 0..24 {
        rows.push(format!("{i},{},0.5,0.5,0,0,0,1", i as f64 + 0.5));
    }
    let u = delays(11, 3 * 320, 0.0, 1.0);
    for k in 0..320 {
        let (i, j) = (k % 20, k / 20);
        let (r, vx, vy) = (0.4 + 0.1 * u[3 * k], 2.0 * u[3 * k + 1] - 1.0, 2.0 * u[3 * k + 2] - 1.0);
        rows.push(format!("{},{},{},{r},{vx},{vy},0,0", 24 + k, 0.6 + 1.2 * i as f64, 2.0 + 1.2 * j as f64));
    }
    let grains = dir.join("gas.csv");
    std::fs::write(&grains, rows.join("\n") + "\n").unwrap();
    let scene = dir.join("gas.toml");
    std::fs::write(&scene, "version = 1\n[layer]\nwidth = 24.0\n").unwrap();
    (scene, grains)
}

#[test]
fn killed_plain_run_resumes_bit_identically() {
    let dir = tmp("run");
    let d = dir.path().to_path_buf();
    let (scene, grains) = settling_gas(&d);
    let args = |out: &Path| -> Vec<String> {
        let a = ["run", "--scene", s(&scene), "--grains", s(&grains), "--steps", "60000", "--quiet"];
        a.iter()
            .map(|x| x.to_string())
            .chain(["--checkpoint-every".into(), "0.1".into(), "--out".into(), s(out).into()])
            .collect()
    };
    let reference = d.join("reference");
    let out = bin().args(args(&reference)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!reference.join("partial.ckpt").exists());

    let k = d.join("killed");
    let partial = k.join("partial.ckpt");
    let resume: Vec<String> = ["run", "--resume", s(&partial), "--checkpoint-every", "0.1", "--quiet", "--out", s(&k)]
        .map(String::from)
        .to_vec();
    let delays = delays(13, 3, 0.0, 0.15);
    let (first, later) = (delays[0], &delays[1..]);
    assert!(!kill_after_checkpoint(&args(&k), &partial, first), "the run finished before its first kill");
    // SIGINT, while a partial checkpoint is there to resume from: exit 130 and one line naming
    // the command that continues the run (or success, had it finished meanwhile).
    let child = bin().args(&resume).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(150));
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let out = child.wait_with_output().unwrap();
    if out.status.code() == Some(130) {
        let err = one_line(&out);
        assert!(err.contains(&format!("resume with: granresp run --resume {}", s(&partial))), "{err}");
    } else {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    // More kills of the resumed run, until one finds it finished.
    for &delay in later {
        if !partial.exists() || kill_after_checkpoint(&resume, &partial, delay) {
            break;
        }
    }
    while partial.exists() {
        let out = bin().args(&resume).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    same(&reference, &k, &["final.csv", "energy.csv", "log.csv"]);
}

//! `granresp study`: a 2 x 2 grid on paper-100 layers plans stable task ids, runs, survives a
//! `kill -9` (the rerun ends with the same task files as an uninterrupted run on another
//! thread count), merges one row per combination; a task that fails is reported with its
//! reason while the others finish; SIGTERM inside a task saves it (partial, not failed) and the
//! next run continues it to the same bytes; malformed study files are refused naming the key.

mod common;

use common::granresp;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

const STUDY: &str = "version = 1\npreset = \"paper-100\"\nsizes = [100]\nrealizations = [1]\n\
[response]\ndepths = [0.5, 1.0]\nspacing = 4.0\n\
[grid]\n\"contact.mu\" = [0.3, 0.5]\n\"response.f0\" = [2.0, 5.0]\n";

fn write_study(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const IDS: [&str; 4] =
    ["t0000-mu0.3-f02-N100-s1", "t0001-mu0.3-f05-N100-s1", "t0002-mu0.5-f02-N100-s1", "t0003-mu0.5-f05-N100-s1"];

#[test]
fn a_grid_plans_runs_survives_kill_9_and_merges() {
    let dir = tempfile::tempdir().unwrap();
    let s = write_study(dir.path(), "s.toml", STUDY);
    let s = s.to_str().unwrap();
    let out = dir.path().join("O");
    let o = out.to_str().unwrap();

    // Plan: the product in order, the last key fastest; the same ids when re-read.
    let plan = ok(&granresp(&["study", "plan", s, "--out", o]));
    let lines: Vec<&str> = plan.lines().take(4).collect();
    for (line, id) in lines.iter().zip(IDS) {
        assert!(line.contains(id), "{line} lacks {id}");
    }
    assert!(lines[1].contains("contact.mu=0.3 response.f0=5"), "{}", lines[1]);
    assert!(lines[2].contains("contact.mu=0.5 response.f0=2"), "{}", lines[2]);
    assert_eq!(plan, ok(&granresp(&["study", "plan", s, "--out", o])));
    let pj: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(pj["tasks"][3]["id"], IDS[3]);
    assert_eq!(pj["tasks"][3]["params"]["contact.mu"], 0.5);
    assert_eq!(pj["tasks"][3]["params"]["response.f0"], 5.0);

    // Run, killed after a second, then run again to the end.
    let mut child = Command::new(env!("CARGO_BIN_EXE_granresp"))
        .args(["study", "run", s, "--out", o, "--threads", "2", "--quiet"])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed as soon as the first task is done (so the kill falls inside the study however
    // fast the machine).
    let first_done = || {
        std::fs::read_dir(out.join("tasks"))
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| std::fs::read_to_string(e.path().join("task.json")).is_ok_and(|t| t.contains("\"done\"")))
    };
    let t0 = std::time::Instant::now();
    while !first_done() && child.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < Duration::from_secs(120), "no task done after 120 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    child.wait().unwrap();
    let status = ok(&granresp(&["study", "status", s, "--out", o]));
    assert!(!status.contains("4 done"), "the kill came after the end, nothing tested: {status}");
    ok(&granresp(&["study", "run", s, "--out", o, "--quiet"]));
    let status = ok(&granresp(&["study", "status", s, "--out", o]));
    assert!(status.contains("4 tasks: 4 done, 0 partial, 0 missing, 0 failed"), "{status}");
    // A second run does nothing.
    assert!(ok(&granresp(&["study", "run", s, "--out", o, "--quiet"])).contains("0 ran, 4 already done"));

    // The same study uninterrupted on one thread: the same task files, byte for byte.
    let clean = dir.path().join("clean");
    ok(&granresp(&["study", "run", s, "--out", clean.to_str().unwrap(), "--threads", "1", "--quiet"]));
    for id in IDS {
        for f in ["layer.ckpt", "points.csv", "ensemble.csv"] {
            let a = std::fs::read(out.join("tasks").join(id).join(f)).unwrap();
            let b = std::fs::read(clean.join("tasks").join(id).join(f)).unwrap();
            assert!(a == b, "{id}/{f} differs after kill and resume");
        }
    }

    // Merge: one row per combination (one size), every grid key a column.
    ok(&granresp(&["study", "merge", s, "--out", o]));
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 5, "{csv}");
    let col = |name: &str| rows[0].iter().position(|c| *c == name).unwrap_or_else(|| panic!("no column {name}"));
    let (mu, f0, n, peak, fwhm) =
        (col("contact.mu"), col("response.f0"), col("n_grains"), col("peak"), col("fwhm_over_h"));
    let combos: Vec<(&str, &str)> = rows[1..].iter().map(|r| (r[mu], r[f0])).collect();
    assert_eq!(combos, [("0.3", "2.0"), ("0.3", "5.0"), ("0.5", "2.0"), ("0.5", "5.0")]);
    // One realization per row: the merged peak is the task's own, as its summary.json says
    // (the averages are made again from points.csv).
    for (r, id) in rows[1..].iter().zip(IDS) {
        assert_eq!(r[n], "100");
        let sj: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("tasks").join(id).join("summary.json")).unwrap())
                .unwrap();
        let want = sj["bottom_peak"]["peak"].as_f64().unwrap();
        assert_eq!(r[peak].parse::<f64>().unwrap(), want, "{id}");
        assert_eq!(r[fwhm].parse::<f64>().unwrap(), sj["bottom_peak"]["fwhm_over_h"].as_f64().unwrap(), "{id}");
    }
    assert!(out.join("figures/collapse-mu0.3-f02.svg").exists());
    assert!(out.join("figures/collapse-mu0.5-f05.png").exists());

    // The SLURM scripts: one array element per task.
    ok(&granresp(&["study", "slurm", s, "--out", o, "--partition", "debug"]));
    let sb = std::fs::read_to_string(out.join("study.sbatch")).unwrap();
    assert!(sb.contains("#SBATCH --array=0-3\n") && sb.contains("--task \"$SLURM_ARRAY_TASK_ID\""), "{sb}");
    assert!(sb.contains("#SBATCH --time=5\n"), "measured tasks of a few seconds give the 5 min floor: {sb}");
    assert!(sb.contains("#SBATCH --partition=debug\n"), "{sb}");
    let submit = std::fs::read_to_string(out.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterany:\"$array\""), "{submit}");
    assert!(sb.contains("#SBATCH --requeue\n") && sb.contains("--checkpoint-every 300"), "{sb}");
}

#[test]
fn sigterm_inside_a_task_saves_it_and_the_next_run_continues_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = "version = 1\npreset = \"paper-400\"\nsizes = [400]\nrealizations = [1]\n\
                [response]\ndepths = [1.0]\nspacing = 20.0\n";
    let s = write_study(dir.path(), "s.toml", text);
    let s = s.to_str().unwrap();
    let out = dir.path().join("O");
    let o = out.to_str().unwrap();
    let task = out.join("tasks/t0000-N400-s1");
    // A checkpoint every 20 ms: the deposition takes a few tenths of a second here.
    let args = ["study", "run", s, "--out", o, "--checkpoint-every", "0.02", "--quiet"];
    // SIGTERM once the deposition has saved itself (as SLURM does at a time limit or requeue).
    // A run that ends before its first checkpoint (a fast host) is started again from scratch.
    let child = (0..5)
        .find_map(|_| {
            let _ = std::fs::remove_dir_all(&out);
            let mut child = Command::new(env!("CARGO_BIN_EXE_granresp"))
                .args(args)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            let t0 = std::time::Instant::now();
            while !task.join("partial.ckpt").exists() {
                if child.try_wait().unwrap().is_some() {
                    return None;
                }
                assert!(t0.elapsed() < Duration::from_secs(120), "no partial checkpoint after 120 s");
                std::thread::sleep(Duration::from_millis(1));
            }
            Some(child)
        })
        .expect("five runs ended before their first partial checkpoint");
    Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    let stopped = child.wait_with_output().unwrap();
    assert_eq!(stopped.status.code(), Some(130), "{}", String::from_utf8_lossy(&stopped.stderr));
    let err = String::from_utf8_lossy(&stopped.stderr);
    assert!(err.contains("interrupted; state saved in") && err.trim_end().lines().count() == 1, "{err}");
    let status = ok(&granresp(&["study", "status", s, "--out", o]));
    assert!(status.contains("1 tasks: 0 done, 1 partial, 0 missing, 0 failed"), "stopped, not failed: {status}");
    let again = granresp(&args);
    ok(&again);
    assert!(String::from_utf8_lossy(&again.stderr).contains("continuing the deposition at step"));
    assert!(!task.join("partial.ckpt").exists() && !task.join("partial").exists());
    let clean = dir.path().join("clean");
    ok(&granresp(&["study", "run", s, "--out", clean.to_str().unwrap(), "--quiet"]));
    for f in ["layer.ckpt", "log.csv", "points.csv", "ensemble.csv"] {
        let a = std::fs::read(task.join(f)).unwrap();
        let b = std::fs::read(clean.join("tasks/t0000-N400-s1").join(f)).unwrap();
        assert!(a == b, "{f} differs after SIGTERM and resume");
    }
}

#[test]
fn a_failing_task_is_reported_and_the_others_finish() {
    let dir = tempfile::tempdir().unwrap();
    let text = "version = 1\npreset = \"paper-100\"\nsizes = [100]\nrealizations = [1]\n\
        [response]\ndepths = [1.0]\nspacing = 12.0\n[grid]\n\"numerics.dt\" = [0.0, 1.0]\n";
    let s = write_study(dir.path(), "s.toml", text);
    let s = s.to_str().unwrap();
    let o = dir.path().join("O");
    let o = o.to_str().unwrap();
    let run = granresp(&["study", "run", s, "--out", o, "--quiet"]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("1 task(s) failed: t0001-dt1-N100-s1 (numerics.dt:"), "{err}");
    let status = ok(&granresp(&["study", "status", s, "--out", o]));
    assert!(status.contains("t0000-dt0-N100-s1 done"), "{status}");
    assert!(status.contains("t0001-dt1-N100-s1 failed: numerics.dt:"), "{status}");
    assert!(status.contains("2 tasks: 1 done, 0 partial, 0 missing, 1 failed"), "{status}");
    // The merge keeps the failed combination's row, empty.
    ok(&granresp(&["study", "merge", s, "--out", o]));
    let csv = std::fs::read_to_string(dir.path().join("O/results.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("numerics.dt,n_grains,realizations,missing,"), "{csv}");
    assert!(rows[1].starts_with("0.0,100,1,0,"), "{csv}");
    assert!(rows[2].starts_with("1.0,100,0,1,0,NaN"), "{csv}");
}

#[test]
fn malformed_study_files_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let base = "version = 1\npreset = \"paper-100\"\nsizes = [100]\nrealizations = [1]\n";
    for (name, text, key) in [
        ("unknown.toml", format!("{base}colour = 1\n"), "colour"),
        (
            "zip.toml",
            format!("{base}[zip]\n\"contact.mu\" = [0.1, 0.2]\n\"grains.r_max\" = [0.6]\n"),
            "zip.grains.r_max",
        ),
        ("dotted.toml", format!("{base}[grid]\n\"contact.muu\" = [0.1]\n"), "grid.contact.muu"),
        ("type.toml", format!("{base}[grid]\n\"contact.mu\" = [\"high\"]\n"), "grid.contact.mu"),
        ("size.toml", "version = 1\npreset = \"paper-100\"\nsizes = [99]\nrealizations = [1]\n".into(), "sizes"),
    ] {
        let s = write_study(dir.path(), name, &text);
        let o = granresp(&["study", "plan", s.to_str().unwrap(), "--out", dir.path().join("O").to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(&format!("{name}: {key}: ")), "{name}: {err}");
    }
    let s = write_study(dir.path(), "d.toml", &format!("{base}[grid]\n\"contact.muu\" = [0.1]\n"));
    let o = granresp(&["study", "plan", s.to_str().unwrap(), "--out", "x"]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("known keys in [contact]: gt, kn, kt, limit_damping, mu, zeta")
    );
}

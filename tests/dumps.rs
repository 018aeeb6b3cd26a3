//! Visualisation dumps (`--dump-every`, `--dump`): they change no other output's bytes, and
//! the files are read back by VTK's and OVITO's own Python readers equal to the run's tables
//! (`tools/dumps/check.py`, in the virtual environment `.ci/run` makes). Without that
//! environment the reader half is skipped with a message, except under CI, where it fails.

mod common;

use common::granresp;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The Python with `vtk` and `ovito`: `$GRANRESP_PYTHON`, else `.ci/run`'s venv in
/// `$HOME/.cache/granresp/venv`. None (with the reason printed) where absent outside CI.
fn readers_python() -> Option<PathBuf> {
    let py = std::env::var_os("GRANRESP_PYTHON").map(PathBuf::from).unwrap_or_else(|| {
        let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_default();
        home.join(".cache/granresp/venv/bin/python")
    });
    let works = Command::new(&py).args(["-c", "import vtk, ovito"]).output().is_ok_and(|o| o.status.success());
    if works {
        return Some(py);
    }
    let why = format!(
        "{}: no Python with the vtk and ovito modules (.ci/run makes it; or set GRANRESP_PYTHON)",
        py.display()
    );
    assert!(std::env::var_os("CI").is_none(), "{why}: CI must run the readers");
    eprintln!("SKIPPED the VTK/OVITO read-back: {why}");
    None
}

fn ok(out: &std::process::Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `tools/dumps/check.py KIND DIR` with the readers' Python.
fn read_back(py: &Path, kind: &str, dir: &Path) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/dumps/check.py");
    let out = Command::new(py).arg(script).arg(kind).arg(dir).output().expect("python runs");
    print!("{}", String::from_utf8_lossy(&out.stdout));
    ok(&out, &format!("check.py {kind} {}", dir.display()));
}

fn same_bytes(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs with dumps on");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn dumps_change_no_output_and_read_back_equal_to_the_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let (plain, dumped) = (tmp.path().join("plain"), tmp.path().join("dumped"));
    let deposit = |out: &Path, extra: &[&str]| {
        let mut args = vec!["deposit", "--preset", "paper-100", "--seed", "2", "--quiet", "--out", s(out)];
        args.extend_from_slice(extra);
        ok(&granresp(&args), "deposit");
    };
    deposit(&plain, &[]);
    deposit(&dumped, &["--dump-every", "2000"]);
    same_bytes(&plain, &dumped, &["layer.ckpt", "grains.csv", "contacts.csv", "log.csv"]);
    assert!(!plain.join("dump").exists());

    // One response point, with and without dumps.
    let respond = |layer: &Path, out: &Path, extra: &[&str]| {
        let ckpt = layer.join("layer.ckpt");
        let mut args =
            vec!["respond", "--layer", s(&ckpt), "--points", "90", "--no-figures", "--quiet", "--out", s(out)];
        args.extend_from_slice(extra);
        ok(&granresp(&args), "respond");
    };
    let (r_plain, r_dumped) = (tmp.path().join("r-plain"), tmp.path().join("r-dumped"));
    respond(&plain, &r_plain, &[]);
    respond(&plain, &r_dumped, &["--dump-every", "1000", "--dump", "vtk,xyz"]);
    same_bytes(&r_plain, &r_dumped, &["points.csv", "ensemble.csv"]);

    // Plain dynamics of the deposited grains, xyz only, then both formats.
    let scene_text = String::from_utf8(granresp(&["scene", "--preset", "paper-100"]).stdout).unwrap();
    let width = 20.0 * 2.0 * (2.0 / 3.0);
    let scene_text = scene_text.replacen("width = 0.0 ", &format!("width = {width:?} "), 1);
    assert!(scene_text.contains(&format!("width = {width:?}")));
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    let grains = plain.join("grains.csv");
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["run", "--scene", s(&scene), "--grains", s(&grains), "--steps", "900", "--out", s(out)];
        args.extend_from_slice(extra);
        ok(&granresp(&args), "run");
    };
    let (run_plain, run_dumped) = (tmp.path().join("run-plain"), tmp.path().join("run-dumped"));
    run(&run_plain, &[]);
    run(&run_dumped, &["--dump-every", "250", "--dump", "xyz"]);
    same_bytes(&run_plain, &run_dumped, &["final.csv", "energy.csv"]);
    let mut names: Vec<String> = std::fs::read_dir(run_dumped.join("dump"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // The start, every 250 steps, and the end (900, not a multiple).
    let steps = [0, 250, 500, 750, 900];
    assert_eq!(names, steps.map(|k| format!("grains-{k:010}.xyz")), "xyz only: no .vtp, no series.pvd");
    let run_both = tmp.path().join("run-both");
    run(&run_both, &["--dump-every", "250"]);

    if let Some(py) = readers_python() {
        read_back(&py, "deposit", &dumped);
        read_back(&py, "respond", &r_dumped);
        read_back(&py, "run", &run_both);
    }
}

#[test]
fn a_stopped_and_resumed_deposition_ends_with_the_frames_of_one_that_was_not() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, resumed) = (tmp.path().join("whole"), tmp.path().join("resumed"));
    let dump = ["--dump-every", "1000", "--quiet"];
    let mut args = vec!["deposit", "--preset", "paper-100", "--seed", "3", "--out", s(&whole)];
    args.extend_from_slice(&dump);
    ok(&granresp(&args), "deposit");
    // Stopped at 10,500 steps (not a multiple of 1000), then resumed.
    let mut args =
        vec!["deposit", "--preset", "paper-100", "--seed", "3", "--max-steps", "10500", "--out", s(&resumed)];
    args.extend_from_slice(&dump);
    assert_eq!(granresp(&args).status.code(), Some(2), "the run stops for lack of steps");
    let partial = resumed.join("partial.ckpt");
    let mut args = vec!["deposit", "--resume", s(&partial), "--out", s(&resumed)];
    args.extend_from_slice(&dump);
    ok(&granresp(&args), "deposit --resume");
    let files = |d: &Path| {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(d.join("dump"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
            .collect();
        v.sort();
        v
    };
    let (a, b) = (files(&whole), files(&resumed));
    assert_eq!(a.iter().map(|f| &f.0).collect::<Vec<_>>(), b.iter().map(|f| &f.0).collect::<Vec<_>>());
    assert!(a == b, "the frames or series.pvd differ after a resume");
}

#[test]
fn bad_dump_options_are_refused_before_anything_is_created() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    let cases: [(&[&str], &str); 3] = [
        (&["--dump-every", "0"], "--dump-every: must be at least 1 step, got 0"),
        (&["--dump-every", "10", "--dump", "vtk,pdb"], "--dump: unknown format 'pdb' (known: vtk, xyz)"),
        (&["--dump", "vtk"], "--dump vtk: needs --dump-every N"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["deposit", "--preset", "paper-100", "--quiet", "--out", s(&out)];
        args.extend_from_slice(extra);
        let o = granresp(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(want) && err.trim().lines().count() == 1, "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?} created --out");
    }
    // The linear method has no run to dump; refused before --out exists.
    let layer = tmp.path().join("layer");
    ok(&granresp(&["deposit", "--preset", "paper-100", "--quiet", "--out", s(&layer)]), "deposit");
    let ckpt = layer.join("layer.ckpt");
    let o = granresp(&["respond", "--layer", s(&ckpt), "--method", "linear", "--dump-every", "10", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--dump: the linear method has no run to dump"));
    assert!(!out.exists());
}

//! Every `summary.json` (deposit, respond, each size of a sweep) and `sweep.json` records
//! where it came from: the build (version, commit, dirty flag, rustc, target features) and
//! the invocation (command line, start time, threads, host, input file hashes).

mod common;

use common::granresp;

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// The SHA-256 of a file computed outside granresp: `sha256sum` when installed, else the
/// `sha2` crate directly.
fn sha256(path: &Path) -> String {
    if let Ok(o) = Command::new("sha256sum").arg(path).output()
        && o.status.success()
    {
        return String::from_utf8_lossy(&o.stdout).split_whitespace().next().unwrap().to_string();
    }
    use sha2::Digest;
    sha2::Sha256::digest(std::fs::read(path).unwrap()).iter().map(|b| format!("{b:02x}")).collect()
}

/// The commit of this checkout by `git rev-parse HEAD`, or None (with a message) when git or
/// the repository is not available.
fn head_commit() -> Option<String> {
    let o = Command::new("git").args(["-C", env!("CARGO_MANIFEST_DIR"), "rev-parse", "HEAD"]).output();
    match o {
        Ok(o) if o.status.success() => Some(String::from_utf8_lossy(&o.stdout).trim().to_string()),
        _ => {
            eprintln!("skipping the commit comparison: `git rev-parse HEAD` is not available here");
            None
        }
    }
}

/// Checks every provenance field of `doc` and returns the provenance object.
fn check_provenance<'a>(doc: &'a Value, threads: u64, what: &str) -> &'a Value {
    let p = &doc["provenance"];
    assert!(p.is_object(), "{what}: no provenance object in {doc}");
    for key in ["granresp_version", "git_commit", "rustc_version", "target_arch", "start_utc", "host"] {
        let v = p[key].as_str().unwrap_or_else(|| panic!("{what}: provenance.{key} missing or not a string: {p}"));
        assert!(!v.is_empty(), "{what}: provenance.{key} is empty");
    }
    assert_eq!(p["granresp_version"], env!("CARGO_PKG_VERSION"), "{what}");
    assert!(p["rustc_version"].as_str().unwrap().starts_with("rustc "), "{what}: {}", p["rustc_version"]);
    assert!(p["git_dirty"].is_boolean(), "{what}: git_dirty is {}", p["git_dirty"]);
    if let Some(head) = head_commit() {
        assert_eq!(p["git_commit"], head.as_str(), "{what}: the binary's commit is not HEAD (stale build?)");
    }
    let features = p["target_features"].as_array().expect("target_features array");
    if cfg!(target_arch = "x86_64") {
        assert!(features.iter().any(|f| f == "sse2"), "{what}: {features:?}");
    }
    assert!(p["rustflags"].is_string(), "{what}");
    let cmd = p["command_line"].as_array().expect("command_line array");
    assert!(cmd.len() > 1 && cmd[0].as_str().unwrap().ends_with("granresp"), "{what}: {cmd:?}");
    let t = p["start_utc"].as_str().unwrap();
    assert!(
        t.len() == 20 && t.as_bytes()[4] == b'-' && t.as_bytes()[10] == b'T' && t.ends_with('Z') && t > "2024",
        "{what}: start_utc {t}"
    );
    assert_eq!(p["threads"].as_u64(), Some(threads), "{what}: threads");
    assert!(p["inputs"].is_array(), "{what}");
    p
}

#[test]
fn deposit_and_respond_summaries_record_their_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let l = dir.path().join("L");
    let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "2", "--out", l.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dep = json(&l.join("summary.json"));
    let p = check_provenance(&dep, 1, "deposit");
    assert_eq!(p["command_line"][1], "deposit");
    assert_eq!(p["inputs"].as_array().unwrap().len(), 0, "a preset has no input file");
    // The SPEC fields are still there beside it.
    for key in ["steps", "dt", "wall_s", "particle_steps_per_s", "seed", "n_grains", "h_over_mean_d", "width"] {
        assert!(!dep[key].is_null(), "deposit summary lost {key}");
    }

    let ckpt = l.join("layer.ckpt");
    let r = dir.path().join("R");
    let o = granresp(&[
        "respond",
        "--layer",
        ckpt.to_str().unwrap(),
        "--out",
        r.to_str().unwrap(),
        "--points",
        "80",
        "--threads",
        "3",
        "--no-figures",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resp = json(&r.join("summary.json"));
    let p = check_provenance(&resp, 3, "respond");
    let inputs = p["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 1, "{inputs:?}");
    assert_eq!(inputs[0]["role"], "checkpoint");
    assert_eq!(inputs[0]["path"], ckpt.to_str().unwrap());
    assert_eq!(inputs[0]["sha256"], sha256(&ckpt).as_str());
    assert_eq!(resp["sum_rule_ok"], true);
    assert_eq!(resp["method"], "md", "the response summary keeps its own fields");
}

#[test]
fn a_sweep_records_its_sweep_and_scene_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("base.toml");
    let o = granresp(&["scene", "--preset", "paper-100"]);
    assert!(o.status.success());
    std::fs::write(&scene, &o.stdout).unwrap();
    let spec = dir.path().join("s.toml");
    std::fs::write(
        &spec,
        format!(
            "version = 1\nsizes = [100]\nrealizations = [1]\nfirst_seed = 4\nscene = {:?}\n",
            scene.to_str().unwrap()
        ),
    )
    .unwrap();
    let out = dir.path().join("S");
    let o = granresp(&[
        "sweep",
        "--sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--points",
        "80",
        "--threads",
        "1",
        "--no-figures",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sweep = json(&out.join("sweep.json"));
    let p = check_provenance(&sweep, 1, "sweep.json");
    let inputs = p["inputs"].as_array().unwrap();
    let roles: Vec<&str> = inputs.iter().map(|i| i["role"].as_str().unwrap()).collect();
    assert_eq!(roles, ["sweep", "scene"]);
    assert_eq!(inputs[0]["sha256"], sha256(&spec).as_str());
    assert_eq!(inputs[1]["sha256"], sha256(&scene).as_str());
    assert_eq!(sweep["sizes"][0]["n_grains"], 100, "{sweep}");
    let size = json(&out.join("N100").join("summary.json"));
    assert_eq!(check_provenance(&size, 1, "N100/summary.json"), p, "one provenance per command");
}

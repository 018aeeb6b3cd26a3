//! Fuzz harness of the command line (issue 12, item 5): a seeded, time-bounded proptest that
//! mutates scenes (TOML keys and values), grain tables, sweep and study files, and layer and
//! partial checkpoints (byte flips, truncations, length-field and value edits with the CRCs
//! recomputed), runs the `granresp` binary on each, and asserts that every run
//!
//! - exits with 0 or 2 (never 101, a panic, or a signal such as SIGABRT),
//! - prints exactly one line on stderr when it exits with 2,
//! - ends within [`TIMEOUT`] (it is killed and the case fails otherwise),
//! - leaves the files already in its output folder unchanged when it exits with 2.
//!
//! The corpus `tests/corpus/` (every input listed in issue 12: scenes, grain tables, sweep
//! and study files, command lines) and a few generated inputs (a table of 1e5 identical
//! grains, checkpoints whose length fields ask for 17 GB) are replayed first, then each kind
//! of input is mutated until its share of the time budget is spent. Runs see
//! `GRANRESP_MAX_MEMORY = 16 MB`, so a mutated size that would only be slow is refused by
//! the memory check instead. A summary line gives the inputs tried and how they ended.
//! `GRANRESP_FUZZ_SECONDS` (default 90) sets the budget of the mutated inputs and
//! `GRANRESP_FUZZ_SEED` (default 12) the seed.

mod common;

use common::{checkpoint_length_fields, fix_checkpoint_crc, granresp};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest run allowed on these small inputs.
const TIMEOUT: Duration = Duration::from_secs(5);
/// The memory limit the runs see (bytes).
const MAX_MEMORY: &str = "16000000";
/// Files an output folder holds before each run (an older run's), compared after a refusal.
const OLDER_FILES: [(&str, &str); 2] = [("keep.txt", "an older run's file\n"), ("summary.json", "{\"older\": true}\n")];

/// How a run ended.
#[derive(Default)]
struct Tally {
    tried: usize,
    ok: usize,
    refused: usize,
}

/// The kinds of input and the command each is run with.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Scene,
    Grains,
    Sweep,
    Study,
    Layer,
    Partial,
}

/// Inputs shared by every case: a deposited paper-100 layer, a partial checkpoint of an
/// unfinished deposition, the scene of the grain tables.
struct Fixture {
    dir: tempfile::TempDir,
    layer: PathBuf,
    layer_bytes: Vec<u8>,
    partial_bytes: Vec<u8>,
    partial_log: Vec<u8>,
    grain_scene: PathBuf,
    cases: RefCell<usize>,
    tally: RefCell<Tally>,
}

impl Fixture {
    fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let l = dir.path().join("L");
        let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "1", "--quiet", "--out", l.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let p = dir.path().join("P");
        let ps = p.to_str().unwrap();
        let o = granresp(&[
            "deposit",
            "--preset",
            "paper-100",
            "--seed",
            "2",
            "--max-steps",
            "3000",
            "--quiet",
            "--out",
            ps,
        ]);
        assert_eq!(o.status.code(), Some(2), "a deposition out of steps saves its state");
        let grain_scene = dir.path().join("grain-scene.toml");
        std::fs::write(&grain_scene, "version = 1\n[layer]\nwidth = 10.0\n[gravity]\ng = 0.0\n").unwrap();
        Fixture {
            layer: l.join("layer.ckpt"),
            layer_bytes: std::fs::read(l.join("layer.ckpt")).unwrap(),
            partial_bytes: std::fs::read(p.join("partial.ckpt")).unwrap(),
            partial_log: std::fs::read(p.join("log.csv")).unwrap(),
            grain_scene,
            dir,
            cases: RefCell::new(0),
            tally: RefCell::new(Tally::default()),
        }
    }

    /// A fresh case folder holding an output folder with [`OLDER_FILES`] in it.
    fn case_dir(&self) -> (PathBuf, PathBuf) {
        let mut k = self.cases.borrow_mut();
        *k += 1;
        let d = self.dir.path().join(format!("case-{k}"));
        let out = d.join("out");
        std::fs::create_dir_all(&out).unwrap();
        for (name, text) in OLDER_FILES {
            std::fs::write(out.join(name), text).unwrap();
        }
        (d, out)
    }

    /// Writes `input` as the kind's file and runs its command; the violation if any.
    fn run_input(&self, kind: Kind, input: &[u8], scene: Option<&Path>) -> Result<(), String> {
        let (d, out) = self.case_dir();
        let ext = match kind {
            Kind::Grains => "csv",
            Kind::Layer | Kind::Partial => "ckpt",
            _ => "toml",
        };
        if matches!(kind, Kind::Partial) {
            // Resumed in the folder of its run, as `deposit --resume L/partial.ckpt --out L` is.
            std::fs::write(out.join("log.csv"), &self.partial_log).unwrap();
        }
        let file = d.join(format!("input.{ext}"));
        std::fs::write(&file, input).unwrap();
        let (f, o) = (file.display().to_string(), out.display().to_string());
        let args: Vec<String> = match kind {
            Kind::Scene => vec!["deposit", "--scene", &f, "--seed", "1", "--max-steps", "2000", "--out", &o],
            Kind::Grains => {
                let s = scene.unwrap_or(&self.grain_scene).display().to_string();
                return self.check(&d, &out, &["run", "--scene", &s, "--grains", &f, "--steps", "500", "--out", &o]);
            }
            Kind::Sweep => vec!["sweep", "--sweep", &f, "--no-figures", "--out", &o],
            Kind::Study => vec!["study", "plan", &f, "--out", &o],
            Kind::Layer => vec!["respond", "--layer", &f, "--no-figures", "--points", "3", "--out", &o],
            Kind::Partial => vec!["deposit", "--resume", &f, "--max-steps", "200", "--out", &o],
        }
        .into_iter()
        .map(String::from)
        .collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        self.check(&d, &out, &args)
    }

    /// Runs `args` (with `--quiet --threads 1` where the verb takes them) and checks the
    /// end; the case folder is removed when it passes.
    fn check(&self, d: &Path, out: &Path, args: &[&str]) -> Result<(), String> {
        let mut all: Vec<&str> = args.to_vec();
        if matches!(args[0], "deposit" | "respond" | "run" | "sweep") && !args.contains(&"--threads") {
            all.extend(["--threads", "1"]);
        }
        if matches!(args[0], "deposit" | "respond" | "sweep") && !args.contains(&"--quiet") {
            all.push("--quiet");
        }
        let ended = run_bounded(&all, d)?;
        let mut t = self.tally.borrow_mut();
        t.tried += 1;
        let stderr = ended.1;
        match ended.0 {
            0 => t.ok += 1,
            2 => {
                t.refused += 1;
                let lines = stderr.trim_end().lines().count();
                if lines != 1 {
                    return Err(format!("{all:?}: exit 2 with {lines} lines on stderr: {stderr}"));
                }
                for (name, text) in OLDER_FILES {
                    if std::fs::read_to_string(out.join(name)).ok().as_deref() != Some(text) {
                        return Err(format!("{all:?}: refused ({stderr}) but changed {name} in its output folder"));
                    }
                }
            }
            code => return Err(format!("{all:?}: exit {code}: {stderr}")),
        }
        let _ = std::fs::remove_dir_all(d);
        Ok(())
    }
}

/// Runs the binary with `args` in `dir` (stdout and stderr to files there), killing it after
/// [`TIMEOUT`]: its exit code and stderr, or why it failed (a signal, a timeout).
fn run_bounded(args: &[&str], dir: &Path) -> Result<(i32, String), String> {
    use std::os::unix::process::ExitStatusExt;
    let err_path = dir.join("stderr.txt");
    let mut child = Command::new(env!("CARGO_BIN_EXE_granresp"))
        .args(args)
        .env("GRANRESP_MAX_MEMORY", MAX_MEMORY)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(dir.join("stdout.txt")).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("{args:?}: still running after {TIMEOUT:?}, killed"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
    match (status.code(), status.signal()) {
        (Some(code), _) => Ok((code, stderr)),
        (None, sig) => Err(format!("{args:?}: killed by signal {sig:?}: {stderr}")),
    }
}

/// Values a mutation puts in place of a TOML value or a CSV field.
const HOSTILE: [&str; 24] = [
    "0",
    "-1",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "18446744073709551615",
    "-9223372036854775808",
    "1e-300",
    "4000000000000",
    "0.5",
    "2",
    "\"x\"",
    "[]",
    "[1, 2]",
    "true",
    "1e5",
    "9.2e18",
    "-0.0",
    "",
    "[[1]]",
    "{ a = 1 }",
];

/// Lines a mutation inserts into a TOML file.
const TOML_LINES: [&str; 8] = [
    "unknown_key = 1",
    "[no_such_section]",
    "version = 2",
    "scene = \"/nonexistent/scene.toml\"",
    "scene = \"/dev/zero\"",
    "preset = \"paper-9\"",
    "[layer]",
    "n_rows = 3",
];

/// Rows a mutation inserts into a grain table.
const CSV_LINES: [&str; 6] = [
    "7,nan,1,0.5,0,0,0,0",
    "8,1,1,0.5,0,0,0,0,9",
    "9,1,1",
    "0,5,5,0.5,0,0,0,0",
    "id,x,y,r,vx,vy,omega,fixed",
    "10,3,8,0.5,1e300,0,0,1",
];

/// One mutation: an operation, a position and a choice, applied by [`mutate_text`] or
/// [`mutate_bytes`].
type Op = (u8, u32, u32);

/// A kind's mutation of its base input.
type Mutator<'a> = Box<dyn Fn(&[Op]) -> Vec<u8> + 'a>;

fn ops() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec((0u8..8, any::<u32>(), any::<u32>()), 1..4)
}

/// A text input mutated line by line: values replaced by hostile ones or scaled by powers of
/// ten (when `scale`), lines deleted, duplicated, inserted or swapped, a byte replaced, the
/// text truncated. `csv` picks fields of comma-separated rows instead of `key = value`.
fn mutate_text(base: &str, ops: &[Op], csv: bool, scale: bool) -> Vec<u8> {
    let mut lines: Vec<String> = base.lines().map(String::from).collect();
    let mut tail: Option<usize> = None;
    let mut byte: Option<(usize, u8)> = None;
    for &(op, pos, c) in ops {
        let n = lines.len().max(1);
        let at = pos as usize % n;
        let hostile = HOSTILE[c as usize % HOSTILE.len()];
        match op {
            0 | 1 if !lines.is_empty() => {
                let line = lines[at].clone();
                let factor = format!("e{}", (c % 25) as i32 - 12);
                let new =
                    |v: &str| if op == 0 || !scale { hostile.to_string() } else { format!("{}{factor}", v.trim()) };
                lines[at] = if csv {
                    let mut f: Vec<String> = line.split(',').map(String::from).collect();
                    let k = (c as usize / 7) % f.len();
                    f[k] = new(f[k].trim_end_matches(|ch: char| !ch.is_ascii_digit()));
                    f.join(",")
                } else if let Some((key, value)) = line.split_once('=') {
                    let v = value.split('#').next().unwrap_or("").trim();
                    let v = v.split(['e', 'E']).next().unwrap_or(v);
                    format!("{key}= {}", new(v))
                } else {
                    line
                };
            }
            2 if !lines.is_empty() => {
                lines.remove(at);
            }
            3 if !lines.is_empty() => {
                let l = lines[at].clone();
                lines.insert(at, l);
            }
            4 => {
                let l = if csv {
                    CSV_LINES[c as usize % CSV_LINES.len()]
                } else {
                    TOML_LINES[c as usize % TOML_LINES.len()]
                };
                lines.insert(at.min(lines.len()), l.to_string());
            }
            5 => tail = Some(c as usize),
            6 => byte = Some((c as usize, (pos % 256) as u8)),
            7 if lines.len() > 1 => {
                let other = c as usize % lines.len();
                lines.swap(at, other);
            }
            _ => {}
        }
    }
    let mut out = (lines.join("\n") + "\n").into_bytes();
    if let Some((at, b)) = byte {
        let at = at % out.len();
        out[at] = b;
    }
    if let Some(t) = tail {
        out.truncate(t % (out.len() + 1));
    }
    out
}

/// Where a partial checkpoint's layer image starts (after the kind's bytes and the image's
/// length).
fn nested_image(b: &[u8]) -> usize {
    let kind = u64::from_le_bytes(b[32..40].try_into().unwrap()) as usize;
    32 + 8 + kind + 8
}

/// Values written over an 8-byte word or a length field.
const WORDS: [u64; 10] = [
    0x7ff8_0000_0000_0000, // NaN
    0x7ff0_0000_0000_0000, // inf
    0x7e37_e43c_8800_759c, // 1e300
    0xbff0_0000_0000_0000, // -1.0
    0,
    0x01a5_6e1f_c2f8_f359, // 1e-300
    u64::MAX,
    4_250_000_000,
    1 << 32,
    1,
];

/// A checkpoint mutated: a byte flipped, the file truncated or extended, a header field
/// changed, or (with the CRCs recomputed, the nested image's first when `nested`) a length
/// field, an aligned word or a byte of the payload set to a hostile value.
fn mutate_bytes(base: &[u8], ops: &[Op], nested: bool) -> Vec<u8> {
    let mut b = base.to_vec();
    let image = if nested { nested_image(base) } else { 0 };
    let fields = checkpoint_length_fields(base, image);
    for &(op, pos, c) in ops {
        let n = b.len().max(1);
        let at = pos as usize % n;
        let word = WORDS[c as usize % WORDS.len()];
        match op {
            0 if !b.is_empty() => b[at] ^= 1 << (c % 8),
            1 => b.truncate(at),
            2 => {
                let f = fields[pos as usize % fields.len()];
                if f + 8 <= b.len() {
                    b[f..f + 8].copy_from_slice(&word.to_le_bytes());
                }
            }
            3 | 4 => {
                let w = (at / 8) * 8;
                if w >= image + 32 && w + 8 <= b.len() {
                    b[w..w + 8].copy_from_slice(&word.to_le_bytes());
                }
            }
            5 => b.extend_from_slice(&word.to_le_bytes()),
            6 if b.len() > 32 => {
                let h = 16 + (at % 16);
                b[h] = (c % 256) as u8;
            }
            7 if !b.is_empty() => b[at] = (c % 256) as u8,
            _ => {}
        }
        if matches!(op, 2..=4 | 7) {
            if nested {
                fix_checkpoint_crc(&mut b, image);
            }
            fix_checkpoint_crc(&mut b, 0);
        }
    }
    b
}

/// Replays every file of `tests/corpus/<sub>` with the extension `ext` as `kind`; a grain
/// table `x.csv` runs in the scene `x.scene.toml` when there is one.
fn replay(fx: &Fixture, sub: &str, ext: &str, kind: Kind, failures: &mut Vec<String>) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus").join(sub);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for f in
        files.iter().filter(|f| f.to_str().unwrap().ends_with(ext) && !f.to_str().unwrap().ends_with(".scene.toml"))
    {
        let scene = f.with_extension("scene.toml");
        let scene = scene.exists().then_some(scene);
        if let Err(e) = fx.run_input(kind, &std::fs::read(f).unwrap(), scene.as_deref()) {
            failures.push(format!("corpus {}: {e}", f.display()));
        }
    }
}

/// Replays `tests/corpus/options.txt`: one command line per line.
fn replay_options(fx: &Fixture, failures: &mut Vec<String>) {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/options.txt")).unwrap();
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let (d, out) = fx.case_dir();
        let line = line
            .replace("{layer}", fx.layer.to_str().unwrap())
            .replace("{out}", out.to_str().unwrap())
            .replace("{dir}", d.to_str().unwrap());
        let args: Vec<&str> = line.split_whitespace().collect();
        if let Err(e) = fx.check(&d, &out, &args) {
            failures.push(format!("corpus options.txt: {e}"));
        }
    }
}

/// Generated corpus inputs: a table of 1e5 identical grains, checkpoints whose length fields
/// ask for 17 GB (CRC recomputed) or whose header asks for 17 GB of payload, and the
/// checkpoint mutations of `tests/corpus/mutations.txt` (crashes the harness found).
fn replay_generated(fx: &Fixture, failures: &mut Vec<String>) {
    let mut table = String::from("id,x,y,r,vx,vy,omega,fixed\n");
    for k in 0..100_000 {
        table.push_str(&format!("{k},2.0,2.0,0.5,0,0,0,0\n"));
    }
    let mut inputs = vec![("1e5 identical grains", Kind::Grains, table.into_bytes())];
    for field in 0..7 {
        inputs.push(("17 GB length field", Kind::Layer, mutate_bytes(&fx.layer_bytes, &[(2, field, 7)], false)));
    }
    let mut header = fx.layer_bytes.clone();
    header[20..28].copy_from_slice(&17_000_000_000u64.to_le_bytes());
    inputs.push(("17 GB payload length", Kind::Layer, header));
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/mutations.txt")).unwrap();
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let mut words = line.split_whitespace();
        let kind = words.next().unwrap();
        let ops: Vec<Op> = words
            .map(|w| {
                let v: Vec<u32> = w.split(',').map(|x| x.parse().unwrap()).collect();
                (v[0] as u8, v[1], v[2])
            })
            .collect();
        let (kind, bytes) = match kind {
            "layer" => (Kind::Layer, mutate_bytes(&fx.layer_bytes, &ops, false)),
            _ => (Kind::Partial, mutate_bytes(&fx.partial_bytes, &ops, true)),
        };
        inputs.push(("mutations.txt", kind, bytes));
    }
    for (name, kind, bytes) in inputs {
        if let Err(e) = fx.run_input(kind, &bytes, None) {
            failures.push(format!("corpus {name}: {e}"));
        }
    }
}

/// Mutates `base` with `mutate` until `seconds` have passed (at most `cases` inputs).
fn fuzz(fx: &Fixture, kind: Kind, seed: u64, seconds: f64, mutate: &dyn Fn(&[Op]) -> Vec<u8>) -> Result<(), String> {
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8] = kind as u8;
    let config = Config { cases: 100_000, max_shrink_iters: 24, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &key));
    runner
        .run(&ops(), |ops| {
            if Instant::now() > deadline {
                return Ok(());
            }
            fx.run_input(kind, &mutate(&ops), None).map_err(TestCaseError::fail)
        })
        .map_err(|e| format!("{kind:?}: {e}"))
}

#[test]
fn the_cli_refuses_or_runs_every_mutated_input_cleanly() {
    let seconds: f64 = std::env::var("GRANRESP_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(90.0);
    let seed: u64 = std::env::var("GRANRESP_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(12);
    let start = Instant::now();
    let fx = Fixture::new();
    let mut failures = Vec::new();
    replay(&fx, "scenes", ".toml", Kind::Scene, &mut failures);
    replay(&fx, "grains", ".csv", Kind::Grains, &mut failures);
    replay(&fx, "sweeps", ".toml", Kind::Sweep, &mut failures);
    replay(&fx, "studies", ".toml", Kind::Study, &mut failures);
    replay_options(&fx, &mut failures);
    replay_generated(&fx, &mut failures);
    let corpus = fx.tally.borrow().tried;
    let scene = granresp(&["scene", "--preset", "paper-100"]);
    let scene = String::from_utf8(scene.stdout).unwrap();
    let grains = "id,x,y,r,vx,vy,omega,fixed\n0,1.0,1.0,0.5,0.1,0,0,0\n1,3.0,1.2,0.4,-0.1,0.2,0,0\n2,5.0,4.0,0.6,0,-0.3,0.5,0\n3,8.0,2.0,0.35,0,0,0,1\n4,2.0,6.0,0.5,0.2,0,0,0\n";
    let sweep = "version = 1\nsizes = [4, 16]\nrealizations = [1, 1]\nfirst_seed = 1\n";
    let study = "version = 1\npreset = \"paper-100\"\nsizes = [100, 400]\nrealizations = [2, 1]\nfirst_seed = 1\n[response]\nf0 = 5.0\ndepths = [0.5, 1.0]\nwindow_over_z = 0.77\nspacing = 6.0\nmethod = \"md\"\n[grid]\n\"contact.mu\" = [0.1, 0.3]\n\"response.f0\" = [2.0, 5.0]\n[zip]\n\"grains.r_max\" = [0.6, 0.8]\n\"overload.f0\" = [2.0, 4.0]\n";
    let kinds: [(Kind, f64, Mutator); 6] = [
        (Kind::Scene, 0.3, Box::new(|o: &[Op]| mutate_text(&scene, o, false, true))),
        (Kind::Grains, 0.15, Box::new(|o: &[Op]| mutate_text(grains, o, true, true))),
        (Kind::Sweep, 0.15, Box::new(|o: &[Op]| mutate_text(sweep, o, false, false))),
        (Kind::Study, 0.1, Box::new(|o: &[Op]| mutate_text(study, o, false, true))),
        (Kind::Layer, 0.15, Box::new(|o: &[Op]| mutate_bytes(&fx.layer_bytes, o, false))),
        (Kind::Partial, 0.15, Box::new(|o: &[Op]| mutate_bytes(&fx.partial_bytes, o, true))),
    ];
    for (kind, share, mutate) in &kinds {
        if let Err(e) = fuzz(&fx, *kind, seed, share * seconds, mutate.as_ref()) {
            failures.push(e);
        }
    }
    let t = fx.tally.borrow();
    println!(
        "fuzz_cli: {} inputs ({corpus} corpus, {} mutated; seed {seed}, {:.0} s): {} ran (exit 0), {} refused cleanly (exit 2, one line), {} failed",
        t.tried,
        t.tried - corpus,
        start.elapsed().as_secs_f64(),
        t.ok,
        t.refused,
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

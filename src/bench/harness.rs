//! The benchmark harness of `granresp bench`: calibrated timing loops over the kernels of
//! [`super::layers`], median, min and max of repeated runs, the table rows, the report with its
//! provenance (date, commit, CPU, target features, load) and its markdown for PERF.md.
//!
//! Every measurement is the median of `repeat` runs, with their min and max:
//! - particle-steps per second of [`Kernel::Run`] for each size and thread count (a fresh
//!   clone of the layer per run, so every run starts from the same state), in `repeat`
//!   rounds that run every layer on every thread count once; the speed-up of each thread
//!   count over one thread, and each later layer's rate over the first layer's on the same
//!   thread count: their median, min and max over the rounds of the ratio within a round;
//!   and, right before each run on two threads or more, the round trip of a cache line
//!   between two threads ([`super::round_trip`]), which sets the two-thread speed-up of a
//!   shared host;
//! - one neighbour rebuild, and one Morton sort + rebuild ([`Kernel::Rebuild`]);
//! - the linear response ([`LinearBench`]): stiffness assembly, Cholesky factorization, and the
//!   solve of a unit load on every surface grain in one call (faer sequential, residual check
//!   included);
//! - bytes per grain of the world state (grain columns + neighbour list + pair states + the
//!   per-step scratch of the kernels, from the vector capacities).
//!
//! A World runs on as many threads as the rayon pool it is called in, so each thread count
//! is a `pool.install(|| world.run(n))` in a pool of that size. This module may not print:
//! the caller prints [`markdown`] of the report.

use super::layers::{self, Kernel, LinearBench};
use super::round_trip::core_round_trip_ns;
use crate::engine::Frictional;
use crate::engine::World;
use crate::io::provenance::Provenance;
use crate::scene::Scene;
use crate::stress::stiffness::LinearNetwork;
use crate::study::{StudyObserver, thread_pool};
use anyhow::{Context, Result, ensure};
use serde::{Deserialize, Serialize};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Wall time one step measurement aims at, seconds (without `steps`).
const TARGET_S: f64 = 1.0;
/// The same with `quick`.
const QUICK_TARGET_S: f64 = 0.02;
/// The measurement name of the step rate rows (M particle-steps/s of [`Kernel::Run`]).
pub const STEP_FIGURE: &str = "step (World::run)";
/// The measurement name of the cores' round trip before each run on two threads or more
/// ([`core_round_trip_ns`]).
pub const ROUND_TRIP_FIGURE: &str = "core-to-core round trip before the run";
/// Hex digits of an abbreviated commit hash (git's own minimum abbreviation).
pub const SHORT_COMMIT: usize = 7;
/// Runs per measurement without `repeat`.
const REPEAT: usize = 5;
/// The same with `quick`.
const QUICK_REPEAT: usize = 3;

/// What `granresp bench` measures.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Directory of the cached bench layers (a missing one is deposited there first).
    pub layers: PathBuf,
    /// Layer sizes: `N` of the `paper-N` presets, or a size of [`layers::TILED`].
    pub sizes: Vec<usize>,
    /// Thread counts of the step and rebuild measurements.
    pub threads: Vec<usize>,
    /// Runs per measurement (None: 5, or 3 when `quick`).
    pub repeat: Option<usize>,
    /// Steps per step measurement (None: calibrated to about 1 s, 0.02 s when `quick`).
    pub steps: Option<u64>,
    /// Very short measurements (a smoke run, not for PERF.md).
    pub quick: bool,
    /// The command line, recorded in the report.
    pub command: String,
}

/// One line of the table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// Preset of the bench layer, `paper-N`.
    pub layer: String,
    /// Grains of the layer, the fixed bottom included.
    pub grains: usize,
    /// What was timed.
    pub measurement: String,
    /// Threads of the pool it ran in (None: not a timing).
    pub threads: Option<usize>,
    /// Median, min and max over the runs, in `unit`.
    pub median: f64,
    /// Smallest value over the runs, in `unit`.
    pub min: f64,
    /// Largest value over the runs, in `unit`.
    pub max: f64,
    /// Unit of `median`, `min`, `max` and `samples`.
    pub unit: String,
    /// Sizes and counts behind the measurement.
    pub notes: String,
    /// Every run, in the table's unit.
    pub samples: Vec<f64>,
}

/// Everything `granresp bench` measured, as written by `--json` (and read back by the
/// benchmark history, [`super::history`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    /// UTC date, `YYYY-MM-DD`.
    pub date: String,
    /// The commit the binary was built from, abbreviated to [`SHORT_COMMIT`] hex digits,
    /// `+dirty` when tracked files differed from it at build time; `unknown` outside a git
    /// checkout. (Before the benchmark history, the commit of the working directory at run
    /// time, `git rev-parse --short HEAD`, in the same form.)
    pub commit: String,
    /// CPU model and logical CPUs.
    pub cpu: String,
    /// Logical CPUs of the machine.
    pub logical_cpus: usize,
    /// SIMD target features this binary was compiled with.
    pub target_features: Vec<String>,
    /// `/proc/loadavg` at the start (1, 5, 15 minutes).
    pub load_average: String,
    /// The command line.
    pub command: String,
    /// Runs per measurement.
    pub repeat: usize,
    /// A smoke run, not for comparison.
    pub quick: bool,
    /// The table.
    pub rows: Vec<Row>,
}

/// Median, min and max of samples.
#[derive(Clone, Copy, Debug)]
pub(super) struct Stats {
    pub(super) median: f64,
    pub(super) min: f64,
    pub(super) max: f64,
}

/// Median (mean of the middle two for an even count), min and max of non-empty `samples`.
pub(super) fn stats(samples: &[f64]) -> Stats {
    let mut s = samples.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
    Stats { median, min: s[0], max: s[n - 1] }
}

impl Row {
    fn new(layer: &str, grains: usize, measurement: &str, threads: Option<usize>, unit: &str) -> Row {
        Row {
            layer: layer.to_string(),
            grains,
            measurement: measurement.to_string(),
            threads,
            median: 0.0,
            min: 0.0,
            max: 0.0,
            unit: unit.to_string(),
            notes: String::new(),
            samples: Vec::new(),
        }
    }

    /// Sets the samples and their statistics.
    pub(super) fn with_samples(mut self, samples: Vec<f64>) -> Row {
        let s = stats(&samples);
        (self.median, self.min, self.max) = (s.median, s.min, s.max);
        self.samples = samples;
        self
    }

    fn with_notes(mut self, notes: String) -> Row {
        self.notes = notes;
        self
    }
}

/// Runs every measurement of `a` and returns the report; `observer` hears of layers deposited first.
pub fn run_bench(a: &BenchOptions, observer: &dyn StudyObserver) -> Result<Report> {
    ensure!(!a.sizes.is_empty(), "--sizes: give at least one size");
    ensure!(!a.threads.is_empty(), "--threads: give at least one thread count");
    for &t in &a.threads {
        ensure!(t >= 1, "--threads: must be at least 1, got {t}");
    }
    for &n in &a.sizes {
        let name = layers::preset_name(layers::layer_recipe(n).0);
        Scene::preset(&name).with_context(|| format!("--sizes: no preset for {n} grains"))?;
    }
    let repeat = a.repeat.unwrap_or(if a.quick { QUICK_REPEAT } else { REPEAT });
    ensure!(repeat >= 1, "--repeat: must be at least 1, got {repeat}");
    if let Some(s) = a.steps {
        ensure!(s >= 1, "--steps: must be at least 1, got {s}");
    }
    let target_s = if a.quick { QUICK_TARGET_S } else { TARGET_S };
    let pools = a
        .threads
        .iter()
        .map(|&t| thread_pool(t).map(|p| (t, p)))
        .collect::<Result<Vec<(usize, rayon::ThreadPool)>>>()?;
    let t_min = *a.threads.iter().min().expect("not empty");
    let t_max = *a.threads.iter().max().expect("not empty");
    let serial = thread_pool(1)?;

    let load_average = std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into());
    let pool = &pools.iter().find(|p| p.0 == t_max).expect("listed").1;
    let fewest = &pools.iter().find(|p| p.0 == t_min).expect("listed").1;
    let mut layers = Vec::new();
    for &n in &a.sizes {
        let (base, copies) = layers::layer_recipe(n);
        let w = load_layer(&a.layers, &layers::preset_name(base), pool, observer)?;
        let w = if copies > 1 { layers::tiled(&w, copies)? } else { w };
        let steps = a.steps.unwrap_or_else(|| calibrate(fewest, &w, target_s, &mut |c| Kernel::Step.apply(c)));
        layers.push(BenchLayer { label: layers::layer_label(n), copies, grains: w.grains().len(), steps, w });
    }

    // Full steps: every layer on every thread count once per round.
    let runs: Vec<(&BenchLayer, usize)> = layers.iter().flat_map(|l| (0..pools.len()).map(move |k| (l, k))).collect();
    // The index in `runs` of layer `l` on pool `k`.
    let run_of = |l: usize, k: usize| l * pools.len() + k;
    // The cores' round trip right before each run on two threads or more, run by run.
    let mut trips: Vec<Vec<f64>> = vec![Vec::new(); runs.len()];
    let by_round = paired_rounds(repeat, runs.len(), &mut |q| {
        let (l, k) = runs[q];
        if pools[k].0 >= 2 {
            trips[q].push(core_round_trip_ns());
        }
        samples(&pools[k].1, &l.w, 1, 1, &mut |c| Kernel::Run(l.steps).apply(c))[0]
    });
    let rate = |l: usize, k: usize| -> Vec<f64> {
        let layer = &layers[l];
        by_round.iter().map(|round| layer.grains as f64 * layer.steps as f64 / round[run_of(l, k)] / 1e6).collect()
    };
    let within_rounds = format!("over the {repeat} rounds: each runs every layer and thread count once");
    let mut rows = Vec::new();
    for (l, layer) in layers.iter().enumerate() {
        let (preset, grains, steps, w) = (&layer.label, layer.grains, layer.steps, &layer.w);
        let one = pools.iter().position(|p| p.0 == 1).map(|k| rate(l, k));
        for (k, (t, _)) in pools.iter().enumerate() {
            let rates = rate(l, k);
            rows.push(
                Row::new(preset, grains, STEP_FIGURE, Some(*t), "M particle-steps/s")
                    .with_samples(rates.clone())
                    .with_notes(format!("{steps} steps per run")),
            );
            // `rates` over `under`, round by round.
            let ratio_row = |what: &str, under: &[f64]| {
                Row::new(preset, grains, what, Some(*t), "x")
                    .with_samples(rates.iter().zip(under).map(|(r, u)| r / u).collect())
                    .with_notes(within_rounds.clone())
            };
            if let (Some(one), true) = (&one, *t != 1) {
                rows.push(ratio_row(&format!("step speed-up, {t} over 1 thread"), one));
            }
            let round_trips = &trips[run_of(l, k)];
            if !round_trips.is_empty() {
                rows.push(
                    Row::new(preset, grains, ROUND_TRIP_FIGURE, Some(*t), "ns")
                        .with_samples(round_trips.clone())
                        .with_notes(format!("one cache line between two threads, before each of the {repeat} runs")),
                );
            }
            if l > 0 {
                rows.push(ratio_row(&format!("step rate over {}'s", layers[0].label), &rate(0, k)));
            }
        }

        // Neighbour rebuilds.
        for (what, sort) in [("neighbour rebuild", false), ("Morton sort + rebuild", true)] {
            for (t, pool) in &pools {
                let calls = calibrate(pool, w, target_s / 4.0, &mut |c| Kernel::Rebuild { sort }.apply(c));
                let secs = samples(pool, w, repeat, calls, &mut |c| Kernel::Rebuild { sort }.apply(c));
                let ms: Vec<f64> = secs.iter().map(|s| 1e3 * s / calls as f64).collect();
                rows.push(
                    Row::new(preset, grains, what, Some(*t), "ms")
                        .with_samples(ms)
                        .with_notes(format!("{calls} calls per run, {} listed pairs", w.listed_pairs())),
                );
            }
        }

        // Linear response, one thread, faer sequential (deposited layers only: a tiled one
        // is the same system repeated, and its all-surface solve would take minutes).
        if layer.copies == 1 {
            rows.extend(serial.install(|| linear_rows(w, preset, repeat))?);
        }

        // Memory of the state, after a sort + rebuild and a step (steady-state capacities).
        let mut c = w.clone();
        Kernel::Rebuild { sort: true }.apply(&mut c);
        Kernel::Step.apply(&mut c);
        let mem = c.memory();
        let (gb, nb, pb, sb) = (mem.grains, mem.neighbors, mem.pairs, mem.scratch);
        let per = mem.total() as f64 / grains as f64;
        let label = "world state (grains + neighbour list + pair states + step scratch)";
        let mut m = Row::new(preset, grains, label, None, "B/grain");
        (m.median, m.min, m.max) = (per, per, per);
        m.samples = vec![per];
        rows.push(m.with_notes(format!("grains {gb} B, list {nb} B, pair states {pb} B, step scratch {sb} B")));
    }

    let report = Report {
        date: utc_date(),
        commit: build_commit(),
        cpu: cpu_model(),
        logical_cpus: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        target_features: target_features(),
        load_average,
        command: a.command.clone(),
        repeat,
        quick: a.quick,
        rows,
    };
    Ok(report)
}

/// The bench layer of `preset`, deposited (reported to `observer`) in `pool` when it is not
/// cached yet.
fn load_layer(
    dir: &Path,
    preset: &str,
    pool: &rayon::ThreadPool,
    observer: &dyn StudyObserver,
) -> Result<World<Frictional>> {
    if layers::is_cached(dir, preset) {
        return Ok(layers::load_or_deposit(dir, preset, &mut |_| {})?);
    }
    let path = layers::layer_path(dir, preset);
    observer.aside(&format!(
        "granresp bench: {} is missing; depositing {preset} (seed {}) first, minutes for the large presets",
        path.display(),
        layers::SEED
    ));
    let label = format!("deposit {preset}");
    let w = pool.install(|| layers::load_or_deposit(dir, preset, &mut |s| observer.relaxing(&label, 0, s)));
    observer.relaxed();
    let w = w?;
    observer.aside(&format!("  wrote {}", path.display()));
    Ok(w)
}

/// Calls of `op` (on a clone of `w`, in `pool`) that take about `target_s`: doubled from one
/// until a fifth of the target has passed, then scaled.
fn calibrate(
    pool: &rayon::ThreadPool,
    w: &World<Frictional>,
    target_s: f64,
    op: &mut (dyn FnMut(&mut World<Frictional>) + Send),
) -> u64 {
    let mut c = w.clone();
    pool.install(|| {
        let mut calls = 1u64;
        loop {
            let t = Instant::now();
            for _ in 0..calls {
                op(&mut c);
            }
            let s = t.elapsed().as_secs_f64();
            if s >= 0.2 * target_s || calls >= 1 << 30 {
                return ((target_s / s * calls as f64).ceil() as u64).max(1);
            }
            calls *= 2;
        }
    })
}

/// A layer of the measurement: its label, the copies tiled in x, its grains, and the steps
/// of one timed run.
struct BenchLayer {
    label: String,
    copies: usize,
    grains: usize,
    steps: u64,
    w: World<Frictional>,
}

/// `rounds` rounds of one `run(k)` for each of `kinds` kinds, in the order `0..kinds` in
/// even rounds and reversed in odd ones; `result[round][k]` is `run(k)` of that round.
///
/// A host whose speed drifts over seconds (a shared VM) moves each round's runs together, so
/// a ratio taken within a round measures the kinds, not the drift; alternating the order
/// cancels a first-or-second bias in a pair of rounds.
fn paired_rounds(rounds: usize, kinds: usize, run: &mut dyn FnMut(usize) -> f64) -> Vec<Vec<f64>> {
    (0..rounds)
        .map(|round| {
            let mut row = vec![0.0; kinds];
            for i in 0..kinds {
                let k = if round % 2 == 0 { i } else { kinds - 1 - i };
                row[k] = run(k);
            }
            row
        })
        .collect()
}

/// Wall seconds of `repeat` runs in `pool`, each of `calls` calls of `op` on a fresh clone
/// of `w` (the clone is not timed).
fn samples(
    pool: &rayon::ThreadPool,
    w: &World<Frictional>,
    repeat: usize,
    calls: u64,
    op: &mut (dyn FnMut(&mut World<Frictional>) + Send),
) -> Vec<f64> {
    (0..repeat)
        .map(|_| {
            let mut c = w.clone();
            pool.install(|| {
                let t = Instant::now();
                for _ in 0..calls {
                    op(black_box(&mut c));
                }
                t.elapsed().as_secs_f64()
            })
        })
        .collect()
}

/// Assembly, factorization and all-surface-grain solve of the linear response, `repeat`
/// times each (the caller's pool; faer's global parallelism is sequential).
fn linear_rows(w: &World<Frictional>, preset: &str, repeat: usize) -> Result<Vec<Row>> {
    let grains = w.grains().len();
    let (mut asm, mut fac) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeat {
        let net = LinearNetwork::assemble(w).with_context(|| format!("{preset}: linear network"))?;
        asm.push(1e3 * net.assembly_seconds());
        fac.push(1e3 * net.factor_seconds());
        last = Some(net);
    }
    let lb =
        LinearBench::with_network(w, last.expect("repeat >= 1")).with_context(|| format!("{preset}: unit loads"))?;
    let mut solve = Vec::new();
    for _ in 0..repeat {
        let t = Instant::now();
        black_box(lb.solve().with_context(|| format!("{preset}: solve"))?);
        solve.push(1e3 * t.elapsed().as_secs_f64());
    }
    let net = &lb.net;
    let size = format!("{} dofs, nnz(K) {}", net.dofs(), net.nnz());
    Ok(vec![
        Row::new(preset, grains, "stiffness assembly", Some(1), "ms").with_samples(asm).with_notes(size.clone()),
        Row::new(preset, grains, "Cholesky factorization", Some(1), "ms").with_samples(fac).with_notes(format!(
            "{size}, factor {:.2} MB{}",
            net.factor_bytes() as f64 / 1e6,
            if net.is_supernodal() { " (supernodal)" } else { " (simplicial)" }
        )),
        Row::new(preset, grains, "solve, all surface grains", Some(1), "ms").with_samples(solve).with_notes(format!(
            "{} of {} surface grains as right-hand sides, residual check included",
            lb.loaded, lb.surface
        )),
    ])
}

/// A number with about three significant digits, plain decimal notation.
fn num(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let decimals = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.decimals$}")
}

/// The report as a PERF.md section: heading, one line of context, the table.
pub fn markdown(r: &Report) -> String {
    let features = ["avx2", "fma", "avx512f"]
        .iter()
        .map(|f| format!("{f} {}", if r.target_features.iter().any(|t| t == f) { "on" } else { "off" }))
        .collect::<Vec<_>>()
        .join(", ");
    let mut s = format!("## {}, commit {}: `granresp bench`\n\n", r.date, r.commit);
    s += &format!(
        "`{}`{}; median of {} runs with min and max. CPU {} ({} logical CPUs), load average at start {}; \
         compiled target features: {features}; faer sequential.\n\n",
        r.command,
        if r.quick { " (quick smoke run, not for comparison)" } else { "" },
        r.repeat,
        r.cpu,
        r.logical_cpus,
        r.load_average,
    );
    s += "| layer | grains | measurement | threads | median | min | max | unit | notes |\n";
    s += "| --- | ---: | --- | ---: | ---: | ---: | ---: | --- | --- |\n";
    for row in &r.rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            row.layer,
            row.grains,
            row.measurement,
            row.threads.map_or("-".to_string(), |t| t.to_string()),
            num(row.median),
            num(row.min),
            num(row.max),
            row.unit,
            row.notes
        );
    }
    s
}

/// Today's UTC date, `YYYY-MM-DD` (civil-from-days, proleptic Gregorian).
fn utc_date() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + (month <= 2) as i64;
    format!("{year:04}-{month:02}-{day:02}")
}

/// The commit this binary was built from (the build facts of [`Provenance`]), abbreviated,
/// `+dirty` when tracked files differed from it at build time; "unknown" outside a checkout.
fn build_commit() -> String {
    let p = Provenance::start(1);
    if p.git_commit == "unknown" {
        return p.git_commit;
    }
    let short: String = p.git_commit.chars().take(SHORT_COMMIT).collect();
    if p.git_dirty == Some(true) { format!("{short}+dirty") } else { short }
}

/// The first `model name` of /proc/cpuinfo, "unknown" elsewhere.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, m)| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".to_string())
}

/// The SIMD target features relevant to the kernels that this binary was compiled with.
fn target_features() -> Vec<String> {
    let all = [
        ("sse4.2", cfg!(target_feature = "sse4.2")),
        ("avx", cfg!(target_feature = "avx")),
        ("avx2", cfg!(target_feature = "avx2")),
        ("fma", cfg!(target_feature = "fma")),
        ("avx512f", cfg!(target_feature = "avx512f")),
        ("avx512dq", cfg!(target_feature = "avx512dq")),
        ("avx512vl", cfg!(target_feature = "avx512vl")),
    ];
    all.iter().filter(|f| f.1).map(|f| f.0.to_string()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each round runs every kind once, forwards then backwards, and files each result
    /// under its kind.
    #[test]
    fn paired_rounds_alternate_the_order_and_keep_each_kind_in_its_column() {
        let mut calls = Vec::new();
        let rounds = paired_rounds(3, 3, &mut |k| {
            calls.push(k);
            (10 * calls.len() + k) as f64
        });
        assert_eq!(calls, [0, 1, 2, 2, 1, 0, 0, 1, 2]);
        assert_eq!(rounds, [vec![10.0, 21.0, 32.0], vec![60.0, 51.0, 42.0], vec![70.0, 81.0, 92.0]]);
    }
}

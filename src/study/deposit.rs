//! Depositing a layer and running plain dynamics as library calls, each writing its files
//! into one output directory: a deposition writes `layer.ckpt`, `grains.csv`, `contacts.csv`
//! and `summary.json` (or `unfinished.ckpt` when it runs out of steps); a plain run of
//! explicit grains writes `final.csv`, `energy.csv` and `summary.json`. The dynamics is
//! [`crate::protocol`] and [`crate::engine`]; this module only sequences it and writes files.

use super::{StudyObserver, claim_out_dir, read_scene, thread_pool, write_json, write_text};
use crate::io::checkpoint;
use crate::io::contact_table::contact_table_string;
use crate::io::grain_table::{grain_table_string, read_grain_table};
use crate::io::provenance::Provenance;
use crate::io::summary::{RunFacts, RunSummary, summarize};
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::protocol::{RunError, Tolerances, realization_rng};
use crate::scene::Scene;
use crate::with_world;
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a deposition starts.
#[derive(Clone, Debug)]
pub enum DepositSource {
    /// A preset scene (`paper-400`, ...), with a seed.
    Preset(String, u64),
    /// A scene file, with a seed.
    Scene(PathBuf, u64),
    /// An unfinished deposition's checkpoint (its scene and seed are used).
    Resume(PathBuf),
}

/// What a finished run wrote.
pub struct RunOutputs {
    /// The run's `summary.json`.
    pub summary: RunSummary,
    /// The file names written into the output directory, `summary.json` last.
    pub files: Vec<&'static str>,
}

/// Writes the text files of a run atomically into `out`, then its summary.
fn write_run_outputs(out: &Path, files: Vec<(&'static str, String)>, summary: RunSummary) -> Result<RunOutputs> {
    for (name, text) in &files {
        write_text(&out.join(name), text)?;
    }
    write_json(&out.join("summary.json"), &summary)?;
    let files = files.iter().map(|f| f.0).chain(["summary.json"]).collect();
    Ok(RunOutputs { summary, files })
}

/// Rains the layer of `source` until static on `threads` workers (`max_steps` overrides
/// `equilibrium.max_steps`), recording `provenance`, and writes `layer.ckpt` and the run's files into `out`. A run that ends before the
/// criteria hold saves `out/unfinished.ckpt` and fails with the command that resumes it.
pub fn deposit(
    source: &DepositSource,
    max_steps: Option<u64>,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<RunOutputs> {
    let (mut layer, label) = match source {
        DepositSource::Preset(p, seed) => {
            (Layer::prepare(&Scene::preset(p)?, *seed)?, format!("deposit {p} seed {seed}"))
        }
        DepositSource::Scene(f, seed) => {
            (Layer::prepare(&read_scene(f)?, *seed)?, format!("deposit {} seed {seed}", f.display()))
        }
        DepositSource::Resume(c) => {
            let l = checkpoint::load(c)?;
            let label = format!("deposit --resume {} (seed {})", c.display(), l.seed);
            (l, label)
        }
    };
    // An override of this invocation only: the saved scene keeps its own step budget.
    let mut tol = Tolerances::deposition(&layer.scene);
    if let Some(m) = max_steps {
        anyhow::ensure!(m > 0, "--max-steps: must be at least 1");
        tol.equilibrium.max_steps = m;
    }
    let _lock = claim_out_dir(out)?;
    let pool = thread_pool(threads)?;
    let start = Instant::now();
    let result = pool.install(|| layer.settle(&tol, &mut |s| observer.relaxing(&label, 0, s)));
    observer.relaxed();
    let outcome = match result {
        Ok(o) => o,
        Err(e @ RunError::NotStatic { .. }) => {
            let path = out.join("unfinished.ckpt");
            checkpoint::save(&layer, &path).with_context(|| format!("{}: cannot write", path.display()))?;
            bail!(
                "{e}; state saved, continue with: granresp deposit --resume {} --out {}",
                path.display(),
                out.display()
            );
        }
        Err(e) => return Err(e.into()),
    };
    let summary = summarize(
        &layer,
        RunFacts {
            command: &label,
            steps: outcome.steps,
            wall_s: start.elapsed().as_secs_f64(),
            cpu_s: cpu_seconds(),
            threads,
            criteria: Some(outcome.criteria),
            provenance,
        },
    );
    let ckpt = out.join("layer.ckpt");
    checkpoint::save(&layer, &ckpt).with_context(|| format!("{}: cannot write", ckpt.display()))?;
    let (grains, contacts) = with_world!(&layer.world, w => (
        grain_table_string(&w.grains().records_by_tag()),
        contact_table_string(w.grains(), &w.contacts()),
    ));
    write_run_outputs(out, vec![("grains.csv", grains), ("contacts.csv", contacts)], summary)
}

/// Runs the explicit grains of the table `grains` in the scene file `scene` (which must set
/// `layer.width`) for `steps` steps on `threads` workers, with a line of `energy.csv` every
/// `energy_every` steps, recording `provenance`, and writes `final.csv`, `energy.csv` and `summary.json` into `out`.
pub fn run_grains(
    scene_path: &Path,
    grains: &Path,
    steps: u64,
    energy_every: u64,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
) -> Result<RunOutputs> {
    let scene = read_scene(scene_path)?;
    anyhow::ensure!(
        scene.layer.width > 0.0,
        "{}: layer.width: must be set (> 0) for a run of explicit grains",
        scene_path.display()
    );
    anyhow::ensure!(energy_every > 0, "--energy-every: must be at least 1");
    let records = read_grain_table(grains)?;
    let mut layer = Layer::from_records(&scene, 0, realization_rng(0), &records)
        .with_context(|| format!("{}", scene_path.display()))?;
    let _lock = claim_out_dir(out)?;
    let pool = thread_pool(threads)?;
    let start = Instant::now();
    let mut energy = String::from("step,time,kinetic,elastic,potential\n");
    pool.install(|| {
        with_world!(&mut layer.world, w => {
            let mut line = |w: &crate::engine::World<_>| {
                let _ = writeln!(energy, "{},{:?},{:?},{:?},{:?}", w.step_count(), w.step_count() as f64 * w.dt(),
                    w.kinetic_energy(), w.elastic_energy(), w.potential_energy());
            };
            line(w);
            let mut done = 0;
            while done < steps {
                let n = energy_every.min(steps - done);
                w.run(n);
                done += n;
                line(w);
            }
        })
    });
    let summary = summarize(
        &layer,
        RunFacts {
            command: &format!("run {} --grains {}", scene_path.display(), grains.display()),
            steps,
            wall_s: start.elapsed().as_secs_f64(),
            cpu_s: cpu_seconds(),
            threads,
            criteria: None,
            provenance,
        },
    );
    let final_table = with_world!(&layer.world, w => grain_table_string(&w.grains().records_by_tag()));
    write_run_outputs(out, vec![("final.csv", final_table), ("energy.csv", energy)], summary)
}

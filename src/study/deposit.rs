//! Depositing a layer and running plain dynamics as library calls, each writing its files
//! into one output directory: a deposition writes `layer.ckpt`, `grains.csv`, `contacts.csv`
//! `log.csv` and `summary.json` (and `partial.ckpt` while it runs, or when it runs out of
//! steps or is stopped); a plain run of
//! explicit grains writes `final.csv`, `energy.csv` and `summary.json`. The dynamics is
//! [`crate::protocol`] and [`crate::engine`]; this module only sequences it and writes files.

use super::{
    CheckpointPolicy, Interrupted, StudyObserver, claim_out_dir, read_scene, thread_pool, write_json, write_text,
};
use crate::io::checkpoint;
use crate::io::contact_table::contact_table_string;
use crate::io::grain_table::{grain_table_string, read_grain_table};
use crate::io::partial;
use crate::io::provenance::Provenance;
use crate::io::run_log::{EnergyLine, RunLog};
use crate::io::summary::{RunFacts, RunSummary, summarize};
use crate::io::table::{Row, append_row};
use crate::process::cpu_seconds;
use crate::protocol::grain_check::{check_overlaps, fit_to_scene};
use crate::protocol::layer::Layer;
use crate::protocol::{Advance, EquilibriumMonitor, RunError, RunState, Tolerances, realization_rng};
use crate::scene::Scene;
use crate::with_world;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Where a deposition starts.
#[derive(Clone, Debug)]
pub enum DepositSource {
    /// A preset scene (`paper-400`, ...), with a seed.
    Preset(String, u64),
    /// A scene file, with a seed.
    Scene(PathBuf, u64),
    /// An unfinished deposition's partial checkpoint (its scene, seed and run state are used).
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

/// The layer and the run state a `--resume` continues: a partial checkpoint's, or a layer
/// checkpoint that is not static yet (an older build's `unfinished.ckpt`), which starts a
/// new run. A finished layer is refused.
fn resumed(path: &Path) -> Result<(Layer, Option<(RunState, u64)>)> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let name = path.display().to_string();
    if partial::is_partial(&bytes) || !checkpoint::is_layer_checkpoint(&bytes) {
        let p = partial::run_from_bytes(&bytes, &name)?;
        anyhow::ensure!(p.kind == "deposit", "{name}: a partial checkpoint of a {} run, not of a deposition", p.kind);
        return Ok((p.layer, Some((p.run, p.log_len))));
    }
    let layer = checkpoint::from_bytes(&bytes, &name)?;
    let tol = Tolerances::deposition(&layer.scene);
    let p = &tol.equilibrium;
    let c = with_world!(&layer.world, w => EquilibriumMonitor::default().test(w, p, tol.energy_unit, 0.0));
    let at_rest = c.sliding_contacts == 0
        && c.bottom_force_rel_error <= p.bottom_force_tol
        && c.min_contacts >= p.min_contacts
        && c.kinetic_energy_per_grain <= p.kinetic_energy_tol;
    anyhow::ensure!(
        !at_rest,
        "{name}: a finished layer (its criteria hold), not a partial checkpoint: nothing to resume (respond it with granresp respond --layer {name})"
    );
    Ok((layer, None))
}

/// Rains the layer of `source` until static on `threads` workers (`max_steps` overrides
/// `equilibrium.max_steps` for this invocation only) and writes `layer.ckpt`, `log.csv` and
/// the run's files into `out`. Every `ckpt.every_s` seconds, at a test boundary, the run's
/// state goes to `out/partial.ckpt`; a run that ends before the criteria hold, or that the
/// observer asks to stop, saves it too and fails with the command that resumes it. A
/// finished run removes `partial.ckpt` (and an older build's `unfinished.ckpt`). The summary
/// records `provenance`.
pub fn deposit(
    source: &DepositSource,
    max_steps: Option<u64>,
    ckpt: CheckpointPolicy,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<RunOutputs> {
    let (mut layer, label, state) = match source {
        DepositSource::Preset(p, seed) => {
            (Layer::prepare(&Scene::preset(p)?, *seed)?, format!("deposit {p} seed {seed}"), None)
        }
        DepositSource::Scene(f, seed) => {
            (Layer::prepare(&read_scene(f)?, *seed)?, format!("deposit {} seed {seed}", f.display()), None)
        }
        DepositSource::Resume(c) => {
            let (l, state) = resumed(c)?;
            let label = format!("deposit --resume {} (seed {})", c.display(), l.seed);
            (l, label, state)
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
    let dt = with_world!(&layer.world, w => w.dt());
    let log_path = out.join("log.csv");
    let cannot = |p: &Path| format!("{}: cannot write", p.display());
    let (mut log, mut run) = match state {
        Some((run, log_len)) => {
            let (log, kept) = RunLog::resume(&log_path, log_len, dt).with_context(|| cannot(&log_path))?;
            if !kept {
                observer.aside(&format!(
                    "{}: not the log of this run (missing or shorter); it restarts at step {}",
                    log_path.display(),
                    with_world!(&layer.world, w => w.step_count())
                ));
            }
            (log, run)
        }
        None => (
            RunLog::create(&log_path, dt).with_context(|| cannot(&log_path))?,
            with_world!(&layer.world, w => RunState::start(w, &tol, 0.0)),
        ),
    };
    let partial_path = out.join("partial.ckpt");
    let resume_cmd = format!("granresp deposit --resume {} --out {}", partial_path.display(), out.display());
    let every = Duration::from_secs_f64(ckpt.every_s);
    let mut log_error = None;
    let outcome = loop {
        let since = Instant::now();
        let result = pool.install(|| {
            with_world!(&mut layer.world, w => run.advance(
                w,
                &tol,
                0.0,
                &mut |s| {
                    observer.relaxing(&label, 0, s);
                    if let Err(e) = log.line(s) {
                        log_error.get_or_insert(e);
                    }
                },
                &mut |_| since.elapsed() >= every || observer.stop_requested(),
                |w, n| w.run(n),
            ))
        });
        if let Some(e) = log_error.take() {
            return Err(e).with_context(|| cannot(&log_path));
        }
        let save = |layer: &Layer, run: &RunState, log: &mut RunLog| -> Result<()> {
            let len = log.sync().with_context(|| cannot(&log_path))?;
            partial::save_run(&partial_path, "deposit", layer, run, len).with_context(|| cannot(&partial_path))
        };
        match result {
            Ok(Advance::Done(o)) => break o,
            Ok(Advance::Paused) => {
                save(&layer, &run, &mut log)?;
                if observer.stop_requested() {
                    observer.relaxed();
                    return Err(Interrupted { saved: partial_path.clone(), resume: Some(resume_cmd) }.into());
                }
            }
            Err(e @ RunError::NotStatic { .. }) => {
                observer.relaxed();
                save(&layer, &run, &mut log)?;
                let more = match max_steps {
                    Some(_) => String::new(),
                    None => format!(" --max-steps {}", 2 * tol.equilibrium.max_steps),
                };
                bail!("{e}; state saved, continue with: {resume_cmd}{more}");
            }
            Err(e) => return Err(e.into()),
        }
    };
    observer.relaxed();
    log.sync().with_context(|| cannot(&log_path))?;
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
    let mut outputs = write_run_outputs(out, vec![("grains.csv", grains), ("contacts.csv", contacts)], summary)?;
    outputs.files.insert(0, "log.csv");
    for stale in ["partial.ckpt", "unfinished.ckpt"] {
        let p = out.join(stale);
        if p.exists() {
            std::fs::remove_file(&p).with_context(|| format!("{}: cannot remove", p.display()))?;
        }
    }
    Ok(outputs)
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
    let records = fit_to_scene(&scene, &records).with_context(|| format!("{}", grains.display()))?;
    let mut layer = Layer::from_records(&scene, 0, realization_rng(0), &records)
        .with_context(|| format!("{}", scene_path.display()))?;
    with_world!(&layer.world, w => check_overlaps(w, &scene)).with_context(|| format!("{}", grains.display()))?;
    let _lock = claim_out_dir(out)?;
    let pool = thread_pool(threads)?;
    let start = Instant::now();
    let mut energy = format!("{}\n", EnergyLine::header());
    pool.install(|| {
        with_world!(&mut layer.world, w => {
            let mut line = |w: &crate::engine::World<_>| {
                append_row(&mut energy, &EnergyLine { step: w.step_count(), time: w.step_count() as f64 * w.dt(),
                    kinetic: w.kinetic_energy(), elastic: w.elastic_energy(), potential: w.potential_energy() });
            };
            line(w);
            let mut done = 0;
            while done < steps {
                let n = energy_every.min(steps - done);
                w.run(n);
                done += n;
                line(w);
                if let Some(tag) = w.first_non_finite() {
                    let row = w.grains().row_of[tag as usize] as usize;
                    let (x, y) = (w.grains().x[row], w.grains().y[row]);
                    anyhow::bail!(
                        "blew up by step {}: grain {tag} (at x = {x:?}, y = {y:?}) has a non-finite position, velocity or force; likely cause: the time step is too large for the stiffness (try a larger numerics.steps_per_contact)",
                        w.step_count()
                    );
                }
            }
            Ok(())
        })
    })?;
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

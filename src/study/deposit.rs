//! Depositing a layer and running plain dynamics as library calls, each writing its files
//! into one output directory: a deposition writes `layer.ckpt`, `grains.csv`, `contacts.csv`
//! `log.csv` and `summary.json` (and `partial.ckpt` while it runs, or when it runs out of
//! steps or is stopped); a plain run of
//! explicit grains writes `final.csv`, `energy.csv` and `summary.json`. The dynamics is
//! [`crate::protocol`] and [`crate::engine`]; this module only sequences it and writes files.

use super::checkpointed::{RunFiles, open_log, relax_saving};
use super::{
    CheckpointPolicy, Interrupted, StudyObserver, claim_out_dir, make_out_dir, read_scene, thread_pool, write_json,
    write_text,
};
use crate::io::append_log::AppendLog;
use crate::io::checkpoint;
use crate::io::checkpoint::Realization;
use crate::io::contact_table::contact_table_string;
use crate::io::dump::{DumpOptions, Dumper};
use crate::io::grain_table::{grain_table_string, read_grain_table};
use crate::io::input_file::read_checkpoint_bytes;
use crate::io::partial::{self, PlainRun};
use crate::io::provenance::Provenance;
use crate::io::run_log::{EnergyLine, RunLog};
use crate::io::summary::{RunFacts, RunSummary, summarize};
use crate::io::table::{Row, append_row};
use crate::process::cpu_seconds;
use crate::protocol::grain_check::{check_overlaps, fit_to_scene};
use crate::protocol::layer::Layer;
use crate::protocol::{EquilibriumMonitor, RunError, RunState, Status, Tolerances, realization_rng};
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
    /// A layer made elsewhere (an import), with the label of its run.
    Layer(Box<Layer>, String),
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
    let bytes = read_checkpoint_bytes(path).with_context(|| format!("{}: cannot read", path.display()))?;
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
/// records `provenance`. `dump` asks for visualisation frames in `out/dump/` ([`Dumper`]).
#[allow(clippy::too_many_arguments)] // the options of one run; the groups have no other use
pub fn deposit(
    source: &DepositSource,
    max_steps: Option<u64>,
    ckpt: CheckpointPolicy,
    dump: &DumpOptions,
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
        DepositSource::Layer(l, label) => ((**l).clone(), label.clone(), None),
    };
    // An override of this invocation only: the saved scene keeps its own step budget.
    let mut tol = Tolerances::deposition(&layer.scene);
    if let Some(m) = max_steps {
        let every = tol.equilibrium.check_interval;
        anyhow::ensure!(
            m >= every,
            "--max-steps: {m} is below equilibrium.check_interval = {every} (the criteria are tested every check_interval steps); allowed: at least {every}"
        );
        tol.equilibrium.max_steps = m;
    }
    let claim = claim_out_dir(out, false)?;
    let pool = thread_pool(threads)?;
    let start = Instant::now();
    let partial_path = out.join("partial.ckpt");
    let log_path = out.join("log.csv");
    let files = RunFiles { partial: &partial_path, kind: "deposit", log: &log_path };
    let resume_cmd = format!("granresp deposit --resume {} --out {}", partial_path.display(), out.display());
    let step = with_world!(&layer.world, w => w.step_count());
    let (mut run, log_len) = match state {
        Some((run, len)) => (run, Some(len)),
        None => {
            // A sheared layer's rain and shear (not resumable mid-way: a kill restarts them).
            layer.prepare_history(&mut |s| observer.relaxing(&label, 0, s))?;
            (with_world!(&layer.world, w => RunState::start(w, &tol, 0.0)), None)
        }
    };
    let mut log = open_log(files, log_len, step, observer)?;
    let mut dumper = with_world!(&layer.world, w => Dumper::start(dump, out, w, None))?;
    let result = pool.install(|| {
        relax_saving(
            &mut layer,
            &mut run,
            &tol,
            0.0,
            files,
            &mut log,
            ckpt,
            &mut dumper,
            &mut |s| observer.relaxing(&label, 0, s),
            &|| observer.stop_requested(),
        )
    });
    observer.relaxed();
    let outcome = match result {
        Ok(o) => o,
        Err(e) if e.is::<Interrupted>() => {
            return Err(Interrupted { saved: partial_path.clone(), resume: Some(resume_cmd) }.into());
        }
        Err(e) if matches!(e.downcast_ref::<RunError>(), Some(RunError::NotStatic { .. })) => {
            let more = match max_steps {
                Some(_) => String::new(),
                None => format!(" --max-steps {}", 2 * tol.equilibrium.max_steps),
            };
            bail!("{e}; state saved, continue with: {resume_cmd}{more}");
        }
        Err(e) => return Err(e),
    };
    with_world!(&layer.world, w => dumper.finish(w))?;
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
    remove_partials(out)?;
    claim.commit("deposit")?;
    outputs.files.push(crate::io::output_set::MANIFEST);
    Ok(outputs)
}

/// The static layer of realization `seed` of `scene` in `dir` (named by its `layer.ckpt`):
/// the checkpoint if it is there (refused when it holds another scene or seed), else
/// deposited there with `log.csv` beside and `partial.ckpt` every `ckpt.every_s` seconds,
/// continuing from a `partial.ckpt` of this scene and seed that a killed run left. Progress
/// goes to `observer` as layer `index`; a stop request saves and fails with [`Interrupted`].
pub fn deposited_layer(
    scene: &Scene,
    seed: u64,
    dir: &Path,
    ckpt: CheckpointPolicy,
    index: usize,
    observer: &dyn StudyObserver,
) -> Result<(String, Layer)> {
    let path = dir.join("layer.ckpt");
    let name = path.display().to_string();
    if path.exists() {
        let layer = checkpoint::load(&path)?;
        anyhow::ensure!(
            layer.scene == *scene && layer.seed == seed,
            "{name}: the checkpoint holds another scene or seed than this study asks for; remove it or use another --out"
        );
        return Ok((name, layer));
    }
    make_out_dir(dir)?;
    let partial_path = dir.join("partial.ckpt");
    let log_path = dir.join("log.csv");
    let files = RunFiles { partial: &partial_path, kind: "deposit", log: &log_path };
    let tol = Tolerances::deposition(scene);
    let (mut layer, mut run, log_len) = match partial::load_run(&partial_path) {
        Ok(p) if p.kind == "deposit" && p.layer.scene == *scene && p.layer.seed == seed => {
            let step = with_world!(&p.layer.world, w => w.step_count());
            observer.aside(&format!("{}: continuing the deposition at step {step}", partial_path.display()));
            (p.layer, p.run, Some(p.log_len))
        }
        _ => {
            let mut layer = Layer::prepare(scene, seed)?;
            layer.prepare_history(&mut |s| observer.relaxing(&format!("prepare seed {seed}"), index, s))?;
            let run = with_world!(&layer.world, w => RunState::start(w, &tol, 0.0));
            (layer, run, None)
        }
    };
    let step = with_world!(&layer.world, w => w.step_count());
    let mut log = open_log(files, log_len, step, observer)?;
    let label = format!("deposit seed {seed}");
    relax_saving(
        &mut layer,
        &mut run,
        &tol,
        0.0,
        files,
        &mut log,
        ckpt,
        &mut Dumper::off(),
        &mut |s| observer.relaxing(&label, index, s),
        &|| observer.stop_requested(),
    )
    .with_context(|| format!("depositing {name}"))?;
    checkpoint::save(&layer, &path).with_context(|| format!("{name}: cannot write"))?;
    remove_partials(dir)?;
    Ok((name, layer))
}

/// Removes the partial checkpoints of a finished deposition in `dir` (and an older build's
/// `unfinished.ckpt`).
fn remove_partials(dir: &Path) -> Result<()> {
    for stale in ["partial.ckpt", "unfinished.ckpt"] {
        let p = dir.join(stale);
        if p.exists() {
            std::fs::remove_file(&p).with_context(|| format!("{}: cannot remove", p.display()))?;
        }
    }
    Ok(())
}

/// Where a plain run of explicit grains starts.
#[derive(Clone, Debug)]
pub enum RunSource {
    /// The grain table `grains` in the scene file `scene` (which must set `layer.width`),
    /// run for `steps` steps with a line of `energy.csv` and `log.csv` every `energy_every`.
    Grains {
        /// The scene file.
        scene: PathBuf,
        /// The grain table.
        grains: PathBuf,
        /// Steps to run.
        steps: u64,
        /// Steps between two lines of `energy.csv` and `log.csv`.
        energy_every: u64,
    },
    /// A stopped run's partial checkpoint (its scene, grains and budget are used).
    Resume(PathBuf),
}

/// The layer, run state and budget of a plain run from `source`, and its label.
fn plain_start(source: &RunSource) -> Result<(Layer, RunState, PlainRun, String)> {
    match source {
        RunSource::Grains { scene: scene_path, grains, steps, energy_every } => {
            let scene = read_scene(scene_path)?;
            anyhow::ensure!(
                scene.layer.width > 0.0,
                "{}: layer.width: must be set (> 0) for a run of explicit grains",
                scene_path.display()
            );
            anyhow::ensure!(*energy_every > 0, "--energy-every: must be at least 1");
            let records = read_grain_table(grains)?;
            let records = fit_to_scene(&scene, &records).with_context(|| format!("{}", grains.display()))?;
            check_overlaps(&scene, &records).with_context(|| format!("{}", grains.display()))?;
            let layer = Layer::from_records(&scene, 0, realization_rng(0), &records)
                .with_context(|| format!("{}", scene_path.display()))?;
            let tol = Tolerances::deposition(&scene);
            let run = with_world!(&layer.world, w => RunState::start(w, &tol, 0.0));
            let plain = PlainRun { steps: *steps, energy_every: *energy_every, energy_len: 0, log_len: 0 };
            Ok((layer, run, plain, format!("run {} --grains {}", scene_path.display(), grains.display())))
        }
        RunSource::Resume(path) => {
            let (layer, run, plain) = partial::load_plain(path)?;
            Ok((layer, run, plain, format!("run --resume {}", path.display())))
        }
    }
}

/// Runs the explicit grains of `source` on `threads` workers, recording `provenance`, and
/// writes `final.csv`, `energy.csv` (kinetic, elastic and potential energy), `log.csv` (the
/// five criteria, as a deposition logs them) and `summary.json` into `out`. Every
/// `ckpt.every_s` seconds, at a line of the logs, the run's state goes to
/// `out/partial.ckpt`; a stop request saves it and fails with [`Interrupted`] and the command
/// that continues the run bit-identically. A finished run removes `partial.ckpt`.
#[allow(clippy::too_many_arguments)] // the options of one run; the groups have no other use
pub fn run_grains(
    source: &RunSource,
    ckpt: CheckpointPolicy,
    dump: &DumpOptions,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<RunOutputs> {
    let (mut layer, mut run, mut plain, label) = plain_start(source)?;
    let resumed = matches!(source, RunSource::Resume(_));
    let claim = claim_out_dir(out, false)?;
    let pool = thread_pool(threads)?;
    let start = Instant::now();
    let (energy_path, log_path, partial_path) = (out.join("energy.csv"), out.join("log.csv"), out.join("partial.ckpt"));
    let cannot = |p: &Path| format!("{}: cannot write", p.display());
    let step = with_world!(&layer.world, w => w.step_count());
    let mut energy = match resumed {
        true => {
            let (e, kept) = AppendLog::resume(&energy_path, plain.energy_len, &EnergyLine::header())
                .with_context(|| cannot(&energy_path))?;
            if !kept {
                observer.aside(&format!(
                    "{}: not the energy log of this run (missing or shorter); it restarts at step {step}",
                    energy_path.display()
                ));
            }
            e
        }
        false => AppendLog::create(&energy_path, &EnergyLine::header()).with_context(|| cannot(&energy_path))?,
    };
    let files = RunFiles { partial: &partial_path, kind: "run", log: &log_path };
    let mut log = open_log(files, resumed.then_some(plain.log_len), step, observer)?;
    let tol = Tolerances::deposition(&layer.scene);
    let mut monitor = EquilibriumMonitor::with_previous(run.previous_contacts.take());
    let every = Duration::from_secs_f64(ckpt.every_s);
    let resume_cmd = format!("granresp run --resume {} --out {}", partial_path.display(), out.display());
    let Layer { scene, seed, rng, world } = &mut layer;
    let real = Realization { scene, seed: *seed, rng };
    pool.install(|| {
        with_world!(world, w => {
            type Logs<'a> = (&'a mut AppendLog, &'a mut RunLog);
            let lines = |w: &crate::engine::World<_>, monitor: &mut EquilibriumMonitor, (energy, log): Logs| -> Result<Status> {
                let mut e = String::new();
                append_row(&mut e, &EnergyLine { step: w.step_count(), time: w.time(),
                    kinetic: w.kinetic_energy(), elastic: w.elastic_energy(), potential: w.potential_energy() });
                energy.line(e.trim_end_matches('\n')).with_context(|| cannot(&energy_path))?;
                let criteria = monitor.test(w, &tol.equilibrium, tol.energy_unit, 0.0);
                let status =
                    Status { step: w.step_count(), time: w.time(), criteria, elapsed_s: start.elapsed().as_secs_f64() };
                log.line(&status).with_context(|| cannot(&log_path))?;
                Ok(status)
            };
            if !resumed {
                lines(w, &mut monitor, (&mut energy, &mut log))?;
            }
            let mut dumper = Dumper::start(dump, out, w, None)?;
            let mut since = Instant::now();
            while w.step_count() < plain.steps {
                dumper.run(w, plain.energy_every.min(plain.steps - w.step_count()));
                let status = lines(w, &mut monitor, (&mut energy, &mut log))?;
                observer.relaxing(&label, 0, &status);
                if let Some(tag) = w.first_non_finite() {
                    let row = w.grains().row_of[tag as usize] as usize;
                    let (x, y) = (w.grains().x[row], w.grains().y[row]);
                    observer.relaxed();
                    anyhow::bail!(
                        "blew up by step {}: grain {tag} (at x = {x:?}, y = {y:?}) has a non-finite position, velocity or force; likely cause: the time step is too large for the stiffness (try a larger numerics.steps_per_contact)",
                        w.step_count()
                    );
                }
                let stop = observer.stop_requested();
                if (since.elapsed() >= every || stop) && w.step_count() < plain.steps {
                    let previous = std::mem::take(&mut monitor).into_previous();
                    run.previous_contacts = previous.clone();
                    monitor = EquilibriumMonitor::with_previous(previous);
                    plain.energy_len = energy.sync().with_context(|| cannot(&energy_path))?;
                    plain.log_len = log.sync().with_context(|| cannot(&log_path))?;
                    partial::save_plain(&partial_path, real, w, &run, &plain).with_context(|| cannot(&partial_path))?;
                    since = Instant::now();
                    if stop {
                        observer.relaxed();
                        return Err(Interrupted { saved: partial_path.clone(), resume: Some(resume_cmd.clone()) }.into());
                    }
                }
            }
            observer.relaxed();
            dumper.finish(w)
        })
    })?;
    energy.sync().with_context(|| cannot(&energy_path))?;
    log.sync().with_context(|| cannot(&log_path))?;
    let summary = summarize(
        &layer,
        RunFacts {
            command: &label,
            steps: plain.steps - step,
            wall_s: start.elapsed().as_secs_f64(),
            cpu_s: cpu_seconds(),
            threads,
            criteria: None,
            provenance,
        },
    );
    let final_table = with_world!(&layer.world, w => grain_table_string(&w.grains().records_by_tag()));
    let mut outputs = write_run_outputs(out, vec![("final.csv", final_table)], summary)?;
    outputs.files.splice(1..1, ["energy.csv", "log.csv"]);
    remove_partials(out)?;
    claim.commit("run")?;
    outputs.files.push(crate::io::output_set::MANIFEST);
    Ok(outputs)
}

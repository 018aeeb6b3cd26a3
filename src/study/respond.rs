//! Responding deposited layers and writing their outputs: relax the references, choose the
//! overload points, run the study, and write `points.csv`, `ensemble.csv`, the figures and
//! `summary.json` into one directory. The physics is [`crate::response`]; this module only
//! sequences it and writes the files.

use super::checkpointed::{RunFiles, open_log, relax_saving};
use super::{CheckpointPolicy, Interrupted, StudyObserver, claim_out_dir, thread_pool, write_json, write_text};
use crate::engine::Tag;
use crate::engine::{AnyWorld, World};
use crate::io::checkpoint;
use crate::io::dump::{DumpOptions, Dumper};
use crate::io::ensemble_table::ensemble_csv;
use crate::io::figures::{NetworkUnits, ensemble_profiles, layer_network, response_network_of};
use crate::io::partial;
use crate::io::points_table::points_csv;
use crate::io::provenance::{Provenance, WithProvenance};
use crate::io::run_log::RunLog;
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::protocol::{Outcome, RunError, RunState, Status, Tolerances};
use crate::response::overload::Reference;
use crate::response::overload::ResponseSetup;
use crate::response::report::{PointSummary, ResponseSummary};
use crate::response::study::{AnyReference, Method, PointChoice, PointStore, StudyError, run_study};
use crate::scene::{Scene, Units};
use crate::stress::profiles::PAPER_WINDOW_OVER_Z;
use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// What a response study asks for (the options of `granresp respond` and `sweep`).
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseOptions {
    /// Overload `F0` in mean grain weights (None: the scene's `overload.f0`).
    pub f0_weights: Option<f64>,
    /// Depths `z/h` of the line probes (1 = the bottom).
    pub depths_over_h: Vec<f64>,
    /// Probe length rule `l = window_over_z * z`.
    pub window_over_z: f64,
    /// Overload points: surface grains about this many mean diameters apart.
    pub spacing_over_mean_d: f64,
    /// Overload exactly these grain tags instead.
    pub points: Option<Vec<u32>>,
    /// MD or the exact linear response.
    pub method: Method,
    /// Relax every MD response to rest, without the final static solve.
    pub md_to_rest: bool,
    /// Let the static solves finish contacts creeping at the Coulomb limit
    /// (`equilibrium.static_solve_creep = true`); false keeps the layer's scene value.
    pub static_solve_creep: bool,
    /// The overload runs' `overload.time_step_factor` (None: the layer's scene value).
    pub time_step_factor: Option<f64>,
    /// Draw the figures.
    pub figures: bool,
}

impl Default for ResponseOptions {
    /// The paper's study: the scene's `F0`, four depths, `l = 0.77 z`, points `6 <D>` apart, MD.
    fn default() -> ResponseOptions {
        ResponseOptions {
            f0_weights: None,
            depths_over_h: vec![0.25, 0.5, 0.75, 1.0],
            window_over_z: PAPER_WINDOW_OVER_Z,
            spacing_over_mean_d: 6.0,
            points: None,
            method: Method::Md,
            md_to_rest: false,
            static_solve_creep: false,
            time_step_factor: None,
            figures: true,
        }
    }
}

impl ResponseOptions {
    /// What a figure says of these options: `F0 = 5 <m>g, l = 0.77 z, MD + static solve`
    /// (`f0_weights` the overload in mean weights).
    pub fn describe(&self, f0_weights: f64) -> String {
        format!("F0 = {f0_weights} <m>g, l = {} z, {}", self.window_over_z, self.method_label())
    }

    /// The method in words: `MD + static solve`, `MD to rest` or `linear response`.
    pub fn method_label(&self) -> &'static str {
        match (self.method, self.md_to_rest) {
            (Method::Linear, _) => "linear response",
            (Method::Md, true) => "MD to rest",
            (Method::Md, false) => "MD + static solve",
        }
    }

    /// The layer's scene with the relaxation these options ask for.
    fn scene_for(&self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        if self.md_to_rest {
            s.overload.static_solve_quiet_tests = 0;
        }
        s.equilibrium.static_solve_creep |= self.static_solve_creep;
        if let Some(f) = self.time_step_factor {
            s.overload.time_step_factor = f;
        }
        s
    }

    /// The checked measurement setup on layers of `scene`, and `F0` in mean weights.
    pub fn setup(&self, scene: &Scene) -> Result<(ResponseSetup, f64)> {
        let f0_weights = self.f0_weights.unwrap_or(scene.overload.f0);
        anyhow::ensure!(f0_weights.is_finite() && f0_weights > 0.0, "--f0: must be a number > 0, got {f0_weights}");
        anyhow::ensure!(
            self.window_over_z.is_finite() && self.window_over_z > 0.0,
            "--window-over-z: must be > 0, got {}",
            self.window_over_z
        );
        for (k, &d) in self.depths_over_h.iter().enumerate() {
            anyhow::ensure!(d > 0.0 && d <= 1.0, "--depths: each z/h must be in (0, 1], got {d}");
            anyhow::ensure!(
                !self.depths_over_h[..k].contains(&d),
                "--depths: {d} is given twice (a point would count twice in the ensemble)"
            );
        }
        anyhow::ensure!(self.spacing_over_mean_d > 0.0, "--spacing: must be > 0, got {}", self.spacing_over_mean_d);
        if let Some(f) = self.time_step_factor {
            self.scene_for(scene).validate().map_err(|e| anyhow::anyhow!("--time-step-factor {f}: {e}"))?;
        }
        let setup = ResponseSetup::from_weights(
            f0_weights,
            scene.mean_weight(),
            self.depths_over_h.clone(),
            self.window_over_z,
        );
        Ok((setup, f0_weights))
    }
}

/// Responds the layer checkpoint `layer` on `threads` workers into `out` (see [`respond_layers`]).
#[allow(clippy::too_many_arguments)] // the options of one run; the groups have no other use
pub fn respond_checkpoint(
    layer: &Path,
    opts: &ResponseOptions,
    ckpt: CheckpointPolicy,
    dump: &DumpOptions,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<ResponseSummary> {
    let layers = [(layer.display().to_string(), checkpoint::load(layer)?)];
    refuse_loaded(&layers[0].0, &layers[0].1)?;
    // Every option is checked before anything is created.
    let scene = &layers[0].1.scene;
    opts.setup(scene)?;
    point_choice(&layers, opts, scene.mean_diameter())?;
    anyhow::ensure!(
        !dump.is_on() || opts.method == Method::Md,
        "--dump: the linear method has no run to dump (use --method md)"
    );
    let claim = claim_out_dir(out, false)?;
    let pool = thread_pool(threads)?;
    let cmd = format!("respond --layer {}", layer.display());
    let summary =
        pool.install(|| respond_layers(&layers, opts, ckpt, dump, out, &cmd, threads, provenance, observer))?;
    claim.commit("respond")?;
    Ok(summary)
}

/// Refuses a layer that carries external loads: a layer to respond is at rest under its
/// weight alone (its reference could never meet criterion 3 otherwise).
fn refuse_loaded(name: &str, layer: &Layer) -> Result<()> {
    crate::with_world!(&layer.world, w => {
        let g = w.grains();
        if let Some(k) = (0..g.len()).find(|&k| g.ext_fx[k] != 0.0 || g.ext_fy[k] != 0.0) {
            bail!(
                "{name}: grain {} carries an external load ({:?}, {:?}); a layer to respond carries none",
                g.tag[k], g.ext_fx[k], g.ext_fy[k]
            );
        }
    });
    Ok(())
}

/// The partial state of a response study in `out/partial/`: each relaxed reference
/// (`reference-K.ckpt`, a layer checkpoint), a reference run's partial checkpoint while it
/// relaxes (`reference-K.partial.ckpt`), each finished point (`point-N.ckpt`), a point's
/// run saved part way every `every` (`point-N.partial.ckpt`), and `key.txt` naming the
/// study it belongs to (options and input layers); the logs go to `out/logs/`.
struct Store<'a> {
    dir: PathBuf,
    logs: PathBuf,
    /// Scene of the saved layer images: the response runs' scene
    /// ([`crate::scene::Scene::response_scene`]).
    scene: Scene,
    /// Seed and stream of the saved layer images (the first layer's; the world is the point's).
    seed: u64,
    rng: &'a rand_chacha::ChaCha8Rng,
    every: Duration,
    observer: &'a dyn StudyObserver,
    /// The logs of the points running now.
    open_logs: Mutex<BTreeMap<usize, RunLog>>,
    error: Mutex<Option<String>>,
}

impl Store<'_> {
    fn failed(&self, what: String) {
        self.error.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(what);
    }

    /// The first write that failed, as an error.
    fn check(&self) -> Result<()> {
        match self.error.lock().unwrap_or_else(|e| e.into_inner()).take() {
            Some(e) => bail!("{e}"),
            None => Ok(()),
        }
    }

    fn point_path(&self, n: usize) -> PathBuf {
        self.dir.join(format!("point-{n}.ckpt"))
    }

    fn paused_path(&self, n: usize) -> PathBuf {
        self.dir.join(format!("point-{n}.partial.ckpt"))
    }

    fn log_path(&self, n: usize) -> PathBuf {
        self.logs.join(format!("point-{n}.log.csv"))
    }

    /// The layer image of a point's world: the response scene, the first layer's seed and stream.
    fn image(&self, loaded: &AnyWorld) -> Layer {
        Layer { scene: self.scene.clone(), seed: self.seed, rng: self.rng.clone(), world: loaded.clone() }
    }

    fn logs(&self) -> std::sync::MutexGuard<'_, BTreeMap<usize, RunLog>> {
        self.open_logs.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl PointStore for Store<'_> {
    fn finished(&self, n: usize) -> Option<(Outcome, AnyWorld)> {
        let path = self.point_path(n);
        if !path.exists() {
            return None;
        }
        match partial::load_point(&path) {
            Ok((layer, _, outcome)) => Some((outcome, layer.world)),
            Err(e) => {
                self.observer.aside(&format!("{e}; the point runs again"));
                None
            }
        }
    }

    fn paused(&self, n: usize) -> Option<(AnyWorld, RunState)> {
        let path = self.paused_path(n);
        if !path.exists() {
            return None;
        }
        let p = match partial::load_run(&path) {
            Ok(p) if p.kind == "point-run" => p,
            Ok(_) => return None,
            Err(e) => {
                self.observer.aside(&format!("{e}; the point starts again"));
                return None;
            }
        };
        let log = self.log_path(n);
        match RunLog::resume(&log, p.log_len) {
            Ok((l, _)) => {
                self.logs().insert(n, l);
            }
            Err(e) => self.failed(format!("{}: cannot write: {e}", log.display())),
        }
        Some((p.layer.world, p.run))
    }

    fn save_every(&self) -> Duration {
        self.every
    }

    fn pause(&self, n: usize, loaded: &AnyWorld, run: &RunState) {
        let path = self.paused_path(n);
        let len = match self.logs().get_mut(&n).map(|l| l.sync()) {
            Some(Ok(len)) => len,
            Some(Err(e)) => return self.failed(format!("{}: cannot write: {e}", self.log_path(n).display())),
            None => 0,
        };
        let layer = self.image(loaded);
        if let Err(e) = partial::save_run(&path, "point-run", &layer, run, len) {
            self.failed(format!("{}: cannot write: {e}", path.display()));
        }
    }

    fn keep(&self, n: usize, tag: Tag, outcome: &Outcome, loaded: &AnyWorld) {
        let path = self.point_path(n);
        if let Some(Err(e)) = self.logs().remove(&n).map(|mut l| l.sync()) {
            self.failed(format!("{}: cannot write: {e}", self.log_path(n).display()));
        }
        let layer = self.image(loaded);
        if let Err(e) = partial::save_point(&path, &layer, tag, outcome) {
            self.failed(format!("{}: cannot write: {e}", path.display()));
        }
        let _ = std::fs::remove_file(self.paused_path(n));
    }

    fn progress(&self, n: usize) -> Box<dyn FnMut(&Status) + '_> {
        if !self.logs().contains_key(&n) {
            let path = self.log_path(n);
            match RunLog::create(&path) {
                Ok(l) => {
                    self.logs().insert(n, l);
                }
                Err(e) => self.failed(format!("{}: cannot write: {e}", path.display())),
            }
        }
        Box::new(move |s| {
            if let Some(Err(e)) = self.logs().get_mut(&n).map(|l| l.line(s)) {
                self.failed(format!("{}: cannot write: {e}", self.log_path(n).display()));
                self.logs().remove(&n);
            }
        })
    }

    fn stop_requested(&self) -> bool {
        self.observer.stop_requested()
    }
}

/// The key of a study's partial state: its options and the bytes of its layers.
fn study_key(layers: &[(String, Layer)], opts: &ResponseOptions) -> String {
    let crcs: Vec<u32> = layers.iter().map(|(_, l)| crc32fast::hash(&checkpoint::to_bytes(l))).collect();
    format!("granresp respond partial state 2\n{opts:?}\nlayers {crcs:?}\n")
}

/// Opens `out/partial/` for the study of `key`: kept when it holds this study's state,
/// emptied otherwise.
fn open_partial(dir: &Path, key: &str, observer: &dyn StudyObserver) -> Result<()> {
    let key_path = dir.join("key.txt");
    if dir.exists() {
        if std::fs::read_to_string(&key_path).ok().as_deref() == Some(key) {
            observer.note(&format!("{}: continuing the stopped study", dir.display()));
            return Ok(());
        }
        std::fs::remove_dir_all(dir).with_context(|| format!("{}: cannot remove", dir.display()))?;
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    write_text(&key_path, key)
}

/// Relaxes layer `k` into its reference, continuing from `store`'s partial state and
/// checkpointing every `ckpt.every_s` seconds.
fn relax_reference(
    k: usize,
    layer: &Layer,
    setup: &ResponseSetup,
    ckpt: CheckpointPolicy,
    store: &Store,
    progress: &mut dyn FnMut(&Status),
) -> Result<AnyReference> {
    let fin = store.dir.join(format!("reference-{k}.ckpt"));
    let part = store.dir.join(format!("reference-{k}.partial.ckpt"));
    let log_path = store.logs.join(format!("reference-{k}.log.csv"));
    let weight = crate::with_world!(&layer.world, w => w.mobile_weight());
    let tol = Tolerances::response(&layer.scene, setup.f0, weight);
    let relaxed = match checkpoint::load(&fin) {
        Ok(l) => l.world,
        Err(_) => {
            let files = RunFiles { partial: &part, kind: "reference", log: &log_path };
            let (mut l, mut run, log_len) = match partial::load_run(&part) {
                Ok(p) if p.kind == "reference" => (p.layer, p.run, Some(p.log_len)),
                _ => {
                    let run = crate::with_world!(&layer.world, w => RunState::start(w, &tol, 0.0));
                    (layer.clone(), run, None)
                }
            };
            let step = crate::with_world!(&l.world, w => w.step_count());
            let mut log = open_log(files, log_len, step, store.observer)?;
            relax_saving(&mut l, &mut run, &tol, 0.0, files, &mut log, ckpt, &mut Dumper::off(), progress, &|| {
                store.stop_requested()
            })?;
            checkpoint::save(&l, &fin).with_context(|| format!("{}: cannot write", fin.display()))?;
            let _ = std::fs::remove_file(&part);
            l.world
        }
    };
    Ok(match relaxed {
        AnyWorld::Frictional(w) => AnyReference::Frictional(Reference::new(w, &layer.scene, setup, tol)),
        AnyWorld::Frictionless(w) => AnyReference::Frictionless(Reference::new(w, &layer.scene, setup, tol)),
    })
}

/// Fails when the summary's sum rule was violated (the run's error, after its files are written).
pub fn check_sum_rule(summary: &ResponseSummary) -> Result<()> {
    if !summary.sum_rule_ok {
        bail!(
            "sum rule violated: residual {:.2e} above overload.sum_rule_tol = {:.0e} (see summary.json, points)",
            summary.max_sum_rule_residual.max(summary.max_horizontal_residual),
            summary.sum_rule_tol
        );
    }
    Ok(())
}

/// True when `s` (a `summary.json` read back) is what [`respond_layers`] would produce for
/// these layers and options: the same scene, seeds, method, F0, depths, window and points.
pub fn summary_matches(s: &ResponseSummary, layers: &[(String, Layer)], opts: &ResponseOptions) -> bool {
    let Some(first) = layers.first() else { return false };
    let scene = opts.scene_for(&first.1.scene);
    s.scene == scene
        && scene.response_time_step().is_ok_and(|t| t.dt.to_bits() == s.dt.to_bits())
        && s.time_step_factors.len() == layers.len()
        && s.seeds == layers.iter().map(|l| l.1.seed).collect::<Vec<_>>()
        && s.method == opts.method.name()
        && s.f0_weights == opts.f0_weights.unwrap_or(first.1.scene.overload.f0)
        && s.depths_over_h == opts.depths_over_h
        && s.window_over_z == opts.window_over_z
        && s.spacing_over_mean_d == opts.spacing_over_mean_d
        && s.requested_points == opts.points
}

/// The force-chain network of the unloaded layer and the response network of one point.
fn networks<F: crate::engine::Friction>(
    reference: &World<F>,
    loaded: &World<F>,
    tag: u32,
    out: &Path,
    title: &str,
    u: NetworkUnits,
) -> Result<()> {
    layer_network(reference, &out.join("force_network"), "force-chain network of the unloaded layer", u)?;
    response_network_of(reference, loaded, tag, &out.join("response_network"), title, u)?;
    Ok(())
}

/// Refuses `--points` tags given twice or that are no mobile grain of one of the layers.
pub(crate) fn check_points(t: &[u32], layers: &[(String, Layer)]) -> Result<()> {
    if let Some(k) = (1..t.len()).find(|&k| t[..k].contains(&t[k])) {
        bail!("--points: tag {} is given twice (the point would count twice in the ensemble)", t[k]);
    }
    for (name, l) in layers {
        let n = crate::with_world!(&l.world, w => w.grains().len());
        let mobile = l.scene.n_mobile();
        if let Some(bad) = t.iter().find(|&&t| t as usize >= mobile.min(n)) {
            bail!("--points: {name}: tag {bad} is not a mobile grain (tags 0..{mobile})");
        }
    }
    Ok(())
}

/// The overload points that `opts` asks for on these layers.
fn point_choice(layers: &[(String, Layer)], opts: &ResponseOptions, mean_d: f64) -> Result<PointChoice> {
    Ok(match &opts.points {
        Some(t) => {
            check_points(t, layers)?;
            PointChoice::Tags(t.clone())
        }
        None if opts.method == Method::Linear => PointChoice::AllSurface,
        None => PointChoice::Spacing(opts.spacing_over_mean_d * mean_d),
    })
}

/// Responds every layer (same scene) in the current rayon pool, writes `points.csv`,
/// `ensemble.csv`, `summary.json` and the figures into `out`, and returns the summary.
/// `command` is recorded in the summary and labels the progress; `threads` and `provenance`
/// are recorded.
/// The relaxed references and the finished points are kept in `out/partial/` (and the
/// reference runs checkpointed every `ckpt.every_s` seconds), so that the same call after a
/// kill or a stop continues where it was and writes the same bytes; a finished study
/// removes `out/partial/`. Each run to equilibrium logs its criteria in `out/logs/`. `dump`
/// asks for the frames of the first point's loaded run ([`super::dumps`]).
#[allow(clippy::too_many_arguments)] // one call site per study verb; the groups have no other use
pub fn respond_layers(
    layers: &[(String, Layer)],
    opts: &ResponseOptions,
    ckpt: CheckpointPolicy,
    dump: &DumpOptions,
    out: &Path,
    command: &str,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<ResponseSummary> {
    let start = Instant::now();
    let layers: Vec<(String, Layer)> = layers
        .iter()
        .map(|(name, l)| {
            let mut l = l.clone();
            l.scene = opts.scene_for(&l.scene);
            (name.clone(), l)
        })
        .collect();
    let layers = &layers[..];
    let first = &layers.first().context("no layer to respond")?.1;
    let (setup, f0_weights) = opts.setup(&first.scene)?;
    let label = format!("relaxing the unloaded layer{}", if layers.len() > 1 { "s" } else { "" });
    let store = Store {
        dir: out.join("partial"),
        logs: out.join("logs"),
        scene: first.scene.response_scene(),
        seed: first.seed,
        rng: &first.rng,
        every: Duration::from_secs_f64(ckpt.every_s),
        observer,
        open_logs: Mutex::new(BTreeMap::new()),
        error: Mutex::new(None),
    };
    open_partial(&store.dir, &study_key(layers, opts), observer)?;
    std::fs::create_dir_all(&store.logs).with_context(|| format!("{}: cannot create", store.logs.display()))?;
    let references: Result<Vec<AnyReference>> = layers
        .par_iter()
        .enumerate()
        .map(|(k, (name, l))| {
            let r = relax_reference(k, l, &setup, ckpt, &store, &mut |s| observer.relaxing(&label, k, s));
            r.with_context(|| format!("{name}: relaxing the unloaded layer"))
        })
        .collect::<Result<_>>();
    observer.relaxed();
    let references = match references {
        Err(e) if e.downcast_ref::<Interrupted>().is_some() => {
            return Err(Interrupted { saved: store.dir.clone(), resume: None }.into());
        }
        r => r?,
    };
    let choice = point_choice(layers, opts, first.scene.mean_diameter())?;
    let n_items = match opts.method {
        Method::Md => references.iter().map(|r| r.points(&choice).len()).sum::<usize>(),
        Method::Linear => references.len(),
    };
    observer.items(command, n_items as u64);
    let study = run_study(&references, &setup, &choice, opts.method, &|| observer.item_done(), &store);
    observer.items_done();
    store.check()?;
    let (study, linear_costs) = match study {
        Err(StudyError::Run(RunError::Stopped { .. })) => {
            return Err(Interrupted { saved: store.dir.clone(), resume: None }.into());
        }
        s => s?,
    };
    if let Some((l, p)) = study.points.first() {
        super::dumps::dump_point(&references[*l], &setup, p.tag, dump, out)?;
    }

    write_text(&out.join("points.csv"), &points_csv(&study.points, |l| references[l].h()))?;
    write_text(&out.join("ensemble.csv"), &ensemble_csv(&study.ensemble))?;

    if opts.figures {
        let label =
            format!("N = {}, {} points, {}", first.scene.n_mobile(), study.points.len(), opts.describe(f0_weights));
        ensemble_profiles(&study.ensemble, out, &label)?;
        let tag = study.points.first().map(|p| p.1.tag);
        let method = opts.method_label();
        let title =
            |tag| format!("Δf_n, F0 = {f0_weights} <m>g on grain {tag}, {method}: black increased, grey decreased");
        let units = NetworkUnits { mean_diameter: first.scene.mean_diameter(), mean_weight: first.scene.mean_weight() };
        match (&study.first_loaded, references.first(), tag) {
            (Some(AnyWorld::Frictional(lw)), Some(AnyReference::Frictional(r)), Some(t)) => {
                networks(&r.world, lw, t, out, &title(t), units)?
            }
            (Some(AnyWorld::Frictionless(lw)), Some(AnyReference::Frictionless(r)), Some(t)) => {
                networks(&r.world, lw, t, out, &title(t), units)?
            }
            _ => {}
        }
    }

    let mut summary = ResponseSummary {
        command: command.to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        method: opts.method.name().to_string(),
        linear: linear_costs,
        layers: layers.iter().map(|l| l.0.clone()).collect(),
        seeds: layers.iter().map(|l| l.1.seed).collect(),
        n_grains: first.scene.n_mobile(),
        h: references.iter().map(|r| r.h()).collect(),
        h_over_mean_d: references.iter().map(|r| r.h() / first.scene.mean_diameter()).collect(),
        width: crate::with_world!(&first.world, w => w.width()),
        f0_weights,
        f0: setup.f0,
        depths_over_h: setup.depths_over_h.clone(),
        window_over_z: setup.window_over_z,
        spacing_over_mean_d: opts.spacing_over_mean_d,
        requested_points: opts.points.clone(),
        reference_steps: references.iter().map(|r| r.steps()).collect(),
        points: study.points.iter().map(|(l, p)| PointSummary::of(*l, p)).collect(),
        max_sum_rule_residual: 0.0,
        max_horizontal_residual: 0.0,
        sum_rule_tol: first.scene.overload.sum_rule_tol,
        sum_rule_ok: true,
        bottom_peak: study.bottom_peak,
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: cpu_seconds(),
        threads,
        units: Units::of(&first.scene),
        scene: first.scene.clone(),
        dt: first.scene.response_time_step()?.dt,
        time_step_factors: references.iter().map(|r| r.time_step_factor()).collect(),
        network_step_limits: references.iter().map(|r| r.network_step_limit()).collect(),
    };
    summary.judge();
    write_json(&out.join("summary.json"), &WithProvenance { body: &summary, provenance })?;
    std::fs::remove_dir_all(&store.dir).with_context(|| format!("{}: cannot remove", store.dir.display()))?;
    Ok(summary)
}

//! A response study: references of one or more layers, every chosen overload point of each,
//! run in parallel (independent work items, so the results do not depend on the thread
//! count), and their ensemble. Prints nothing and writes no files; progress goes to a callback.

use crate::engine::AnyWorld;
use crate::engine::Tag;
use crate::engine::{Frictional, Frictionless};
use crate::engine::{World, WorldKind};
use crate::protocol::Outcome;
use crate::protocol::layer::Layer;
use crate::protocol::{RunError, RunState, Status};
use crate::response::ensemble::{EnsembleRow, PeakStats, Sample, bottom_peak, ensemble};
use crate::response::linear::{LinearCost, linear_responses};
use crate::response::overload::{
    PointResponse, Reference, ResponseSetup, measure_point, prepare_reference_observed, ramped_point, relax_ramped,
};
use crate::response::surface::overload_points;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// How overload points are chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum PointChoice {
    /// Surface grains about this far apart along x.
    Spacing(f64),
    /// These tags (the same on every layer).
    Tags(Vec<Tag>),
    /// Every surface grain (the linear method's default).
    AllSurface,
}

/// How a response is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Molecular dynamics: ramp `F0`, relax to the criteria (SPEC section 5).
    Md,
    /// The exact linear response of the contact network (stiffness matrix, faer Cholesky).
    Linear,
}

impl Method {
    /// The method's name in summaries and on the command line: `md` or `linear`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Md => "md",
            Method::Linear => "linear",
        }
    }
}

/// A reference of either friction kind.
pub enum AnyReference {
    /// With friction.
    Frictional(Reference<Frictional>),
    /// Without friction.
    Frictionless(Reference<Frictionless>),
}

impl AnyReference {
    /// Thickness of the layer.
    pub fn h(&self) -> f64 {
        match self {
            AnyReference::Frictional(r) => r.frame.geometry.h,
            AnyReference::Frictionless(r) => r.frame.geometry.h,
        }
    }

    /// Relaxation steps spent on the reference.
    pub fn steps(&self) -> u64 {
        match self {
            AnyReference::Frictional(r) => r.world.step_count(),
            AnyReference::Frictionless(r) => r.world.step_count(),
        }
    }

    /// The overload runs' step as a multiple of the layer's ([`Reference::time_step_factor`]).
    pub fn time_step_factor(&self) -> f64 {
        match self {
            AnyReference::Frictional(r) => r.time_step_factor,
            AnyReference::Frictionless(r) => r.time_step_factor,
        }
    }

    /// The stability limit of the reference's contact network ([`Reference::network_step_limit`]).
    pub fn network_step_limit(&self) -> f64 {
        match self {
            AnyReference::Frictional(r) => r.network_step_limit,
            AnyReference::Frictionless(r) => r.network_step_limit,
        }
    }

    /// The overload points of this reference.
    pub fn points(&self, choice: &PointChoice) -> Vec<Tag> {
        let (g, w) = match self {
            AnyReference::Frictional(r) => (r.world.grains(), r.world.width()),
            AnyReference::Frictionless(r) => (r.world.grains(), r.world.width()),
        };
        match choice {
            PointChoice::Spacing(s) => overload_points(g, w, *s),
            PointChoice::Tags(t) => t.clone(),
            PointChoice::AllSurface => crate::response::surface::surface_grains(g, w),
        }
    }
}

/// Relaxes a deposited layer into a reference.
pub fn reference_of(
    layer: &Layer,
    setup: &ResponseSetup,
    progress: &mut dyn FnMut(&Status),
) -> Result<AnyReference, RunError> {
    Ok(match &layer.world {
        AnyWorld::Frictional(w) => {
            AnyReference::Frictional(prepare_reference_observed(w.clone(), &layer.scene, setup, progress)?)
        }
        AnyWorld::Frictionless(w) => {
            AnyReference::Frictionless(prepare_reference_observed(w.clone(), &layer.scene, setup, progress)?)
        }
    })
}

/// Everything a study measured.
pub struct StudyResult {
    /// `(layer index, point)` in the order of layers, then points.
    pub points: Vec<(usize, PointResponse)>,
    /// Ensemble averages `h delta_sigma / F0` over every point of every layer.
    pub ensemble: Vec<EnsembleRow>,
    /// Peak and width of the mean bottom response (None without a bottom profile).
    pub bottom_peak: Option<PeakStats>,
    /// The loaded layer of the first point (for the response-network figure).
    pub first_loaded: Option<AnyWorld>,
}

/// Why a study failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A relaxation failed (blow-up, no equilibrium within the step limit).
    #[error(transparent)]
    Run(#[from] RunError),
    /// The linear system could not be assembled or solved.
    #[error("linear response: {0}")]
    Linear(#[from] crate::stress::stiffness::StiffnessError),
}

/// Where an MD study keeps its finished points, so that a stopped study continues without
/// running them again; item `n` is the `n`-th point in the order of layers, then points.
pub trait PointStore: Sync {
    /// The outcome and loaded world of item `n`, if it finished before.
    fn finished(&self, _n: usize) -> Option<(Outcome, AnyWorld)> {
        None
    }
    /// Keeps finished item `n` (overloaded grain `tag`); a store that fails to keep it
    /// reports that itself, after the study.
    fn keep(&self, _n: usize, _tag: Tag, _outcome: &Outcome, _loaded: &AnyWorld) {}
    /// Item `n`'s run saved part way by [`PointStore::pause`] (its loaded world and run
    /// state), to continue from; asked before [`PointStore::progress`].
    fn paused(&self, _n: usize) -> Option<(AnyWorld, RunState)> {
        None
    }
    /// Wall time between saves of a running item ([`Duration::MAX`]: never).
    fn save_every(&self) -> Duration {
        Duration::MAX
    }
    /// Saves item `n`'s run part way (the loaded world after its ramp and the run state); a
    /// store that fails to save reports that itself, after the study.
    fn pause(&self, _n: usize, _loaded: &AnyWorld, _run: &RunState) {}
    /// Item `n`'s run starts (or continues): a status sink for each of its tests.
    fn progress(&self, _n: usize) -> Box<dyn FnMut(&Status) + '_> {
        Box::new(|_| {})
    }
    /// True once the study should stop (its runs end with [`RunError::Stopped`]).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// A store that keeps nothing.
pub struct NoStore;

impl PointStore for NoStore {}

/// Responds every chosen point of every reference by `method`, in parallel on the current
/// rayon pool (MD: one work item per point; linear: one per layer). `tick` is called once
/// per finished point (MD) or layer (linear), for progress displays; MD points go through
/// `store`.
pub fn run_study(
    references: &[AnyReference],
    setup: &ResponseSetup,
    choice: &PointChoice,
    method: Method,
    tick: &(dyn Fn() + Sync),
    store: &dyn PointStore,
) -> Result<(StudyResult, Vec<LinearCost>), StudyError> {
    if method == Method::Linear {
        let per_layer = references
            .par_iter()
            .map(|r| {
                let tags = r.points(choice);
                let out = match r {
                    AnyReference::Frictional(r) => linear_responses(r, setup, &tags),
                    AnyReference::Frictionless(r) => linear_responses(r, setup, &tags),
                };
                tick();
                out
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut points = Vec::new();
        let mut costs = Vec::new();
        for (l, (pts, cost)) in per_layer.into_iter().enumerate() {
            points.extend(pts.into_iter().map(|p| (l, p)));
            costs.push(cost);
        }
        return Ok((summarize_points(references, setup, points, None), costs));
    }
    Ok((run_md(references, setup, choice, tick, store)?, Vec::new()))
}

/// Ensemble and peak statistics of measured points.
fn summarize_points(
    references: &[AnyReference],
    setup: &ResponseSetup,
    points: Vec<(usize, PointResponse)>,
    first_loaded: Option<AnyWorld>,
) -> StudyResult {
    let samples: Vec<Sample> =
        points.iter().map(|(l, p)| Sample { h: references[*l].h(), f0: setup.f0, point: p }).collect();
    let ensemble = ensemble(&samples);
    let bottom_peak = bottom_peak(&samples);
    StudyResult { points, ensemble, bottom_peak, first_loaded }
}

/// One MD point: restored from `store`, or run (continuing the run `store` saved part way,
/// and saving it every [`PointStore::save_every`]) and kept there; the response and the
/// loaded world.
fn md_point<F: WorldKind>(
    r: &Reference<F>,
    setup: &ResponseSetup,
    n: usize,
    tag: Tag,
    store: &dyn PointStore,
) -> Result<(PointResponse, World<F>), RunError> {
    let restored = store.finished(n).and_then(|(o, w)| F::unwrap(w).map(|w| (o, w)));
    // A stored point of the other friction kind cannot be this study's: it runs again.
    let (out, w) = match restored {
        Some(x) => x,
        None => {
            if store.stop_requested() {
                return Err(RunError::Stopped { step: r.world.step_count() });
            }
            let t0 = Instant::now();
            let paused = store.paused(n).and_then(|(w, run)| F::unwrap(w).map(|w| (w, run)));
            let (mut w, mut run) = paused.unwrap_or_else(|| ramped_point(r, setup, tag));
            let mut progress = store.progress(n);
            let mut save = |w: &World<F>, run: &RunState| {
                store.pause(n, &F::wrap(w.clone()), run);
                Ok(())
            };
            let stop = || store.stop_requested();
            let out = relax_ramped(r, &mut w, &mut run, &mut *progress, store.save_every(), &stop, &mut save)?;
            let out = Outcome { wall_s: t0.elapsed().as_secs_f64(), ..out };
            store.keep(n, tag, &out, &F::wrap(w.clone()));
            (out, w)
        }
    };
    Ok((measure_point(r, setup, tag, &out, &w), w))
}

/// The MD study: one work item per point.
fn run_md(
    references: &[AnyReference],
    setup: &ResponseSetup,
    choice: &PointChoice,
    tick: &(dyn Fn() + Sync),
    store: &dyn PointStore,
) -> Result<StudyResult, RunError> {
    let items: Vec<(usize, Tag)> =
        references.iter().enumerate().flat_map(|(l, r)| r.points(choice).into_iter().map(move |t| (l, t))).collect();
    let done = items
        .par_iter()
        .enumerate()
        .map(|(n, &(l, tag))| {
            let keep = |w| if n == 0 { Some(w) } else { None };
            let p = match &references[l] {
                AnyReference::Frictional(r) => {
                    md_point(r, setup, n, tag, store).map(|(p, w)| (p, keep(AnyWorld::Frictional(w))))
                }
                AnyReference::Frictionless(r) => {
                    md_point(r, setup, n, tag, store).map(|(p, w)| (p, keep(AnyWorld::Frictionless(w))))
                }
            };
            tick();
            p.map(|(p, w)| (l, p, w))
        })
        .collect::<Result<Vec<_>, RunError>>()?;
    let mut first_loaded = None;
    let mut points = Vec::with_capacity(done.len());
    for (l, p, w) in done {
        first_loaded = first_loaded.or(w);
        points.push((l, p));
    }
    Ok(summarize_points(references, setup, points, first_loaded))
}

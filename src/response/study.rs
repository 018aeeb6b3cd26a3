//! A response study: references of one or more layers, every chosen overload point of each,
//! run in parallel (independent work items, so the results do not depend on the thread
//! count), and their ensemble.

use crate::contact::{Frictional, Frictionless};
use crate::engine::AnyWorld;
use crate::grains::Tag;
use crate::layer::Layer;
use crate::protocol::RunError;
use crate::response::ensemble::{EnsembleRow, PeakStats, Sample, bottom_peak, ensemble};
use crate::response::overload::{PointResponse, Reference, ResponseSetup, prepare_reference, respond_point};
use crate::response::surface::overload_points;
use crate::scene::Scene;
use rayon::prelude::*;

/// How overload points are chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum PointChoice {
    /// Surface grains about this far apart along x.
    Spacing(f64),
    /// These tags (the same on every layer).
    Tags(Vec<Tag>),
}

/// A reference of either friction kind.
pub enum AnyReference {
    Frictional(Reference<Frictional>, Scene),
    Frictionless(Reference<Frictionless>, Scene),
}

impl AnyReference {
    /// Thickness of the layer.
    pub fn h(&self) -> f64 {
        match self {
            AnyReference::Frictional(r, _) => r.geometry.h,
            AnyReference::Frictionless(r, _) => r.geometry.h,
        }
    }

    /// Relaxation steps spent on the reference.
    pub fn steps(&self) -> u64 {
        match self {
            AnyReference::Frictional(r, _) => r.world.step,
            AnyReference::Frictionless(r, _) => r.world.step,
        }
    }

    /// The overload points of this reference.
    pub fn points(&self, choice: &PointChoice) -> Vec<Tag> {
        let (g, w) = match self {
            AnyReference::Frictional(r, _) => (&r.world.grains, r.world.dyn_.width),
            AnyReference::Frictionless(r, _) => (&r.world.grains, r.world.dyn_.width),
        };
        match choice {
            PointChoice::Spacing(s) => overload_points(g, w, *s),
            PointChoice::Tags(t) => t.clone(),
        }
    }
}

/// Relaxes a deposited layer into a reference.
pub fn reference_of(layer: &Layer, setup: &ResponseSetup) -> Result<AnyReference, RunError> {
    Ok(match &layer.world {
        AnyWorld::Frictional(w) => {
            let (r, s) = prepare_reference(w.clone(), &layer.scene, setup)?;
            AnyReference::Frictional(r, s)
        }
        AnyWorld::Frictionless(w) => {
            let (r, s) = prepare_reference(w.clone(), &layer.scene, setup)?;
            AnyReference::Frictionless(r, s)
        }
    })
}

/// Everything a study measured.
pub struct StudyResult {
    /// `(layer index, point)` in the order of layers, then points.
    pub points: Vec<(usize, PointResponse)>,
    pub ensemble: Vec<EnsembleRow>,
    pub bottom_peak: Option<PeakStats>,
    /// The loaded layer of the first point (for the response-network figure).
    pub first_loaded: Option<AnyWorld>,
}

/// Responds every chosen point of every reference, in parallel on the current rayon pool.
/// `tick` is called once per finished point (for progress displays).
pub fn run_study(
    references: &[AnyReference],
    setup: &ResponseSetup,
    choice: &PointChoice,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyResult, RunError> {
    let items: Vec<(usize, Tag)> =
        references.iter().enumerate().flat_map(|(l, r)| r.points(choice).into_iter().map(move |t| (l, t))).collect();
    let done = items
        .par_iter()
        .enumerate()
        .map(|(n, &(l, tag))| {
            let keep = |w| if n == 0 { Some(w) } else { None };
            let p = match &references[l] {
                AnyReference::Frictional(r, s) => {
                    respond_point(r, s, setup, tag).map(|(p, w)| (p, keep(AnyWorld::Frictional(w))))
                }
                AnyReference::Frictionless(r, s) => {
                    respond_point(r, s, setup, tag).map(|(p, w)| (p, keep(AnyWorld::Frictionless(w))))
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
    let samples: Vec<Sample> =
        points.iter().map(|(l, p)| Sample { h: references[*l].h(), f0: setup.f0, point: p }).collect();
    let ensemble = ensemble(&samples);
    let bottom_peak = bottom_peak(&samples);
    Ok(StudyResult { points, ensemble, bottom_peak, first_loaded })
}

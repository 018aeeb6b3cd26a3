//! The figures of a response study (paper Figs. 2-4): force-chain network of the unloaded
//! layer, the response network of one overload point, and ensemble profiles with bands.

use crate::engine::Grains;
use crate::engine::World;
use crate::engine::wrap_delta;
use crate::engine::{Contact, Friction, pair_key};
use crate::figures::{Curve, FigureError, Segment, force_network, profiles, response_network};
use crate::response::ensemble::{Component, EnsembleRow};
use rustc_hash::FxHashMap;
use std::path::{Path, PathBuf};

/// Grains as `(x, y, r)`.
fn circles(g: &Grains) -> Vec<(f64, f64, f64)> {
    (0..g.len()).map(|k| (g.x[k], g.y[k], g.r[k])).collect()
}

/// The segment between the centres of a contact's grains, unwrapped next to grain i.
fn segment(g: &Grains, c: &Contact, width: f64, value: f64) -> Segment {
    let dx = wrap_delta(g.x[c.i] - g.x[c.j], width);
    Segment { x0: g.x[c.i], y0: g.y[c.i], x1: g.x[c.i] - dx, y1: g.y[c.j], value }
}

/// Force-chain network of a layer (paper Fig. 2 left): width proportional to `f_n`.
pub fn layer_network<F: Friction>(w: &World<F>, stem: &Path, title: &str) -> Result<[PathBuf; 2], FigureError> {
    let g = w.grains();
    let segs: Vec<Segment> = w.contacts().iter().map(|c| segment(g, c, w.width(), c.force.f_n)).collect();
    force_network(stem, title, w.width(), &circles(g), &segs)
}

/// Response network (paper Fig. 2 right): the change of `f_n` of every contact between the
/// reference and the loaded layer, drawn on the loaded geometry; black increased, grey decreased.
pub fn response_network_of<F: Friction>(
    reference: &World<F>,
    loaded: &World<F>,
    load_tag: u32,
    stem: &Path,
    title: &str,
) -> Result<[PathBuf; 2], FigureError> {
    let (gr, gl) = (reference.grains(), loaded.grains());
    let before: FxHashMap<u64, f64> =
        reference.contacts().iter().map(|c| (pair_key(gr.tag[c.i], gr.tag[c.j]), c.force.f_n)).collect();
    let mut segs: Vec<Segment> = Vec::new();
    let mut seen = rustc_hash::FxHashSet::default();
    for c in loaded.contacts() {
        let key = pair_key(gl.tag[c.i], gl.tag[c.j]);
        seen.insert(key);
        segs.push(segment(gl, &c, loaded.width(), c.force.f_n - before.get(&key).copied().unwrap_or(0.0)));
    }
    for c in reference.contacts() {
        if !seen.contains(&pair_key(gr.tag[c.i], gr.tag[c.j])) {
            segs.push(segment(gr, &c, reference.width(), -c.force.f_n));
        }
    }
    let row = gl.row_of[load_tag as usize] as usize;
    response_network(stem, title, loaded.width(), &circles(gl), &segs, Some((gl.x[row], gl.y[row] + gl.r[row])))
}

/// One figure per component: `h delta sigma / F0` against `x/h`, a curve per depth with its
/// standard-error band; `label` names the ensemble (e.g. the size).
pub fn ensemble_profiles(rows: &[EnsembleRow], dir: &Path, label: &str) -> Result<Vec<PathBuf>, FigureError> {
    let mut files = Vec::new();
    for comp in [
        Component::SigmaZz,
        Component::SigmaXz,
        Component::SigmaXx,
        Component::CgSigmaZz,
        Component::CgSigmaXz,
        Component::CgSigmaXx,
    ] {
        let mut depths: Vec<f64> = rows.iter().filter(|r| r.component == comp).map(|r| r.depth_over_h).collect();
        depths.sort_by(f64::total_cmp);
        depths.dedup();
        let curves: Vec<Curve> = depths
            .iter()
            .map(|&d| {
                let pts: Vec<&EnsembleRow> =
                    rows.iter().filter(|r| r.component == comp && r.depth_over_h == d && r.mean.is_finite()).collect();
                Curve {
                    label: if d == 1.0 { "bottom (z = h)".into() } else { format!("z = {d} h") },
                    x: pts.iter().map(|r| r.x_over_h).collect(),
                    y: pts.iter().map(|r| r.mean).collect(),
                    err: Some(pts.iter().map(|r| if r.stderr.is_finite() { r.stderr } else { 0.0 }).collect()),
                }
            })
            .filter(|c| !c.x.is_empty())
            .collect();
        if curves.is_empty() {
            continue;
        }
        let name = comp.name();
        let stem = dir.join(format!("response_{name}"));
        let title = format!("{label}: response h d{name} / F0 (mean +- standard error)");
        files.extend(profiles(&stem, &title, "x / h", &format!("h d{name} / F0"), &curves)?);
    }
    Ok(files)
}

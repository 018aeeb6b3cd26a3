//! Grain and contact-network pictures (paper Fig. 2): the force-chain network of a layer and
//! the response network of one overload, drawn with an equal aspect ratio and clipped to the
//! periodic domain. Owns the network drawing and the conversion of a world's contacts into
//! segments; may not plot profiles (that is [`super::profile`]).
//!
//! Network figures use an equal aspect ratio: one data unit is the same number of pixels along
//! x and y. The picture is [`NETWORK_WIDTH_PX`] wide and as tall as the layer's aspect ratio
//! asks (at least [`NETWORK_MIN_HEIGHT_PX`], at most [`NETWORK_MAX_HEIGHT_PX`]; when a bound
//! applies, the data range is padded, not stretched). Drawing is clipped to the periodic domain
//! `[0, width]`: grains and contacts that cross the boundary are drawn at both sides.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rustc_hash::{FxHashMap, FxHashSet};

use crate::engine::Grains;
use crate::engine::World;
use crate::engine::wrap_delta;
use crate::engine::{Contact, Friction, pair_key};
use crate::io::figures::render::{FONT_FAMILY, Figure, FigureError, empty, invalid, nonfinite, write_both};

/// Width in pixels of the network figures ([`force_network`], [`response_network`]).
pub const NETWORK_WIDTH_PX: u32 = 1200;
/// Smallest height in pixels of a network figure.
pub const NETWORK_MIN_HEIGHT_PX: u32 = 300;
/// Largest height in pixels of a network figure (a very tall layer is shown narrower instead).
pub const NETWORK_MAX_HEIGHT_PX: u32 = 4800;

/// A segment between two grain centres carrying a value (a contact force, or its change).
///
/// For a contact across the periodic boundary the segment arrives unwrapped: `x1` may be
/// below 0 or above the domain width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// x of the first end (a grain centre).
    pub x0: f64,
    /// y of the first end.
    pub y0: f64,
    /// x of the second end, unwrapped next to `x0` for a contact across the periodic boundary.
    pub x1: f64,
    /// y of the second end.
    pub y1: f64,
    /// The value carried: the line width is proportional to `|value|`.
    pub value: f64,
}

/// Force-chain network (paper Fig. 2 left): the grains as thin grey circles, each contact a black
/// segment between centres with line width proportional to |value| (max width ~ 0.8 of the mean
/// diameter in pixels at the figure scale); domain `[0, width] x [ymin, ymax]`, equal aspect ratio.
/// Lengths are taken to be in mean diameters (axes `x / <D>`, `y / <D>`) and values in mean
/// grain weights: a key under the title shows the line widths of three values of `f_n` in
/// `<m> g` (the largest, its half and quarter, or smaller fractions where those are too wide).
/// Writes `<stem>.svg` and `<stem>.png`, returns both paths.
///
/// `grains` are `(x, y, r)`; `ymin`/`ymax` are the lowest and highest grain edges. Segments
/// thinner than one pixel are drawn one pixel wide with proportionally reduced opacity, so the
/// ink stays proportional to `|value|`. The picture is [`NETWORK_WIDTH_PX`] wide; its height
/// is given by [`network_size`].
pub fn force_network(
    stem: &Path,
    title: &str,
    width: f64,
    grains: &[(f64, f64, f64)],
    segments: &[Segment],
) -> Result<[PathBuf; 2], FigureError> {
    let plan = NetworkPlan::new(stem, title, width, grains, segments, None, false)?;
    write_both(stem, &plan)
}

/// Response network (paper Fig. 2 right): increased forces (value > 0) black, decreased grey, width ∝ |value|.
///
/// `mark`, the overload point, is drawn as a red dot with a red arrow coming down onto it, and
/// the picture is centred on it: x is measured from the mark, wrapped into `[-width/2,
/// width/2)` (axis `x - x_load / <D>`). Widths are scaled as in [`force_network`], with the
/// largest `|value|` drawn ~0.8 mean diameters wide, and keyed as `|Δf_n|` in `<m> g`. All
/// values zero gives the grains alone.
pub fn response_network(
    stem: &Path,
    title: &str,
    width: f64,
    grains: &[(f64, f64, f64)],
    segments: &[Segment],
    mark: Option<(f64, f64)>,
) -> Result<[PathBuf; 2], FigureError> {
    let plan = NetworkPlan::new(stem, title, width, grains, segments, mark, true)?;
    write_both(stem, &plan)
}

/// Pixel size `(width, height)` that [`force_network`] / [`response_network`] will use for this
/// domain width, these grains and this overload mark, or None if the input would be refused.
pub fn network_size(width: f64, grains: &[(f64, f64, f64)], mark: Option<(f64, f64)>) -> Option<(u32, u32)> {
    NetworkPlan::new(Path::new("network"), "", width, grains, &[], mark, true).ok().map(|p| p.size)
}

// ---------------------------------------------------------------------------------------------
// Geometry helpers.

/// Clip the segment `a`-`b` to the rectangle `[x0,x1] x [y0,y1]` (Liang-Barsky). Returns the
/// clipped ends and, for each end, whether it is an original end (not cut by the rectangle).
#[allow(clippy::type_complexity)]
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    rect: (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64), bool, bool)> {
    let (x0, x1, y0, y1) = rect;
    let dx = b.0 - a.0;
    let dy = b.1 - a.1;
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    if t1 < t0 {
        return None;
    }
    Some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy), t0 == 0.0, t1 == 1.0))
}

/// A closed polyline approximating a circle, clipped to `rect`: the runs of consecutive
/// vertices inside (each run a polyline to draw).
fn clipped_circle(c: (f64, f64), r: f64, rect: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    const N: usize = 48;
    let pts: Vec<(f64, f64)> = (0..=N)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / N as f64;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect();
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], rect) {
            Some((p, q, _, _)) => {
                if cur.is_empty() {
                    cur.push(p);
                } else if cur.last() != Some(&p) {
                    runs.push(std::mem::take(&mut cur));
                    cur.push(p);
                }
                cur.push(q);
            }
            None => {
                if !cur.is_empty() {
                    runs.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

// ---------------------------------------------------------------------------------------------
// Networks.

const NET_TITLE_H: u32 = 46;
const NET_MARGIN: u32 = 14;
const NET_XLAB: u32 = 48;
const NET_YLAB: u32 = 64;
/// Largest segment width, in mean grain diameters.
const MAX_WIDTH_D: f64 = 0.8;
/// Overload arrow: length above the marked point, in mean diameters.
const ARROW_TOP_D: f64 = 2.5;
const ARROW_TIP_D: f64 = 0.3;
const ARROW_HEAD_D: f64 = 0.9;

const GRAIN_GREY: RGBColor = RGBColor(185, 185, 185);
const DECREASE_GREY: RGBColor = RGBColor(140, 140, 140);
const MARK_RED: RGBColor = RGBColor(215, 25, 28);

/// Height of the force-scale key strip under the title (pixels).
const NET_KEY_H: u32 = 40;
/// Widest key line drawn (pixels); wider key entries are left out.
const KEY_MAX_PX: f64 = 30.0;

struct NetworkPlan<'a> {
    title: &'a str,
    width: f64,
    /// Left end of the periodic domain: 0, or `-width/2` when centred on the mark.
    x_lo: f64,
    grains: Vec<(f64, f64, f64)>,
    segments: Vec<Segment>,
    mark: Option<(f64, f64)>,
    response: bool,
    size: (u32, u32),
    x_range: (f64, f64),
    y_range: (f64, f64),
    /// Pixels per data unit (equal along x and y).
    scale: f64,
    mean_d: f64,
    vmax: f64,
}

impl<'a> NetworkPlan<'a> {
    fn new(
        stem: &Path,
        title: &'a str,
        width: f64,
        grains: &[(f64, f64, f64)],
        segments: &[Segment],
        mark: Option<(f64, f64)>,
        response: bool,
    ) -> Result<Self, FigureError> {
        if !width.is_finite() {
            return Err(nonfinite(stem, format!("domain width is {width}")));
        }
        if width <= 0.0 {
            return Err(invalid(stem, format!("domain width {width} is not positive")));
        }
        if grains.is_empty() {
            return Err(empty(stem, "no grains".into()));
        }
        let mut ylo = f64::INFINITY;
        let mut yhi = f64::NEG_INFINITY;
        let mut dsum = 0.0;
        for (i, &(x, y, r)) in grains.iter().enumerate() {
            if !(x.is_finite() && y.is_finite() && r.is_finite()) {
                return Err(nonfinite(stem, format!("grain {i} is ({x}, {y}, r = {r})")));
            }
            if r <= 0.0 {
                return Err(invalid(stem, format!("grain {i} has radius {r}")));
            }
            ylo = ylo.min(y - r);
            yhi = yhi.max(y + r);
            dsum += 2.0 * r;
        }
        let mean_d = dsum / grains.len() as f64;
        let mut vmax = 0.0f64;
        for (i, s) in segments.iter().enumerate() {
            if ![s.x0, s.y0, s.x1, s.y1, s.value].iter().all(|v| v.is_finite()) {
                return Err(nonfinite(
                    stem,
                    format!("segment {i} is ({}, {}) - ({}, {}) value {}", s.x0, s.y0, s.x1, s.y1, s.value),
                ));
            }
            vmax = vmax.max(s.value.abs());
        }
        let mark = match mark {
            None => None,
            Some((mx, my)) => {
                if !(mx.is_finite() && my.is_finite()) {
                    return Err(nonfinite(stem, format!("overload mark is ({mx}, {my})")));
                }
                ylo = ylo.min(my - 0.5 * mean_d);
                yhi = yhi.max(my + (ARROW_TOP_D + 0.3) * mean_d);
                Some((mx.rem_euclid(width), my))
            }
        };
        // Centred on the mark: x measured from it, wrapped into [-width/2, width/2).
        let (x_lo, grains, segments, mark) = match mark {
            Some((mx, my)) => {
                let wrap = |x: f64| (x - mx + 0.5 * width).rem_euclid(width) - 0.5 * width;
                let g = grains.iter().map(|&(x, y, r)| (wrap(x), y, r)).collect();
                let segs = segments
                    .iter()
                    .map(|s| {
                        let x0 = wrap(s.x0);
                        Segment { x0, x1: x0 + (s.x1 - s.x0), ..*s }
                    })
                    .collect();
                (-0.5 * width, g, segs, Some((0.0, my)))
            }
            None => (0.0, grains.to_vec(), segments.to_vec(), None),
        };
        let pad = 0.15 * mean_d;
        ylo -= pad;
        yhi += pad;
        let yspan = yhi - ylo;
        if !(yspan.is_finite() && yspan > 0.0 && (width / yspan).is_finite()) {
            return Err(invalid(stem, format!("data span {yspan} (width {width}) cannot be drawn")));
        }
        let plot_w = f64::from(NETWORK_WIDTH_PX - 2 * NET_MARGIN - NET_YLAB);
        let frame_h = NET_TITLE_H + NET_KEY_H + 2 * NET_MARGIN + NET_XLAB;
        let wanted = (plot_w * yspan / width).ceil();
        let h = (f64::from(frame_h) + wanted).clamp(f64::from(NETWORK_MIN_HEIGHT_PX), f64::from(NETWORK_MAX_HEIGHT_PX))
            as u32;
        let plot_h = f64::from(h - frame_h);
        let scale = (plot_w / width).min(plot_h / yspan);
        let (xc, yc) = (x_lo + 0.5 * width, 0.5 * (ylo + yhi));
        let (hx, hy) = (0.5 * plot_w / scale, 0.5 * plot_h / scale);
        let x_range = (xc - hx, xc + hx);
        let y_range = (yc - hy, yc + hy);
        if ![x_range.0, x_range.1, y_range.0, y_range.1, scale].iter().all(|v| v.is_finite())
            || x_range.1 <= x_range.0
            || y_range.1 <= y_range.0
        {
            return Err(invalid(stem, format!("data range x {x_range:?}, y {y_range:?} cannot be drawn")));
        }
        Ok(Self {
            title,
            width,
            x_lo,
            grains,
            segments,
            mark,
            response,
            size: (NETWORK_WIDTH_PX, h),
            x_range,
            y_range,
            scale,
            mean_d,
            vmax,
        })
    }

    /// The drawing rectangle: the periodic domain in x, the whole plot in y.
    fn clip_rect(&self) -> (f64, f64, f64, f64) {
        (self.x_lo, self.x_lo + self.width, self.y_range.0, self.y_range.1)
    }

    /// Line width in pixels of a segment carrying `|value| = v`.
    fn width_px(&self, v: f64) -> f64 {
        MAX_WIDTH_D * self.mean_d * self.scale * v / self.vmax
    }

    /// The force-scale key: the line widths of three values, the largest one and its half and
    /// quarter (or, where those lines would be wider than [`KEY_MAX_PX`], the first three of
    /// its tenth, twentieth, fortieth, ... that are not), right-aligned in the strip `area`.
    fn draw_key<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        if self.vmax <= 0.0 {
            return Ok(());
        }
        let name = if self.response { "|Δf_n|" } else { "f_n" };
        let font = (FONT_FAMILY, 16).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
        let y = (NET_KEY_H / 2) as i32;
        let entries: Vec<(f64, f64)> = [1.0, 0.5, 0.25, 0.1, 0.05, 0.025, 0.01, 0.005, 0.0025]
            .iter()
            .map(|f| (self.vmax * f, self.width_px(self.vmax * f)))
            .filter(|e| e.1 <= KEY_MAX_PX)
            .take(3)
            .collect();
        let mut x = (self.size.0 - NET_MARGIN) as i32 - 190 * entries.len() as i32;
        area.draw_text(&format!("{name}:"), &font, (x - 60, y)).map_err(e)?;
        for (v, px) in entries {
            let (stroke, alpha) = if px < 1.0 { (1u32, px) } else { (px.round() as u32, 1.0) };
            let style = ShapeStyle::from(&BLACK.mix(alpha)).stroke_width(stroke);
            area.draw(&PathElement::new(vec![(x, y), (x + 44, y)], style)).map_err(e)?;
            let label = if v >= 0.01 { format!("{v:.3} <m> g") } else { format!("{v:.2e} <m> g") };
            area.draw_text(&label, &font, (x + 52, y)).map_err(e)?;
            x += 190;
        }
        Ok(())
    }
}

impl Figure for NetworkPlan<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (top, rest) = root.split_vertically(NET_TITLE_H);
        let title_style = (FONT_FAMILY, 24).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center));
        top.draw_text(self.title, &title_style, ((self.size.0 / 2) as i32, (NET_TITLE_H / 2) as i32 + 4)).map_err(e)?;
        let (key, body) = rest.split_vertically(NET_KEY_H);
        self.draw_key(&key)?;

        let mut chart = ChartBuilder::on(&body)
            .margin(NET_MARGIN)
            .x_label_area_size(NET_XLAB)
            .y_label_area_size(NET_YLAB)
            .build_cartesian_2d(self.x_range.0..self.x_range.1, self.y_range.0..self.y_range.1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(if self.mark.is_some() { "x − x_load / <D>" } else { "x / <D>" })
            .y_desc("y / <D>")
            .label_style((FONT_FAMILY, 16))
            .axis_desc_style((FONT_FAMILY, 18))
            .draw()
            .map_err(e)?;

        let rect = self.clip_rect();
        let shifts = [-self.width, 0.0, self.width];

        // Grains: thin grey circles; periodic images where a grain crosses x = 0 or x = width.
        let grain_style = ShapeStyle::from(&GRAIN_GREY).stroke_width(1);
        let mut whole = Vec::new();
        let mut runs = Vec::new();
        for &(x, y, r) in &self.grains {
            for s in shifts {
                let cx = x + s;
                if cx + r < rect.0 || cx - r > rect.1 {
                    continue;
                }
                if cx - r >= rect.0 && cx + r <= rect.1 && y - r >= rect.2 && y + r <= rect.3 {
                    whole.push(((cx, y), (r * self.scale).round().max(1.0)));
                } else {
                    runs.extend(clipped_circle((cx, y), r, rect));
                }
            }
        }
        chart.draw_series(whole.into_iter().map(|(c, rpx)| Circle::new(c, rpx, grain_style))).map_err(e)?;
        chart.draw_series(runs.into_iter().map(|p| PathElement::new(p, grain_style))).map_err(e)?;

        // Contacts: decreased (grey) first, then increased (black) on top.
        if self.vmax > 0.0 {
            let passes: &[bool] = if self.response { &[false, true] } else { &[true] };
            for &positive in passes {
                let base = if !self.response || positive { BLACK } else { DECREASE_GREY };
                let mut lines = Vec::new();
                let mut caps = Vec::new();
                for sg in &self.segments {
                    if self.response && (sg.value > 0.0) != positive {
                        continue;
                    }
                    let wpx = self.width_px(sg.value.abs());
                    if wpx < 0.02 {
                        continue;
                    }
                    let (stroke, alpha) = if wpx < 1.0 { (1u32, wpx) } else { (wpx.round() as u32, 1.0) };
                    let style = ShapeStyle::from(&base.mix(alpha)).stroke_width(stroke);
                    for s in shifts {
                        let a = (sg.x0 + s, sg.y0);
                        let b = (sg.x1 + s, sg.y1);
                        if let Some((p, q, pa, qa)) = clip_segment(a, b, rect) {
                            lines.push(PathElement::new(vec![p, q], style));
                            // Round caps at real ends so chains join without notches.
                            if stroke >= 3 {
                                let cap = ShapeStyle::from(&base).filled();
                                let rpx = f64::from(stroke) / 2.0;
                                if pa {
                                    caps.push(Circle::new(p, rpx, cap));
                                }
                                if qa {
                                    caps.push(Circle::new(q, rpx, cap));
                                }
                            }
                        }
                    }
                }
                chart.draw_series(lines).map_err(e)?;
                chart.draw_series(caps).map_err(e)?;
            }
        }

        // Overload mark: red arrow down onto the grain, red dot at its centre.
        if let Some((mx, my)) = self.mark {
            let d = self.mean_d;
            let tip = my + ARROW_TIP_D * d;
            let head_base = tip + ARROW_HEAD_D * d;
            let top = my + ARROW_TOP_D * d;
            let shaft_px = ((0.12 * d * self.scale).round() as u32).max(2);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(mx, top), (mx, head_base)],
                    ShapeStyle::from(&MARK_RED).stroke_width(shaft_px),
                )))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Polygon::new(
                    vec![(mx - 0.4 * d, head_base), (mx + 0.4 * d, head_base), (mx, tip)],
                    MARK_RED.filled(),
                )))
                .map_err(e)?;
            let rpx = (0.18 * d * self.scale).round().max(3.0);
            chart.draw_series(std::iter::once(Circle::new((mx, my), rpx, MARK_RED.filled()))).map_err(e)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Networks of a world.

/// The units the network pictures are drawn in: lengths in mean diameters, forces in mean
/// grain weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkUnits {
    /// The mean diameter `<D>` (length units of the scene).
    pub mean_diameter: f64,
    /// The mean grain weight `<m> g` (force units of the scene).
    pub mean_weight: f64,
}

/// Grains as `(x, y, r)` in mean diameters.
fn circles(g: &Grains, u: NetworkUnits) -> Vec<(f64, f64, f64)> {
    let d = u.mean_diameter;
    (0..g.len()).map(|k| (g.x[k] / d, g.y[k] / d, g.r[k] / d)).collect()
}

/// The segment between the centres of a contact's grains, unwrapped next to grain i, in mean
/// diameters, carrying `value` (force units) in mean weights.
fn segment(g: &Grains, c: &Contact, width: f64, value: f64, u: NetworkUnits) -> Segment {
    let d = u.mean_diameter;
    let dx = wrap_delta(g.x[c.i] - g.x[c.j], width);
    Segment {
        x0: g.x[c.i] / d,
        y0: g.y[c.i] / d,
        x1: (g.x[c.i] - dx) / d,
        y1: g.y[c.j] / d,
        value: value / u.mean_weight,
    }
}

/// Force-chain network of a layer (paper Fig. 2 left): width proportional to `f_n`, drawn in
/// the units `u`.
pub fn layer_network<F: Friction>(
    w: &World<F>,
    stem: &Path,
    title: &str,
    u: NetworkUnits,
) -> Result<[PathBuf; 2], FigureError> {
    let g = w.grains();
    let segs: Vec<Segment> = w.contacts().iter().map(|c| segment(g, c, w.width(), c.force.f_n, u)).collect();
    force_network(stem, title, w.width() / u.mean_diameter, &circles(g, u), &segs)
}

/// Response network (paper Fig. 2 right): the change of `f_n` of every contact between the
/// reference and the loaded layer, drawn on the loaded geometry in the units `u`, centred on
/// the loaded grain; black increased, grey decreased.
pub fn response_network_of<F: Friction>(
    reference: &World<F>,
    loaded: &World<F>,
    load_tag: u32,
    stem: &Path,
    title: &str,
    u: NetworkUnits,
) -> Result<[PathBuf; 2], FigureError> {
    let (gr, gl) = (reference.grains(), loaded.grains());
    let before: FxHashMap<u64, f64> =
        reference.contacts().iter().map(|c| (pair_key(gr.tag[c.i], gr.tag[c.j]), c.force.f_n)).collect();
    let mut segs: Vec<Segment> = Vec::new();
    let mut seen = FxHashSet::default();
    for c in loaded.contacts() {
        let key = pair_key(gl.tag[c.i], gl.tag[c.j]);
        seen.insert(key);
        segs.push(segment(gl, &c, loaded.width(), c.force.f_n - before.get(&key).copied().unwrap_or(0.0), u));
    }
    for c in reference.contacts() {
        if !seen.contains(&pair_key(gr.tag[c.i], gr.tag[c.j])) {
            segs.push(segment(gr, &c, reference.width(), -c.force.f_n, u));
        }
    }
    let row = gl.row_of[load_tag as usize] as usize;
    let d = u.mean_diameter;
    let mark = Some((gl.x[row] / d, (gl.y[row] + gl.r[row]) / d));
    response_network(stem, title, loaded.width() / d, &circles(gl, u), &segs, mark)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_response_network_is_centred_on_the_loaded_grain_across_the_seam() {
        // Width 10, the mark at x = 9.5: grains at 0.5 (across the seam) and 5 come out at
        // 1.0 and -4.5 from it; a segment keeps its length.
        let grains = [(0.5, 1.0, 0.5), (5.0, 1.0, 0.5), (9.5, 1.0, 0.5)];
        let segs = [Segment { x0: 9.5, y0: 1.0, x1: 10.5, y1: 1.0, value: 1.0 }];
        let plan = NetworkPlan::new(Path::new("n"), "", 10.0, &grains, &segs, Some((9.5, 1.5)), true).unwrap();
        assert_eq!(plan.mark, Some((0.0, 1.5)));
        let xs: Vec<f64> = plan.grains.iter().map(|g| g.0).collect();
        assert_eq!(xs, [1.0, -4.5, 0.0]);
        assert_eq!((plan.segments[0].x0, plan.segments[0].x1), (0.0, 1.0));
        assert_eq!(plan.clip_rect().0, -5.0);
        // Without a mark the domain stays [0, width).
        let plain = NetworkPlan::new(Path::new("n"), "", 10.0, &grains, &segs, None, false).unwrap();
        assert_eq!((plain.clip_rect().0, plain.grains[0].0), (0.0, 0.5));
    }

    #[test]
    fn clip_keeps_inside_and_cuts_across() {
        let r = (0.0, 10.0, 0.0, 5.0);
        let (p, q, pa, qa) = clip_segment((1.0, 1.0), (2.0, 2.0), r).unwrap();
        assert_eq!((p, q, pa, qa), ((1.0, 1.0), (2.0, 2.0), true, true));
        let (p, q, pa, qa) = clip_segment((9.0, 1.0), (11.0, 1.0), r).unwrap();
        assert_eq!((p, q, pa, qa), ((9.0, 1.0), (10.0, 1.0), true, false));
        assert!(clip_segment((11.0, 1.0), (12.0, 1.0), r).is_none());
        let runs = clipped_circle((0.2, 2.0), 0.5, r);
        assert!(!runs.is_empty());
        assert!(runs.iter().flatten().all(|p| p.0 >= 0.0 && p.0 <= 10.0));
    }
}

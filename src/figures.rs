//! Publication figures: force-chain networks, response networks and response profiles
//! (paper Fig. 2, 3 and 4), each written as an SVG and a PNG of the same pixel size.
//!
//! Every figure is rendered to `<stem>.tmp.svg` / `<stem>.tmp.png` first and renamed to
//! `<stem>.svg` / `<stem>.png` only when both renders succeeded, so a reader never sees a
//! half-written file. The stem's own extension, if any, is kept (`fig.n400` gives
//! `fig.n400.svg`).
//!
//! Inputs are validated before anything is drawn: NaN or infinite coordinates, values or error
//! bars, mismatched lengths, non-positive radii or widths and empty inputs give a
//! [`FigureError`], never a panic. As a last line of defence, a panic inside plotters is caught
//! and reported as [`FigureError::Render`].
//!
//! Network figures use an equal aspect ratio: one data unit is the same number of pixels along
//! x and y. The picture is [`NETWORK_WIDTH_PX`] wide and as tall as the layer's aspect ratio
//! asks (at least [`NETWORK_MIN_HEIGHT_PX`], at most [`NETWORK_MAX_HEIGHT_PX`]; when a bound
//! applies, the data range is padded, not stretched). Drawing is clipped to the periodic domain
//! `[0, width]`: grains and contacts that cross the boundary are drawn at both sides.

use std::ffi::OsString;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Width in pixels of the network figures ([`force_network`], [`response_network`]).
pub const NETWORK_WIDTH_PX: u32 = 1200;
/// Smallest height in pixels of a network figure.
pub const NETWORK_MIN_HEIGHT_PX: u32 = 300;
/// Largest height in pixels of a network figure (a very tall layer is shown narrower instead).
pub const NETWORK_MAX_HEIGHT_PX: u32 = 4800;
/// Pixel size `(width, height)` of the profile figures ([`profiles`]).
pub const PROFILE_SIZE_PX: (u32, u32) = (900, 600);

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

/// One curve of a profile plot; `err` gives a symmetric band (standard error) if Some.
///
/// `x`, `y` and `err` (if given) have the same length. Points are drawn in increasing `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend entry; an empty label leaves the curve out of the legend.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Half-width of the band `y ± err` (finite, `>= 0`), or None for no band.
    pub err: Option<Vec<f64>>,
}

/// Why a figure could not be written. Every message is one line naming the figure's files.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// Nothing to plot (no grains, no curves, a curve without points).
    #[error("figure {}.svg/.png: nothing to plot: {what}", .stem.display())]
    Empty {
        /// The figure's stem as given.
        stem: PathBuf,
        /// What is missing.
        what: String,
    },
    /// A coordinate, radius, value, error bar or width is NaN or infinite.
    #[error("figure {}.svg/.png: non-finite input: {what}", .stem.display())]
    NonFinite {
        /// The figure's stem as given.
        stem: PathBuf,
        /// Which number, where.
        what: String,
    },
    /// Inconsistent input: lengths differ, a width or radius is not positive, an error bar is
    /// negative, or the data span is too large to map to pixels.
    #[error("figure {}.svg/.png: invalid input: {what}", .stem.display())]
    Invalid {
        /// The figure's stem as given.
        stem: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// plotters failed to draw or encode the file (or panicked while doing so).
    #[error("cannot render {}: {message}", .path.display())]
    Render {
        /// The temporary file being rendered.
        path: PathBuf,
        /// The backend's message, on one line.
        message: String,
    },
    /// Renaming the rendered temporary file into place failed.
    #[error("cannot write {}: {source}", .path.display())]
    Io {
        /// The final file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Force-chain network (paper Fig. 2 left): the grains as thin grey circles, each contact a black
/// segment between centres with line width proportional to |value| (max width ~ 0.8 of the mean
/// diameter in pixels at the figure scale); domain [0,width] x [ymin,ymax], equal aspect ratio.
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
/// `mark`, the overload point, is drawn as a red dot with a red arrow coming down onto it
/// (its x is wrapped into `[0, width)`). Widths are scaled as in [`force_network`], with the
/// largest `|value|` drawn ~0.8 mean diameters wide. All values zero gives the grains alone.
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

/// Profiles with standard-error bands (paper Fig. 3, 4): x label, y label, several curves with legend.
///
/// Each curve is a coloured line with point markers (when it has at most 60 points) and, if
/// `err` is given, a translucent band `y ± err` of the same colour. The legend goes in the upper
/// corner with less data under it. The picture is [`PROFILE_SIZE_PX`]. An empty curve list, a
/// curve without points, mismatched lengths or any non-finite number give an error.
pub fn profiles(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve],
) -> Result<[PathBuf; 2], FigureError> {
    let plan = ProfilePlan::new(stem, title, x_label, y_label, curves)?;
    write_both(stem, &plan)
}

/// Pixel size `(width, height)` that [`force_network`] / [`response_network`] will use for this
/// domain width, these grains and this overload mark, or None if the input would be refused.
pub fn network_size(width: f64, grains: &[(f64, f64, f64)], mark: Option<(f64, f64)>) -> Option<(u32, u32)> {
    NetworkPlan::new(Path::new("network"), "", width, grains, &[], mark, true).ok().map(|p| p.size)
}

// ---------------------------------------------------------------------------------------------
// Rendering to both files, atomically.

/// A figure that knows its pixel size and can draw itself on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// `<stem><suffix>`, keeping whatever extension the stem already has.
fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

fn render_svg<F: Figure>(tmp: &Path, fig: &F) -> Result<(), FigureError> {
    let run = || -> Result<(), String> {
        let root = SVGBackend::new(tmp, fig.size()).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(|e| e.to_string())
    };
    match catch_unwind(AssertUnwindSafe(run)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(m)) => Err(FigureError::Render { path: tmp.to_path_buf(), message: one_line(&m) }),
        Err(p) => Err(FigureError::Render {
            path: tmp.to_path_buf(),
            message: format!("plotters panicked: {}", one_line(&panic_message(&*p))),
        }),
    }
}

fn render_png<F: Figure>(tmp: &Path, fig: &F) -> Result<(), FigureError> {
    let run = || -> Result<(), String> {
        let root = BitMapBackend::new(tmp, fig.size()).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(|e| e.to_string())
    };
    match catch_unwind(AssertUnwindSafe(run)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(m)) => Err(FigureError::Render { path: tmp.to_path_buf(), message: one_line(&m) }),
        Err(p) => Err(FigureError::Render {
            path: tmp.to_path_buf(),
            message: format!("plotters panicked: {}", one_line(&panic_message(&*p))),
        }),
    }
}

/// Render `<stem>.tmp.svg` and `<stem>.tmp.png`, then rename both into place.
fn write_both<F: Figure>(stem: &Path, fig: &F) -> Result<[PathBuf; 2], FigureError> {
    let svg = with_suffix(stem, ".svg");
    let png = with_suffix(stem, ".png");
    // The PNG temporary must end in `.png`: plotters picks the encoder from the extension.
    let tmp_svg = with_suffix(stem, ".tmp.svg");
    let tmp_png = with_suffix(stem, ".tmp.png");
    let cleanup = || {
        let _ = std::fs::remove_file(&tmp_svg);
        let _ = std::fs::remove_file(&tmp_png);
    };
    let rendered = render_svg(&tmp_svg, fig).and_then(|()| render_png(&tmp_png, fig));
    if let Err(e) = rendered {
        cleanup();
        return Err(e);
    }
    for (tmp, dst) in [(&tmp_svg, &svg), (&tmp_png, &png)] {
        if let Err(source) = std::fs::rename(tmp, dst) {
            cleanup();
            return Err(FigureError::Io { path: dst.clone(), source });
        }
    }
    Ok([svg, png])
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

fn nonfinite(stem: &Path, what: String) -> FigureError {
    FigureError::NonFinite { stem: stem.to_path_buf(), what }
}

fn invalid(stem: &Path, what: String) -> FigureError {
    FigureError::Invalid { stem: stem.to_path_buf(), what }
}

fn empty(stem: &Path, what: String) -> FigureError {
    FigureError::Empty { stem: stem.to_path_buf(), what }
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

struct NetworkPlan<'a> {
    title: &'a str,
    width: f64,
    grains: &'a [(f64, f64, f64)],
    segments: &'a [Segment],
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
        grains: &'a [(f64, f64, f64)],
        segments: &'a [Segment],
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
        let pad = 0.15 * mean_d;
        ylo -= pad;
        yhi += pad;
        let yspan = yhi - ylo;
        if !(yspan.is_finite() && yspan > 0.0 && (width / yspan).is_finite()) {
            return Err(invalid(stem, format!("data span {yspan} (width {width}) cannot be drawn")));
        }
        let plot_w = f64::from(NETWORK_WIDTH_PX - 2 * NET_MARGIN - NET_YLAB);
        let frame_h = NET_TITLE_H + 2 * NET_MARGIN + NET_XLAB;
        let wanted = (plot_w * yspan / width).ceil();
        let h = (f64::from(frame_h) + wanted).clamp(f64::from(NETWORK_MIN_HEIGHT_PX), f64::from(NETWORK_MAX_HEIGHT_PX))
            as u32;
        let plot_h = f64::from(h - frame_h);
        let scale = (plot_w / width).min(plot_h / yspan);
        let (xc, yc) = (0.5 * width, 0.5 * (ylo + yhi));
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
        (0.0, self.width, self.y_range.0, self.y_range.1)
    }
}

impl Figure for NetworkPlan<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (top, body) = root.split_vertically(NET_TITLE_H);
        let title_style = ("sans-serif", 26).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center));
        top.draw_text(self.title, &title_style, ((self.size.0 / 2) as i32, (NET_TITLE_H / 2) as i32 + 4)).map_err(e)?;

        let mut chart = ChartBuilder::on(&body)
            .margin(NET_MARGIN)
            .x_label_area_size(NET_XLAB)
            .y_label_area_size(NET_YLAB)
            .build_cartesian_2d(self.x_range.0..self.x_range.1, self.y_range.0..self.y_range.1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x")
            .y_desc("y")
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(e)?;

        let rect = self.clip_rect();
        let shifts = [-self.width, 0.0, self.width];

        // Grains: thin grey circles; periodic images where a grain crosses x = 0 or x = width.
        let grain_style = ShapeStyle::from(&GRAIN_GREY).stroke_width(1);
        let mut whole = Vec::new();
        let mut runs = Vec::new();
        for &(x, y, r) in self.grains {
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
            let full_px = MAX_WIDTH_D * self.mean_d * self.scale;
            let passes: &[bool] = if self.response { &[false, true] } else { &[true] };
            for &positive in passes {
                let base = if !self.response || positive { BLACK } else { DECREASE_GREY };
                let mut lines = Vec::new();
                let mut caps = Vec::new();
                for sg in self.segments {
                    if self.response && (sg.value > 0.0) != positive {
                        continue;
                    }
                    let wpx = full_px * sg.value.abs() / self.vmax;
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
// Profiles.

/// Colour-blind friendly qualitative palette (Tableau 10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// Markers are drawn on curves with at most this many points.
const MAX_MARKED_POINTS: usize = 60;

struct ProfilePlan<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    curves: &'a [Curve],
    /// For each curve, its point indices in increasing x.
    order: Vec<Vec<usize>>,
    x_range: (f64, f64),
    y_range: (f64, f64),
    legend_left: bool,
}

/// Widen a degenerate or tight range `[lo, hi]` and pad it by `frac` of its span.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        (lo - frac * span, hi + frac * span)
    } else {
        let w = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - w, hi + w)
    }
}

impl<'a> ProfilePlan<'a> {
    fn new(
        stem: &Path,
        title: &'a str,
        x_label: &'a str,
        y_label: &'a str,
        curves: &'a [Curve],
    ) -> Result<Self, FigureError> {
        if curves.is_empty() {
            return Err(empty(stem, "no curves".into()));
        }
        let (mut xlo, mut xhi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut order = Vec::with_capacity(curves.len());
        for (c, cv) in curves.iter().enumerate() {
            let name = format!("curve {c} \"{}\"", cv.label);
            if cv.x.is_empty() {
                return Err(empty(stem, format!("{name} has no points")));
            }
            if cv.x.len() != cv.y.len() {
                return Err(invalid(stem, format!("{name} has {} x but {} y", cv.x.len(), cv.y.len())));
            }
            if let Some(err) = &cv.err
                && err.len() != cv.x.len()
            {
                return Err(invalid(stem, format!("{name} has {} x but {} err", cv.x.len(), err.len())));
            }
            for i in 0..cv.x.len() {
                let (x, y) = (cv.x[i], cv.y[i]);
                let s = cv.err.as_ref().map_or(0.0, |e| e[i]);
                if !(x.is_finite() && y.is_finite() && s.is_finite()) {
                    return Err(nonfinite(stem, format!("{name} point {i} is x = {x}, y = {y}, err = {s}")));
                }
                if s < 0.0 {
                    return Err(invalid(stem, format!("{name} point {i} has err = {s} < 0")));
                }
                xlo = xlo.min(x);
                xhi = xhi.max(x);
                ylo = ylo.min(y - s);
                yhi = yhi.max(y + s);
            }
            let mut idx: Vec<usize> = (0..cv.x.len()).collect();
            idx.sort_by(|&a, &b| cv.x[a].total_cmp(&cv.x[b]));
            order.push(idx);
        }
        let x_range = padded(xlo, xhi, 0.02);
        let y_range = padded(ylo, yhi, 0.06);
        // Room for the legend above the data.
        let y_range = (y_range.0, y_range.1 + 0.12 * (y_range.1 - y_range.0));
        for v in [x_range.0, x_range.1, y_range.0, y_range.1] {
            if !v.is_finite() {
                return Err(invalid(stem, format!("data range x {x_range:?}, y {y_range:?} is too large to draw")));
            }
        }
        if !((x_range.1 - x_range.0).is_finite() && (y_range.1 - y_range.0).is_finite()) {
            return Err(invalid(stem, format!("data range x {x_range:?}, y {y_range:?} is too large to draw")));
        }
        // Legend on the side whose upper part holds fewer points.
        let (mut left, mut right) = (0usize, 0usize);
        let y_cut = y_range.0 + 0.55 * (y_range.1 - y_range.0);
        let x_left = x_range.0 + 0.35 * (x_range.1 - x_range.0);
        let x_right = x_range.1 - 0.35 * (x_range.1 - x_range.0);
        for cv in curves {
            for i in 0..cv.x.len() {
                let top = cv.y[i] + cv.err.as_ref().map_or(0.0, |e| e[i]);
                if top >= y_cut {
                    if cv.x[i] <= x_left {
                        left += 1;
                    }
                    if cv.x[i] >= x_right {
                        right += 1;
                    }
                }
            }
        }
        Ok(Self { title, x_label, y_label, curves, order, x_range, y_range, legend_left: left < right })
    }
}

impl Figure for ProfilePlan<'_> {
    fn size(&self) -> (u32, u32) {
        PROFILE_SIZE_PX
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 26))
            .margin(18)
            .x_label_area_size(58)
            .y_label_area_size(84)
            .build_cartesian_2d(self.x_range.0..self.x_range.1, self.y_range.0..self.y_range.1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style(("sans-serif", 17))
            .axis_desc_style(("sans-serif", 20))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(e)?;

        // Zero line when the range spans zero.
        if self.y_range.0 < 0.0 && self.y_range.1 > 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(self.x_range.0, 0.0), (self.x_range.1, 0.0)],
                    ShapeStyle::from(&RGBColor(120, 120, 120)).stroke_width(1),
                )))
                .map_err(e)?;
        }

        // Bands first, under every line.
        for (c, cv) in self.curves.iter().enumerate() {
            let Some(err) = &cv.err else { continue };
            let color = PALETTE[c % PALETTE.len()];
            let idx = &self.order[c];
            let mut poly: Vec<(f64, f64)> = idx.iter().map(|&i| (cv.x[i], cv.y[i] + err[i])).collect();
            poly.extend(idx.iter().rev().map(|&i| (cv.x[i], cv.y[i] - err[i])));
            chart.draw_series(std::iter::once(Polygon::new(poly, color.mix(0.22).filled()))).map_err(e)?;
        }

        let mut labelled = false;
        for (c, cv) in self.curves.iter().enumerate() {
            let color = PALETTE[c % PALETTE.len()];
            let idx = &self.order[c];
            let line = ShapeStyle::from(&color).stroke_width(2);
            let marked = cv.x.len() <= MAX_MARKED_POINTS;
            let series = chart
                .draw_series(std::iter::once(PathElement::new(
                    idx.iter().map(|&i| (cv.x[i], cv.y[i])).collect::<Vec<_>>(),
                    line,
                )))
                .map_err(e)?;
            if !cv.label.is_empty() {
                labelled = true;
                let marker = if marked { color.filled() } else { color.mix(0.0).filled() };
                series.label(cv.label.as_str()).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (26, 0)], line)
                        + Circle::new((13, 0), 4, marker)
                });
            }
            if marked {
                chart
                    .draw_series(idx.iter().map(|&i| Circle::new((cv.x[i], cv.y[i]), 4, color.filled())))
                    .map_err(e)?;
            }
        }

        if labelled {
            chart
                .configure_series_labels()
                .position(if self.legend_left {
                    SeriesLabelPosition::UpperLeft
                } else {
                    SeriesLabelPosition::UpperRight
                })
                .margin(12)
                .legend_area_size(34)
                .label_font(("sans-serif", 17))
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(150, 150, 150))
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn suffix_keeps_stem_extension() {
        assert_eq!(with_suffix(Path::new("a/fig.n400"), ".tmp.png"), PathBuf::from("a/fig.n400.tmp.png"));
    }
}

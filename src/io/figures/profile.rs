//! Profile curves with standard-error bands (paper Fig. 3, 4): several curves against one
//! abscissa with a legend, and the per-component figures of an ensemble. May not draw
//! networks (that is [`super::network`]).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::io::figures::render::{FONT_FAMILY, Figure, FigureError, empty, invalid, nonfinite, write_both};
use crate::response::ensemble::{Component, EnsembleRow};

/// Pixel size `(width, height)` of the profile figures ([`profiles`]).
pub const PROFILE_SIZE_PX: (u32, u32) = (900, 600);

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
            .caption(self.title, (FONT_FAMILY, 26))
            .margin(18)
            .x_label_area_size(58)
            .y_label_area_size(84)
            .build_cartesian_2d(self.x_range.0..self.x_range.1, self.y_range.0..self.y_range.1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style((FONT_FAMILY, 17))
            .axis_desc_style((FONT_FAMILY, 20))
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
                .label_font((FONT_FAMILY, 17))
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(150, 150, 150))
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

/// One figure per component: `h delta sigma / F0` against `x/h`, a curve per depth with its
/// standard-error band; `label` names the ensemble (e.g. the size).
pub fn ensemble_profiles(rows: &[EnsembleRow], dir: &Path, label: &str) -> Result<Vec<PathBuf>, FigureError> {
    let mut files = Vec::new();
    for comp in Component::ALL {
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

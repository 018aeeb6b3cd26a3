//! Profile curves with standard-error bands (paper Fig. 3, 4): several curves against one
//! abscissa with a legend, and the per-component figures of an ensemble. May not draw
//! networks (that is [`super::network`]).

use std::path::{Path, PathBuf};

use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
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
    profiles_on(stem, title, x_label, y_label, curves, Axes::default())
}

/// Which axes of a profile figure are logarithmic (decades labelled `1e-3`, `1e-2`, ...).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Axes {
    /// A logarithmic x axis (every x must be > 0).
    pub x_log: bool,
    /// A logarithmic y axis (every y must be > 0; bands are cut at the bottom of the axis).
    pub y_log: bool,
}

/// [`profiles`] with logarithmic axes where `axes` says.
pub fn profiles_on(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve],
    axes: Axes,
) -> Result<[PathBuf; 2], FigureError> {
    let plan = ProfilePlan::new(stem, title, x_label, y_label, curves, axes)?;
    write_both(stem, &plan)
}

/// Colour-blind friendly qualitative palette (Tableau 10), shared by the line figures.
pub(super) const PALETTE: [RGBColor; 10] = [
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
    axes: Axes,
}

/// Plot-area height of a profile figure below the caption and above the x labels (pixels).
const PLOT_H_PX: f64 = 460.0;
/// Height of one legend entry and the legend's margins (pixels).
const LEGEND_ENTRY_PX: f64 = 26.0;
const LEGEND_FRAME_PX: f64 = 34.0;

/// `(lo, hi)` with room added above `hi` for a legend of `entries` lines, so that the legend
/// box (at the top of the plot) covers no data: the top `f` of the plot stays empty.
pub(super) fn with_legend_room(lo: f64, hi: f64, entries: usize) -> (f64, f64) {
    if entries == 0 {
        return (lo, hi);
    }
    let f = ((LEGEND_FRAME_PX + LEGEND_ENTRY_PX * entries as f64) / PLOT_H_PX).min(0.6);
    (lo, hi + f / (1.0 - f) * (hi - lo))
}

/// A tick label: decades and their multiples on a log axis as `2e-3`; on a linear axis
/// with as many decimals as the tick step `step` needs, and never `-0.0`.
fn tick(v: f64, log: bool, step: f64) -> String {
    if log {
        let t = format!("{v:.1e}");
        let (m, e) = t.split_once('e').unwrap_or((&t, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return if e == "0" { m.to_string() } else { format!("{m}e{e}") };
    }
    let decimals = if step > 0.0 { (-step.log10()).ceil().clamp(0.0, 6.0) as usize } else { 1 };
    let t = format!("{v:.decimals$}");
    if t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        t.trim_start_matches('-').to_string()
    } else {
        t
    }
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
        axes: Axes,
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
                if (axes.x_log && x <= 0.0) || (axes.y_log && y <= 0.0) {
                    return Err(invalid(stem, format!("{name} point {i} is x = {x}, y = {y}: not > 0 on a log axis")));
                }
                xlo = xlo.min(x);
                xhi = xhi.max(x);
                // On a log axis a band reaching zero is cut at the lowest point.
                ylo = ylo.min(if axes.y_log { y } else { y - s });
                yhi = yhi.max(y + s);
            }
            let mut idx: Vec<usize> = (0..cv.x.len()).collect();
            idx.sort_by(|&a, &b| cv.x[a].total_cmp(&cv.x[b]));
            order.push(idx);
        }
        // Log axes are padded in log space.
        let pad = |lo: f64, hi: f64, frac: f64, log: bool| {
            if log {
                let (a, b) = padded(lo.log10(), hi.log10(), frac);
                (10f64.powf(a), 10f64.powf(b))
            } else {
                padded(lo, hi, frac)
            }
        };
        let x_range = pad(xlo, xhi, 0.02, axes.x_log);
        let y_range = pad(ylo, yhi, 0.06, axes.y_log);
        // Room for the legend above the data.
        let entries = curves.iter().filter(|c| !c.label.is_empty()).count();
        let y_range = if axes.y_log {
            let (a, b) = with_legend_room(y_range.0.log10(), y_range.1.log10(), entries);
            (10f64.powf(a), 10f64.powf(b))
        } else {
            with_legend_room(y_range.0, y_range.1, entries)
        };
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
        Ok(Self { title, x_label, y_label, curves, order, x_range, y_range, legend_left: left < right, axes })
    }
}

impl Figure for ProfilePlan<'_> {
    fn size(&self) -> (u32, u32) {
        PROFILE_SIZE_PX
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let mut builder = ChartBuilder::on(root);
        builder.caption(self.title, (FONT_FAMILY, 21)).margin(18).x_label_area_size(58).y_label_area_size(84);
        let ((x0, x1), (y0, y1)) = (self.x_range, self.y_range);
        match (self.axes.x_log, self.axes.y_log) {
            (false, false) => self.draw_on(&mut builder.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?),
            (true, false) => self.draw_on(&mut builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1).map_err(e)?),
            (false, true) => self.draw_on(&mut builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(e)?),
            (true, true) => {
                self.draw_on(&mut builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()).map_err(e)?)
            }
        }
    }
}

impl ProfilePlan<'_> {
    /// Draws the mesh, bands, curves and legend on a chart with linear or log axes.
    fn draw_on<'a, DB: DrawingBackend + 'a, X, Y>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    ) -> Result<(), String>
    where
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        // Tick steps of the linear axes (plotters picks about 10 ticks), for the decimals.
        let x_step = (self.x_range.1 - self.x_range.0) / 10.0;
        let y_step = (self.y_range.1 - self.y_range.0) / 10.0;
        let (x_log, y_log) = (self.axes.x_log, self.axes.y_log);
        let x_fmt = move |v: &f64| tick(*v, x_log, x_step);
        let y_fmt = move |v: &f64| tick(*v, y_log, y_step);
        house_mesh(chart.configure_mesh().x_desc(self.x_label).y_desc(self.y_label))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .draw()
            .map_err(e)?;

        // Zero line when the range spans zero.
        if !y_log && self.y_range.0 < 0.0 && self.y_range.1 > 0.0 {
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
            let floor = self.y_range.0;
            let lower = |i: usize| if y_log { (cv.y[i] - err[i]).max(floor) } else { cv.y[i] - err[i] };
            let mut poly: Vec<(f64, f64)> = idx.iter().map(|&i| (cv.x[i], cv.y[i] + err[i])).collect();
            poly.extend(idx.iter().rev().map(|&i| (cv.x[i], lower(i))));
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
            let corner =
                if self.legend_left { SeriesLabelPosition::UpperLeft } else { SeriesLabelPosition::UpperRight };
            draw_legend(chart, corner)?;
        }
        Ok(())
    }
}

/// The grid and fonts of every line figure (profiles, history) on `mesh`.
pub(super) fn house_mesh<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.label_style((FONT_FAMILY, 17))
        .axis_desc_style((FONT_FAMILY, 20))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
}

/// The legend of a line figure's labelled series, framed, in the upper `corner`.
pub(super) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    corner: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(corner)
        .margin(12)
        .legend_area_size(34)
        .label_font((FONT_FAMILY, 17))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(150, 150, 150))
        .draw()
        .map_err(|e| e.to_string())
}

/// The component's name with a Greek sigma: `σ_zz`, `σ_xz`, `σ_xx`, `cg σ_zz`, ...
pub fn unicode_name(c: Component) -> String {
    let name = c.name();
    match name.strip_prefix("cg_") {
        Some(rest) => format!("cg {}", rest.replace("sigma", "σ")),
        None => name.replace("sigma", "σ"),
    }
}

/// One figure per component: `h delta sigma / F0` against `x/h`, a curve per depth with its
/// standard-error band; `label` names the ensemble (the size, F0, the probe rule and the
/// method), and the title says which component in Unicode (`h Δσ_zz / F0`, mean ± standard error).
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
        let symbol = unicode_name(comp);
        let title = format!("h Δ{symbol} / F0 (mean ± s.e.), {label}");
        files.extend(profiles(&stem, &title, "x / h", &format!("h Δ{symbol} / F0"), &curves)?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_never_read_minus_zero_and_decades_read_as_powers() {
        assert_eq!(tick(-1e-17, false, 0.5), "0.0");
        assert_eq!(tick(-0.0, false, 0.1), "0.0");
        assert_eq!(tick(-0.25, false, 0.05), "-0.25");
        assert_eq!(tick(3.0, false, 2.0), "3");
        assert_eq!(tick(0.0010000000000000002, true, 0.0), "1e-3");
        assert_eq!(tick(0.002, true, 0.0), "2e-3");
        assert_eq!(tick(100.0, true, 0.0), "1e2");
        assert_eq!(tick(5.0, true, 0.0), "5");
    }

    #[test]
    fn the_legend_room_leaves_the_top_of_the_plot_empty() {
        let (lo, hi) = with_legend_room(0.0, 1.0, 4);
        let f = (LEGEND_FRAME_PX + 4.0 * LEGEND_ENTRY_PX) / PLOT_H_PX;
        // The data (up to 1.0) stays below the legend's band, the top f of the axis.
        assert!((1.0 - lo) / (hi - lo) <= 1.0 - f + 1e-12);
        assert_eq!(with_legend_room(0.0, 1.0, 0), (0.0, 1.0));
    }

    #[test]
    fn log_axes_refuse_values_that_are_not_positive() {
        let c = [Curve { label: "a".into(), x: vec![0.0, 1.0], y: vec![1.0, 2.0], err: None }];
        let log_x = Axes { x_log: true, y_log: false };
        assert!(matches!(ProfilePlan::new(Path::new("p"), "", "", "", &c, log_x), Err(FigureError::Invalid { .. })));
        assert!(ProfilePlan::new(Path::new("p"), "", "", "", &c, Axes { x_log: false, y_log: true }).is_ok());
    }
}

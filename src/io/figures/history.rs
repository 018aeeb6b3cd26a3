//! A history figure: values measured at a sequence of labelled moments (commits), one line per
//! track with a marker at each point and a min-max bar through it; the benchmark history draws
//! its particle-steps/s with it. Nothing here reads a history: the caller hands over the
//! labels of the x axis and the tracks.

use crate::io::figures::profile::{PALETTE, draw_legend, house_mesh, with_legend_room};
use crate::io::figures::render::{FONT_FAMILY, Figure, FigureError, empty, invalid, nonfinite, write_both};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Pixel size `(width, height)` of a history figure.
pub const HISTORY_SIZE_PX: (u32, u32) = (900, 600);

/// Most commit labels along the x axis: a commit's seven characters at the label font are
/// about 60 pixels, so twelve fill the plot's 800 without overlapping.
const MAX_X_LABELS: usize = 12;

/// One track of a history figure: a value with its range at some of the x positions.
///
/// `x`, `median`, `min` and `max` have the same length; `x` indexes the figure's x labels
/// (a track may miss positions: its line then joins its neighbours).
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Legend entry.
    pub label: String,
    /// Positions on the x axis, indices into the x labels, increasing.
    pub x: Vec<usize>,
    /// The value drawn with a marker and joined by the line.
    pub median: Vec<f64>,
    /// Bottom of the bar, `<= median`.
    pub min: Vec<f64>,
    /// Top of the bar, `>= median`.
    pub max: Vec<f64>,
}

struct HistoryPlan<'a> {
    title: &'a str,
    y_label: &'a str,
    x_labels: &'a [String],
    tracks: &'a [Track],
    y_range: (f64, f64),
}

/// Writes `<stem>.svg` and `<stem>.png` ([`HISTORY_SIZE_PX`]): the `x_labels` as categories
/// along the x axis, each track as a line through its medians with a marker and a min-max bar
/// at each of its points, a legend of the track labels, the y axis from 0 (or the lowest bar
/// when negative). No tracks, a track without points, mismatched lengths, an x beyond the
/// labels or not increasing, a non-finite value or `min <= median <= max` violated give an
/// error.
pub fn history(
    stem: &Path,
    title: &str,
    y_label: &str,
    x_labels: &[String],
    tracks: &[Track],
) -> Result<[PathBuf; 2], FigureError> {
    let plan = HistoryPlan::new(stem, title, y_label, x_labels, tracks)?;
    write_both(stem, &plan)
}

impl<'a> HistoryPlan<'a> {
    fn new(
        stem: &Path,
        title: &'a str,
        y_label: &'a str,
        x_labels: &'a [String],
        tracks: &'a [Track],
    ) -> Result<Self, FigureError> {
        if tracks.is_empty() {
            return Err(empty(stem, "no tracks".into()));
        }
        let (mut lo, mut hi) = (0.0f64, f64::NEG_INFINITY);
        for (k, t) in tracks.iter().enumerate() {
            let name = format!("track {k} \"{}\"", t.label);
            if t.x.is_empty() {
                return Err(empty(stem, format!("{name} has no points")));
            }
            let n = t.x.len();
            if [t.median.len(), t.min.len(), t.max.len()].iter().any(|&m| m != n) {
                return Err(invalid(
                    stem,
                    format!("{name} has {n} x but {} median, {} min, {} max", t.median.len(), t.min.len(), t.max.len()),
                ));
            }
            for i in 0..n {
                let (x, a, m, b) = (t.x[i], t.min[i], t.median[i], t.max[i]);
                if x >= x_labels.len() || (i > 0 && x <= t.x[i - 1]) {
                    return Err(invalid(
                        stem,
                        format!("{name} point {i} is at x {x}: not increasing below {}", x_labels.len()),
                    ));
                }
                if !(a.is_finite() && m.is_finite() && b.is_finite()) {
                    return Err(nonfinite(stem, format!("{name} point {i} is min {a}, median {m}, max {b}")));
                }
                if !(a <= m && m <= b) {
                    return Err(invalid(
                        stem,
                        format!("{name} point {i} is min {a}, median {m}, max {b}: not ordered"),
                    ));
                }
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
        let hi = if hi > lo { hi + 0.05 * (hi - lo) } else { lo + 1.0 };
        let y_range = with_legend_room(lo, hi, tracks.len());
        if !(y_range.1 - y_range.0).is_finite() {
            return Err(invalid(stem, format!("data range {y_range:?} is too large to draw")));
        }
        Ok(Self { title, y_label, x_labels, tracks, y_range })
    }
}

/// The markers of track `k`: filled discs for the first [`PALETTE`]'s worth of tracks, rings
/// for the next, and so on alternately, so that two tracks of the same colour (more tracks
/// than colours: a history from two machines) still differ.
fn marker_style(k: usize) -> ShapeStyle {
    let color = PALETTE[k % PALETTE.len()];
    if (k / PALETTE.len()).is_multiple_of(2) { color.filled() } else { color.stroke_width(2) }
}

impl Figure for HistoryPlan<'_> {
    fn size(&self) -> (u32, u32) {
        HISTORY_SIZE_PX
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let n = self.x_labels.len() as i32;
        // Segments 0..=n-1, one per label, with the ticks at their centres.
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, (FONT_FAMILY, 21))
            .margin(18)
            .x_label_area_size(58)
            .y_label_area_size(84)
            .build_cartesian_2d((0..n - 1).into_segmented(), self.y_range.0..self.y_range.1)
            .map_err(e)?;
        let label = |v: &SegmentValue<i32>| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                usize::try_from(*i).ok().and_then(|i| self.x_labels.get(i)).cloned().unwrap_or_default()
            }
            SegmentValue::Last => String::new(),
        };
        let x_desc = "commit (oldest run left; * built from a modified tree)";
        house_mesh(chart.configure_mesh().x_desc(x_desc).y_desc(self.y_label))
            .x_labels(self.x_labels.len().min(MAX_X_LABELS))
            .x_label_formatter(&label)
            .draw()
            .map_err(e)?;
        for (k, t) in self.tracks.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let line = ShapeStyle::from(&color).stroke_width(2);
            let marker = marker_style(k);
            let at = |i: usize| SegmentValue::CenterOf(t.x[i] as i32);
            chart
                .draw_series(
                    (0..t.x.len()).map(|i| ErrorBar::new_vertical(at(i), t.min[i], t.median[i], t.max[i], line, 10)),
                )
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    (0..t.x.len()).map(|i| (at(i), t.median[i])).collect::<Vec<_>>(),
                    line,
                )))
                .map_err(e)?
                .label(t.label.as_str())
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (26, 0)], line)
                        + Circle::new((13, 0), 4, marker)
                });
            chart.draw_series((0..t.x.len()).map(|i| Circle::new((at(i), t.median[i]), 4, marker))).map_err(e)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(x: Vec<usize>, m: Vec<f64>) -> Track {
        Track {
            label: "t".into(),
            min: m.iter().map(|v| v - 1.0).collect(),
            max: m.iter().map(|v| v + 1.0).collect(),
            x,
            median: m,
        }
    }

    #[test]
    fn one_label_and_several_draw_and_bad_tracks_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let one = ["a".to_string()];
        history(&dir.path().join("one"), "t", "y", &one, &[track(vec![0], vec![5.0])]).unwrap();
        let five: Vec<String> = (0..5).map(|i| format!("c{i}")).collect();
        history(&dir.path().join("five"), "t", "y", &five, &[track(vec![0, 2, 4], vec![5.0, 6.0, 4.0])]).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("five.svg")).unwrap();
        // Every text of the SVG stands on a line of its own.
        assert!(svg.lines().any(|l| l.trim() == "c0") && svg.lines().any(|l| l.trim() == "c4"), "{svg}");
        let p = Path::new("p");
        assert!(matches!(
            HistoryPlan::new(p, "", "", &five, &[track(vec![0, 5], vec![1.0, 2.0])]),
            Err(FigureError::Invalid { .. })
        ));
        assert!(matches!(
            HistoryPlan::new(p, "", "", &five, &[track(vec![2, 1], vec![1.0, 2.0])]),
            Err(FigureError::Invalid { .. })
        ));
        let mut t = track(vec![0], vec![1.0]);
        t.min[0] = 3.0;
        assert!(matches!(HistoryPlan::new(p, "", "", &five, &[t]), Err(FigureError::Invalid { .. })));
        assert!(matches!(
            HistoryPlan::new(p, "", "", &five, &[track(vec![0], vec![f64::NAN])]),
            Err(FigureError::NonFinite { .. })
        ));
        assert!(matches!(HistoryPlan::new(p, "", "", &five, &[]), Err(FigureError::Empty { .. })));
    }

    /// More tracks than colours: the tracks that share a colour have filled and hollow markers.
    #[test]
    fn tracks_sharing_a_colour_differ_in_their_markers() {
        let dir = tempfile::tempdir().unwrap();
        let labels: Vec<String> = (0..3).map(|i| format!("c{i}")).collect();
        let tracks: Vec<Track> = (0..PALETTE.len() + 1).map(|k| track(vec![0, 2], vec![k as f64, 2.0])).collect();
        history(&dir.path().join("many"), "t", "y", &labels, &tracks).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("many.svg")).unwrap();
        let first = PALETTE[0];
        let hex = format!("#{:02X}{:02X}{:02X}", first.0, first.1, first.2);
        let circles: Vec<&str> = svg.lines().filter(|l| l.contains("<circle") && l.contains(&hex)).collect();
        assert!(circles.iter().any(|l| l.contains("fill=\"none\"")), "no ring of the first colour: {circles:?}");
        assert!(circles.iter().any(|l| !l.contains("fill=\"none\"")), "no disc of the first colour: {circles:?}");
    }
}

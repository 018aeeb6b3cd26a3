//! Surface grains and overload points. Prints nothing and writes no files.

use crate::engine::wrap_delta;
use crate::engine::{Grains, Tag};

/// The surface grains: a mobile grain is at the surface when the highest point of the layer
/// above its own centre is its own top (`y_i + r_i >= y_j + sqrt(r_j^2 - (x_i - x_j)^2)` for
/// every mobile `j` covering `x_i`), i.e. no grain lies above it. Sorted by x.
pub fn surface_grains(g: &Grains, width: f64) -> Vec<Tag> {
    let mobile: Vec<usize> = (0..g.len()).filter(|&k| !g.is_fixed(k)).collect();
    let mut by_x = mobile.clone();
    by_x.sort_by(|&a, &b| g.x[a].total_cmp(&g.x[b]));
    let r_max = mobile.iter().map(|&k| g.r[k]).fold(0.0, f64::max);
    let mut out: Vec<(f64, Tag)> = Vec::new();
    for &i in &mobile {
        let top_i = g.y[i] + g.r[i];
        let covered = |j: usize| {
            let d = wrap_delta(g.x[i] - g.x[j], width);
            j != i && d.abs() < g.r[j] && g.y[j] + (g.r[j] * g.r[j] - d * d).sqrt() > top_i
        };
        // Only grains within r_max in x can cover x_i; scan the x-sorted list around x_i.
        let lo = by_x.partition_point(|&k| g.x[k] < g.x[i] - r_max);
        let hi = by_x.partition_point(|&k| g.x[k] <= g.x[i] + r_max);
        let mut hidden = by_x[lo..hi].iter().any(|&j| covered(j));
        if !hidden && (g.x[i] < r_max || g.x[i] > width - r_max) {
            hidden = mobile.iter().any(|&j| covered(j));
        }
        if !hidden {
            out.push((g.x[i], g.tag[i]));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.into_iter().map(|(_, t)| t).collect()
}

/// Overload points about `spacing` apart along x: the surface grains taken from the
/// smallest x on, each at least `spacing` after the previous one, and the last at least
/// `spacing` before the first across the periodic boundary.
pub fn overload_points(g: &Grains, width: f64, spacing: f64) -> Vec<Tag> {
    let surface = surface_grains(g, width);
    let x_of = |t: Tag| g.x[g.row_of[t as usize] as usize];
    let mut chosen: Vec<Tag> = Vec::new();
    for &t in &surface {
        let ok = match (chosen.first(), chosen.last()) {
            (Some(&first), Some(&last)) => x_of(t) - x_of(last) >= spacing && x_of(first) + width - x_of(t) >= spacing,
            _ => true,
        };
        if ok {
            chosen.push(t);
        }
    }
    chosen
}

//! The layer's thickness and the derived ratios (SPEC section 6), from the grains of a state.

use crate::engine::Grains;
use serde::{Deserialize, Serialize};

/// Thickness of a layer and derived ratios (SPEC section 6).
///
/// `h = <y_top(x)>_x - <y_b + r_b>`: the top surface `y_top(x)` is the highest point of any
/// mobile grain above `x` (`y_i + sqrt(r_i^2 - (x - x_i)^2)`), sampled at 16 points per mean
/// diameter and averaged over x; the top of the bottom line is the mean of `y + r` of the
/// fixed grains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerGeometry {
    /// Thickness `h = y_top - y_bottom_top` (length units).
    pub h: f64,
    /// `h / <D>`, the thickness in mean diameters.
    pub h_over_mean_d: f64,
    /// `h / Dmax`, the thickness in largest diameters.
    pub h_over_max_d: f64,
    /// Aspect ratio `W / h` of the periodic width to the thickness.
    pub width_over_h: f64,
    /// Height of the top of the bottom line.
    pub y_bottom_top: f64,
    /// Mean height of the top surface.
    pub y_top: f64,
}

impl LayerGeometry {
    /// Measures the layer of `g` in a periodic width `w`.
    pub fn measure(g: &Grains, w: f64, mean_d: f64, max_d: f64) -> LayerGeometry {
        let samples = ((16.0 * w / mean_d).ceil() as usize).max(16);
        let mut top = vec![f64::NEG_INFINITY; samples];
        let dxs = w / samples as f64;
        for k in (0..g.len()).filter(|&k| !g.is_fixed(k)) {
            let (x, y, r) = (g.x[k], g.y[k], g.r[k]);
            let lo = ((x - r) / dxs).floor() as i64;
            let hi = ((x + r) / dxs).ceil() as i64;
            for s in lo..=hi {
                let xs = (s as f64 + 0.5) * dxs;
                let d = xs - x;
                if d.abs() < r {
                    let idx = s.rem_euclid(samples as i64) as usize;
                    top[idx] = top[idx].max(y + (r * r - d * d).sqrt());
                }
            }
        }
        let covered: Vec<f64> = top.iter().cloned().filter(|t| t.is_finite()).collect();
        let y_top = covered.iter().sum::<f64>() / covered.len().max(1) as f64;
        let fixed: Vec<usize> = (0..g.len()).filter(|&k| g.is_fixed(k)).collect();
        let y_bottom_top = fixed.iter().map(|&k| g.y[k] + g.r[k]).sum::<f64>() / fixed.len().max(1) as f64;
        let h = y_top - y_bottom_top;
        LayerGeometry {
            h,
            h_over_mean_d: h / mean_d,
            h_over_max_d: h / max_d,
            width_over_h: w / h,
            y_bottom_top,
            y_top,
        }
    }
}

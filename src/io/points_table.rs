//! `points.csv`: every overload point's profiles, one row per point, depth and grid position,
//! unloaded, loaded and their difference for each component. Owns the file format only; the
//! profiles are measured in [`crate::response::overload`].

use crate::response::overload::PointResponse;
use crate::stress::profiles::DX_OVER_H;
use std::fmt::Write as _;

/// Header of `points.csv`. Paper conventions: `depth` is `z`, measured down from the top
/// surface; `x` is measured from the overload point, wrapped into `[-W/2, W/2)`.
pub const POINTS_HEADER: &str = "layer,point,tag,x0,depth_over_h,depth,window,x_over_h,x,\
sigma_zz_unloaded,sigma_zz_loaded,delta_sigma_zz,sigma_xz_unloaded,sigma_xz_loaded,delta_sigma_xz,\
sigma_xx_unloaded,sigma_xx_loaded,delta_sigma_xx,cg_delta_sigma_zz,cg_delta_sigma_xz,cg_delta_sigma_xx";

/// Appends the rows of one point of layer `layer` (thickness `h`) to a `points.csv` text.
fn append_point_rows(out: &mut String, layer: usize, index: usize, h: f64, p: &PointResponse) {
    for d in &p.depths {
        for (n, &k) in d.grid.iter().enumerate() {
            let xoh = k as f64 * DX_OVER_H;
            let _ = writeln!(
                out,
                "{layer},{index},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                p.tag,
                p.x0,
                d.depth_over_h,
                d.depth,
                d.window,
                xoh,
                xoh * h,
                d.szz_unloaded[n],
                d.szz_loaded[n],
                d.szz_loaded[n] - d.szz_unloaded[n],
                d.sxz_unloaded[n],
                d.sxz_loaded[n],
                d.sxz_loaded[n] - d.sxz_unloaded[n],
                d.sxx_unloaded[n],
                d.sxx_loaded[n],
                d.sxx_loaded[n] - d.sxx_unloaded[n],
                d.cg_loaded[0][n] - d.cg_unloaded[0][n],
                d.cg_loaded[1][n] - d.cg_unloaded[1][n],
                d.cg_loaded[2][n] - d.cg_unloaded[2][n],
            );
        }
    }
}

/// `points.csv` of measured points `(layer index, point)`, numbered in order; `h(layer)` is
/// the thickness of each layer.
pub fn points_csv(points: &[(usize, PointResponse)], h: impl Fn(usize) -> f64) -> String {
    let mut s = String::from(POINTS_HEADER);
    s.push('\n');
    for (n, (l, p)) in points.iter().enumerate() {
        append_point_rows(&mut s, *l, n, h(*l), p);
    }
    s
}

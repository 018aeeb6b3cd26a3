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

/// Parses a `points.csv` back into its points `(layer index, point)` in file order (`src`
/// names it in errors). Only what the file holds comes back: the profiles of each depth (the
/// coarse-grained fields as their differences, with a zero reference), the tag and `x0`; the
/// steps, timings, criteria and residuals of the points are in `summary.json`.
pub fn parse_points_csv(text: &str, src: &str) -> Result<Vec<(usize, PointResponse)>, String> {
    use crate::stress::profiles::DepthProfile;
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|(_, h)| h.trim()).unwrap_or("");
    if header != POINTS_HEADER {
        return Err(format!("{src}:1: expected the points.csv header, got '{header}'"));
    }
    let mut points: Vec<(usize, usize, PointResponse)> = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 21 {
            return Err(format!("{src}:{}: expected 21 columns, got {}", i + 1, f.len()));
        }
        let num = |c: usize| f[c].trim().parse::<f64>().map_err(|_| format!("{src}:{}: bad number '{}'", i + 1, f[c]));
        let int =
            |c: usize| f[c].trim().parse::<usize>().map_err(|_| format!("{src}:{}: bad integer '{}'", i + 1, f[c]));
        let (layer, index, tag) = (int(0)?, int(1)?, int(2)? as u32);
        if points.last().is_none_or(|p| (p.0, p.1) != (layer, index)) {
            points.push((
                layer,
                index,
                PointResponse {
                    tag,
                    x0: num(3)?,
                    steps: 0,
                    wall_s: 0.0,
                    criteria: Default::default(),
                    static_solve: None,
                    static_refusals: Vec::new(),
                    depths: Vec::new(),
                },
            ));
        }
        let p = &mut points.last_mut().expect("pushed").2;
        let depth_over_h = num(4)?;
        if p.depths.last().is_none_or(|d| d.depth_over_h != depth_over_h) {
            p.depths.push(DepthProfile {
                depth_over_h,
                depth: num(5)?,
                window: num(6)?,
                grid: Vec::new(),
                szz_unloaded: Vec::new(),
                szz_loaded: Vec::new(),
                sxz_unloaded: Vec::new(),
                sxz_loaded: Vec::new(),
                sxx_unloaded: Vec::new(),
                sxx_loaded: Vec::new(),
                cg_unloaded: Default::default(),
                cg_loaded: Default::default(),
                sum_rule_residual: f64::NAN,
                horizontal_residual: f64::NAN,
            });
        }
        let d = p.depths.last_mut().expect("pushed");
        d.grid.push((num(7)? / DX_OVER_H).round() as i32);
        d.szz_unloaded.push(num(9)?);
        d.szz_loaded.push(num(10)?);
        d.sxz_unloaded.push(num(12)?);
        d.sxz_loaded.push(num(13)?);
        d.sxx_unloaded.push(num(15)?);
        d.sxx_loaded.push(num(16)?);
        for c in 0..3 {
            d.cg_unloaded[c].push(0.0);
            d.cg_loaded[c].push(num(18 + c)?);
        }
    }
    Ok(points.into_iter().map(|(l, _, p)| (l, p)).collect())
}

//! `points.csv`: every overload point's profiles, one row per point, depth and grid position,
//! unloaded, loaded and their difference for each component. Owns the file format only; the
//! profiles are measured in [`crate::response::overload`].

use crate::io::table::{Column, Row, col, from_csv, round_trip, to_csv};
use crate::response::overload::PointResponse;
use crate::stress::profiles::DX_OVER_H;
use serde::{Deserialize, Serialize};

/// One line of `points.csv`: one point, one depth, one grid position. Paper conventions:
/// `depth` is `z`, measured down from the top surface; `x` is measured from the overload
/// point, wrapped into `[-W/2, W/2)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct PointLine {
    pub layer: usize,
    pub point: usize,
    pub tag: u32,
    #[serde(serialize_with = "round_trip")]
    pub x0: f64,
    #[serde(serialize_with = "round_trip")]
    pub depth_over_h: f64,
    #[serde(serialize_with = "round_trip")]
    pub depth: f64,
    #[serde(serialize_with = "round_trip")]
    pub window: f64,
    #[serde(serialize_with = "round_trip")]
    pub x_over_h: f64,
    #[serde(serialize_with = "round_trip")]
    pub x: f64,
    #[serde(serialize_with = "round_trip")]
    pub sigma_zz_unloaded: f64,
    #[serde(serialize_with = "round_trip")]
    pub sigma_zz_loaded: f64,
    #[serde(serialize_with = "round_trip")]
    pub delta_sigma_zz: f64,
    #[serde(serialize_with = "round_trip")]
    pub sigma_xz_unloaded: f64,
    #[serde(serialize_with = "round_trip")]
    pub sigma_xz_loaded: f64,
    #[serde(serialize_with = "round_trip")]
    pub delta_sigma_xz: f64,
    #[serde(serialize_with = "round_trip")]
    pub sigma_xx_unloaded: f64,
    #[serde(serialize_with = "round_trip")]
    pub sigma_xx_loaded: f64,
    #[serde(serialize_with = "round_trip")]
    pub delta_sigma_xx: f64,
    #[serde(serialize_with = "round_trip")]
    pub cg_delta_sigma_zz: f64,
    #[serde(serialize_with = "round_trip")]
    pub cg_delta_sigma_xz: f64,
    #[serde(serialize_with = "round_trip")]
    pub cg_delta_sigma_xx: f64,
}

/// The stress columns' unit: force per length (2D stresses), in the scene's units.
const STRESS: &str = "F/L";

impl Row for PointLine {
    const FILE: &'static str = "points.csv";
    const COLUMNS: &'static [Column] = &[
        col("layer", "-", "index of the layer (realization) in the study, from 0"),
        col("point", "-", "index of the overload point in the file, from 0 (logs/point-N.log.csv)"),
        col("tag", "-", "tag of the overloaded grain (its id in grains.csv)"),
        col("x0", "L", "x of the overloaded grain's centre in the unloaded reference (simulation x, in [0, W))"),
        col("depth_over_h", "h", "depth z of the probe below the top surface"),
        col("depth", "L", "the same depth z"),
        col("window", "L", "probe length l (l = window_over_z * z)"),
        col(
            "x_over_h",
            "h",
            "horizontal distance from the overload point, on the grid k * 0.05, wrapped into [-W/2, W/2)",
        ),
        col("x", "L", "the same distance"),
        col("sigma_zz_unloaded", STRESS, "sigma_zz of the line probe in the unloaded reference (compression positive)"),
        col("sigma_zz_loaded", STRESS, "sigma_zz in the overloaded equilibrium"),
        col("delta_sigma_zz", STRESS, "loaded minus unloaded sigma_zz (the response; integrates to F0 over x)"),
        col("sigma_xz_unloaded", STRESS, "sigma_xz of the line probe, unloaded"),
        col("sigma_xz_loaded", STRESS, "sigma_xz, loaded"),
        col("delta_sigma_xz", STRESS, "loaded minus unloaded sigma_xz (integrates to 0)"),
        col(
            "sigma_xx_unloaded",
            STRESS,
            "sigma_xx of the vertical probes at this depth, unloaded (compression positive)",
        ),
        col("sigma_xx_loaded", STRESS, "sigma_xx, loaded"),
        col("delta_sigma_xx", STRESS, "loaded minus unloaded sigma_xx"),
        col(
            "cg_delta_sigma_zz",
            STRESS,
            "response of the coarse-grained sigma_zz at the probe height (Gaussian of width l / sqrt(12))",
        ),
        col("cg_delta_sigma_xz", STRESS, "response of the coarse-grained sigma_xz"),
        col("cg_delta_sigma_xx", STRESS, "response of the coarse-grained sigma_xx"),
    ];
}

/// Header of `points.csv`.
pub fn points_header() -> String {
    PointLine::header()
}

/// The lines of one point of layer `layer` (thickness `h`), numbered `index`.
fn point_lines(layer: usize, index: usize, h: f64, p: &PointResponse) -> impl Iterator<Item = PointLine> + '_ {
    p.depths.iter().flat_map(move |d| {
        d.grid.iter().enumerate().map(move |(n, &k)| {
            let xoh = k as f64 * DX_OVER_H;
            PointLine {
                layer,
                point: index,
                tag: p.tag,
                x0: p.x0,
                depth_over_h: d.depth_over_h,
                depth: d.depth,
                window: d.window,
                x_over_h: xoh,
                x: xoh * h,
                sigma_zz_unloaded: d.szz_unloaded[n],
                sigma_zz_loaded: d.szz_loaded[n],
                delta_sigma_zz: d.szz_loaded[n] - d.szz_unloaded[n],
                sigma_xz_unloaded: d.sxz_unloaded[n],
                sigma_xz_loaded: d.sxz_loaded[n],
                delta_sigma_xz: d.sxz_loaded[n] - d.sxz_unloaded[n],
                sigma_xx_unloaded: d.sxx_unloaded[n],
                sigma_xx_loaded: d.sxx_loaded[n],
                delta_sigma_xx: d.sxx_loaded[n] - d.sxx_unloaded[n],
                cg_delta_sigma_zz: d.cg_loaded[0][n] - d.cg_unloaded[0][n],
                cg_delta_sigma_xz: d.cg_loaded[1][n] - d.cg_unloaded[1][n],
                cg_delta_sigma_xx: d.cg_loaded[2][n] - d.cg_unloaded[2][n],
            }
        })
    })
}

/// `points.csv` of measured points `(layer index, point)`, numbered in order; `h(layer)` is
/// the thickness of each layer.
pub fn points_csv(points: &[(usize, PointResponse)], h: impl Fn(usize) -> f64) -> String {
    let lines: Vec<PointLine> =
        points.iter().enumerate().flat_map(|(n, (l, p))| point_lines(*l, n, h(*l), p)).collect();
    to_csv(&lines)
}

/// Parses a `points.csv` back into its points `(layer index, point)` in file order (`src`
/// names it in errors). Only what the file holds comes back: the profiles of each depth (the
/// coarse-grained fields as their differences, with a zero reference), the tag and `x0`; the
/// steps, timings, criteria and residuals of the points are in `summary.json`.
pub fn parse_points_csv(text: &str, src: &str) -> Result<Vec<(usize, PointResponse)>, String> {
    use crate::stress::profiles::DepthProfile;
    let lines = from_csv::<PointLine>(text, src).map_err(|e| e.to_string())?;
    let mut points: Vec<(usize, usize, PointResponse)> = Vec::new();
    for f in lines {
        let (layer, index, tag) = (f.layer, f.point, f.tag);
        if points.last().is_none_or(|p| (p.0, p.1) != (layer, index)) {
            points.push((
                layer,
                index,
                PointResponse {
                    tag,
                    x0: f.x0,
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
        let depth_over_h = f.depth_over_h;
        if p.depths.last().is_none_or(|d| d.depth_over_h != depth_over_h) {
            p.depths.push(DepthProfile {
                depth_over_h,
                depth: f.depth,
                window: f.window,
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
        d.grid.push((f.x_over_h / DX_OVER_H).round() as i32);
        d.szz_unloaded.push(f.sigma_zz_unloaded);
        d.szz_loaded.push(f.sigma_zz_loaded);
        d.sxz_unloaded.push(f.sigma_xz_unloaded);
        d.sxz_loaded.push(f.sigma_xz_loaded);
        d.sxx_unloaded.push(f.sigma_xx_unloaded);
        d.sxx_loaded.push(f.sigma_xx_loaded);
        for (c, v) in [f.cg_delta_sigma_zz, f.cg_delta_sigma_xz, f.cg_delta_sigma_xx].into_iter().enumerate() {
            d.cg_unloaded[c].push(0.0);
            d.cg_loaded[c].push(v);
        }
    }
    Ok(points.into_iter().map(|(l, _, p)| (l, p)).collect())
}

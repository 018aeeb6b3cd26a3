//! The units of every output, as a `units` block of `summary.json`: one entry per unit symbol
//! of the tables' columns (README, Output files), with the scene's own values of `<D>` and
//! `<m> g` in them.
//!
//! All numbers are in the scene's units (SPEC section 1): lengths `L` (the presets: radii in
//! `[1/3, 2/3]`, so the mean diameter `<D> = 1 L`), masses from the areal density `rho`
//! (`m = rho pi r^2`), time `T` with gravity `g` in `L/T^2` (the presets: `rho = g = 1`).

use crate::scene::format::Scene;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Unit symbol -> what it is, for one scene.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Units(pub BTreeMap<String, String>);

impl Units {
    /// The units of outputs of `scene`.
    pub fn of(scene: &Scene) -> Units {
        let d = scene.mean_diameter();
        let w = scene.mean_weight();
        let entries = [
            ("L", format!("length: the scene's length unit; the mean diameter <D> = {d} L")),
            ("T", format!("time: the scene's time unit; gravity g = {} L/T^2", scene.gravity.g)),
            (
                "F",
                format!(
                    "force: (areal density) L^2 (L/T^2), areal density rho = {}; the mean grain weight <m> g = {w} F",
                    scene.grains.density
                ),
            ),
            ("F/L", "stress: force per length (2D stresses)".to_string()),
            ("F L", "energy".to_string()),
            ("L/T", "velocity".to_string()),
            ("1/T", "angular velocity".to_string()),
            ("<D>", format!("the mean diameter, {d} L (lengths divided by it)")),
            ("<m> g", format!("the mean grain weight, {w} F (the unit of F0)")),
            ("<m> g <D>", format!("the energy unit of the kinetic-energy criterion, {} F L", w * d)),
            ("h", "the layer thickness (positions and depths divided by it; per layer in summary.json)".to_string()),
            ("1", "dimensionless (the responses h delta_sigma / F0, relative errors, unit normals)".to_string()),
            ("s", "wall-clock or CPU seconds".to_string()),
            ("-", "counts, tags, indices, flags and labels".to_string()),
        ];
        Units(entries.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
    }
}

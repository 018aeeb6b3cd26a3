//! The exact linear response of a static layer: the contact network's stiffness
//! matrix is factored once, the unit vertical load on every chosen surface grain is solved in
//! one call, and the loaded force vectors `F_ref + F0 dF` are fed to the probe operator.
//! The outputs are those of the MD method (`PointResponse`), with no steps. Prints nothing and
//! writes no files.

use crate::engine::Friction;
use crate::engine::Tag;
use crate::response::overload::{PointResponse, Reference, ResponseSetup};
use crate::stress::forces::force_columns;
use crate::stress::operator::ProbeOperator;
use crate::stress::probe::total_down;
use crate::stress::profiles::{DepthProfile, coarse_pair};
use crate::stress::stiffness::{LinearNetwork, StiffnessError};
use faer::Mat;
use rayon::prelude::*;
use std::time::Instant;

/// Timings and sizes of one linear solve, for reports.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct LinearCost {
    /// Number of unknowns of the stiffness matrix `K` (grain displacements and rotations).
    pub dofs: usize,
    /// Stored entries of `K` (both triangles).
    pub nnz: usize,
    /// Memory of the Cholesky factor in bytes (0 for the LU path).
    pub factor_bytes: usize,
    /// Wall time of the assembly of `K` (seconds).
    pub assembly_s: f64,
    /// Wall time of the factorization of `K`, symbolic and numeric (seconds).
    pub factor_s: f64,
    /// Solve of every right-hand side and the force increments.
    pub solve_s: f64,
    /// Probing every point (operators built and applied).
    pub probe_s: f64,
    /// Mobile grains removed from the linear system (rattlers, single contacts, pruned).
    pub excluded_grains: usize,
}

/// Linear responses of the reference to `setup.f0` on each of `tags`.
pub fn linear_responses<F: Friction>(
    reference: &Reference<F>,
    setup: &ResponseSetup,
    tags: &[Tag],
) -> Result<(Vec<PointResponse>, LinearCost), StiffnessError> {
    let net = LinearNetwork::assemble(&reference.world)?;
    let t0 = Instant::now();
    let unit = net.unit_responses(tags)?;
    let solve_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let frame = &reference.frame;
    let g = reference.world.grains();
    let h = frame.geometry.h;
    let base = force_columns(&frame.contacts);
    // Points are independent: measured on the current rayon pool, collected in tag order.
    let points = tags
        .par_iter()
        .zip(&unit)
        .map(|(&tag, resp)| {
            let x0 = g.x[g.row_of[tag as usize] as usize];
            let loaded = net.loaded_contacts(resp, setup.f0);
            let op = ProbeOperator::build(frame, g, &frame.contacts, &[tag], x0, setup.window_over_z);
            let lf = force_columns(&loaded);
            let cols = Mat::from_fn(base.len(), 2, |r, c| if c == 0 { base[r] } else { lf[r] });
            let prof = op.apply(cols.as_ref());
            let depths = frame
                .probes
                .iter()
                .enumerate()
                .map(|(d, probe)| {
                    let [zz_u, xz_u, xx_u] = op.block(&prof, d, 0);
                    let [zz_l, xz_l, xx_l] = op.block(&prof, d, 1);
                    let ref_cross = probe.crossings(g, &frame.contacts, &[tag]);
                    let cross = probe.crossings(g, &loaded, &[tag]);
                    let dz = total_down(&cross) - total_down(&ref_cross);
                    let dx: f64 = cross.iter().map(|c| c.horizontal).sum::<f64>()
                        - ref_cross.iter().map(|c| c.horizontal).sum::<f64>();
                    let window = setup.window_over_z * probe.depth;
                    let (cg_unloaded, cg_loaded) = coarse_pair(frame, g, &loaded, x0, &op.grid, probe.y_line, window);
                    DepthProfile {
                        depth_over_h: probe.depth / h,
                        depth: probe.depth,
                        window,
                        grid: op.grid.clone(),
                        szz_unloaded: zz_u,
                        szz_loaded: zz_l,
                        sxz_unloaded: xz_u,
                        sxz_loaded: xz_l,
                        sxx_unloaded: xx_u,
                        sxx_loaded: xx_l,
                        cg_unloaded,
                        cg_loaded,
                        sum_rule_residual: (dz - setup.f0).abs() / setup.f0,
                        horizontal_residual: dx.abs() / setup.f0,
                    }
                })
                .collect();
            PointResponse {
                tag,
                x0,
                steps: 0,
                wall_s: 0.0,
                criteria: Default::default(),
                static_solve: None,
                static_refusals: Vec::new(),
                depths,
            }
        })
        .collect();
    let cost = LinearCost {
        dofs: net.dofs(),
        nnz: net.nnz(),
        factor_bytes: net.factor_bytes(),
        assembly_s: net.assembly_seconds(),
        factor_s: net.factor_seconds(),
        solve_s,
        probe_s: t1.elapsed().as_secs_f64(),
        excluded_grains: net.excluded().len(),
    };
    Ok((points, cost))
}

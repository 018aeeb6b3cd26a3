//! The probe operator: every line probe of a layer (all windows at all depths, `sigma_zz`,
//! `sigma_xz` and `sigma_xx`) as one sparse matrix (faer) acting on the vector of contact
//! forces, so that many force states (e.g. the linear responses to loads on every surface
//! grain) are probed by one sparse-dense product.
//!
//! Columns: two per contact, the force on grain `i` `(F_x, F_y)` (the engine's convention:
//! `F_i = f_n n + f_t t`). Rows: for each probe depth, three blocks of `grid.len()` rows:
//! `sigma_zz`, `sigma_xz`, `sigma_xx` at `x/h = k * DX_OVER_H` from `x0`. The coefficients
//! are those of [`crate::stress::probe`]: a contact crossing the line from `U` contributes
//! `-f_y / l` to `sigma_zz` and `f_x / l` to `sigma_xz` of every window holding its contact
//! point, with `f = -F_i` when `i` is in `U` and `f = F_i` otherwise; across a vertical line
//! `f_x / l` of the force the left grain exerts.

use crate::engine::Contact;
use crate::engine::wrap_delta;
use crate::engine::{Grains, Tag};
use crate::stress::profiles::{DX_OVER_H, ProbeFrame, grid_indices};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, MatRef};

/// All line probes of one overload point as a sparse matrix.
pub struct ProbeOperator {
    /// Per depth three blocks (`sigma_zz`, `sigma_xz`, `sigma_xx`) of `grid.len()` rows, by `2` columns per contact.
    pub matrix: SparseColMat<usize, f64>,
    /// Grid indices `k` of the rows of each block.
    pub grid: Vec<i32>,
    /// Number of probe depths.
    pub depths: usize,
}

impl ProbeOperator {
    /// The operator of the state `(g, contacts)` (a layer in equilibrium, or the reference
    /// geometry carrying linear force increments), with `U` and the left sets of the
    /// reference, the `loaded` grains in every `U`, x measured from `x0`.
    pub fn build(
        reference: &ProbeFrame,
        g: &Grains,
        contacts: &[Contact],
        loaded: &[Tag],
        x0: f64,
        window_over_z: f64,
    ) -> ProbeOperator {
        let g_ref = &reference.grains;
        let (h, width) = (reference.geometry.h, reference.width);
        let grid = grid_indices(width, h);
        let xs: Vec<f64> = grid.iter().map(|&k| k as f64 * DX_OVER_H * h).collect();
        let n = grid.len();
        let reach = 4.0 * reference.r_max;
        let mut trip: Vec<Triplet<usize, usize, f64>> = Vec::new();
        for (d, probe) in reference.probes.iter().enumerate() {
            let l = window_over_z * probe.depth;
            let (zz, xz, xx) = (3 * d * n, (3 * d + 1) * n, (3 * d + 2) * n);
            let member = |row: usize| {
                let t = g.tag[row];
                probe.in_u[t as usize] || loaded.contains(&t)
            };
            for (c_idx, c) in contacts.iter().enumerate() {
                let (cx, cy) = (2 * c_idx, 2 * c_idx + 1);
                let (ui, uj) = (member(c.i), member(c.j));
                if ui != uj {
                    let s = if ui { 1.0 } else { -1.0 };
                    let xr = wrap_delta(c.xc - x0, width);
                    for (k, &x) in xs.iter().enumerate() {
                        if (-0.5 * l..0.5 * l).contains(&wrap_delta(xr - x, width)) {
                            trip.push(Triplet::new(zz + k, cy, s / l));
                            trip.push(Triplet::new(xz + k, cx, -s / l));
                        }
                    }
                }
                if (probe.y_line - 0.5 * l..probe.y_line + 0.5 * l).contains(&c.yc) {
                    let ref_x = |row: usize| g_ref.x[g_ref.row_of[g.tag[row] as usize] as usize];
                    let (xi, xj) = (ref_x(c.i), ref_x(c.j));
                    for (k, &x) in xs.iter().enumerate() {
                        let xl = x0 + x;
                        if wrap_delta(c.xc - xl, width).abs() > reach {
                            continue;
                        }
                        let (li, lj) = (wrap_delta(xi - xl, width) < 0.0, wrap_delta(xj - xl, width) < 0.0);
                        if li != lj {
                            trip.push(Triplet::new(xx + k, cx, if li { -1.0 } else { 1.0 } / l));
                        }
                    }
                }
            }
        }
        let rows = 3 * reference.probes.len() * n;
        let matrix = SparseColMat::try_new_from_triplets(rows, 2 * contacts.len(), &trip)
            .expect("triplet indices are within the operator's shape");
        ProbeOperator { matrix, grid, depths: reference.probes.len() }
    }

    /// Profiles of force states given as columns (`2 n_contacts x n_states`).
    pub fn apply(&self, forces: MatRef<'_, f64>) -> Mat<f64> {
        &self.matrix * forces
    }

    /// `(sigma_zz, sigma_xz, sigma_xx)` of depth `d` in column `col` of applied profiles.
    pub fn block(&self, profiles: &Mat<f64>, d: usize, col: usize) -> [Vec<f64>; 3] {
        let n = self.grid.len();
        let take = |b: usize| (0..n).map(|k| profiles[((3 * d + b) * n + k, col)]).collect();
        [take(0), take(1), take(2)]
    }
}

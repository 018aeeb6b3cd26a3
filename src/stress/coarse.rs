//! Coarse-grained stress fields (Goldhirsch 2010, as in MercuryDPM's coarse-graining): the
//! contact (Love-Weber) part with the branch-vector line integral of a Gaussian kernel, as a
//! sparse matrix (faer) acting on the contact forces, plus the kinetic part.
//!
//! Compression positive, simulation axes (`x`, `y` up):
//! `sigma_ab(r) = sum_contacts F_a b_b int_0^1 phi(r - x_i + s b) ds + sum_grains m v_a v_b phi(r - x_i)`,
//! `F` the force on grain `i` of the contact, `b = x_i - x_j` (minimum image), and
//! `phi(r) = exp(-|r|^2 / (2 w^2)) / (2 pi w^2)` cut at `4 w`. The line integral along the branch is
//! exact (erf). In the paper's axes (depth `z` down): `sigma_zz = sigma_yy`,
//! `sigma_xz = -sigma_xy`, `sigma_xx = sigma_xx`.
//! For a kernel narrow against the grain size, the x-integral of `sigma_yy` at a height
//! between grain rows is the total vertical force across that height: the sum rule of the
//! line probe, up to the smoothing error.

use crate::engine::Contact;
use crate::engine::Grains;
use crate::engine::wrap_delta;
use faer::sparse::{SparseColMat, Triplet};

/// The kernel is cut at `CUT * w` (the Gaussian's weight beyond is `exp(-8) = 3e-4`).
pub const CUT: f64 = 4.0;

/// `int_0^1 phi(a + s b) ds` for the normalised 2D Gaussian of width `w`, exactly:
/// with `s0 = -a.b/|b|^2` the closest point and `d_perp^2 = |a|^2 - (a.b)^2/|b|^2`,
/// `exp(-d_perp^2/(2 w^2)) / (2 pi w^2) * sqrt(pi/2) (w/|b|) [erf((1 - s0)|b|/(sqrt2 w)) + erf(s0 |b|/(sqrt2 w))]`.
pub fn line_integral(ax: f64, ay: f64, bx: f64, by: f64, w: f64) -> f64 {
    let b2 = bx * bx + by * by;
    let b = b2.sqrt();
    let ab = ax * bx + ay * by;
    let s0 = -ab / b2;
    let perp2 = (ax * ax + ay * ay - ab * ab / b2).max(0.0);
    let k = b / (std::f64::consts::SQRT_2 * w);
    let along = (std::f64::consts::PI / 2.0).sqrt() * (w / b) * (libm::erf((1.0 - s0) * k) + libm::erf(s0 * k));
    (-perp2 / (2.0 * w * w)).exp() / (2.0 * std::f64::consts::PI * w * w) * along
}

/// A grid of field points: `nx` points `x0 + k dx` along the periodic x (any `x0`, wrapped
/// when used), at each of the heights `ys`.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldGrid {
    /// x of the first point of each row (length units).
    pub x0: f64,
    /// Spacing of the points along x (length units).
    pub dx: f64,
    /// Number of points per row.
    pub nx: usize,
    /// Heights of the rows (`y` up, length units).
    pub ys: Vec<f64>,
}

impl FieldGrid {
    /// Row of point `(ix, iy)` in a component block.
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        iy * self.nx + ix
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nx * self.ys.len()
    }

    /// True when the grid has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid columns whose x lies in `[lo, hi]` modulo the periodic width `w` (the
    /// interval is shorter than `w`), without scanning the whole row.
    fn columns_in(&self, lo: f64, hi: f64, w: f64) -> impl Iterator<Item = usize> + '_ {
        let n = self.nx as i64;
        [-w, 0.0, w].into_iter().flat_map(move |shift| {
            let a = ((lo + shift - self.x0) / self.dx).ceil().max(0.0) as i64;
            let b = (((hi + shift - self.x0) / self.dx).floor() as i64).min(n - 1);
            (a..=b).map(|k| k as usize)
        })
    }
}

/// The contact part of the coarse-grained stress as a sparse matrix: rows are three blocks
/// (`sigma_xx`, `sigma_yy`, `sigma_xy`) of `grid` points, columns the force columns of
/// [`crate::stress::forces::force_columns`] (`F_x, F_y` per contact).
pub struct CoarseGrainOperator {
    /// `3 grid.len()` rows (`sigma_xx`, `sigma_yy`, `sigma_xy` blocks) by `2` columns per contact.
    pub matrix: SparseColMat<usize, f64>,
    /// The field points of each row block.
    pub grid: FieldGrid,
    /// Kernel width `w`.
    pub width: f64,
}

impl CoarseGrainOperator {
    /// Builds the operator for the contacts of `g` in a periodic width `w_box`, kernel width `w`.
    pub fn build(g: &Grains, contacts: &[Contact], w_box: f64, grid: FieldGrid, w: f64) -> CoarseGrainOperator {
        let npts = grid.len();
        let mut trip: Vec<Triplet<usize, usize, f64>> = Vec::new();
        for_each_branch_weight(g, contacts, w_box, &grid, w, |c_idx, k, v, bx, by| {
            let (cx, cy) = (2 * c_idx, 2 * c_idx + 1);
            trip.push(Triplet::new(k, cx, v * bx)); // sigma_xx = F_x b_x
            trip.push(Triplet::new(npts + k, cy, v * by)); // sigma_yy = F_y b_y
            trip.push(Triplet::new(2 * npts + k, cx, 0.5 * v * by)); // sigma_xy, symmetrised
            trip.push(Triplet::new(2 * npts + k, cy, 0.5 * v * bx));
        });
        let matrix = SparseColMat::try_new_from_triplets(3 * npts, 2 * contacts.len(), &trip)
            .expect("triplet indices are within the operator's shape");
        CoarseGrainOperator { matrix, grid, width: w }
    }
}

/// Calls `visit(c, k, v, b_x, b_y)` for every contact `c` (in order) and every grid point `k`
/// its branch reaches, with `v = int_0^1 phi(r_k - x_i + s b) ds > 0` the kernel's line
/// integral along the branch `b = x_i - x_j` (minimum image) of contact `c`.
fn for_each_branch_weight(
    g: &Grains,
    contacts: &[Contact],
    w_box: f64,
    grid: &FieldGrid,
    w: f64,
    mut visit: impl FnMut(usize, usize, f64, f64, f64),
) {
    let cut = CUT * w;
    for (c_idx, c) in contacts.iter().enumerate() {
        // Branch from x_i to x_j: points x_i - s b, b = x_i - x_j (minimum image).
        let bx = wrap_delta(g.x[c.i] - g.x[c.j], w_box);
        let by = g.y[c.i] - g.y[c.j];
        let (xi, yi) = (g.x[c.i], g.y[c.i]);
        let (ylo, yhi) = (yi.min(yi - by) - cut, yi.max(yi - by) + cut);
        let (xlo, xhi) = (xi.min(xi - bx) - cut, xi.max(xi - bx) + cut);
        for (iy, &y) in grid.ys.iter().enumerate() {
            if y < ylo || y > yhi {
                continue;
            }
            for ix in grid.columns_in(xlo, xhi, w_box) {
                let ax = wrap_delta(grid.x0 + ix as f64 * grid.dx - xi, w_box);
                // phi(r - (x_i - s b)) = phi(a + s b) with a = r - x_i.
                let v = line_integral(ax, y - yi, bx, by, w);
                if v > 0.0 {
                    visit(c_idx, grid.index(ix, iy), v, bx, by);
                }
            }
        }
    }
}

/// The kinetic part `sum m v_a v_b phi` on the grid: `(sigma_xx, sigma_yy, sigma_xy)` blocks.
pub fn kinetic_stress(g: &Grains, w_box: f64, grid: &FieldGrid, w: f64) -> Vec<f64> {
    let npts = grid.len();
    let mut out = vec![0.0; 3 * npts];
    let norm = 1.0 / (2.0 * std::f64::consts::PI * w * w);
    // A grain at rest adds exactly +0 to every point: skipped (static layers cost nothing).
    for k in (0..g.len()).filter(|&k| !g.is_fixed(k) && (g.vx[k] != 0.0 || g.vy[k] != 0.0)) {
        let m = 1.0 / g.inv_mass[k];
        for (iy, &y) in grid.ys.iter().enumerate() {
            let dy = y - g.y[k];
            if dy.abs() > CUT * w {
                continue;
            }
            for ix in grid.columns_in(g.x[k] - CUT * w, g.x[k] + CUT * w, w_box) {
                let dx = wrap_delta(grid.x0 + ix as f64 * grid.dx - g.x[k], w_box);
                let phi = m * norm * (-(dx * dx + dy * dy) / (2.0 * w * w)).exp();
                let p = grid.index(ix, iy);
                out[p] += phi * g.vx[k] * g.vx[k];
                out[npts + p] += phi * g.vy[k] * g.vy[k];
                out[2 * npts + p] += phi * g.vx[k] * g.vy[k];
            }
        }
    }
    out
}

/// `(sigma_zz, sigma_xz, sigma_xx)` in the paper's axes (depth `z` down: `sigma_zz = sigma_yy`,
/// `sigma_xz = -sigma_xy`) along one height `y`, at `x0 + k dx` for `k` in `0..nx`: contact
/// part plus kinetic part, kernel width `w`.
#[allow(clippy::too_many_arguments)]
pub fn paper_profile(
    g: &Grains,
    contacts: &[Contact],
    w_box: f64,
    x0: f64,
    dx: f64,
    nx: usize,
    y: f64,
    w: f64,
) -> [Vec<f64>; 3] {
    let grid = FieldGrid { x0, dx, nx, ys: vec![y] };
    let kin = kinetic_stress(g, w_box, &grid, w);
    // The operator's product with the one force column, accumulated directly (each row's
    // terms in the operator's column order) instead of building the matrix for one product.
    let f = crate::stress::forces::force_columns(contacts);
    let mut s = vec![0.0; 3 * nx];
    for_each_branch_weight(g, contacts, w_box, &grid, w, |c, k, v, bx, by| {
        let (fx, fy) = (f[2 * c], f[2 * c + 1]);
        s[k] += v * bx * fx;
        s[nx + k] += v * by * fy;
        s[2 * nx + k] += 0.5 * v * by * fx;
        s[2 * nx + k] += 0.5 * v * bx * fy;
    });
    let comp = |b: usize| (0..nx).map(|k| s[b * nx + k] + kin[b * nx + k]).collect::<Vec<f64>>();
    let (xx, yy, xy) = (comp(0), comp(1), comp(2));
    [yy, xy.into_iter().map(|v| -v).collect(), xx]
}

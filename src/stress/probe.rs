//! Horizontal line probes (SPEC section 6): the forces that a fixed set `U` of grains exerts
//! across a line on the grains outside it, windowed along x.
//!
//! A line at depth `z` (height `y_L = y_top - z`) defines `U` = the mobile grains lying wholly
//! above it in the **unloaded reference** layer (`y_i - r_i >= y_L`), fixed by tag. At `z = h`
//! the probe is the bottom: `U` = every mobile grain, and the outside is the fixed line.
//! The overloaded grains always belong to `U`: a shallow line may cut through the loaded
//! grain, and the load is applied above the line.
//! For every contact between a grain of `U` and one outside, the force `f` exerted by the `U`
//! grain is located at the contact point's x; then, compression positive,
//! `sigma_zz(x) = (1/l) sum -f_y` and `sigma_xz(x) = (1/l) sum f_x` over the contact points in
//! `[x - l/2, x + l/2)` (periodic). Since `U` is fixed by identity, in any equilibrium
//! `sum -f_y` = weight of `U` + loads on `U` exactly: the response integrates to `F0`.

use crate::engine::Contact;
use crate::engine::wrap_delta;
use crate::engine::{Grains, Tag};

/// The set `U` of one horizontal probe, by tag.
#[derive(Clone, Debug, PartialEq)]
pub struct HorizontalProbe {
    /// Depth `z` below the top surface.
    pub depth: f64,
    /// Height of the line, `y_top - z` (the top of the bottom line for the bottom probe).
    pub y_line: f64,
    /// True for the bottom probe (`U` = all mobile grains).
    pub bottom: bool,
    /// `in_u[tag]`.
    pub in_u: Vec<bool>,
}

/// One force crossing a probe line: where, and the force the `U` side exerts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Contact point x in `[0, W)`.
    pub x: f64,
    /// Downward (compressive) component `-f_y`.
    pub down: f64,
    /// Horizontal component `f_x`.
    pub horizontal: f64,
}

impl HorizontalProbe {
    /// The probe at depth `depth` of a reference layer with top surface at `y_top`; the
    /// bottom probe when `bottom`.
    pub fn new(reference: &Grains, y_top: f64, depth: f64, bottom: bool, y_bottom_top: f64) -> HorizontalProbe {
        let y_line = if bottom { y_bottom_top } else { y_top - depth };
        let mut in_u = vec![false; reference.len()];
        for k in 0..reference.len() {
            if !reference.is_fixed(k) && (bottom || reference.y[k] - reference.r[k] >= y_line) {
                in_u[reference.tag[k] as usize] = true;
            }
        }
        HorizontalProbe { depth, y_line, bottom, in_u }
    }

    /// The forces that `U` exerts across the line in the state `g` with its `contacts`;
    /// the `loaded` grains count as members of `U` (the load is applied above the line even
    /// when a shallow line cuts through the loaded grain), so the sum rule holds at any depth.
    pub fn crossings(&self, g: &Grains, contacts: &[Contact], loaded: &[Tag]) -> Vec<Crossing> {
        let member = |row: usize| {
            let t = g.tag[row];
            self.in_u[t as usize] || loaded.contains(&t)
        };
        let mut out = Vec::new();
        for c in contacts {
            let (ui, uj) = (member(c.i), member(c.j));
            if ui == uj {
                continue;
            }
            let (fx_i, fy_i) = c.force.on_i();
            // Exerted by the U grain on the other one: on j (= -F_i) if i is in U, else on i.
            let (fx, fy) = if ui { (-fx_i, -fy_i) } else { (fx_i, fy_i) };
            out.push(Crossing { x: c.xc, down: -fy, horizontal: fx });
        }
        out
    }
}

/// Total downward force across the line: `integral of sigma_zz dx`.
pub fn total_down(crossings: &[Crossing]) -> f64 {
    crossings.iter().map(|c| c.down).sum()
}

/// Windowed stresses at the offsets `xs` from `x0` (periodic, width `w`, window `l`):
/// `(sigma_zz, sigma_xz)` with `sigma(x) = (1/l) sum over wrap(x_c - x0) in [x - l/2, x + l/2)`.
pub fn windowed(crossings: &[Crossing], x0: f64, w: f64, l: f64, xs: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut szz = vec![0.0; xs.len()];
    let mut sxz = vec![0.0; xs.len()];
    for c in crossings {
        let xr = wrap_delta(c.x - x0, w);
        for (k, &x) in xs.iter().enumerate() {
            // Periodic distance from the window centre, in [-w/2, w/2).
            let d = wrap_delta(xr - x, w);
            if (-0.5 * l..0.5 * l).contains(&d) {
                szz[k] += c.down / l;
                sxz[k] += c.horizontal / l;
            }
        }
    }
    (szz, sxz)
}

/// `sigma_xx` from vertical line probes (SPEC section 6, the horizontal probe turned by 90
/// degrees): for a vertical line at `x_L = x0 + x`, the left set is the grains whose centre
/// lies left of it in the **reference** layer (`wrap(x_ref - x_L) < 0`, minimum image). The
/// centre, not "wholly left", so that the probes at `x` and `-x` of a mirror-symmetric packing
/// are mirror images of each other (with "wholly left", grains cut by the line would side
/// with the right at `x` and with the left at `-x`);
/// `sigma_xx(x) = (1/l) sum f_x` over the contacts between a left grain and a grain that is
/// not, whose contact point is within `reach` of the line and at a height in
/// `[y_L - l/2, y_L + l/2)`; `f` is the force the left grain exerts (compression positive).
#[allow(clippy::too_many_arguments)]
pub fn sigma_xx_profile(
    reference: &Grains,
    g: &Grains,
    contacts: &[Contact],
    x0: f64,
    width: f64,
    y_line: f64,
    l: f64,
    reach: f64,
    xs: &[f64],
) -> Vec<f64> {
    let ref_x = |row: usize| reference.x[reference.row_of[g.tag[row] as usize] as usize];
    let mut out = vec![0.0; xs.len()];
    for c in contacts {
        if !(y_line - 0.5 * l..y_line + 0.5 * l).contains(&c.yc) {
            continue;
        }
        let (fx_i, _) = c.force.on_i();
        let (xi, xj) = (ref_x(c.i), ref_x(c.j));
        for (k, &x) in xs.iter().enumerate() {
            let xl = x0 + x;
            if wrap_delta(c.xc - xl, width).abs() > reach {
                continue;
            }
            let left_i = wrap_delta(xi - xl, width) < 0.0;
            let left_j = wrap_delta(xj - xl, width) < 0.0;
            if left_i != left_j {
                // Exerted by the left grain: on j (-F_i) if i is left, else on i (F_i).
                out[k] += if left_i { -fx_i } else { fx_i } / l;
            }
        }
    }
    out
}

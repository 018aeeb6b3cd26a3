//! The stiffest and the most damped collective modes of a layer's contact network, and the
//! time step they allow.
//!
//! A pair's stability limit ([`crate::engine::time_step`]) is not the layer's: a grain with
//! several contacts, and the zone-boundary modes of a dense packing, are stiffer and more
//! damped than one pair (in a triangular crystal of equal disks the largest `omega^2` is three
//! times the pair's and the damping rate grows with it). Measured: a disordered frictionless
//! crystal whose pair limit is `t_c/6.65` is unstable at `t_c/12.5` and at `t_c/16`, and its
//! network limit below is `t_c/16.5`.
//!
//! Linearised about the current contacts, every one sticking, the motion of the mobile grains
//! is `M u'' + C u' + K u = 0` with `u = (u_x, u_y[, theta])` per grain (the rotation only with
//! friction), `M = diag(m, m[, I])`, and over the touching pairs
//! `K = sum kn b_n b_n^T + kt b_t b_t^T` and `C = sum g_n b_n b_n^T + g_t b_t b_t^T`
//! (`b_n . u = n . (u_i - u_j)`, `b_t . u = t . (u_i - u_j) - (r_i theta_i + r_j theta_j)`,
//! fixed grains clamped; the tangential terms only with friction). The largest eigenvalues
//! `lambda_K` (1/time^2) and `lambda_C` (1/time) of `M^-1/2 K M^-1/2` and `M^-1/2 C M^-1/2` come
//! from [`LANCZOS_STEPS`] Lanczos steps from a fixed start vector (sequential sums: the same
//! bits on every run and thread count), and the network's limit is
//! [`damped_step_limit`]`(lambda_K, lambda_C)`, exact when the two share their top mode (damping
//! proportional to stiffness, as for equal masses) and an estimate otherwise.

use crate::engine::contact::friction::Friction;
use crate::engine::contact::law::normal_damping;
use crate::engine::time_step::damped_step_limit;
use crate::engine::world::World;
use faer::Mat;

/// Lanczos steps per eigenvalue: on paper-1600 and crystal-400 layers the largest Ritz value
/// is within 5e-5 of the largest eigenvalue after 30 steps and exact to 1e-9 after 50.
pub const LANCZOS_STEPS: usize = 40;

/// The spare dofs after the grains' that a fixed grain's end of a contact points at.
const SPARE_DOFS: usize = 3;

/// The extreme modes of a contact network.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkModes {
    /// Largest eigenvalue of `M^-1/2 K M^-1/2`: the stiffest mode's `omega^2` (1/time^2).
    pub stiffness: f64,
    /// Largest eigenvalue of `M^-1/2 C M^-1/2`: the most damped mode's rate `2 zeta omega`
    /// (1/time).
    pub damping: f64,
}

impl NetworkModes {
    /// The modes of `w`'s touching pairs (none touching: both 0).
    pub fn of<F: Friction>(w: &World<F>) -> NetworkModes {
        let net = Network::of(w);
        NetworkModes {
            stiffness: largest_eigenvalue(net.dofs(), |x, y| net.apply(x, y, Coefficient::Stiffness)),
            damping: largest_eigenvalue(net.dofs(), |x, y| net.apply(x, y, Coefficient::Damping)),
        }
    }

    /// The largest stable time step of the network, `2 / (lambda_C + sqrt(lambda_C^2 +
    /// lambda_K))` (infinite without contacts).
    pub fn step_limit(&self) -> f64 {
        damped_step_limit(self.stiffness, self.damping)
    }
}

/// Which coefficient of a contact an operator applies.
#[derive(Clone, Copy)]
enum Coefficient {
    Stiffness,
    Damping,
}

/// One touching pair, in mass-weighted coordinates: the first dof of each grain and the
/// factors `1/sqrt(m)` and `r/sqrt(I)` that turn its mass-weighted dofs into `b_n . u` and
/// `b_t . u` (a fixed grain points at the operator's spare dofs with factors 0).
struct Link {
    ends: [(usize, f64, f64); 2],
    /// Unit normal from the first end to the second's other side (`n` from `j` to `i`).
    n: (f64, f64),
    /// The pair's normal dashpot `g_n` (the only coefficient that differs from pair to pair).
    gn: f64,
}

/// The contact network as a matrix-free operator on mass-weighted dofs, with three spare
/// dofs after the grains' that fixed grains point at (always 0 in the input, cleared in the
/// output).
struct Network {
    links: Vec<Link>,
    dofs: usize,
    /// With friction: the rotations and the tangential terms.
    rotations: bool,
    /// `kn`, and `kt` and `g_t` (0 without friction).
    kn: f64,
    kt: f64,
    gt: f64,
}

impl Network {
    fn of<F: Friction>(w: &World<F>) -> Network {
        let g = w.grains();
        let law = &w.dynamics().law;
        let per_grain = if F::ON { 3 } else { 2 };
        // Dofs in tag order, so the operator does not depend on the storage order.
        let mut first = vec![None; g.len()];
        let mut dofs = 0;
        for tag in 0..g.len() {
            let row = g.row_of[tag] as usize;
            if !g.is_fixed(row) {
                first[row] = Some(dofs);
                dofs += per_grain;
            }
        }
        let end = |row: usize| match first[row] {
            Some(d) => (d, g.inv_mass[row].sqrt(), g.r[row] * g.inv_inertia[row].sqrt()),
            None => (dofs, 0.0, 0.0),
        };
        let mut links: Vec<Link> = w
            .contacts()
            .iter()
            .map(|c| {
                // Each pair the same way round whatever the storage order: the end with the
                // lower dof first (b_n and b_t change sign together with n).
                let (mut ends, mut n) = ([end(c.i), end(c.j)], (c.force.nx, c.force.ny));
                if ends[0].0 > ends[1].0 {
                    ends.swap(0, 1);
                    n = (-n.0, -n.1);
                }
                Link { ends, n, gn: normal_damping(law, g.inv_mass[c.i] + g.inv_mass[c.j]) }
            })
            .collect();
        links.sort_by_key(|l| (l.ends[0].0, l.ends[1].0));
        let tangential = |v: f64| if F::ON { v } else { 0.0 };
        Network { links, dofs, rotations: F::ON, kn: law.kn, kt: tangential(law.kt), gt: tangential(law.gt) }
    }

    /// The grains' dofs (the operator's vectors have three spare ones after them).
    fn dofs(&self) -> usize {
        self.dofs
    }

    /// `y = M^-1/2 A M^-1/2 x` for `A` = `K` or `C` (`x`, `y` with the spare dofs).
    fn apply(&self, x: &[f64], y: &mut [f64], which: Coefficient) {
        y.fill(0.0);
        for l in &self.links {
            let (normal, tangential) = match which {
                Coefficient::Stiffness => (self.kn, self.kt),
                Coefficient::Damping => (l.gn, self.gt),
            };
            let (nx, ny) = l.n;
            let (tx, ty) = (-ny, nx);
            let [(a, sa, ra), (b, sb, rb)] = l.ends;
            let (dx, dy) = (sa * x[a] - sb * x[b], sa * x[a + 1] - sb * x[b + 1]);
            let a_n = nx * dx + ny * dy;
            let mut a_t = tx * dx + ty * dy;
            if self.rotations {
                a_t -= ra * x[a + 2] + rb * x[b + 2];
            }
            let (f_n, f_t) = (normal * a_n, tangential * a_t);
            let (fx, fy) = (f_n * nx + f_t * tx, f_n * ny + f_t * ty);
            y[a] += sa * fx;
            y[a + 1] += sa * fy;
            y[b] -= sb * fx;
            y[b + 1] -= sb * fy;
            if self.rotations {
                y[a + 2] -= ra * f_t;
                y[b + 2] -= rb * f_t;
            }
        }
        y[self.dofs..].fill(0.0);
    }
}

/// The largest eigenvalue of the symmetric positive semi-definite operator `apply` on `n`
/// dofs: the largest Ritz value of [`LANCZOS_STEPS`] Lanczos steps (without
/// re-orthogonalisation, which only duplicates converged Ritz values) from the start vector
/// `x_k = cos(0.7 k + 0.3)`. 0 for an empty or null operator.
fn largest_eigenvalue(n: usize, mut apply: impl FnMut(&[f64], &mut [f64])) -> f64 {
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    // The n dofs and the operator's three spare ones (0 throughout).
    let mut v: Vec<f64> = (0..n + SPARE_DOFS).map(|k| if k < n { (0.7 * k as f64 + 0.3).cos() } else { 0.0 }).collect();
    let start = norm(&v);
    if start == 0.0 {
        return 0.0;
    }
    v.iter_mut().for_each(|a| *a /= start);
    let (mut previous, mut w) = (vec![0.0; n + SPARE_DOFS], vec![0.0; n + SPARE_DOFS]);
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    for _ in 0..LANCZOS_STEPS.min(n) {
        apply(&v, &mut w);
        let b = beta.last().copied().unwrap_or(0.0);
        w.iter_mut().zip(&previous).for_each(|(a, p)| *a -= b * p);
        let a: f64 = w.iter().zip(&v).map(|(a, b)| a * b).sum();
        w.iter_mut().zip(&v).for_each(|(x, vk)| *x -= a * vk);
        alpha.push(a);
        let b = norm(&w);
        if b <= 1e-14 * a.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        beta.push(b);
        std::mem::swap(&mut previous, &mut v);
        v.iter_mut().zip(&w).for_each(|(x, wk)| *x = wk / b);
    }
    let k = alpha.len();
    let t = Mat::<f64>::from_fn(k, k, |i, j| match i.abs_diff(j) {
        0 => alpha[i],
        1 => beta[i.min(j)],
        _ => 0.0,
    });
    match t.self_adjoint_eigenvalues(faer::Side::Lower) {
        Ok(ev) => ev.iter().copied().fold(0.0, f64::max),
        // The tridiagonal of a finite operator always has eigenvalues; a failure here is a
        // non-finite state, which the run's own checks report.
        Err(_) => f64::INFINITY,
    }
}

/// The fraction of the network's limit a coarser step may reach: room for the contacts a
/// load or the settling adds (they stiffen the network) and for the Ritz value being a lower
/// bound. At 0.8 of the limit a mode of damping ratio 1 still shrinks by 0.73 per step, one of
/// 2 by 0.95.
pub const NETWORK_STEP_MARGIN: f64 = 0.8;

/// The multiple of `dt` a run asked to step at `requested x dt` may take on a network whose
/// limit is `limit`: `requested` when `requested dt <= NETWORK_STEP_MARGIN limit`, else the
/// largest quarter below that bound, and never below `min(requested, 1)` (the layer's own
/// step, which its deposition took).
pub fn stable_factor(requested: f64, dt: f64, limit: f64) -> f64 {
    let bound = NETWORK_STEP_MARGIN * limit / dt;
    if requested <= bound { requested } else { in_quarters(bound, f64::floor).max(requested.min(1.0)) }
}

/// `q` rounded by `round` to a multiple of a quarter, the grid of the factors
/// [`stable_factor`] lowers to.
pub fn in_quarters(q: f64, round: fn(f64) -> f64) -> f64 {
    round(4.0 * q) / 4.0
}

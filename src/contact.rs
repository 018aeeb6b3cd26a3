//! The contact law (SPEC section 2) as the scalar reference, the compile-time friction switch,
//! the per-slot pair state, and the hashed pair table that carries contact histories across
//! neighbour rebuilds and re-orderings.
//!
//! Per pair `i-j` (`n` the unit normal from `j` to `i`, `t = (-n_y, n_x)`):
//! - overlap `delta = r_i + r_j - |x_i - x_j|`, normal velocity `v_n = (v_i - v_j) . n`
//!   (dashpots see the predicted full-step velocities, the spring increment the half-step ones);
//! - `f_n = kn delta - g_n v_n`, `g_n = 2 zeta sqrt(m_eff kn)`, `m_eff = 1/(1/m_i + 1/m_j)`,
//!   clipped at `f_n >= 0` when `limit_damping`;
//! - tangential velocity at the contact `v_t = (v_i - v_j) . t - (r_i w_i + r_j w_j)`;
//!   elastic displacement `s += v_t dt` (a scalar along `t`: in 2D, carrying it along the
//!   rotating contact frame is exactly "kept tangent to the contact plane");
//! - `f_t = -kt s - g_t v_t`, and if `|f_t| > mu f_n` the contact slides: `f_t = +-mu f_n`,
//!   `s = -(f_t + g_t v_t)/kt`;
//! - force on `i`: `f_n n + f_t t` (opposite on `j`); torque on each: `-r f_t`.
//!   `s` is symmetric in `i <-> j` (both `n` and `t` flip), so no sign follows a re-ordering.

use crate::grains::{Grains, Tag};
use crate::neighbors::{NeighborList, wrap_delta};
use crate::scene::Scene;
use rustc_hash::FxHashMap;

/// Compile-time switch: a frictionless scene carries no history and integrates no rotation.
pub trait Friction: Copy + Send + Sync + 'static {
    /// True when tangential forces, histories and rotations are active.
    const ON: bool;
    /// Name in run reports.
    const NAME: &'static str;
}

/// Coulomb friction, tangential springs with history, rotations.
#[derive(Clone, Copy, Debug)]
pub struct Frictional;
/// Normal forces only: no pair table, no rotation.
#[derive(Clone, Copy, Debug)]
pub struct Frictionless;

impl Friction for Frictional {
    const ON: bool = true;
    const NAME: &'static str = "frictional (normal + tangential + Coulomb, rotations, pair history)";
}
impl Friction for Frictionless {
    const ON: bool = false;
    const NAME: &'static str = "frictionless (normal forces only, no rotation, no pair history)";
}

/// Contact-law constants in the form the kernels use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    pub kn: f64,
    pub kt: f64,
    pub mu: f64,
    /// `2 zeta sqrt(kn)`: `g_n = two_zeta_sqrt_kn * sqrt(m_eff)`.
    pub two_zeta_sqrt_kn: f64,
    pub gt: f64,
    pub limit_damping: bool,
    /// Time step (the tangential displacement is integrated with it).
    pub dt: f64,
}

impl ContactLaw {
    /// The law of a scene with time step `dt`.
    pub fn new(scene: &Scene, dt: f64) -> ContactLaw {
        let c = &scene.contact;
        ContactLaw {
            kn: c.kn,
            kt: c.kt,
            mu: c.mu,
            two_zeta_sqrt_kn: 2.0 * c.zeta * c.kn.sqrt(),
            gt: c.gt,
            limit_damping: c.limit_damping,
            dt,
        }
    }
}

/// Result of the law for one touching pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// Unit normal from j to i.
    pub nx: f64,
    pub ny: f64,
    /// Overlap `delta > 0`.
    pub delta: f64,
    /// Normal force magnitude (compression positive).
    pub fn_: f64,
    /// Tangential force along `t = (-n_y, n_x)` on grain i.
    pub ft: f64,
    /// At the Coulomb limit.
    pub sliding: bool,
}

/// Relative kinematics of a pair, everything the law reads.
#[derive(Clone, Copy, Debug)]
pub struct PairKinematics {
    pub dx: f64,
    pub dy: f64,
    /// Relative velocity that advances the tangential spring (the half-step velocity in the
    /// integrator: the midpoint of the step, so `s` is second order).
    pub dvx: f64,
    pub dvy: f64,
    /// `r_i w_i + r_j w_j` with the same velocities.
    pub spin: f64,
    /// Relative velocity seen by the dashpots: the full-step velocity predicted as
    /// `v(n+1/2) + dt/2 a(n)`, which keeps the damped part second order in `dt`.
    pub dvx_damp: f64,
    pub dvy_damp: f64,
    pub spin_damp: f64,
    pub ri: f64,
    pub rj: f64,
    /// `1/m_i + 1/m_j`.
    pub inv_mass_sum: f64,
}

impl PairKinematics {
    /// Kinematics of rows `i, j` (minimum image in x). `half_dt` predicts the dashpot
    /// velocities from the forces still in `g.fx, g.fy, g.torque` (the kernel passes `dt/2`;
    /// a report on a state at the end of a step passes 0).
    #[inline(always)]
    pub fn of(g: &Grains, i: usize, j: usize, width: f64, half_dt: f64) -> PairKinematics {
        let (dvx, dvy) = (g.vx[i] - g.vx[j], g.vy[i] - g.vy[j]);
        let spin = g.r[i] * g.omega[i] + g.r[j] * g.omega[j];
        let (hi, hj) = (half_dt * g.inv_mass[i], half_dt * g.inv_mass[j]);
        let (ti, tj) = (half_dt * g.inv_inertia[i], half_dt * g.inv_inertia[j]);
        PairKinematics {
            dx: wrap_delta(g.x[i] - g.x[j], width),
            dy: g.y[i] - g.y[j],
            dvx,
            dvy,
            spin,
            dvx_damp: dvx + hi * g.fx[i] - hj * g.fx[j],
            dvy_damp: dvy + hi * g.fy[i] - hj * g.fy[j],
            spin_damp: spin + g.r[i] * ti * g.torque[i] + g.r[j] * tj * g.torque[j],
            ri: g.r[i],
            rj: g.r[j],
            inv_mass_sum: g.inv_mass[i] + g.inv_mass[j],
        }
    }
}

impl ContactLaw {
    /// The scalar reference law. `s` is the pair's tangential displacement: advanced by
    /// `v_t dt` and cut at the Coulomb limit when `F::ON`, zeroed when the pair is apart.
    /// Returns `None` for a pair that does not touch.
    #[inline(always)]
    pub fn apply<F: Friction>(&self, k: &PairKinematics, s: &mut f64) -> Option<PairForce> {
        let d2 = k.dx * k.dx + k.dy * k.dy;
        let rs = k.ri + k.rj;
        if d2 >= rs * rs {
            *s = 0.0;
            return None;
        }
        let d = d2.sqrt();
        let (nx, ny) = (k.dx / d, k.dy / d);
        let delta = rs - d;
        let vn = k.dvx_damp * nx + k.dvy_damp * ny;
        let gn = self.two_zeta_sqrt_kn * (1.0 / k.inv_mass_sum).sqrt();
        let mut fn_ = self.kn * delta - gn * vn;
        if self.limit_damping && fn_ < 0.0 {
            fn_ = 0.0;
        }
        let (mut ft, mut sliding) = (0.0, false);
        if F::ON {
            let vt = -k.dvx * ny + k.dvy * nx - k.spin;
            let vt_damp = -k.dvx_damp * ny + k.dvy_damp * nx - k.spin_damp;
            *s += vt * self.dt;
            ft = -self.kt * *s - self.gt * vt_damp;
            let limit = self.mu * fn_.max(0.0);
            if ft.abs() > limit {
                ft = limit.copysign(ft);
                *s = -(ft + self.gt * vt_damp) / self.kt;
                sliding = true;
            }
        }
        Some(PairForce { nx, ny, delta, fn_, ft, sliding })
    }
}

/// State parallel to the neighbour-list slots: the tangential displacement `s`, whether the
/// contact slid, and the normal force the kernel used at the last force evaluation (so that
/// reports satisfy `|f_t| <= mu f_n` exactly as the dynamics did). Empty in a frictionless scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairStates {
    pub s: Vec<f64>,
    pub sliding: Vec<u8>,
    pub fn_: Vec<f64>,
}

impl PairStates {
    /// Heap bytes held by the per-slot states (from their capacities).
    pub fn memory_bytes(&self) -> usize {
        (self.s.capacity() + self.fn_.capacity()) * size_of::<f64>() + self.sliding.capacity()
    }
}

/// Key of an unordered pair of tags.
#[inline]
pub fn pair_key(a: Tag, b: Tag) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    ((lo as u64) << 32) | hi as u64
}

/// Contact histories keyed by the two permanent tags (deterministic FxHash), consulted only
/// at a neighbour rebuild: the live contacts are stashed before, and read back after.
#[derive(Clone, Debug, Default)]
pub struct PairTable {
    map: FxHashMap<u64, (f64, u8)>,
}

impl PairTable {
    /// Stores every slot that carries a history (touching pairs have `s != 0` or slid).
    pub fn stash(&mut self, nl: &NeighborList, tags: &[Tag], st: &PairStates) {
        self.map.clear();
        for (slot, i, j) in nl.slot_rows() {
            if st.s[slot] != 0.0 || st.sliding[slot] != 0 {
                self.map.insert(pair_key(tags[i], tags[j]), (st.s[slot], st.sliding[slot]));
            }
        }
    }

    /// Fills the slot states of a freshly built list from the table (0 for new pairs).
    pub fn restore(&self, nl: &NeighborList, tags: &[Tag], st: &mut PairStates) {
        st.s.clear();
        st.sliding.clear();
        st.fn_.clear();
        for (_, i, j) in nl.slot_rows() {
            let (s, sl) = self.map.get(&pair_key(tags[i], tags[j])).copied().unwrap_or((0.0, 0));
            st.s.push(s);
            st.sliding.push(sl);
        }
        // Rebuilds happen between two force evaluations, which rewrite every touching slot.
        st.fn_.resize(st.s.len(), 0.0);
    }

    /// Number of stored histories.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// True when no history is stored.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

/// One touching pair of the current state, for criteria, reports and stress probes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Storage rows (i < j).
    pub i: usize,
    pub j: usize,
    /// Contact point: the middle of the overlap, `x_j + (r_j - delta/2) n`, x wrapped to `[0, W)`.
    pub xc: f64,
    pub yc: f64,
    pub force: PairForce,
}

/// Every touching pair of the current state, evaluated with the law (without advancing any
/// history). With friction, `f_n`, `f_t = -kt s` and `sliding` are those of the last force
/// evaluation; without, `f_n` is re-evaluated from the end-of-step velocities.
pub fn contacts<F: Friction>(
    g: &Grains,
    nl: &NeighborList,
    st: &PairStates,
    law: &ContactLaw,
    width: f64,
) -> Vec<Contact> {
    let mut out = Vec::new();
    for (slot, i, j) in nl.slot_rows() {
        let k = PairKinematics::of(g, i, j, width, 0.0);
        let mut dummy = 0.0;
        let frozen = ContactLaw { mu: 0.0, kt: 0.0, gt: 0.0, ..*law };
        if let Some(mut f) = frozen.apply::<Frictionless>(&k, &mut dummy) {
            if F::ON {
                f.fn_ = st.fn_[slot];
                f.ft = -law.kt * st.s[slot];
                f.sliding = st.sliding[slot] != 0;
            }
            let a = g.r[j] - 0.5 * f.delta;
            let xc = (g.x[j] + a * f.nx).rem_euclid(width);
            out.push(Contact { i, j, xc, yc: g.y[j] + a * f.ny, force: f });
        }
    }
    out
}

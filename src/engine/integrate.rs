//! Velocity Verlet for translation and rotation, as one fused pass per grain in vector lanes
//! ([`GrainVector`]).
//!
//! One step: `v += dt/2 f/m` (and `w += dt/2 tau/I`), `x += dt v` (x wrapped into `[0, W)`),
//! forces at the new positions, `v += dt/2 f/m`. The tangential spring advances with the
//! half-step (midpoint) velocity; the dashpots see the full-step velocity predicted as
//! `v(n+1/2) + dt/2 a(n)`. With the half-step velocity alone (LAMMPS' `fix nve/sphere`) the
//! dashpot lags by `dt/2` and the damped part is first order in `dt`; with the prediction
//! it is second order (measured in `tests/collision.rs`).

use crate::engine::contact::friction::Friction;
use crate::engine::contact::law::PackedGrain;
use crate::engine::force::accum::{Accum, CHUNKS, EXTERNAL_X};
use crate::engine::force::lanes::{GrainLane, GrainVector, Lane};
use crate::engine::grains::Grains;

/// Runs of rows handed to the integrator start at multiples of this many rows (a multiple
/// of every build's [`GrainVector`] width). Within a run the rows go in [`GrainVector`]
/// lane groups, and its last `len % width` rows lane by lane (the same operations, so the
/// same bits).
pub const GROUP_ROWS: usize = 8;
const _: () = assert!(GROUP_ROWS.is_multiple_of(<GrainVector as Lane>::WIDTH), "a run starts at a whole lane group");

/// Per-grain columns derived for the force evaluation of a step, re-ordered with the grains.
#[derive(Clone, Debug, Default)]
pub struct Derived {
    /// What the force kernels read of each grain (written by the integrator every step).
    pub pack: Vec<PackedGrain>,
    /// The force y on each grain besides its contacts, `ext_fy - m g` ([`vertical_load`];
    /// force units): one column read per step instead of two.
    pub load_y: Vec<f64>,
}

/// The force y on a grain besides its contacts: its external force `ext_fy` less its weight
/// `m g = g / inv_mass` (no weight on a fixed grain, `inv_mass = 0`), in force units.
pub fn vertical_load(ext_fy: f64, inv_mass: f64, gravity: f64) -> f64 {
    let weight = if inv_mass > 0.0 { gravity / inv_mass } else { 0.0 };
    ext_fy - weight
}

impl Derived {
    /// Columns for the grains of `g` under gravity `gravity`.
    pub fn of(g: &Grains, gravity: f64) -> Derived {
        let mut d = Derived { pack: vec![PackedGrain::default(); g.len()], load_y: Vec::new() };
        d.set_loads(g, gravity);
        d
    }

    /// `load_y` of every grain ([`vertical_load`]).
    pub fn set_loads(&mut self, g: &Grains, gravity: f64) {
        self.load_y.clear();
        self.load_y.extend(g.ext_fy.iter().zip(&g.inv_mass).map(|(&f, &im)| vertical_load(f, im, gravity)));
    }

    /// Packs every record from the grains, the dashpots' velocities `v + h a` with the
    /// grains' last forces (`h = 0`: a force evaluation of the current state).
    pub fn repack<F: Friction>(&mut self, g: &Grains, h: f64) {
        for (k, p) in self.pack.iter_mut().enumerate() {
            let im = g.inv_mass[k];
            let alpha = if F::ON { h * g.torque[k] * g.inv_inertia[k] } else { 0.0 };
            let omega = if F::ON { g.omega[k] } else { 0.0 };
            *p = PackedGrain::new(
                g.x[k],
                g.y[k],
                g.vx[k],
                g.vy[k],
                omega,
                g.r[k],
                h * g.fx[k] * im,
                h * g.fy[k] * im,
                alpha,
            );
        }
    }

    /// Writes the records' centres into `x, y`: the positions of a run's current step, which
    /// inside a run live in the records only ([`Rows`]), for a neighbour build.
    pub fn positions_into(&self, x: &mut [f64], y: &mut [f64]) {
        assert!(x.len() == self.pack.len() && y.len() == self.pack.len(), "position columns differ in length");
        for ((p, x), y) in self.pack.iter().zip(x).zip(y) {
            (*x, *y) = (p.v[0], p.v[1]);
        }
    }
}

/// The per-grain columns one integration part reads and writes, cut to its rows.
///
/// Inside a run the positions and velocities live in the records only: `OPEN` reads them
/// from the columns `x, y, vx, vy` at the start of a run, `CLOSE` reads them from the
/// records the last `OPEN` (or [`Derived::repack`]) wrote, and the columns are written only
/// by a `CLOSE` without `OPEN` (the end of a run), as the forces are. A record holds `x, y`
/// and the half-step `vx, vy` unchanged, so no value depends on where they are read.
pub struct Rows<'a> {
    /// Centre x, wrapped into `[0, W)` by the drift; read by `OPEN` without `CLOSE`, written
    /// by `CLOSE` without `OPEN`.
    pub x: &'a mut [f64],
    /// Centre y (up), read and written as `x`.
    pub y: &'a mut [f64],
    /// Velocity x, read and written as `x`.
    pub vx: &'a mut [f64],
    /// Velocity y, read and written as `x`.
    pub vy: &'a mut [f64],
    /// Angular velocity (counter-clockwise positive).
    pub omega: &'a mut [f64],
    /// Total force x (contacts + external - weight), written by a `CLOSE` without `OPEN`
    /// (the end of a run): inside a run the forces live in the chunk buffers only.
    pub fx: &'a mut [f64],
    /// Total force y (contacts + external - weight), written as `fx`.
    pub fy: &'a mut [f64],
    /// Total torque, written as `fx`.
    pub torque: &'a mut [f64],
    /// The kernels' record of each grain: its `x, y, vx, vy` read by `CLOSE`, the whole
    /// record written by `OPEN`.
    pub pack: &'a mut [PackedGrain],
    /// The chunks' force buffers: those that reach a lane group's rows (`reached`) are
    /// summed in chunk order, then cleared; the others hold `+0` there and are not read.
    pub acc: [&'a mut [Accum]; CHUNKS],
    /// Per row, bit `c` set when chunk `c` can put a force on it, and [`EXTERNAL_X`] when
    /// the row's `ext_fx` is not `+0`.
    pub reached: &'a [u8],
    /// Radius.
    pub r: &'a [f64],
    /// `1/m` (0 for a fixed grain).
    pub inv_mass: &'a [f64],
    /// `1/I`, `I = m r^2 / 2` (0 for a fixed grain).
    pub inv_inertia: &'a [f64],
    /// External force x, read only for a lane group with a row marked [`EXTERNAL_X`] (the
    /// others add `+0`, the value the column holds there).
    pub ext_fx: &'a [f64],
    /// The force y besides the contacts, `ext_fy - m g` ([`Derived::load_y`]).
    pub load_y: &'a [f64],
    /// Centre x at the last neighbour build (for the displacement returned).
    pub x_build: &'a [f64],
    /// Centre y at the last neighbour build.
    pub y_build: &'a [f64],
}

/// What a step's integration does to each grain of `rows`, in this order:
/// - `CLOSE` (end of the previous step): total force `f = sum_c buf_c + (ext_fx, ext_fy - m g)`
///   (chunk buffers cleared, chunk 0's left as they are with `KEEP_CHUNK0`; stored into
///   `fx, fy, torque` only without `OPEN`, i.e. at the end of a run), then the half kick
///   `v += h f/m`, `w += h tau/I` of the records' `v` (stored with the records' `x` into
///   `x, y, vx, vy` only without `OPEN`);
/// - `OPEN` (start of the next step): half kick `v += h f/m`, drift `x += dt v` (x wrapped
///   into `[0, W)`), and the kernels' record of the grain ([`PackedGrain`]: the dashpots
///   see `v + h f/m`, `w + h tau/I`).
///
/// Returns the largest squared displacement since the last neighbour build (minimum image
/// in x), 0 without `OPEN`. `h = dt/2`.
pub fn integrate_rows<F: Friction, const CLOSE: bool, const OPEN: bool, const KEEP_CHUNK0: bool>(
    mut r: Rows,
    h: f64,
    dt: f64,
    width: f64,
) -> f64 {
    let n = r.x.len();
    let cols = [&*r.y, &*r.vx, &*r.vy, &*r.omega, &*r.fx, &*r.fy, &*r.torque];
    let inputs = [r.r, r.inv_mass, r.inv_inertia, r.ext_fx, r.load_y, r.x_build, r.y_build];
    let bufs = r.acc.iter().map(|b| b.len());
    assert!(
        cols.iter().chain(&inputs).map(|c| c.len()).chain(bufs).chain([r.pack.len(), r.reached.len()]).all(|l| l == n),
        "integration columns differ in length"
    );
    let lanes = <GrainVector as Lane>::WIDTH;
    let full = n / lanes * lanes;
    let mut max_sq = 0.0f64;
    for k in (0..full).step_by(lanes) {
        // SAFETY: every column is `n` long (asserted above) and `k + lanes <= full <= n`.
        max_sq = unsafe { integrate_lanes::<F, GrainVector, CLOSE, OPEN, KEEP_CHUNK0>(&mut r, k, h, dt, width) }
            .max_into(max_sq);
    }
    for k in full..n {
        // SAFETY: as above, `k < n`.
        max_sq =
            unsafe { integrate_lanes::<F, f64, CLOSE, OPEN, KEEP_CHUNK0>(&mut r, k, h, dt, width) }.max_into(max_sq);
    }
    max_sq
}

/// [`integrate_rows`] for grains `k .. k + L::WIDTH`; returns their squared displacements
/// since the last neighbour build (0 without `OPEN`). Reads and writes without bounds checks.
///
/// # Safety
/// Every column of `r` is at least `k + L::WIDTH` long.
#[inline(always)]
unsafe fn integrate_lanes<F: Friction, L: GrainLane, const CLOSE: bool, const OPEN: bool, const KEEP_CHUNK0: bool>(
    r: &mut Rows,
    k: usize,
    h: f64,
    dt: f64,
    width: f64,
) -> L {
    // SAFETY (of `load`, `store` and the accumulators, records and chunk bits below): the
    // caller's contract.
    let load = |col: &[f64]| unsafe { L::load_unchecked(col, k) };
    let store = |v: L, col: &mut [f64]| unsafe { v.store_unchecked(col, k) };
    let (hv, dtv) = (L::splat(h), L::splat(dt));
    let im = load(r.inv_mass);
    let ii = load(r.inv_inertia);
    let (mut fx, mut fy, mut tq) = (load(r.fx), load(r.fy), load(r.torque));
    let [x0, y0, mut vx, mut vy] =
        if CLOSE { unsafe { L::states_of_records(r.pack, k) } } else { [load(r.x), load(r.y), load(r.vx), load(r.vy)] };
    let mut omega = load(r.omega);
    if CLOSE {
        let live = unsafe { L::chunks_reaching(r.reached, k) };
        let [sx, sy, st] = unsafe { L::take_accums::<KEEP_CHUNK0>(&mut r.acc, live, k) };
        fx = sx + if live & EXTERNAL_X != 0 { load(r.ext_fx) } else { L::splat(0.0) };
        fy = sy + load(r.load_y);
        if F::ON {
            tq = st;
        }
        if !OPEN {
            store(x0, r.x);
            store(y0, r.y);
            store(fx, r.fx);
            store(fy, r.fy);
            if F::ON {
                store(tq, r.torque);
            }
        }
        vx = vx + hv * fx * im;
        vy = vy + hv * fy * im;
        if F::ON {
            omega = omega + hv * tq * ii;
        }
    }
    let mut d2 = L::splat(0.0);
    if OPEN {
        let (ax, ay) = (hv * fx * im, hv * fy * im);
        vx = vx + ax;
        vy = vy + ay;
        let mut alpha = L::splat(0.0);
        if F::ON {
            alpha = hv * tq * ii;
            omega = omega + alpha;
        } else {
            omega = L::splat(0.0);
        }
        let x = (x0 + dtv * vx).wrap_into(width);
        let y = y0 + dtv * vy;
        let rad = load(r.r);
        let (u, ud) = (rad * omega, rad * (omega + alpha));
        let (vxd, vyd) = (vx + ax, vy + ay);
        unsafe { L::records_into([x, y, vx, vy, u, vxd, vyd, ud], r.pack, k) };
        let dx = (x - load(r.x_build)).wrap_delta(width);
        let dy = y - load(r.y_build);
        d2 = dx * dx + dy * dy;
    }
    if !OPEN {
        store(vx, r.vx);
        store(vy, r.vy);
    }
    if F::ON {
        store(omega, r.omega);
    }
    d2
}

//! The pair-force kernels over a run of neighbour-list slots: the SIMD kernel (`wide`,
//! [`LANES`] pairs per vector) and the scalar reference ([`ContactLaw::apply`] slot by slot).
//!
//! SIMD lanes take [`LANES`] consecutive slots, across row boundaries (the slot's row comes
//! from [`NeighborList::rows`]). Per block: the [`PackedGrain`] records of the lanes' two
//! grains (one aligned cache line each) are loaded as vectors and transposed into one vector
//! per field (`wide` has no gather), the law runs in lanes with the contact test as a mask, the
//! histories `s`, `f_n` and the sliding flags are written back by slot, and the forces are
//! scattered onto the grains lane by lane in slot order, touching lanes only (one 4-wide
//! addition per grain with AVX-512). The slots left
//! over (fewer than [`LANES`]) go through the scalar reference.
//!
//! The lanes perform exactly the operations of [`ContactLaw::apply`] in the same order, with
//! no fused multiply-add, and the scatter adds in slot order: the two kernels give
//! bit-identical forces and histories (tested in `tests/simd_kernel.rs`, tolerance 0).

use crate::engine::contact::friction::Friction;
use crate::engine::contact::law::{ContactLaw, PackedGrain, PairKinematics, normal_damping};
use crate::engine::force::accum::Accum;
use crate::engine::force::lanes::Lane;
use crate::engine::grains::Grains;
use crate::engine::neighbors::NeighborList;
use std::ops::Range;
use wide::f64x8;

/// Pairs per SIMD vector (`f64x8`: one AVX-512 register, or two AVX2 ones).
pub const LANES: usize = 8;

/// Byte `l` of entry `m` is bit `l` of the lane mask `m`: the sliding flags of a block.
static LANE_FLAGS: [[u8; LANES]; 1 << LANES] = {
    let mut t = [[0u8; LANES]; 1 << LANES];
    let mut m = 0;
    while m < 1 << LANES {
        let mut l = 0;
        while l < LANES {
            t[m][l] = ((m >> l) & 1) as u8;
            l += 1;
        }
        m += 1;
    }
    t
};
type V = f64x8;

/// What a kernel writes for its slots: force and torque accumulators over the grains from
/// [`KernelInput::row0`] on (one buffer set per chunk), and the per-slot history, indexed
/// from the chunk's first slot. The history slices are empty in a frictionless scene.
pub struct KernelOut<'a> {
    /// `[fx, fy, torque]` per grain, from row `row0` on.
    pub acc: &'a mut [Accum],
    /// Tangential elastic displacement `s` per slot (length units).
    pub s: &'a mut [f64],
    /// Sliding flag per slot: 1 at the Coulomb limit, 0 otherwise.
    pub sliding: &'a mut [u8],
    /// Normal force `f_n` per slot used by this evaluation (compression positive, force units).
    pub f_n: &'a mut [f64],
}

/// Counts of one kernel call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KernelCounts {
    /// Touching pairs.
    pub touching: u32,
    /// Pairs at the Coulomb limit.
    pub sliding: u32,
}

impl KernelCounts {
    /// Sum of two counts.
    pub fn merge(self, o: KernelCounts) -> KernelCounts {
        KernelCounts { touching: self.touching + o.touching, sliding: self.sliding + o.sliding }
    }
}

/// Constants of every slot, derived once per neighbour build.
#[derive(Clone, Debug, Default)]
pub struct SlotConstants {
    /// Normal dashpot coefficient `g_n` ([`normal_damping`]).
    pub gn: Vec<f64>,
    /// Contact distance `r_i + r_j`.
    pub rs: Vec<f64>,
}

impl SlotConstants {
    /// The constants of every slot of `nl`.
    pub fn derive(&mut self, law: &ContactLaw, g: &Grains, nl: &NeighborList) {
        let pairs = || nl.rows.iter().zip(&nl.partner).map(|(&i, &j)| (i as usize, j as usize));
        self.gn.clear();
        self.gn.extend(pairs().map(|(i, j)| normal_damping(law, g.inv_mass[i] + g.inv_mass[j])));
        self.rs.clear();
        self.rs.extend(pairs().map(|(i, j)| g.r[i] + g.r[j]));
    }
}

/// Everything the kernels read: the packed grain records and the radii, the list and its
/// slot constants, the law, the time step and the periodic width.
#[derive(Clone, Copy)]
pub struct KernelInput<'a> {
    /// First storage row of `pack`, `r` and the output accumulators: row `k` is at index
    /// `k - row0` (a run of slots touches only rows from its first slot's row on, so a
    /// chunk may be handed the rows it touches and nothing else).
    pub row0: usize,
    /// Packed record of every grain from `row0` on (position and the velocities the law reads).
    pub pack: &'a [PackedGrain],
    /// Radius of every grain from `row0` on (length units).
    pub r: &'a [f64],
    /// The half neighbour list whose slots are evaluated.
    pub nl: &'a NeighborList,
    /// Per-slot constants `g_n` and `r_i + r_j` of that list.
    pub slot: &'a SlotConstants,
    /// The contact law's constants.
    pub law: &'a ContactLaw,
    /// Time step (the tangential springs advance by `v_t dt`).
    pub dt: f64,
    /// Periodic width `W` of the layer in x (length units).
    pub width: f64,
}

/// Adds the force `(px, py)` of one touching pair onto `i` (opposite onto `j`) and the
/// torques `-r_i f_t`, `-r_j f_t`, in the reference's order.
#[inline(always)]
fn deposit<F: Friction>(acc: &mut [Accum], r: &[f64], i: usize, j: usize, px: f64, py: f64, ft: f64) {
    let a = &mut acc[i].0;
    a[0] += px;
    a[1] += py;
    if F::ON {
        a[2] -= r[i] * ft;
    }
    let b = &mut acc[j].0;
    b[0] -= px;
    b[1] -= py;
    if F::ON {
        b[2] -= r[j] * ft;
    }
}

/// The scalar reference kernel over `slots` (`out`'s history starts at `slot0`).
pub fn scalar_pairs<F: Friction>(
    inp: &KernelInput,
    slots: Range<usize>,
    slot0: usize,
    out: &mut KernelOut,
) -> KernelCounts {
    let nl = inp.nl;
    let mut counts = KernelCounts::default();
    let mut no_history = 0.0;
    for slot in slots {
        let (i, j) = (nl.rows[slot] as usize - inp.row0, nl.partner[slot] as usize - inp.row0);
        let k = PairKinematics::of(&inp.pack[i], &inp.pack[j], inp.r[i], inp.r[j], inp.width, inp.slot.gn[slot]);
        let local = slot - slot0;
        let hist = if F::ON { &mut out.s[local] } else { &mut no_history };
        let Some(f) = inp.law.apply::<F>(&k, inp.dt, hist) else {
            if F::ON {
                out.sliding[local] = 0;
                out.f_n[local] = 0.0;
            }
            continue;
        };
        let px = f.f_n * f.nx + f.ft * -f.ny;
        let py = f.f_n * f.ny + f.ft * f.nx;
        deposit::<F>(out.acc, inp.r, i, j, px, py, f.ft);
        if F::ON {
            out.sliding[local] = f.sliding as u8;
            out.f_n[local] = f.f_n;
            counts.sliding += f.sliding as u32;
        }
        counts.touching += 1;
    }
    counts
}

/// The records of the lanes' grains, transposed into one vector per field
/// (`[x, y, vx, vy, u, vx_damp, vy_damp, u_damp]`).
#[inline(always)]
fn fields(pack: &[PackedGrain], rows: [usize; LANES]) -> [V; 8] {
    crate::engine::force::lanes::transpose8(std::array::from_fn(|l| V::from(&pack[rows[l]].v[..])))
}

/// The SIMD kernel over `slots` (`out`'s history starts at `slot0`); the last
/// `len % LANES` slots go through [`scalar_pairs`].
pub fn simd_pairs<F: Friction>(
    inp: &KernelInput,
    slots: Range<usize>,
    slot0: usize,
    out: &mut KernelOut,
) -> KernelCounts {
    let (law, nl) = (inp.law, inp.nl);
    let zero = V::ZERO;
    let (kn, kt, mu, gt, dt) =
        (V::splat(law.kn), V::splat(law.kt), V::splat(law.mu), V::splat(law.gt), V::splat(inp.dt));
    let mut counts = KernelCounts::default();
    let full = slots.start + (slots.len() / LANES) * LANES;
    for base in (slots.start..full).step_by(LANES) {
        let ri: [usize; LANES] = std::array::from_fn(|l| nl.rows[base + l] as usize - inp.row0);
        let rj: [usize; LANES] = std::array::from_fn(|l| nl.partner[base + l] as usize - inp.row0);
        let [xi, yi, vxi, vyi, ui, vxdi, vydi, udi] = fields(inp.pack, ri);
        let [xj, yj, vxj, vyj, uj, vxdj, vydj, udj] = fields(inp.pack, rj);
        let local = base - slot0;
        let dx = (xi - xj).wrap_delta(inp.width);
        let dy = yi - yj;
        let d2 = dx * dx + dy * dy;
        let rs = V::from(&inp.slot.rs[base..base + LANES]);
        let touch = d2.simd_lt(rs * rs);
        let touch_bits = touch.to_bitmask();
        if touch_bits == 0 {
            if F::ON {
                out.s[local..local + LANES].fill(0.0);
                out.sliding[local..local + LANES].fill(0);
                out.f_n[local..local + LANES].fill(0.0);
            }
            continue;
        }
        let d = d2.sqrt();
        let inv_d = V::ONE / d;
        let (nx, ny) = (dx * inv_d, dy * inv_d);
        let delta = rs - d;
        let (dvx_damp, dvy_damp) = (vxdi - vxdj, vydi - vydj);
        let vn = dvx_damp * nx + dvy_damp * ny;
        let gn = V::from(&inp.slot.gn[base..base + LANES]);
        let mut f_n = kn * delta - gn * vn;
        if law.limit_damping {
            f_n = f_n.simd_lt(zero).select(zero, f_n);
        }
        let mut ft = zero;
        let mut slide_bits = 0u32;
        if F::ON {
            let vt = -(vxi - vxj) * ny + (vyi - vyj) * nx - (ui + uj);
            let vt_damp = -dvx_damp * ny + dvy_damp * nx - (udi + udj);
            let mut s = V::from(&out.s[local..local + LANES]) + vt * dt;
            ft = -kt * s - gt * vt_damp;
            let limit = mu * f_n.simd_lt(zero).select(zero, f_n);
            let slide = ft.abs().simd_gt(limit) & touch;
            ft = slide.select(ft.simd_lt(zero).select(-limit, limit), ft);
            if slide.any() {
                // Rare in a static layer: the division only when some lane slides.
                s = slide.select(-(ft + gt * vt_damp) / kt, s);
            }
            out.s[local..local + LANES].copy_from_slice(touch.select(s, zero).as_array());
            out.f_n[local..local + LANES].copy_from_slice(touch.select(f_n, zero).as_array());
            slide_bits = slide.to_bitmask();
            out.sliding[local..local + LANES].copy_from_slice(&LANE_FLAGS[slide_bits as usize]);
        }
        let px = f_n * nx + ft * -ny;
        let py = f_n * ny + ft * nx;
        scatter::<F>(out.acc, inp.r, &ri, &rj, [px, py, ft], touch_bits);
        counts.touching += touch_bits.count_ones();
        counts.sliding += slide_bits.count_ones();
    }
    counts.merge(scalar_pairs::<F>(inp, full..slots.end, slot0, out))
}

/// Adds the forces `[px, py, ft]` of the lanes set in `bits` onto their grains, lane by lane
/// in slot order, as [`deposit`] does: one 4-wide addition per grain, `[px, py, -r_i f_t, 0]`
/// onto `i` and `[-px, -py, -r_j f_t, 0]` onto `j` (the same values, since `a - b` is `a + (-b)`
/// exactly in IEEE arithmetic), the lanes' vectors made by one 8x8 transpose.
#[cfg(target_feature = "avx512f")]
#[inline(always)]
fn scatter<F: Friction>(
    acc: &mut [Accum],
    r: &[f64],
    ri: &[usize; LANES],
    rj: &[usize; LANES],
    [px, py, ft]: [V; 3],
    bits: u32,
) {
    use crate::engine::force::lanes::transpose_m512;
    use std::arch::x86_64::*;
    let (ti, tj) = if F::ON {
        let radii = |rows: &[usize; LANES]| V::from(std::array::from_fn::<f64, LANES, _>(|l| r[rows[l]]));
        (-(radii(ri) * ft), -(radii(rj) * ft))
    } else {
        (V::ZERO, V::ZERO)
    };
    let rows = [px, py, ti, V::ZERO, -px, -py, tj, V::ZERO];
    // SAFETY: AVX-512F is enabled at compile time (this item's cfg); every load and store
    // touches one whole `Accum` (32 bytes, 32-aligned) of a grain in bounds (checked by the
    // slice index).
    unsafe {
        let lanes = transpose_m512(rows.map(|v| _mm512_loadu_pd(v.as_array().as_ptr())));
        let mut bits = bits;
        while bits != 0 {
            let l = bits.trailing_zeros() as usize;
            let add = |a: &mut Accum, v: __m256d| {
                let p = a.0.as_mut_ptr();
                _mm256_store_pd(p, _mm256_add_pd(_mm256_load_pd(p), v));
            };
            add(&mut acc[ri[l]], _mm512_castpd512_pd256(lanes[l]));
            add(&mut acc[rj[l]], _mm512_extractf64x4_pd::<1>(lanes[l]));
            bits &= bits - 1;
        }
    }
}

/// [`scatter`] without AVX-512: [`deposit`] lane by lane.
#[cfg(not(target_feature = "avx512f"))]
#[inline(always)]
fn scatter<F: Friction>(
    acc: &mut [Accum],
    r: &[f64],
    ri: &[usize; LANES],
    rj: &[usize; LANES],
    [px, py, ft]: [V; 3],
    bits: u32,
) {
    let (px, py, ft) = (px.to_array(), py.to_array(), ft.to_array());
    let mut bits = bits;
    while bits != 0 {
        let l = bits.trailing_zeros() as usize;
        deposit::<F>(acc, r, ri[l], rj[l], px[l], py[l], ft[l]);
        bits &= bits - 1;
    }
}

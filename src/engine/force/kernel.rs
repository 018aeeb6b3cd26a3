//! The pair-force kernels over a run of neighbour-list slots: the SIMD kernel (`wide`,
//! [`LANES`] pairs per vector) and the scalar reference ([`ContactLaw::apply`] slot by slot).
//!
//! SIMD lanes take [`LANES`] consecutive slots, across row boundaries (the slot's two rows
//! come from [`SlotConstants::offset_i`] and `offset_j`, the rows of [`NeighborList::rows`]
//! and `partner` as byte offsets). The blocks go in groups of `STAGED_BLOCKS`, in two passes:
//! 1. geometry (`block_geometry`): the first halves of the [`PackedGrain`] records of the
//!    lanes' two grains (one aligned cache line each: positions and half-step velocities)
//!    are combined into one pair record per lane and transposed into one vector per field
//!    (`wide` has no gather); then the separation, `d = sqrt(d^2)` and the unit normal. The
//!    iterations are independent, so the blocks' `sqrt -> div` chains overlap;
//! 2. law and scatter (`block_forces`): for a block with a touching lane, the records'
//!    second halves (rim speeds, the dashpots' velocities; still in L1) are combined the
//!    same way, the law runs in lanes with the contact test as a mask, the histories `s`
//!    (and, reporting contacts, `f_n` and the sliding flags) are written back by slot, and
//!    the forces are added onto the grains lane by lane in slot order (one 4-wide addition
//!    per grain; a lane that does not touch adds zeros).
//!
//! The slots left over (fewer than [`LANES`]) go through the scalar reference.
//! Every `REPORT_GROUPS` staged groups the kernel can report its progress
//! ([`simd_pairs_reporting`]): no row below the next slot's row is read or written again, so
//! that the caller may integrate those rows while they are still in cache.
//! On a world out of cache the kernel prefetches the partners' rows a report window ahead
//! (`simd_pairs_reporting`'s `PREFETCH`).
//! The blocks index without a check per lane, after one check of the whole run
//! (`rows_in_bounds`).
//!
//! The lanes perform exactly the operations of [`ContactLaw::apply`] in the same order, with
//! no fused multiply-add, and the scatter adds in slot order: the two kernels give
//! bit-identical forces and histories (tested in `tests/simd_kernel.rs`, tolerance 0).

use crate::engine::contact::friction::Friction;
use crate::engine::contact::law::{ContactLaw, PackedGrain, PairKinematics, normal_damping};
use crate::engine::force::accum::Accum;
use crate::engine::force::lanes::Lane;
use crate::engine::force::shared_rows::{RowsMut, RowsRef};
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
    /// `[fx, fy, torque]` per grain, from row `row0` on (reached only on the rows of the
    /// slots being evaluated).
    pub acc: RowsMut<'a, Accum>,
    /// Tangential elastic displacement `s` per slot (length units).
    pub s: &'a mut [f64],
    /// Sliding flag per slot: 1 at the Coulomb limit, 0 otherwise (written by a kernel that
    /// reports contacts, `REPORT_CONTACTS`).
    pub sliding: &'a mut [u8],
    /// Normal force `f_n` per slot used by this evaluation (compression positive, force
    /// units; written as `sliding`).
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
    /// Radius `r_i` of the slot's row grain (length units): with `r_j`, the contact
    /// distance `r_i + r_j` and the lever arms of the torques, read as one vector per block
    /// instead of gathered by row.
    pub r_i: Vec<f64>,
    /// Radius `r_j` of the slot's partner (length units).
    pub r_j: Vec<f64>,
    /// Byte offset `i * ROW_STRIDE` of the slot's row in the accumulators (a record's is
    /// twice it): the kernel's blocks address their rows with no shift ([`LaneOffsets`]).
    pub offset_i: Vec<u32>,
    /// Byte offset `j * ROW_STRIDE` of the slot's partner.
    pub offset_j: Vec<u32>,
}

impl SlotConstants {
    /// The constants of every slot of `nl`.
    pub fn derive(&mut self, law: &ContactLaw, g: &Grains, nl: &NeighborList) {
        let pairs = || nl.rows.iter().zip(&nl.partner).map(|(&i, &j)| (i as usize, j as usize));
        self.gn.clear();
        self.gn.extend(pairs().map(|(i, j)| normal_damping(law, g.inv_mass[i] + g.inv_mass[j])));
        self.r_i.clear();
        self.r_i.extend(pairs().map(|(i, _)| g.r[i]));
        self.r_j.clear();
        self.r_j.extend(pairs().map(|(_, j)| g.r[j]));
        // Rows beyond `u32::MAX / ROW_STRIDE` (134 million grains, 50 GB of state) saturate:
        // `rows_in_bounds` then refuses the run.
        let offset = |row: usize| u32::try_from(row * ROW_STRIDE).unwrap_or(u32::MAX);
        self.offset_i.clear();
        self.offset_i.extend(pairs().map(|(i, _)| offset(i)));
        self.offset_j.clear();
        self.offset_j.extend(pairs().map(|(_, j)| offset(j)));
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
    /// Packed record of every grain from `row0` on (position and the velocities the law
    /// reads; reached only on the rows of the slots being evaluated).
    pub pack: RowsRef<'a, PackedGrain>,
    /// Radius of every grain from `row0` on (length units).
    pub r: &'a [f64],
    /// The half neighbour list whose slots are evaluated.
    pub nl: &'a NeighborList,
    /// Per-slot constants of that list: `g_n` and the two radii.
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
fn deposit<F: Friction>(acc: &mut RowsMut<Accum>, r: &[f64], i: usize, j: usize, px: f64, py: f64, ft: f64) {
    let torques = if F::ON { [-(r[i] * ft), -(r[j] * ft)] } else { [0.0; 2] };
    add_pair(acc, i, j, [px, py], torques);
}

/// Adds `(px, py)` and the torque `t_i` onto `i`, `(-px, -py)` and `t_j` onto `j`. Adding
/// `-r f_t` is subtracting `r f_t` bit for bit (`a + (-x)` is `a - x` in IEEE arithmetic),
/// and a frictionless scene's `+0` torques leave its accumulators unchanged (they start at
/// `+0`, and an IEEE sum is `-0` only when both terms are).
#[inline(always)]
fn add_pair(acc: &mut RowsMut<Accum>, i: usize, j: usize, [px, py]: [f64; 2], [ti, tj]: [f64; 2]) {
    let a = &mut acc.get_mut(i).0;
    a[0] += px;
    a[1] += py;
    a[2] += ti;
    let b = &mut acc.get_mut(j).0;
    b[0] -= px;
    b[1] -= py;
    b[2] += tj;
}

/// The scalar reference kernel over `slots` (`out`'s history starts at `slot0`). With
/// `REPORT_CONTACTS` it also writes each slot's normal force and sliding flag
/// ([`KernelOut::f_n`], [`KernelOut::sliding`]); without, only the tangential displacements.
pub fn scalar_pairs<F: Friction, const REPORT_CONTACTS: bool>(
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
        let k = PairKinematics::of(inp.pack.get(i), inp.pack.get(j), inp.r[i], inp.r[j], inp.width, inp.slot.gn[slot]);
        let local = slot - slot0;
        let hist = if F::ON { &mut out.s[local] } else { &mut no_history };
        let Some(f) = inp.law.apply::<F>(&k, inp.dt, hist) else {
            if F::ON && REPORT_CONTACTS {
                out.sliding[local] = 0;
                out.f_n[local] = 0.0;
            }
            continue;
        };
        let px = f.f_n * f.nx + f.ft * -f.ny;
        let py = f.f_n * f.ny + f.ft * f.nx;
        deposit::<F>(&mut out.acc, inp.r, i, j, px, py, f.ft);
        if F::ON {
            if REPORT_CONTACTS {
                out.sliding[local] = f.sliding as u8;
                out.f_n[local] = f.f_n;
            }
            counts.sliding += f.sliding as u32;
        }
        counts.touching += 1;
    }
    counts
}

/// Signs that make one record of a pair from its two: `i + j * sign` is `i - j` for the
/// positions and velocities, `i + j` for the rim speeds (`u`, `u_damp`), exactly (a product
/// by `-1` is exact, and `a + (-b)` is `a - b` in IEEE arithmetic).
const PAIR_SIGNS: [f64; 8] = [-1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0];

/// Half `HALF` of the lanes' pair records `i + j * PAIR_SIGNS`, one vector per field: the
/// positions and half-step velocities `[x_i - x_j, y_i - y_j, vx_i - vx_j, vy_i - vy_j]`
/// (`HALF = 0`, for the geometry) or the rim speeds and the dashpots' velocities, `[u_i + u_j,
/// vx_damp_i - vx_damp_j, vy_damp_i - vy_damp_j, u_damp_i + u_damp_j]` (`HALF = 1`, read by
/// the law only where a lane touches). `oi`, `oj` are the lanes' [`LaneOffsets`]. With AVX2:
/// per four lanes, their four record halves combined in one register each and transposed
/// 4x4; without, lane by lane.
///
/// # Safety
/// Every lane's rows are in `row0 .. row0 + pack.len()` (checked for the whole run by
/// [`rows_in_bounds`]).
#[inline(always)]
unsafe fn pair_fields<const HALF: usize>(
    pack: &RowsRef<PackedGrain>,
    row0: usize,
    oi: &LaneOffsets,
    oj: &LaneOffsets,
) -> [V; 4] {
    const { assert!(HALF < 2, "a record has two halves") };
    // SAFETY: the caller's contract; a record is twice an accumulator's stride.
    let record = |o: usize| unsafe { &pack.get_unchecked_at_bytes(row0, 2 * o).v };
    #[cfg(target_feature = "avx2")]
    // SAFETY: AVX2 is enabled at compile time (this block's cfg); `HALF < 2`, so the four signs
    // read are in `PAIR_SIGNS`; a record is 64-byte aligned, its half `HALF` 32-byte aligned.
    unsafe {
        use crate::engine::force::lanes::{from_halves, transpose4};
        use std::arch::x86_64::*;
        let sign = _mm256_loadu_pd(PAIR_SIGNS[4 * HALF..].as_ptr());
        let half = |o: usize| _mm256_load_pd(record(o).as_ptr().add(4 * HALF));
        let quarter = |q: usize| {
            transpose4(std::array::from_fn(|l| {
                let l = 4 * q + l;
                _mm256_add_pd(half(oi[l]), _mm256_mul_pd(half(oj[l]), sign))
            }))
        };
        let (low, high) = (quarter(0), quarter(1));
        std::array::from_fn(|f| from_halves([low[f], high[f]]))
    }
    #[cfg(not(target_feature = "avx2"))]
    {
        let f0 = 4 * HALF;
        std::array::from_fn(|f| {
            V::from(std::array::from_fn(|l| record(oi[l])[f0 + f] + record(oj[l])[f0 + f] * PAIR_SIGNS[f0 + f]))
        })
    }
}

/// Whether the SIMD blocks of `slots` index only what the kernel holds: each slot's two
/// rows (their [`LaneOffsets`], multiples of `ROW_STRIDE`) in `row0 .. row0 + pack.len()`, with `r` and the accumulators
/// as long as `pack`, and every per-slot array (constants, history from `slot0`) covering the
/// run. One pass over the run's offsets, so that the blocks may index without a check per
/// lane.
fn rows_in_bounds<F: Friction>(inp: &KernelInput, slots: &Range<usize>, slot0: usize, out: &KernelOut) -> bool {
    let (sc, n) = (inp.slot, inp.pack.len());
    let per_slot = [sc.gn.len(), sc.r_i.len(), sc.r_j.len(), sc.offset_i.len(), sc.offset_j.len()];
    let history = if F::ON { [out.s.len(), out.sliding.len(), out.f_n.len()].into_iter().min() } else { None };
    // Every offset is in `u32` up to the view's end (so none saturated in the derivation).
    let offset_of = |row: usize| row.checked_mul(ROW_STRIDE).and_then(|o| u32::try_from(o).ok());
    let (Some(first), Some(_)) = (offset_of(inp.row0), offset_of(inp.row0 + n)) else {
        return false;
    };
    // The largest `offset - first` over the run (wrapping, so a row below `row0` is huge),
    // with the low bits of every offset or-ed in (an offset not a multiple of `ROW_STRIDE`
    // would misalign the accumulators' aligned loads): a reduction without early exit, which
    // the compiler vectorises.
    let top = |col: &[u32]| {
        let (top, bits) =
            col[slots.clone()].iter().fold((0u32, 0u32), |(m, b), &o| (m.max(o.wrapping_sub(first)), b | o));
        if bits % ROW_STRIDE as u32 == 0 { top as usize } else { usize::MAX }
    };
    inp.r.len() == n
        && out.acc.len() == n
        && per_slot.iter().all(|&l| l >= slots.end)
        && history.is_none_or(|h| slot0 <= slots.start && h >= slots.end - slot0)
        && (slots.is_empty() || top(&sc.offset_i) < n * ROW_STRIDE && top(&sc.offset_j) < n * ROW_STRIDE)
}

/// Lane blocks staged at once: [`block_geometry`] runs over this many blocks before
/// [`block_forces`] runs over them, so that the blocks' `sqrt -> div` chains (about 33 cycles
/// each) overlap instead of stalling the law behind each one. 16 staged blocks are 6 KiB
/// of stack, and their records 16 KiB, inside L1 for the second pass.
const STAGED_BLOCKS: usize = 16;

/// What the law reads of one lane block from its geometry pass: the unit normal `n`, the
/// overlap `delta = r_i + r_j - d`, the half-step relative velocity, and the contact test
/// (all-ones lanes where `d^2 < (r_i + r_j)^2`). The rest of the pair records (the rim-speed
/// sums and the dashpots' velocities) the law pass reads again from the records, still in
/// L1, and only for a block with a touching lane.
#[derive(Clone, Copy, Default)]
struct BlockGeometry {
    /// Unit normal from `j` to `i`, x component.
    nx: V,
    /// Unit normal, y component.
    ny: V,
    /// Overlap `r_i + r_j - d` (length units; negative apart).
    delta: V,
    /// Half-step relative velocity `vx_i - vx_j`.
    dvx: V,
    /// Half-step relative velocity `vy_i - vy_j`.
    dvy: V,
    /// All-ones lanes where the grains overlap, `d^2 < (r_i + r_j)^2`.
    touch: V,
}

/// Bytes per row of the accumulators: the kernel's blocks carry their rows as byte offsets
/// `row * ROW_STRIDE` ([`SlotConstants::offset_i`], [`LaneOffsets`]), the accumulators' own;
/// a record, twice as long, is at twice the offset, which the addressing mode's scale
/// absorbs. So no row is shifted per lane and access (four shifts per pair before).
const ROW_STRIDE: usize = size_of::<Accum>();
const _: () = assert!(size_of::<PackedGrain>() == 2 * ROW_STRIDE);

/// Byte offsets `row * ROW_STRIDE` of the storage rows of a block's lanes.
type LaneOffsets = [usize; LANES];

/// The [`LaneOffsets`] of the rows `i` and `j` of the block from `base` (the views index
/// them from [`KernelInput::row0`]).
///
/// # Safety
/// `base + LANES` is within the list (checked for the whole run by [`rows_in_bounds`]).
#[inline(always)]
unsafe fn block_offsets(inp: &KernelInput, base: usize) -> (LaneOffsets, LaneOffsets) {
    // SAFETY: the caller's contract.
    let lanes = |col: &[u32]| std::array::from_fn(|l| unsafe { *col.get_unchecked(base + l) } as usize);
    (lanes(&inp.slot.offset_i), lanes(&inp.slot.offset_j))
}

/// The geometry of the block of slots from `base`: the pair records, the separation
/// (minimum image in x), `d = sqrt(d^2)`, `n = (dx, dy) / d`, and the differences the law reads.
///
/// # Safety
/// The block's slots and rows are in bounds (checked for the whole run by [`rows_in_bounds`]).
#[inline(always)]
unsafe fn block_geometry(inp: &KernelInput, base: usize) -> BlockGeometry {
    // SAFETY: the caller's contract.
    let (oi, oj) = unsafe { block_offsets(inp, base) };
    let [dx, dy, dvx, dvy] = unsafe { pair_fields::<0>(&inp.pack, inp.row0, &oi, &oj) };
    let dx = dx.wrap_delta(inp.width);
    let d2 = dx * dx + dy * dy;
    // SAFETY: the caller's contract.
    let rs = unsafe { V::load_unchecked(&inp.slot.r_i, base) + V::load_unchecked(&inp.slot.r_j, base) };
    let touch = d2.simd_lt(rs * rs);
    let d = d2.sqrt();
    let inv_d = V::ONE / d;
    BlockGeometry { nx: dx * inv_d, ny: dy * inv_d, delta: rs - d, dvx, dvy, touch }
}

/// The SIMD kernel over `slots` (`out`'s history starts at `slot0`); the last
/// `len % LANES` slots go through [`scalar_pairs`]. The blocks go in groups of
/// `STAGED_BLOCKS`: the geometry of every block of a group, then the law and the scatter
/// of each, in slot order. `REPORT_CONTACTS` as [`scalar_pairs`].
pub fn simd_pairs<F: Friction, const PREFETCH: bool, const REPORT_CONTACTS: bool>(
    inp: &KernelInput,
    slots: Range<usize>,
    slot0: usize,
    out: &mut KernelOut,
) -> KernelCounts {
    simd_pairs_reporting::<F, PREFETCH, REPORT_CONTACTS>(inp, slots, slot0, out, |_| {})
}

/// Staged groups of blocks between two calls of the progress report of
/// [`simd_pairs_reporting`]: 1024 slots, about 440 rows of a dense layer, whose records and
/// accumulators are still in L1 and L2 when the report integrates them.
const REPORT_GROUPS: usize = 8;

/// Slots between a staged group and the group whose partners' rows it prefetches, when the
/// kernel prefetches: one report window (`REPORT_GROUPS` groups), about 440 rows of a dense
/// layer. On the 102,400-grain bench layer the partners' records and accumulators then come
/// from memory before their block needs them (PERF.md, session 17).
const PREFETCH_SLOTS: usize = REPORT_GROUPS * STAGED_BLOCKS * LANES;

/// [`simd_pairs`], calling `done_below(s)` after every `REPORT_GROUPS` staged groups with
/// the next slot `s` to evaluate: every slot of the run before `s` is evaluated, and the
/// kernel will not touch a row below `nl.rows[s]` again (a slot's partner is above its row).
/// The report may read and write those rows meanwhile (the kernel reaches `pack` and `acc`
/// row by row, [`RowsRef`], [`RowsMut`]).
///
/// With `PREFETCH`, each group first prefetches the record and the accumulator of the
/// partner of every slot [`PREFETCH_SLOTS`] ahead: for a world whose step state is out of
/// cache, where the partners (up to a Morton block away from their rows) are the loads the
/// hardware's stream prefetcher does not foresee. It changes no value; in cache it only
/// costs instructions (about six per slot), so the caller chooses it by the world's size.
///
/// Without `REPORT_CONTACTS` the normal forces and sliding flags of the slots are not
/// written: an evaluation inside a run, whose contacts nobody reads before the run's last
/// evaluation writes them again: 9 bytes per listed pair fewer written, which a world out of
/// cache would also have read first.
pub fn simd_pairs_reporting<F: Friction, const PREFETCH: bool, const REPORT_CONTACTS: bool>(
    inp: &KernelInput,
    slots: Range<usize>,
    slot0: usize,
    out: &mut KernelOut,
    mut done_below: impl FnMut(usize),
) -> KernelCounts {
    // A local copy of the input, whose fields (the row offset, the width, the views) the
    // compiler keeps in registers or its own frame across the blocks: through the reference
    // it reloads them after every store (callgrind, paper-1600: 72 -> 67 instructions per
    // listed pair with the rows by address).
    let inp_local = *inp;
    let inp = &inp_local;
    let law = inp.law;
    let c = LawLanes {
        kn: V::splat(law.kn),
        kt: V::splat(law.kt),
        mu: V::splat(law.mu),
        gt: V::splat(law.gt),
        dt: V::splat(inp.dt),
    };
    let mut counts = KernelCounts::default();
    let full = slots.start + (slots.len() / LANES) * LANES;
    assert!(rows_in_bounds::<F>(inp, &slots, slot0, out), "kernel input does not cover its slots");
    let mut staged = [BlockGeometry::default(); STAGED_BLOCKS];
    for (k, group) in (slots.start..full).step_by(LANES * STAGED_BLOCKS).enumerate() {
        let blocks = ((full - group) / LANES).min(STAGED_BLOCKS);
        if PREFETCH {
            let ahead = (group + PREFETCH_SLOTS).min(full)..(group + PREFETCH_SLOTS + blocks * LANES).min(full);
            for slot in ahead {
                // SAFETY: the slot is below `full`, checked above.
                let o = unsafe { *inp.slot.offset_j.get_unchecked(slot) } as usize;
                inp.pack.prefetch_at_bytes(inp.row0, 2 * o);
                out.acc.prefetch_at_bytes(inp.row0, o);
            }
        }
        for (b, g) in staged[..blocks].iter_mut().enumerate() {
            // SAFETY: the block's slots are below `full`, all checked above.
            *g = unsafe { block_geometry(inp, group + b * LANES) };
        }
        for (b, g) in staged[..blocks].iter().enumerate() {
            // SAFETY: as the block's geometry.
            counts =
                counts.merge(unsafe { block_forces::<F, REPORT_CONTACTS>(inp, &c, g, group + b * LANES, slot0, out) });
        }
        if (k + 1) % REPORT_GROUPS == 0 {
            done_below(group + blocks * LANES);
        }
    }
    counts.merge(scalar_pairs::<F, REPORT_CONTACTS>(inp, full..slots.end, slot0, out))
}

/// The law's constants in every lane.
struct LawLanes {
    kn: V,
    kt: V,
    mu: V,
    gt: V,
    dt: V,
}

/// The law and the scatter of the block from `base`, after its geometry `g`: histories
/// written by slot (`REPORT_CONTACTS` as [`scalar_pairs`]), forces added onto the touching
/// lanes' grains.
///
/// # Safety
/// The block's slots, its history from `slot0` and its rows are in bounds (checked for the
/// whole run by [`rows_in_bounds`]).
#[inline(always)]
unsafe fn block_forces<F: Friction, const REPORT_CONTACTS: bool>(
    inp: &KernelInput,
    c: &LawLanes,
    g: &BlockGeometry,
    base: usize,
    slot0: usize,
    out: &mut KernelOut,
) -> KernelCounts {
    let zero = V::ZERO;
    let local = base - slot0;
    let touch = g.touch;
    let touch_bits = touch.to_bitmask();
    // SAFETY (of every access by slot below): the caller's contract.
    if touch_bits == 0 {
        if F::ON {
            unsafe { write_history::<REPORT_CONTACTS>(out, local, zero, zero, 0) };
        }
        return KernelCounts::default();
    }
    let (oi, oj) = unsafe { block_offsets(inp, base) };
    let [spin, dvx_damp, dvy_damp, spin_damp] = unsafe { pair_fields::<1>(&inp.pack, inp.row0, &oi, &oj) };
    let (nx, ny) = (g.nx, g.ny);
    let vn = dvx_damp * nx + dvy_damp * ny;
    let gn = unsafe { V::load_unchecked(&inp.slot.gn, base) };
    let mut f_n = c.kn * g.delta - gn * vn;
    if inp.law.limit_damping {
        f_n = f_n.simd_lt(zero).select(zero, f_n);
    }
    let mut ft = zero;
    let mut slide_bits = 0u32;
    if F::ON {
        let vt = -g.dvx * ny + g.dvy * nx - spin;
        let vt_damp = -dvx_damp * ny + dvy_damp * nx - spin_damp;
        let mut s = unsafe { V::load_unchecked(out.s, local) } + vt * c.dt;
        ft = -c.kt * s - c.gt * vt_damp;
        let limit = c.mu * f_n.simd_lt(zero).select(zero, f_n);
        let slide = ft.abs().simd_gt(limit) & touch;
        ft = slide.select(ft.simd_lt(zero).select(-limit, limit), ft);
        if slide.any() {
            // Rare in a static layer: the division only when some lane slides.
            s = slide.select(-(ft + c.gt * vt_damp) / c.kt, s);
        }
        slide_bits = slide.to_bitmask();
        unsafe {
            write_history::<REPORT_CONTACTS>(out, local, touch.select(s, zero), touch.select(f_n, zero), slide_bits)
        };
    }
    let px = f_n * nx + ft * -ny;
    let py = f_n * ny + ft * nx;
    let (ti, tj) = if F::ON {
        let radius = |col: &[f64]| unsafe { V::load_unchecked(col, base) };
        (-(radius(&inp.slot.r_i) * ft), -(radius(&inp.slot.r_j) * ft))
    } else {
        (zero, zero)
    };
    unsafe { scatter(&mut out.acc, inp.row0, &oi, &oj, [px, py, ti, tj], touch_bits) };
    KernelCounts { touching: touch_bits.count_ones(), sliding: slide_bits.count_ones() }
}

/// Writes a block's pair histories from its slot `local` (of the chunk): the tangential
/// displacements `s`, and with `REPORT_CONTACTS` the normal forces `f_n` and the sliding
/// flags of the lanes set in `slide_bits`. A lane apart gets `s = 0`, `f_n = 0`, not sliding.
///
/// # Safety
/// `local + LANES` is within the history slices (checked for the whole run by
/// [`rows_in_bounds`]).
#[inline(always)]
unsafe fn write_history<const REPORT_CONTACTS: bool>(out: &mut KernelOut, local: usize, s: V, f_n: V, slide_bits: u32) {
    // SAFETY: the caller's contract.
    unsafe {
        s.store_unchecked(out.s, local);
        if REPORT_CONTACTS {
            f_n.store_unchecked(out.f_n, local);
            out.sliding.get_unchecked_mut(local..local + LANES).copy_from_slice(&LANE_FLAGS[slide_bits as usize]);
        }
    }
}

/// Adds the forces `[px, py]` and torques `[ti, tj] = [-r_i f_t, -r_j f_t]` of the lanes set
/// in `bits` onto their grains, lane by lane in slot order, as [`deposit`] does: one 4-wide
/// addition per grain, `[px, py, ti, 0]` onto `i` and `[-px, -py, tj, 0]` onto `j` (the same
/// values, since `a - b` is `a + (-b)` exactly in IEEE arithmetic), the lanes' vectors made by
/// one 8x8 transpose.
/// Every lane is added, without a branch: a lane not in `bits` adds `+0`, which leaves an
/// accumulator unchanged bit for bit (an accumulator starts at `+0`, and an IEEE sum is `-0`
/// only when both terms are, so it is never `-0`).
///
/// # Safety
/// Every lane's rows (`oi`, `oj`: [`LaneOffsets`]) are in `row0 .. row0 + acc.len()`.
#[cfg(target_feature = "avx512f")]
#[inline(always)]
unsafe fn scatter(
    acc: &mut RowsMut<Accum>,
    row0: usize,
    oi: &LaneOffsets,
    oj: &LaneOffsets,
    [px, py, ti, tj]: [V; 4],
    bits: u32,
) {
    use crate::engine::force::lanes::transpose_m512;
    use std::arch::x86_64::*;
    let rows = [px, py, ti, V::ZERO, -px, -py, tj, V::ZERO];
    // SAFETY: AVX-512F is enabled at compile time (this item's cfg); every load and store
    // touches one whole `Accum` (32 bytes, 32-aligned) of a grain in bounds (the caller's
    // contract).
    unsafe {
        let lanes =
            transpose_m512(rows.map(|v| _mm512_maskz_mov_pd(bits as u8, _mm512_loadu_pd(v.as_array().as_ptr()))));
        for l in 0..LANES {
            add4(acc.get_unchecked_mut_at_bytes(row0, oi[l]), _mm512_castpd512_pd256(lanes[l]));
            add4(acc.get_unchecked_mut_at_bytes(row0, oj[l]), _mm512_extractf64x4_pd::<1>(lanes[l]));
        }
    }
}

/// `a += v`, one 4-wide addition onto a grain's `[f_x, f_y, tau, 0]` (the vector scatters').
#[cfg(target_feature = "avx2")]
#[inline(always)]
fn add4(a: &mut Accum, v: std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    let p = a.0.as_mut_ptr();
    // SAFETY: AVX is enabled at compile time (this item's cfg); `Accum` is 32 bytes, 32-aligned.
    unsafe { _mm256_store_pd(p, _mm256_add_pd(_mm256_load_pd(p), v)) }
}

/// [`scatter`] with AVX2 (no AVX-512): the same 4-wide additions in the same order, the
/// lanes' vectors made by two 4x4 transposes per grain side, and the lanes not in `bits`
/// zeroed by a lane mask (their `+0` and `-0` leave an accumulator unchanged bit for bit:
/// `a + (-0)` is `a` for every `a`).
///
/// # Safety
/// Every lane's rows (`oi`, `oj`: [`LaneOffsets`]) are in `row0 .. row0 + acc.len()`.
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
#[inline(always)]
unsafe fn scatter(
    acc: &mut RowsMut<Accum>,
    row0: usize,
    oi: &LaneOffsets,
    oj: &LaneOffsets,
    [px, py, ti, tj]: [V; 4],
    bits: u32,
) {
    use crate::engine::force::lanes::{halves, transpose4};
    use std::arch::x86_64::*;
    let [px, py, ti, tj] = [px, py, ti, tj].map(halves);
    // SAFETY: AVX2 is enabled at compile time (this item's cfg); every load and store
    // touches one whole `Accum` (32 bytes, 32-aligned) of a grain in bounds (the caller's
    // contract).
    unsafe {
        let lane_bits = _mm256_setr_epi64x(1, 2, 4, 8);
        let (zero, sign) = (_mm256_setzero_pd(), _mm256_set1_pd(-0.0));
        for h in 0..2 {
            // All-ones in lane `l` when bit `4h + l` of `bits` is set.
            let set = _mm256_and_si256(_mm256_set1_epi64x(i64::from((bits >> (4 * h)) as u8)), lane_bits);
            let mask = _mm256_castsi256_pd(_mm256_cmpeq_epi64(set, lane_bits));
            let (x, y) = (_mm256_and_pd(px[h], mask), _mm256_and_pd(py[h], mask));
            let on_i = transpose4([x, y, _mm256_and_pd(ti[h], mask), zero]);
            let on_j = transpose4([_mm256_xor_pd(x, sign), _mm256_xor_pd(y, sign), _mm256_and_pd(tj[h], mask), zero]);
            for l in 0..LANES / 2 {
                add4(acc.get_unchecked_mut_at_bytes(row0, oi[4 * h + l]), on_i[l]);
                add4(acc.get_unchecked_mut_at_bytes(row0, oj[4 * h + l]), on_j[l]);
            }
        }
    }
}

/// [`scatter`] without AVX2: [`add_pair`] lane by lane in slot order (indices checked).
///
/// # Safety
/// None needed; `unsafe` only to share the vector variants' signature.
#[cfg(not(target_feature = "avx2"))]
#[inline(always)]
unsafe fn scatter(
    acc: &mut RowsMut<Accum>,
    row0: usize,
    oi: &LaneOffsets,
    oj: &LaneOffsets,
    [px, py, ti, tj]: [V; 4],
    bits: u32,
) {
    let [px, py, ti, tj] = [px, py, ti, tj].map(|v| v.to_array());
    let mut bits = bits;
    while bits != 0 {
        let l = bits.trailing_zeros() as usize;
        let row = |o: usize| o / ROW_STRIDE - row0;
        add_pair(acc, row(oi[l]), row(oj[l]), [px[l], py[l]], [ti[l], tj[l]]);
        bits &= bits - 1;
    }
}

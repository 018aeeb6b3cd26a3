//! The world: the whole dynamic state of one run, sealed. Its fields are private; the
//! protocol and the measurements read it through accessors ([`World::grains`],
//! [`World::contacts`], the energies) and change it only through the named mutators
//! ([`World::set_external_force`], [`World::set_velocity`], [`World::stop_motion`],
//! [`World::displace`], [`World::set_time_step`]; the box mutators of
//! [`crate::engine::reshape`]).
//!
//! `World::run` is a short, linear list of phases per step (close the previous step and open
//! this one: sum forces, half kick, half kick, drift -> maybe rebuild -> forces), each timed,
//! run in fixed parts by one or two threads ([`crate::engine::team`]); inside a run the
//! forces of one step and the integration that closes it and opens the next are one phase
//! (`FORCES_CLOSE_OPEN`), and the grains' `x, y, vx, vy` and `fx, fy, torque` columns are
//! written only at its end (the positions also before each neighbour build). Generic over
//! [`Friction`], so a frictionless scene compiles without history, pair table or rotation.

use crate::engine::contact::friction::Friction;
use crate::engine::contact::history::{PairStates, PairTable, pair_key};
use crate::engine::contact::law::{ContactLaw, PackedGrain};
use crate::engine::contact::{Contact, contacts};
use crate::engine::force::accum::{Accum, CHUNKS, EXTERNAL_X, ForceBuffers, external_x_bit, has_chunk};
use crate::engine::force::kernel::{KernelCounts, KernelInput, SlotConstants};
use crate::engine::force::shared_rows::{RowsMut, RowsRef};
use crate::engine::force::{chunk_forces, chunk_slots, chunks_reaching_rows};
use crate::engine::grains::{Grains, Permutation, Tag};
use crate::engine::integrate::{Derived, GROUP_ROWS, Rows, integrate_rows, vertical_load};
use crate::engine::neighbors::{CellGrid, NeighborList, SEARCH_PARTS, wrap_delta};
use crate::engine::team::{Backoff, with_crew};
use crate::engine::time_step::TimeStep;
use bumpalo::Bump;
use std::cell::UnsafeCell;
use std::marker::PhantomData;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Constants of the dynamics of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dynamics {
    /// The contact law.
    pub law: ContactLaw,
    /// The time step, chosen once (the only home of `dt`).
    pub time_step: TimeStep,
    /// Periodic width `W`.
    pub width: f64,
    /// Gravity `g` (acting along `-y`).
    pub gravity: f64,
    /// Verlet skin.
    pub skin: f64,
    /// Morton re-sort every this many rebuilds (0: never).
    pub sort_every_rebuilds: u32,
}

impl Dynamics {
    /// Time step `dt`.
    pub fn dt(&self) -> f64 {
        self.time_step.dt
    }
}

/// Heap bytes held by a world, by store.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryUse {
    /// Grain columns.
    pub grains: usize,
    /// Neighbour list.
    pub neighbors: usize,
    /// Per-slot pair states.
    pub pairs: usize,
    /// Per-step scratch of the kernels (records, accumulators, weights, slot constants).
    pub scratch: usize,
}

impl MemoryUse {
    /// All stores together.
    pub fn total(&self) -> usize {
        self.grains + self.neighbors + self.pairs + self.scratch
    }
}

/// Counters of the stages, for run reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Counters {
    /// Neighbour-list builds.
    pub rebuilds: u64,
    /// Morton re-sorts.
    pub sorts: u64,
    /// Rebuilds since the last sort.
    pub rebuilds_since_sort: u32,
    /// Time in force evaluation. Inside a run, where the forces of a step and the
    /// integration around them are one phase, the phase's wall time is split between this
    /// and `t_integrate` in the proportion of the parts' work, timed in one phase of every
    /// [`TIMED_EVERY`].
    pub t_force: Duration,
    /// Time in neighbour builds and re-sorts.
    pub t_neighbor: Duration,
    /// Time in integration.
    pub t_integrate: Duration,
}

/// The whole dynamic state of a run.
#[derive(Debug)]
pub struct World<F: Friction> {
    pub(super) grains: Grains,
    pub(super) neighbors: NeighborList,
    pub(super) pairs: PairStates,
    /// Histories across rebuilds; stays empty in a frictionless scene.
    pub(super) table: PairTable,
    pub(super) dynamics: Dynamics,
    /// Steps done.
    pub(super) step: u64,
    /// Simulated time less `step * dt` (time units): 0 until the time step is changed
    /// ([`World::set_time_step`]), so that [`World::time`] is `step * dt` bit for bit until then.
    pub(super) time_offset: f64,
    pub(super) counters: Counters,
    /// What the last force evaluation saw.
    last: KernelCounts,
    scratch_state: StepScratch,
    /// Per-rebuild scratch; in a Mutex only so that a World can be shared read-only across
    /// threads (rebuilds reach it through `get_mut`, never locking).
    arena: Mutex<Bump>,
    scratch: Vec<f64>,
    tag_scratch: Vec<u32>,
    perm: Permutation,
    _friction: PhantomData<F>,
}

/// Columns derived from the state for the force evaluation: kept between steps, re-derived
/// whenever the list or the law changes (slot constants) or the rows are re-ordered or the
/// gravity changes (weights).
#[derive(Debug, Default)]
struct StepScratch {
    buffers: ForceBuffers,
    derived: Derived,
    /// Constants of every slot.
    slot: SlotConstants,
    /// Slot starts of the force chunks.
    chunks: [usize; CHUNKS + 1],
    /// First storage row each chunk touches (the row of its first slot; `n` for an empty
    /// chunk): the pairs of a chunk have `j > i >=` this row.
    chunk_rows: [usize; CHUNKS],
    /// Per storage row, bit `c` set when a slot of chunk `c` has the row as `i` or `j`: the
    /// chunks whose force buffers can hold a force on it (the others stay `+0` there); and
    /// [`EXTERNAL_X`] when the row's external force x is not `+0`.
    reached: Vec<u8>,
    /// The list build and law the slot constants were derived for.
    slots_for: Option<(u64, usize, ContactLaw)>,
    /// The re-sort count, grain count and gravity the loads were derived for.
    grains_for: Option<(u64, usize, f64)>,
    /// The rows of part 1 of [`FORCES_CLOSE_OPEN`] (from [`fused_cut`] on) that chunk 0
    /// reaches. Part 1 reads chunk 0's accumulators there without clearing them; chunk 0
    /// clears them before it adds again, and the leader before a neighbour build
    /// ([`clear_chunk0_past_cut`]). So each of those cache lines is written by one thread
    /// only in a step (part 1 clearing them cost the two threads one more round trip per
    /// line: PERF.md, session 21).
    chunk0_past_cut: Vec<u32>,
}

/// Clears chunk 0's accumulators `acc0` on `rows`, its rows past the fused cut (`+0` already
/// unless a fused phase's part 1 has read and left them).
fn clear_chunk0_past_cut(acc0: &mut [Accum], rows: &[u32]) {
    for &k in rows {
        acc0[k as usize] = Accum::default();
    }
}

impl StepScratch {
    /// Keeps row `row`'s derived load and [`EXTERNAL_X`] bit current after its external force
    /// changed (between steps, or between the phases of [`World::run_with_loads`]; a column
    /// not derived yet, or derived for other rows or another gravity, is derived whole before
    /// the next step).
    fn external_force_changed(&mut self, g: &Grains, row: usize, gravity: f64) {
        if let Some(load) = self.derived.load_y.get_mut(row) {
            *load = vertical_load(g.ext_fy[row], g.inv_mass[row], gravity);
        }
        if let Some(bits) = self.reached.get_mut(row) {
            *bits = *bits & !EXTERNAL_X | external_x_bit(g.ext_fx[row]);
        }
    }
}

impl<F: Friction> Clone for World<F> {
    /// A copy of the state; scratch starts empty and is re-derived, which changes no result.
    fn clone(&self) -> Self {
        World::from_parts(
            self.grains.clone(),
            self.neighbors.clone(),
            self.pairs.clone(),
            self.dynamics,
            self.step,
            self.counters,
        )
        .with_table(self.table.clone(), self.last)
        .with_time_offset(self.time_offset)
    }
}

/// Phases of a step, in order.
const OPEN: u8 = 0;
const CLOSE_OPEN: u8 = 1;
const FORCES: u8 = 2;
const CLOSE: u8 = 3;
/// Sums the forces into the grains without moving anything (a new world's first evaluation).
const REDUCE: u8 = 4;
/// The pair search of a neighbour build.
const NEIGHBORS: u8 = 5;
/// `FORCES` then `CLOSE_OPEN` in one phase, part `c` = chunk `c`'s forces then its rows
/// ([`PhaseView::fused_rows`]): rows below the second chunk's first row receive forces from
/// the first chunk only, so part 0 integrates them as soon as its own chunk is done, and
/// part 1 waits only for chunk 0 (not for a whole phase) before integrating the rest. One
/// hand-over per step instead of two; every value is computed as in the two phases.
const FORCES_CLOSE_OPEN: u8 = 6;

// The fused phase is written for two chunks.
const _: () = assert!(CHUNKS == 2);

/// Fewest rows of a world whose step state (about 380 B per grain) is treated as out of
/// cache: one thread integrates the rows of a step during the pair kernel
/// ([`PhaseView::forces_close_open`]), and the kernel prefetches its partners' rows
/// ([`crate::engine::force::kernel::simd_pairs_reporting`]). Below, the state stays in the
/// 2 MiB L2 of the Xeon this was first measured on, and both only cost instructions:
/// integrating during the kernel measured 0.98x on `paper-6400` (6,611 rows) and 1.10x to
/// 1.20x on its tilings of 26,444 and 105,776 rows (PERF.md, session 12); on the AMD machine
/// of session 17 the prefetch gave 0.95-0.99x on `paper-6400`, 1.04x on 26,444 rows and
/// 1.58x on 105,776.
const OUT_OF_CACHE_MIN_ROWS: usize = 16_384;

/// One fused phase in this many has its parts time their force and integration work
/// ([`PhaseView::timed`]); the others split their wall time in the proportion last timed.
/// A clock read costs ~22 ns on the machine PERF.md describes: timing every phase (eight
/// reads) took 1.2% of a one-thread `paper-1600` step.
const TIMED_EVERY: u64 = 64;

/// Parts of the integration phases: halves of the rows.
const ROW_PARTS: usize = 2;

/// First row part 1 of [`FORCES_CLOSE_OPEN`] integrates, for `n` rows and chunk 1 from row
/// `chunk1_row`: the half, moved down to chunk 1's first row when that is lower (part 0's
/// rows get no force from chunk 1).
fn fused_cut(n: usize, chunk1_row: usize) -> usize {
    (n / 2).min(chunk1_row)
}

/// Smallest run (grains x steps, a force evaluation counting as one step) worth a second
/// thread: below it the hand-over (a `rayon::join` per call) costs more than the second
/// core gains (PERF.md).
const PARALLEL_MIN_PARTICLE_STEPS: u64 = 5_000;

/// Raw pointers to what the phases read and write, made by the leader between phases
/// (after every rebuild, which may move the columns). Parts of one phase touch disjoint
/// rows (integration) or own their buffers and slots (forces); a phase starts only when the
/// previous one is finished ([`crate::engine::team::Crew`]), which makes the sharing sound.
struct PhaseView<F: Friction> {
    world: *mut World<F>,
    n: usize,
    max_sq: [AtomicU64; ROW_PARTS],
    touching: [AtomicU32; CHUNKS],
    sliding: [AtomicU32; CHUNKS],
    /// Fused phases published since the view was made (written by the leader between phases).
    fused: u64,
    /// The last fused phase whose chunk 0 forces are done.
    chunk0_done: AtomicU64,
    /// Nanoseconds of force and integration work of each part of the last timed fused phase.
    fused_ns: [[AtomicU64; 2]; CHUNKS],
    /// The last fused phase whose part 1 has started (on either thread).
    part1_started: AtomicU64,
}

// SAFETY: see the type's documentation; the pointee outlives every use (the view lives in
// `World::run`'s frame, which joins the helper before returning).
unsafe impl<F: Friction> Sync for PhaseView<F> {}
unsafe impl<F: Friction> Send for PhaseView<F> {}

/// Mutable slice of rows `r` of a column reached through a raw world pointer.
///
/// # Safety
/// No other live reference may overlap these rows while the slice is used.
unsafe fn rows_of<'a, T>(col: *mut Vec<T>, r: &std::ops::Range<usize>) -> &'a mut [T] {
    unsafe { std::slice::from_raw_parts_mut((*col).as_mut_ptr().add(r.start), r.len()) }
}

/// Shared slice of rows `r` of a column reached through a raw world pointer.
///
/// # Safety
/// No live mutable reference may overlap these rows while the slice is used.
unsafe fn rows_ref<'a, T>(col: *const Vec<T>, r: &std::ops::Range<usize>) -> &'a [T] {
    unsafe { std::slice::from_raw_parts((*col).as_ptr().add(r.start), r.len()) }
}

/// The view's cell, shared with the helper.
#[derive(Clone, Copy)]
struct SharedView<F: Friction>(*mut PhaseView<F>);
// SAFETY: used only under the crew protocol (see [`PhaseView`]).
unsafe impl<F: Friction> Sync for SharedView<F> {}
unsafe impl<F: Friction> Send for SharedView<F> {}
impl<F: Friction> SharedView<F> {
    fn get(self) -> *mut PhaseView<F> {
        self.0
    }
}

/// The world, handed to the leader closure.
struct SelfPtr<F: Friction>(*mut World<F>);
// SAFETY: the leader is the only user outside the phases.
unsafe impl<F: Friction> Send for SelfPtr<F> {}
impl<F: Friction> SelfPtr<F> {
    fn get(self) -> *mut World<F> {
        self.0
    }
}

impl<F: Friction> PhaseView<F> {
    /// Whether the parts of the current fused phase time their work: the first fused phase
    /// of the view, then one in [`TIMED_EVERY`].
    fn timed(&self) -> bool {
        self.fused % TIMED_EVERY == 1
    }

    /// Whether the world has [`OUT_OF_CACHE_MIN_ROWS`] rows or more.
    fn out_of_cache(&self) -> bool {
        self.n >= OUT_OF_CACHE_MIN_ROWS
    }

    fn rows(&self, part: usize) -> std::ops::Range<usize> {
        (self.n * part / ROW_PARTS)..(self.n * (part + 1) / ROW_PARTS)
    }

    /// Rows integrated by part `part` of [`FORCES_CLOSE_OPEN`]: below and from [`fused_cut`].
    ///
    /// # Safety
    /// Called during a phase (the list and its chunks are not written).
    unsafe fn fused_rows(&self, part: usize) -> std::ops::Range<usize> {
        // SAFETY: see above.
        let cut = fused_cut(self.n, unsafe { (*self.world).scratch_state.chunk_rows[1] });
        if part == 0 { 0..cut } else { cut..self.n }
    }

    /// Runs part `part` of phase `phase`.
    ///
    /// # Safety
    /// Called only through the crew protocol: one call per part, phases in sequence.
    unsafe fn execute(&self, phase: u8, part: usize) {
        let w = self.world;
        if phase == FORCES {
            return unsafe { self.forces::<true>(part, |_| {}) };
        }
        if phase == FORCES_CLOSE_OPEN {
            return unsafe { self.forces_close_open(part) };
        }
        if phase == NEIGHBORS {
            // SAFETY: nothing writes the grains or the binning during the search; part `p`
            // alone writes its output.
            return unsafe {
                let nl = &raw mut (*w).neighbors;
                (*nl).bins.search(&(*w).grains, part, &mut (*nl).parts[part]);
            };
        }
        let max_sq = unsafe { self.integrate(phase, self.rows(part), false) };
        self.max_sq[part].store(max_sq.to_bits(), Ordering::Relaxed);
    }

    /// Part `part` of [`FORCES_CLOSE_OPEN`]: chunk `part`'s forces, then (part 1 after
    /// chunk 0 is done) the closing and opening integration of [`PhaseView::fused_rows`].
    ///
    /// On a world of [`OUT_OF_CACHE_MIN_ROWS`] rows or more, when no thread waits for
    /// this part's chunk and its rows need no forces of another chunk still running (part 0
    /// while part 1 has not started; part 1 when chunk 0 was done before it started: one
    /// thread running both), its rows are integrated while its chunk runs, at each progress
    /// report of the kernel. The rows below the row of the next slot have every force of the
    /// step (the list's partners are above their rows, and chunk 1 reaches no row below its
    /// first), and the kernel will not read them again; their records and accumulators are
    /// still in cache. Each row is integrated exactly as in one pass after the chunk, so no
    /// result changes (`tests/fused_integration.rs`).
    ///
    /// # Safety
    /// As [`PhaseView::execute`]. While part 0 integrates its rows, chunk 1 may still be
    /// running: it reads and writes only rows from its first row on, which part 0's rows
    /// are below. The kernels reach the records and accumulators row by row ([`RowsRef`],
    /// [`RowsMut`]), so the rows integrated during a report are claimed by nothing else.
    unsafe fn forces_close_open(&self, part: usize) {
        let timed = self.timed();
        let clock = || timed.then(Instant::now);
        let since = |t: Option<Instant>| t.map_or(Duration::ZERO, |t| t.elapsed());
        let t0 = clock();
        // SAFETY: as above; the list is not written during a phase.
        let (rows, slot_rows) = unsafe { (self.fused_rows(part), &(*self.world).neighbors.rows) };
        let chunk0_done = || self.chunk0_done.load(Ordering::Acquire) == self.fused;
        if part == 1 {
            self.part1_started.store(self.fused, Ordering::Relaxed);
        }
        // Whether a report may integrate: part 1 when chunk 0 was done before it started;
        // part 0 while part 1 has not started (once it has, part 1 will wait for chunk 0,
        // which must then end as early as it can).
        let large = self.out_of_cache();
        let part1_after_chunk0 = large && part == 1 && chunk0_done();
        let integrate_now =
            || part1_after_chunk0 || large && part == 0 && self.part1_started.load(Ordering::Relaxed) != self.fused;
        let (mut below, mut max_sq, mut integration) = (rows.start, 0.0f64, Duration::ZERO);
        let mut integrate_below = |end: usize| {
            let end = end.min(rows.end);
            if end > below {
                let t = clock();
                // SAFETY: rows `below..end` have all their forces and are no kernel's any more.
                // Part 1 leaves chunk 0's accumulators on its rows to chunk 0 (`chunk0_past_cut`).
                max_sq = max_sq.max(unsafe { self.integrate(CLOSE_OPEN, below..end, part == 1) });
                integration += since(t);
                below = end;
            }
        };
        // Whole lane groups only, so that no run of rows ends in a lane-by-lane tail.
        let report = |next_slot: usize| {
            if integrate_now() {
                integrate_below(slot_rows.get(next_slot).map_or(rows.end, |&r| r as usize / GROUP_ROWS * GROUP_ROWS));
            }
        };
        unsafe { self.forces::<false>(part, report) };
        let mut waited = Duration::ZERO;
        if part == 0 {
            self.chunk0_done.store(self.fused, Ordering::Release);
        } else if !chunk0_done() {
            let (t, mut b) = (clock(), Backoff::default());
            while !chunk0_done() {
                b.snooze();
            }
            waited = since(t);
        }
        integrate_below(rows.end);
        self.max_sq[part].store(max_sq.to_bits(), Ordering::Relaxed);
        if timed {
            let ns = |d: Duration| d.as_nanos() as u64;
            self.fused_ns[part][0].store(ns(since(t0).saturating_sub(integration + waited)), Ordering::Relaxed);
            self.fused_ns[part][1].store(ns(integration), Ordering::Relaxed);
        }
    }

    /// Integration phase `phase` over rows `r`; returns their largest squared displacement
    /// since the last neighbour build. With `keep_chunk0` (part 1 of a fused phase), chunk 0's
    /// accumulators are read and left for chunk 0 to clear ([`StepScratch::chunk0_past_cut`]).
    ///
    /// # Safety
    /// Nothing else touches rows `r` of any column, or reads the records of rows `r`, while
    /// this runs.
    unsafe fn integrate(&self, phase: u8, r: std::ops::Range<usize>, keep_chunk0: bool) -> f64 {
        let w = self.world;
        // SAFETY: each part owns rows `r` of every column it writes.
        let rows = unsafe {
            let g = &raw mut (*w).grains;
            let d = &raw mut (*w).scratch_state.derived;
            let b = &raw mut (*w).scratch_state.buffers;
            Rows {
                x: rows_of(&raw mut (*g).x, &r),
                y: rows_of(&raw mut (*g).y, &r),
                vx: rows_of(&raw mut (*g).vx, &r),
                vy: rows_of(&raw mut (*g).vy, &r),
                omega: rows_of(&raw mut (*g).omega, &r),
                fx: rows_of(&raw mut (*g).fx, &r),
                fy: rows_of(&raw mut (*g).fy, &r),
                torque: rows_of(&raw mut (*g).torque, &r),
                pack: rows_of(&raw mut (*d).pack, &r),
                acc: [rows_of(&raw mut (*b).acc[0], &r), rows_of(&raw mut (*b).acc[1], &r)],
                reached: rows_ref(&raw const (*w).scratch_state.reached, &r),
                r: rows_ref(&raw const (*g).r, &r),
                inv_mass: rows_ref(&raw const (*g).inv_mass, &r),
                inv_inertia: rows_ref(&raw const (*g).inv_inertia, &r),
                ext_fx: rows_ref(&raw const (*g).ext_fx, &r),
                load_y: rows_ref(&raw const (*d).load_y, &r),
                x_build: rows_ref(&raw const (*g).x_build, &r),
                y_build: rows_ref(&raw const (*g).y_build, &r),
            }
        };
        // SAFETY: the dynamics are not written during a phase.
        let d = unsafe { &(*w).dynamics };
        let (dt, width) = (d.time_step.dt, d.width);
        let h = 0.5 * dt;
        match phase {
            OPEN => integrate_rows::<F, false, true, false>(rows, h, dt, width),
            CLOSE_OPEN if keep_chunk0 => integrate_rows::<F, true, true, true>(rows, h, dt, width),
            CLOSE_OPEN => integrate_rows::<F, true, true, false>(rows, h, dt, width),
            CLOSE => integrate_rows::<F, true, false, false>(rows, h, dt, width),
            _ => integrate_rows::<F, true, false, false>(rows, 0.0, dt, width),
        }
    }

    /// Forces of chunk `c` into its own buffers and slots; `done_below` gets the kernel's
    /// progress reports ([`crate::engine::force::kernel::simd_pairs_reporting`]). With
    /// `REPORT_CONTACTS` (the `FORCES` phase: a run's last evaluation, or a new world's
    /// first) the slots' normal forces and sliding flags are written too; the fused phases
    /// inside a run leave them to the last one.
    unsafe fn forces<const REPORT_CONTACTS: bool>(&self, c: usize, done_below: impl FnMut(usize)) {
        let w = self.world;
        // SAFETY: during the force phase nothing writes the list, the slot coefficients or
        // the radii; of the records and buffers of the rows from the chunk's first row on,
        // only rows the chunk's remaining slots do not reach are written (in the fused phase:
        // part 0's rows, below chunk 1's first row, and the rows a progress report of this
        // chunk integrates), and the kernel reaches them row by row; chunk `c` alone writes
        // its buffers and its slots.
        let (counts, slots) = unsafe {
            let st = &raw mut (*w).scratch_state;
            let chunks = (*st).chunks;
            let slots = chunks[c]..chunks[c + 1];
            let touched = (*st).chunk_rows[c]..self.n;
            if c == 0 {
                // SAFETY: chunk 0's buffer is this chunk's alone during the phase (part 1
                // reads it only after chunk 0), and its rows past the cut are not written.
                clear_chunk0_past_cut(&mut (*st).buffers.acc[0], &(*st).chunk0_past_cut);
            }
            let inp = KernelInput {
                row0: touched.start,
                pack: RowsRef::from_raw((*st).derived.pack.as_ptr().add(touched.start), touched.len()),
                r: rows_ref(&raw const (*w).grains.r, &touched),
                nl: &(*w).neighbors,
                slot: &(*st).slot,
                law: &(*w).dynamics.law,
                dt: (*w).dynamics.time_step.dt,
                width: (*w).dynamics.width,
            };
            let b = &raw mut (*st).buffers;
            let acc = RowsMut::from_raw((*b).acc[c].as_mut_ptr().add(touched.start), touched.len());
            let p = &raw mut (*w).pairs;
            let hist = if F::ON {
                (
                    rows_of(&raw mut (*p).s, &slots),
                    std::slice::from_raw_parts_mut((*p).sliding.as_mut_ptr().add(slots.start), slots.len()),
                    rows_of(&raw mut (*p).f_n, &slots),
                )
            } else {
                (&mut [][..], &mut [][..], &mut [][..])
            };
            let counts = if self.out_of_cache() {
                chunk_forces::<F, true, REPORT_CONTACTS>(&inp, slots.clone(), acc, hist, done_below)
            } else {
                chunk_forces::<F, false, REPORT_CONTACTS>(&inp, slots.clone(), acc, hist, done_below)
            };
            (counts, slots)
        };
        debug_assert!(slots.end <= unsafe { (*w).neighbors.len() });
        self.touching[c].store(counts.touching, Ordering::Relaxed);
        self.sliding[c].store(counts.sliding, Ordering::Relaxed);
    }
}

impl<F: Friction> World<F> {
    /// A world at step 0: sorted, listed, with the forces of the initial state evaluated.
    pub fn new(grains: Grains, dynamics: Dynamics) -> World<F> {
        let mut w =
            World::from_parts(grains, NeighborList::default(), PairStates::default(), dynamics, 0, Counters::default());
        w.rebuild(true);
        w.in_phases(0, true, None);
        w
    }

    /// A world restored from saved parts (a [`crate::engine::snapshot::WorldState`]): no
    /// rebuild, no force evaluation, so that the continuation is bit-identical.
    pub(super) fn from_parts(
        grains: Grains,
        neighbors: NeighborList,
        pairs: PairStates,
        dynamics: Dynamics,
        step: u64,
        counters: Counters,
    ) -> World<F> {
        World {
            grains,
            neighbors,
            pairs,
            table: PairTable::default(),
            dynamics,
            step,
            time_offset: 0.0,
            counters,
            last: KernelCounts::default(),
            scratch_state: StepScratch::default(),
            arena: Mutex::new(Bump::new()),
            scratch: Vec::new(),
            tag_scratch: Vec::new(),
            perm: Permutation::default(),
            _friction: PhantomData,
        }
    }

    fn with_table(mut self, table: PairTable, last: KernelCounts) -> World<F> {
        self.table = table;
        self.last = last;
        self
    }

    pub(super) fn with_time_offset(mut self, time_offset: f64) -> World<F> {
        self.time_offset = time_offset;
        self
    }

    /// Simulated time since step 0 (time units): `step * dt` while the time step has never
    /// changed, else the sum of each stretch's steps times its `dt`.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt() + self.time_offset
    }

    /// Simulated time less `step * dt` (0 unless the time step has changed).
    pub fn time_offset(&self) -> f64 {
        self.time_offset
    }

    /// Time step `dt`.
    pub fn dt(&self) -> f64 {
        self.dynamics.time_step.dt
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) {
        self.run(1);
    }

    /// Runs `n` velocity-Verlet steps on the threads of the current rayon pool (one or two;
    /// the result does not depend on it).
    pub fn run(&mut self, n: u64) {
        if n > 0 {
            self.in_phases(n, false, None);
        }
    }

    /// Runs `n` steps as [`World::run`] does, calling `before_step(s, loads)` before step
    /// `s = 1..=n` to change the vertical loads: the same bits as `n` times `before_step`
    /// then [`World::step`], without leaving the fused phases (a load ramp at the speed of
    /// a run).
    pub fn run_with_loads(&mut self, n: u64, before_step: &mut LoadsBeforeStep<F>) {
        if n > 0 {
            self.in_phases(n, false, Some(before_step));
        }
    }

    /// Bytes held by the per-step scratch: the kernels' grain records, the chunk
    /// accumulators, the weights and the slot constants.
    fn scratch_bytes(&self) -> usize {
        let st = &self.scratch_state;
        let d = &st.derived;
        d.pack.capacity() * size_of::<PackedGrain>()
            + d.load_y.capacity() * 8
            + st.buffers.acc.iter().map(|a| a.capacity() * size_of::<Accum>()).sum::<usize>()
            + (st.slot.gn.capacity() + st.slot.r_i.capacity() + st.slot.r_j.capacity()) * 8
            + (st.slot.offset_i.capacity() + st.slot.offset_j.capacity()) * 4
    }

    /// Evaluates the forces of the current state into `grains.fx, fy, torque` without
    /// moving anything (the dashpots see the current velocities), as a new world does.
    pub fn evaluate_forces(&mut self) {
        self.in_phases(0, true, None);
    }

    /// Re-derives the per-slot and per-grain columns if the list, law or gravity changed.
    fn refresh_derived(&mut self) {
        let n = self.grains.len();
        let slot_key = (self.neighbors.builds, self.neighbors.len(), self.dynamics.law);
        let grain_key = (self.counters.sorts, n, self.dynamics.gravity);
        let st = &mut self.scratch_state;
        if st.grains_for != Some(grain_key) {
            if st.derived.load_y.len() != n {
                st.derived = Derived::of(&self.grains, self.dynamics.gravity);
                st.buffers = ForceBuffers::zeroed(n);
            } else {
                st.derived.set_loads(&self.grains, self.dynamics.gravity);
            }
            st.grains_for = Some(grain_key);
        }
        if st.slots_for != Some(slot_key) {
            st.slot.derive(&self.dynamics.law, &self.grains, &self.neighbors);
            st.chunks = chunk_slots(self.neighbors.len());
            let nl = &self.neighbors;
            st.chunk_rows = std::array::from_fn(|c| nl.rows.get(st.chunks[c]).map_or(n, |&r| r as usize));
            chunks_reaching_rows(nl, &st.chunks, &self.grains.ext_fx, &mut st.reached);
            let cut = fused_cut(n, st.chunk_rows[1]);
            st.chunk0_past_cut.clear();
            st.chunk0_past_cut.extend((cut..n).filter(|&k| has_chunk(st.reached[k], 0)).map(|k| k as u32));
            st.slots_for = Some(slot_key);
        }
    }

    /// Runs `n` steps as phases on the crew, calling `before_step` (if any) before each as
    /// [`World::run_with_loads`]; with `n = 0` and `initial`, only evaluates the forces of the
    /// current state.
    fn in_phases(&mut self, n: u64, initial: bool, mut before_step: Option<&mut LoadsBeforeStep<F>>) {
        self.refresh_derived();
        let view = UnsafeCell::new(self.view());
        let view_ptr = SharedView(view.get());
        // SAFETY: the crew runs each part once, phases in sequence; the leader changes the
        // view only between phases.
        let work = move |phase: u8, part: usize| unsafe { (*view_ptr.get()).execute(phase, part) };
        let me = SelfPtr(self as *mut World<F>);
        let parallel = n.max(1) * self.grains.len() as u64 >= PARALLEL_MIN_PARTICLE_STEPS;
        with_crew(parallel, &work, move |crew| {
            // SAFETY: the leader is the only user of the world outside the phases.
            let w = unsafe { &mut *me.get() };
            let t_int = |w: &mut World<F>, t: Instant| w.counters.t_integrate += t.elapsed();
            if initial {
                w.scratch_state.derived.repack::<F>(&w.grains, 0.0);
                let t = Instant::now();
                crew.run_phase(FORCES, CHUNKS as u8, &work);
                crew.run_phase(REDUCE, ROW_PARTS as u8, &work);
                w.counters.t_force += t.elapsed();
            }
            let half_skin = 0.5 * w.dynamics.skin;
            // The share of force work in a fused phase's wall time, as last timed.
            let mut force_share = 1.0;
            if n > 0 {
                let t = Instant::now();
                crew.run_phase(OPEN, ROW_PARTS as u8, &work);
                t_int(w, t);
            }
            for s in 0..n {
                // A load of step `s + 1` acts from its closing half kick on, as between two
                // `step()` calls: the opening half kick before it used the last forces.
                if let Some(before) = before_step.as_mut() {
                    before(s + 1, &mut Loads(w));
                }
                // SAFETY: between phases.
                let v = unsafe { &*view_ptr.get() };
                let max_sq = v.max_sq.iter().map(|m| f64::from_bits(m.load(Ordering::Relaxed))).fold(0.0, f64::max);
                if max_sq > half_skin * half_skin {
                    let every = w.dynamics.sort_every_rebuilds;
                    let sort = every > 0 && w.counters.rebuilds_since_sort + 1 >= every;
                    let t = Instant::now();
                    w.scratch_state.derived.positions_into(&mut w.grains.x, &mut w.grains.y);
                    let st = &mut w.scratch_state;
                    clear_chunk0_past_cut(&mut st.buffers.acc[0], &st.chunk0_past_cut);
                    w.rebuild_begin(sort);
                    crew.run_phase(NEIGHBORS, SEARCH_PARTS as u8, &work);
                    w.rebuild_end();
                    w.counters.t_neighbor += t.elapsed();
                    w.refresh_derived();
                    // SAFETY: between phases, the helper holds no part.
                    unsafe { *view_ptr.get() = w.view() };
                }
                let t = Instant::now();
                if s + 1 < n {
                    // SAFETY: between phases, the helper holds no part.
                    unsafe { (*view_ptr.get()).fused += 1 };
                    crew.run_phase(FORCES_CLOSE_OPEN, CHUNKS as u8, &work);
                    let wall = t.elapsed();
                    // SAFETY: between phases.
                    let v = unsafe { &*view_ptr.get() };
                    if v.timed() {
                        let sum = |k: usize| v.fused_ns.iter().map(|p| p[k].load(Ordering::Relaxed)).sum::<u64>();
                        let (f, i) = (sum(0), sum(1));
                        force_share = if f + i > 0 { f as f64 / (f + i) as f64 } else { 1.0 };
                    }
                    let force = wall.mul_f64(force_share);
                    w.counters.t_force += force;
                    w.counters.t_integrate += wall.saturating_sub(force);
                } else {
                    crew.run_phase(FORCES, CHUNKS as u8, &work);
                    w.counters.t_force += t.elapsed();
                    let t = Instant::now();
                    crew.run_phase(CLOSE, ROW_PARTS as u8, &work);
                    t_int(w, t);
                }
                w.step += 1;
            }
            let v = unsafe { &*view_ptr.get() };
            let load = |a: &[AtomicU32; CHUNKS]| a.iter().map(|x| x.load(Ordering::Relaxed)).sum();
            w.last = KernelCounts { touching: load(&v.touching), sliding: load(&v.sliding) };
        });
    }

    fn view(&mut self) -> PhaseView<F> {
        PhaseView {
            world: self as *mut World<F>,
            n: self.grains.len(),
            max_sq: Default::default(),
            touching: Default::default(),
            sliding: Default::default(),
            fused: 0,
            chunk0_done: AtomicU64::new(0),
            fused_ns: Default::default(),
            part1_started: AtomicU64::new(0),
        }
    }

    /// Rebuilds the neighbour list, re-sorting the storage into Morton order first when
    /// `sort`; contact histories go through the pair table keyed by tags.
    pub fn rebuild(&mut self, sort: bool) {
        let t = Instant::now();
        self.rebuild_begin(sort);
        self.neighbors.search_all(&self.grains);
        self.rebuild_end();
        self.counters.t_neighbor += t.elapsed();
    }

    /// A rebuild up to the pair search: histories stashed, storage re-sorted when `sort`,
    /// rows binned.
    fn rebuild_begin(&mut self, sort: bool) {
        if F::ON && !self.neighbors.offsets.is_empty() {
            self.table.stash(&self.neighbors, &self.grains.tag, &self.pairs);
        }
        if sort {
            let r_max = self.grains.r.iter().cloned().fold(0.0, f64::max);
            let grid = CellGrid::covering(&self.grains, self.dynamics.width, 2.0 * r_max + self.dynamics.skin);
            let arena = self.arena.get_mut().unwrap_or_else(|e| e.into_inner());
            arena.reset();
            let keys = arena.alloc_slice_fill_copy(self.grains.len(), 0u64);
            grid.morton_keys(&self.grains, keys);
            self.perm.sort_by_morton(keys, &self.grains.tag);
            self.grains.permute(&self.perm, &mut self.scratch, &mut self.tag_scratch);
            // In a run the records of this step are packed already (the grains' force
            // columns are only written at its end): they move with their grains.
            let pack = &mut self.scratch_state.derived.pack;
            if pack.len() == self.grains.len() {
                let old = arena.alloc_slice_copy(pack);
                for (p, &o) in pack.iter_mut().zip(&self.perm.new_to_old) {
                    *p = old[o as usize];
                }
            }
            self.counters.sorts += 1;
            self.counters.rebuilds_since_sort = 0;
        } else {
            self.counters.rebuilds_since_sort += 1;
        }
        let arena = self.arena.get_mut().unwrap_or_else(|e| e.into_inner());
        self.neighbors.bin(&self.grains, self.dynamics.width, self.dynamics.skin, arena);
    }

    /// A rebuild after the pair search: the list joined, histories restored.
    fn rebuild_end(&mut self) {
        self.neighbors.assemble(&mut self.grains);
        if F::ON {
            self.table.restore(&self.neighbors, &self.grains.tag, &mut self.pairs);
        }
        self.counters.rebuilds += 1;
    }

    /// Largest overlap of the current state as a fraction of the smaller radius.
    pub fn max_overlap_fraction(&self) -> f64 {
        let r = &self.grains.r;
        self.contacts().iter().map(|c| c.force.delta / r[c.i].min(r[c.j])).fold(0.0, f64::max)
    }

    /// The touching pairs of the current state.
    pub fn contacts(&self) -> Vec<Contact> {
        contacts::<F>(&self.grains, &self.neighbors, &self.pairs, &self.dynamics.law, self.dynamics.width)
    }

    /// Kinetic energy, translation + rotation, of the mobile grains.
    pub fn kinetic_energy(&self) -> f64 {
        let g = &self.grains;
        let mut e = 0.0;
        for k in 0..g.len() {
            if g.inv_mass[k] > 0.0 {
                e += 0.5 * (g.vx[k] * g.vx[k] + g.vy[k] * g.vy[k]) / g.inv_mass[k];
                if F::ON {
                    e += 0.5 * g.omega[k] * g.omega[k] / g.inv_inertia[k];
                }
            }
        }
        e
    }

    /// Elastic energy of the contacts, `sum 1/2 kn delta^2 + 1/2 kt s^2`.
    pub fn elastic_energy(&self) -> f64 {
        let law = &self.dynamics.law;
        let mut e = 0.0;
        for c in self.contacts() {
            e += 0.5 * law.kn * c.force.delta * c.force.delta;
        }
        if F::ON {
            e += self.pairs.s.iter().map(|s| 0.5 * law.kt * s * s).sum::<f64>();
        }
        e
    }

    /// Total weight `sum m g` of the mobile grains (force units), summed in storage order.
    pub fn mobile_weight(&self) -> f64 {
        let g = &self.grains;
        (0..g.len()).filter(|&k| !g.is_fixed(k)).map(|k| self.dynamics.gravity / g.inv_mass[k]).sum()
    }

    /// Gravitational potential energy `sum m g y` of the mobile grains.
    pub fn potential_energy(&self) -> f64 {
        let g = &self.grains;
        (0..g.len()).filter(|&k| g.inv_mass[k] > 0.0).map(|k| self.dynamics.gravity * g.y[k] / g.inv_mass[k]).sum()
    }

    /// Force exerted on the fixed grains: `(f_x, -f_y)`, i.e. horizontal and downward.
    pub fn bottom_force_vector(&self) -> (f64, f64) {
        let g = &self.grains;
        (0..g.len()).filter(|&k| g.is_fixed(k)).fold((0.0, 0.0), |(x, y), k| (x + g.fx[k], y - g.fy[k]))
    }

    /// Vertical force exerted on the fixed grains, downward positive.
    pub fn bottom_force(&self) -> f64 {
        let g = &self.grains;
        -(0..g.len()).filter(|&k| g.is_fixed(k)).map(|k| g.fy[k]).sum::<f64>()
    }
}

/// The read-only view of the state: what the protocol, the measurements and the outputs see.
impl<F: Friction> World<F> {
    /// The grain columns (positions, velocities, radii, last forces, tags), read-only.
    pub fn grains(&self) -> &Grains {
        &self.grains
    }

    /// The constants of the dynamics (law, time step, width, gravity, skin, sort interval).
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }

    /// The chosen time step with its stability limit and the mode that set it.
    pub fn time_step(&self) -> &TimeStep {
        &self.dynamics.time_step
    }

    /// Periodic width `W`.
    pub fn width(&self) -> f64 {
        self.dynamics.width
    }

    /// Steps done since the layer was prepared.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Counters and stage times of the run.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Touching and sliding pairs seen by the last force evaluation.
    pub fn last_counts(&self) -> KernelCounts {
        self.last
    }

    /// Number of pairs in the neighbour list.
    pub fn listed_pairs(&self) -> usize {
        self.neighbors.len()
    }

    /// Storage rows `(i, j)`, `i < j`, of every pair in the neighbour list (the pairs within
    /// `r_i + r_j + skin` at the last build: every touching pair and the near ones).
    pub fn near_pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.neighbors.slot_rows().map(|(_, i, j)| (i, j))
    }

    /// The first grain (by tag) whose position, velocity, angular velocity or last force is
    /// NaN or infinite, if any: the sign of a blown-up run.
    pub fn first_non_finite(&self) -> Option<Tag> {
        let g = &self.grains;
        let bad = |k: usize| {
            ![g.x[k], g.y[k], g.vx[k], g.vy[k], g.omega[k], g.fx[k], g.fy[k], g.torque[k]].iter().all(|v| v.is_finite())
        };
        g.row_of.iter().position(|&row| bad(row as usize)).map(|t| t as Tag)
    }

    /// Pair keys (`pair_key` of the two tags) of the listed pairs that slid at the last force
    /// evaluation.
    pub fn sliding_pairs(&self) -> impl Iterator<Item = u64> + '_ {
        let tag = &self.grains.tag;
        self.neighbors
            .slot_rows()
            .filter(move |&(slot, _, _)| F::ON && self.pairs.sliding[slot] != 0)
            .map(move |(_, i, j)| pair_key(tag[i], tag[j]))
    }

    /// Heap bytes held, from the vectors' capacities.
    pub fn memory(&self) -> MemoryUse {
        MemoryUse {
            grains: self.grains.memory_bytes(),
            neighbors: self.neighbors.memory_bytes(),
            pairs: self.pairs.memory_bytes(),
            scratch: self.scratch_bytes(),
        }
    }

    /// The tangential history `(pair_key(tag_i, tag_j), s, sliding)` of every listed pair
    /// that carries one (`s != 0` or sliding), keyed by the permanent tags, sorted by key.
    pub fn histories(&self) -> Vec<(u64, f64, bool)> {
        if !F::ON {
            return Vec::new();
        }
        let tag = &self.grains.tag;
        let mut out: Vec<(u64, f64, bool)> = self
            .neighbors
            .slot_rows()
            .filter(|&(slot, _, _)| self.pairs.s[slot] != 0.0 || self.pairs.sliding[slot] != 0)
            .map(|(slot, i, j)| (pair_key(tag[i], tag[j]), self.pairs.s[slot], self.pairs.sliding[slot] != 0))
            .collect();
        out.sort_by_key(|h| h.0);
        out
    }
}

/// The callback of [`World::run_with_loads`]: `(s, loads)` before step `s` of the run.
pub type LoadsBeforeStep<'a, F> = dyn FnMut(u64, &mut Loads<F>) + Send + 'a;

/// What [`World::run_with_loads`] lets its callback change between the steps of a run: the
/// vertical loads, nothing else.
pub struct Loads<'a, F: Friction>(&'a mut World<F>);

impl<F: Friction> Loads<'_, F> {
    /// [`World::set_vertical_load`].
    pub fn set_vertical_load(&mut self, tag: Tag, f: f64) {
        self.0.set_vertical_load(tag, f);
    }
}

/// The mutators the protocol needs; everything else about the state is the step's business.
impl<F: Friction> World<F> {
    /// Sets the external force `(fx, fy)` on grain `tag` (an overload; a downward load has
    /// `fy < 0`). It acts from the next step's closing half kick on: the opening one uses the
    /// forces of the last evaluation, which are not changed ([`World::evaluate_forces`]
    /// re-evaluates them).
    pub fn set_external_force(&mut self, tag: Tag, fx: f64, fy: f64) {
        let row = self.grains.row_of[tag as usize] as usize;
        self.grains.ext_fx[row] = fx;
        self.grains.ext_fy[row] = fy;
        self.scratch_state.external_force_changed(&self.grains, row, self.dynamics.gravity);
    }

    /// Sets the downward vertical load `f` on grain `tag` (`fy = -f`), its horizontal external
    /// force unchanged.
    pub fn set_vertical_load(&mut self, tag: Tag, f: f64) {
        let (fx, _) = self.external_force(tag);
        self.set_external_force(tag, fx, -f);
    }

    /// Total downward external load `-sum fy_ext` on all grains (summed in storage order).
    pub fn vertical_load(&self) -> f64 {
        -self.grains.ext_fy.iter().sum::<f64>()
    }

    /// The external force `(fx, fy)` on grain `tag`.
    pub fn external_force(&self, tag: Tag) -> (f64, f64) {
        let row = self.grains.row_of[tag as usize] as usize;
        (self.grains.ext_fx[row], self.grains.ext_fy[row])
    }

    /// Sets the velocity `(vx, vy)` and angular velocity `omega` of the mobile grain `tag`.
    pub fn set_velocity(&mut self, tag: Tag, vx: f64, vy: f64, omega: f64) {
        let row = self.grains.row_of[tag as usize] as usize;
        if !self.grains.is_fixed(row) {
            (self.grains.vx[row], self.grains.vy[row], self.grains.omega[row]) = (vx, vy, omega);
        }
    }

    /// Zeroes every velocity and angular velocity (forces are not re-evaluated).
    pub fn stop_motion(&mut self) {
        self.grains.vx.fill(0.0);
        self.grains.vy.fill(0.0);
        self.grains.omega.fill(0.0);
    }

    /// Replaces the time step (a run at another `dt` from the same state); the simulated
    /// time [`World::time`] goes on from where it is.
    pub fn set_time_step(&mut self, time_step: TimeStep) {
        let (old, new) = (self.dynamics.time_step.dt, time_step.dt);
        if old.to_bits() != new.to_bits() {
            self.time_offset += self.step as f64 * (old - new);
        }
        self.dynamics.time_step = time_step;
    }

    /// A static displacement: grain `tag` moves by `(du[tag][0], du[tag][1])` and turns by
    /// `du[tag][2]` (indexed by tag; fixed grains must have zeros). Every touching pair's
    /// tangential history grows by its contact point's slip
    /// `a_t = t . (u_i - u_j) - (r_i theta_i + r_j theta_j)`, exactly what `s += v_t dt`
    /// accumulates along a path with that end point. When a grain has moved more than
    /// `skin/2` since the last neighbour build, the list is rebuilt (histories carried by
    /// tag), so the list stays valid. Returns the largest translation `|(u_x, u_y)|`.
    pub fn displace(&mut self, du: &[[f64; 3]]) -> f64 {
        let width = self.dynamics.width;
        let g = &self.grains;
        let by_row = |row: usize| du[g.tag[row] as usize];
        if F::ON {
            for (slot, i, j) in self.neighbors.slot_rows() {
                let (dx, dy) = (wrap_delta(g.x[i] - g.x[j], width), g.y[i] - g.y[j]);
                let d = dx.hypot(dy);
                if d < g.r[i] + g.r[j] {
                    let (tx, ty) = (-dy / d, dx / d);
                    let (a, b) = (by_row(i), by_row(j));
                    self.pairs.s[slot] += tx * (a[0] - b[0]) + ty * (a[1] - b[1]) - (g.r[i] * a[2] + g.r[j] * b[2]);
                }
            }
        }
        let g = &mut self.grains;
        let mut largest = 0.0f64;
        let mut max_sq = 0.0f64;
        for k in 0..g.len() {
            let d = du[g.tag[k] as usize];
            g.x[k] = (g.x[k] + d[0]).rem_euclid(width);
            g.y[k] += d[1];
            largest = largest.max(d[0].hypot(d[1]));
            let (bx, by) = (wrap_delta(g.x[k] - g.x_build[k], width), g.y[k] - g.y_build[k]);
            max_sq = max_sq.max(bx * bx + by * by);
        }
        let half_skin = 0.5 * self.dynamics.skin;
        if max_sq > half_skin * half_skin {
            self.rebuild(false);
        }
        largest
    }
}

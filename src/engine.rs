//! `World::run`: a short, linear list of phases per step (close the previous step and open
//! this one: sum forces, half kick, half kick, drift -> maybe rebuild -> forces), each timed,
//! run in fixed parts by one or two threads ([`crate::team`]). Generic over [`Friction`], so
//! a frictionless scene compiles without history, pair table or rotation.

use crate::contact::{Contact, ContactLaw, Friction, PairStates, PairTable, contacts};
use crate::force::{CHUNKS, ForceBuffers, chunk_forces, chunk_slots};
use crate::grains::{Grains, Permutation};
use crate::integrate::{Derived, Rows, integrate_rows};
use crate::kernel::{KernelCounts, KernelInput, SlotConstants};
use crate::neighbors::{CellGrid, NeighborList, SEARCH_PARTS};
use crate::team::with_crew;
use bumpalo::Bump;
use std::cell::UnsafeCell;
use std::marker::PhantomData;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Constants of the dynamics of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dynamics {
    pub law: ContactLaw,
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
    /// The dynamics of a scene with the chosen time step.
    pub fn new(scene: &crate::scene::Scene, dt: f64) -> Dynamics {
        Dynamics {
            law: ContactLaw::new(scene, dt),
            width: scene.width(),
            gravity: scene.gravity.g,
            skin: scene.numerics.skin,
            sort_every_rebuilds: scene.numerics.sort_every_rebuilds,
        }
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
    /// Time in force evaluation.
    pub t_force: Duration,
    /// Time in neighbour builds and re-sorts.
    pub t_neighbor: Duration,
    /// Time in integration.
    pub t_integrate: Duration,
}

/// The whole dynamic state of a run.
#[derive(Debug)]
pub struct World<F: Friction> {
    pub grains: Grains,
    pub neighbors: NeighborList,
    pub pairs: PairStates,
    /// Histories across rebuilds; stays empty in a frictionless scene.
    pub table: PairTable,
    pub dyn_: Dynamics,
    /// Steps done.
    pub step: u64,
    pub counters: Counters,
    /// What the last force evaluation saw.
    pub last: KernelCounts,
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
    /// The list build and law the slot constants were derived for.
    slots_for: Option<(u64, usize, ContactLaw)>,
    /// The re-sort count, grain count and gravity the weights were derived for.
    grains_for: Option<(u64, usize, f64)>,
}

impl<F: Friction> Clone for World<F> {
    /// A copy of the state; scratch starts empty and is re-derived, which changes no result.
    fn clone(&self) -> Self {
        World::from_parts(
            self.grains.clone(),
            self.neighbors.clone(),
            self.pairs.clone(),
            self.dyn_,
            self.step,
            self.counters,
        )
        .with_table(self.table.clone(), self.last)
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

/// Parts of the integration phases: halves of the rows.
const ROW_PARTS: usize = 2;

/// Smallest run (grains x steps, a force evaluation counting as one step) worth a second
/// thread: below it the hand-over (a `rayon::join` per call) costs more than the second
/// core gains (a paper-100 step takes about 3 µs).
const PARALLEL_MIN_PARTICLE_STEPS: u64 = 5_000;

/// Raw pointers to what the phases read and write, made by the leader between phases
/// (after every rebuild, which may move the columns). Parts of one phase touch disjoint
/// rows (integration) or own their buffers and slots (forces); a phase starts only when the
/// previous one is finished ([`crate::team::Crew`]), which makes the sharing sound.
struct PhaseView<F: Friction> {
    world: *mut World<F>,
    n: usize,
    h: f64,
    dt: f64,
    width: f64,
    max_sq: [AtomicU64; ROW_PARTS],
    touching: [AtomicU32; CHUNKS],
    sliding: [AtomicU32; CHUNKS],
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
    fn rows(&self, part: usize) -> std::ops::Range<usize> {
        (self.n * part / ROW_PARTS)..(self.n * (part + 1) / ROW_PARTS)
    }

    /// Runs part `part` of phase `phase`.
    ///
    /// # Safety
    /// Called only through the crew protocol: one call per part, phases in sequence.
    unsafe fn execute(&self, phase: u8, part: usize) {
        let w = self.world;
        if phase == FORCES {
            return unsafe { self.forces(part) };
        }
        if phase == NEIGHBORS {
            // SAFETY: nothing writes the grains or the binning during the search; part `p`
            // alone writes its output.
            return unsafe {
                let nl = &raw mut (*w).neighbors;
                (*nl).bins.search(&(*w).grains, part, &mut (*nl).parts[part]);
            };
        }
        let r = self.rows(part);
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
                r: rows_of(&raw mut (*g).r, &r),
                inv_mass: rows_of(&raw mut (*g).inv_mass, &r),
                inv_inertia: rows_of(&raw mut (*g).inv_inertia, &r),
                ext_fx: rows_of(&raw mut (*g).ext_fx, &r),
                ext_fy: rows_of(&raw mut (*g).ext_fy, &r),
                weight: rows_of(&raw mut (*d).weight, &r),
                x_build: rows_of(&raw mut (*g).x_build, &r),
                y_build: rows_of(&raw mut (*g).y_build, &r),
            }
        };
        let (h, dt, width) = (self.h, self.dt, self.width);
        let max_sq = match phase {
            OPEN => integrate_rows::<F, false, true>(rows, h, dt, width),
            CLOSE_OPEN => integrate_rows::<F, true, true>(rows, h, dt, width),
            CLOSE => integrate_rows::<F, true, false>(rows, h, dt, width),
            _ => integrate_rows::<F, true, false>(rows, 0.0, dt, width),
        };
        self.max_sq[part].store(max_sq.to_bits(), Ordering::Relaxed);
    }

    /// Forces of chunk `c` into its own buffers and slots.
    unsafe fn forces(&self, c: usize) {
        let w = self.world;
        // SAFETY: during the force phase nothing writes the grains, the derived columns, the
        // list or the slot coefficients; chunk `c` alone writes its buffers and its slots.
        let (counts, slots) = unsafe {
            let st = &raw mut (*w).scratch_state;
            let chunks = (*st).chunks;
            let slots = chunks[c]..chunks[c + 1];
            let inp = KernelInput {
                pack: &(*st).derived.pack,
                r: &(*w).grains.r,
                nl: &(*w).neighbors,
                slot: &(*st).slot,
                law: &(*w).dyn_.law,
                width: self.width,
            };
            let all = 0..self.n;
            let b = &raw mut (*st).buffers;
            let acc = rows_of(&raw mut (*b).acc[c], &all);
            let p = &raw mut (*w).pairs;
            let hist = if F::ON {
                (
                    rows_of(&raw mut (*p).s, &slots),
                    std::slice::from_raw_parts_mut((*p).sliding.as_mut_ptr().add(slots.start), slots.len()),
                    rows_of(&raw mut (*p).fn_, &slots),
                )
            } else {
                (&mut [][..], &mut [][..], &mut [][..])
            };
            (chunk_forces::<F>(&inp, slots.clone(), acc, hist), slots)
        };
        debug_assert!(slots.end <= unsafe { (*w).neighbors.len() });
        self.touching[c].store(counts.touching, Ordering::Relaxed);
        self.sliding[c].store(counts.sliding, Ordering::Relaxed);
    }
}

impl<F: Friction> World<F> {
    /// A world at step 0: sorted, listed, with the forces of the initial state evaluated.
    pub fn new(grains: Grains, dyn_: Dynamics) -> World<F> {
        let mut w =
            World::from_parts(grains, NeighborList::default(), PairStates::default(), dyn_, 0, Counters::default());
        w.rebuild(true);
        w.in_phases(0, true);
        w
    }

    /// A world restored from saved parts (checkpoint): no rebuild, no force evaluation,
    /// so that the continuation is bit-identical.
    pub fn from_parts(
        grains: Grains,
        neighbors: NeighborList,
        pairs: PairStates,
        dyn_: Dynamics,
        step: u64,
        counters: Counters,
    ) -> World<F> {
        World {
            grains,
            neighbors,
            pairs,
            table: PairTable::default(),
            dyn_,
            step,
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

    /// Time step.
    pub fn dt(&self) -> f64 {
        self.dyn_.law.dt
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) {
        self.run(1);
    }

    /// Runs `n` velocity-Verlet steps on the threads of the current rayon pool (one or two;
    /// the result does not depend on it).
    pub fn run(&mut self, n: u64) {
        if n > 0 {
            self.in_phases(n, false);
        }
    }

    /// Bytes held by the per-step scratch: the kernels' grain records, the chunk
    /// accumulators, the weights and the slot constants.
    pub fn scratch_bytes(&self) -> usize {
        let st = &self.scratch_state;
        let d = &st.derived;
        d.pack.capacity() * size_of::<crate::contact::PackedGrain>()
            + d.weight.capacity() * 8
            + st.buffers.acc.iter().map(|a| a.capacity() * size_of::<crate::force::Accum>()).sum::<usize>()
            + (st.slot.gn.capacity() + st.slot.rs.capacity()) * 8
    }

    /// Evaluates the forces of the current state into `grains.fx, fy, torque` without
    /// moving anything (the dashpots see the current velocities), as a new world does.
    pub fn evaluate_forces(&mut self) {
        self.in_phases(0, true);
    }

    /// Re-derives the per-slot and per-grain columns if the list, law or gravity changed.
    fn refresh_derived(&mut self) {
        let n = self.grains.len();
        let slot_key = (self.neighbors.builds, self.neighbors.len(), self.dyn_.law);
        let grain_key = (self.counters.sorts, n, self.dyn_.gravity);
        let st = &mut self.scratch_state;
        if st.grains_for != Some(grain_key) {
            if st.derived.weight.len() != n {
                st.derived = Derived::of(&self.grains, self.dyn_.gravity);
                st.buffers = ForceBuffers::zeroed(n);
            } else {
                st.derived.set_weights(&self.grains, self.dyn_.gravity);
            }
            st.grains_for = Some(grain_key);
        }
        if st.slots_for != Some(slot_key) {
            st.slot.derive(&self.dyn_.law, &self.grains, &self.neighbors);
            st.chunks = chunk_slots(self.neighbors.len());
            st.slots_for = Some(slot_key);
        }
    }

    /// Runs `n` steps as phases on the crew; with `n = 0` and `initial`, only evaluates the
    /// forces of the current state.
    fn in_phases(&mut self, n: u64, initial: bool) {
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
            let half_skin = 0.5 * w.dyn_.skin;
            for s in 0..n {
                let t = Instant::now();
                crew.run_phase(if s == 0 { OPEN } else { CLOSE_OPEN }, ROW_PARTS as u8, &work);
                t_int(w, t);
                // SAFETY: between phases.
                let v = unsafe { &*view_ptr.get() };
                let max_sq = v.max_sq.iter().map(|m| f64::from_bits(m.load(Ordering::Relaxed))).fold(0.0, f64::max);
                if max_sq > half_skin * half_skin {
                    let every = w.dyn_.sort_every_rebuilds;
                    let sort = every > 0 && w.counters.rebuilds_since_sort + 1 >= every;
                    let t = Instant::now();
                    w.rebuild_begin(sort);
                    crew.run_phase(NEIGHBORS, SEARCH_PARTS as u8, &work);
                    w.rebuild_end();
                    w.counters.t_neighbor += t.elapsed();
                    w.refresh_derived();
                    if sort {
                        w.scratch_state.derived.repack::<F>(&w.grains, 0.5 * w.dyn_.law.dt);
                    }
                    // SAFETY: between phases, the helper holds no part.
                    unsafe { *view_ptr.get() = w.view() };
                }
                let t = Instant::now();
                crew.run_phase(FORCES, CHUNKS as u8, &work);
                w.counters.t_force += t.elapsed();
                w.step += 1;
            }
            if n > 0 {
                let t = Instant::now();
                crew.run_phase(CLOSE, ROW_PARTS as u8, &work);
                t_int(w, t);
            }
            let v = unsafe { &*view_ptr.get() };
            let load = |a: &[AtomicU32; CHUNKS]| a.iter().map(|x| x.load(Ordering::Relaxed)).sum();
            w.last = KernelCounts { touching: load(&v.touching), sliding: load(&v.sliding) };
        });
    }

    fn view(&mut self) -> PhaseView<F> {
        let d = self.dyn_;
        PhaseView {
            world: self as *mut World<F>,
            n: self.grains.len(),
            h: 0.5 * d.law.dt,
            dt: d.law.dt,
            width: d.width,
            max_sq: Default::default(),
            touching: Default::default(),
            sliding: Default::default(),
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
            let grid = CellGrid::covering(&self.grains, self.dyn_.width, 2.0 * r_max + self.dyn_.skin);
            let arena = self.arena.get_mut().unwrap_or_else(|e| e.into_inner());
            arena.reset();
            let keys = arena.alloc_slice_fill_copy(self.grains.len(), 0u64);
            grid.morton_keys(&self.grains, keys);
            self.perm.sort_by_morton(keys, &self.grains.tag);
            self.grains.permute(&self.perm, &mut self.scratch, &mut self.tag_scratch);
            self.counters.sorts += 1;
            self.counters.rebuilds_since_sort = 0;
        } else {
            self.counters.rebuilds_since_sort += 1;
        }
        let arena = self.arena.get_mut().unwrap_or_else(|e| e.into_inner());
        self.neighbors.bin(&self.grains, self.dyn_.width, self.dyn_.skin, arena);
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
        contacts::<F>(&self.grains, &self.neighbors, &self.pairs, &self.dyn_.law, self.dyn_.width)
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
        let law = &self.dyn_.law;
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
        (0..g.len()).filter(|&k| !g.is_fixed(k)).map(|k| self.dyn_.gravity / g.inv_mass[k]).sum()
    }

    /// Gravitational potential energy `sum m g y` of the mobile grains.
    pub fn potential_energy(&self) -> f64 {
        let g = &self.grains;
        (0..g.len()).filter(|&k| g.inv_mass[k] > 0.0).map(|k| self.dyn_.gravity * g.y[k] / g.inv_mass[k]).sum()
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

/// A world of either friction kind, as read from a checkpoint or chosen from a scene.
#[derive(Clone, Debug)]
pub enum AnyWorld {
    Frictional(World<crate::contact::Frictional>),
    Frictionless(World<crate::contact::Frictionless>),
}

/// Runs `$body` with `$w` bound to the concrete world inside an [`AnyWorld`] (monomorphised
/// per friction kind, no runtime flag in the hot loop).
#[macro_export]
macro_rules! with_world {
    ($any:expr, $w:ident => $body:expr) => {
        match $any {
            $crate::engine::AnyWorld::Frictional($w) => $body,
            $crate::engine::AnyWorld::Frictionless($w) => $body,
        }
    };
}

impl AnyWorld {
    /// A world at step 0 for `grains`: frictional when `mu > 0`, frictionless otherwise.
    pub fn new(grains: Grains, dyn_: Dynamics) -> AnyWorld {
        if dyn_.law.mu > 0.0 {
            AnyWorld::Frictional(World::new(grains, dyn_))
        } else {
            AnyWorld::Frictionless(World::new(grains, dyn_))
        }
    }

    /// Which parts of the physics are active.
    pub fn physics(&self) -> &'static str {
        match self {
            AnyWorld::Frictional(_) => crate::contact::Frictional::NAME,
            AnyWorld::Frictionless(_) => crate::contact::Frictionless::NAME,
        }
    }
}

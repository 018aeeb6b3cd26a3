//! `World::step`: a short, linear list of stages (half kick and drift -> maybe rebuild ->
//! forces -> half kick), each timed. Generic over [`Friction`], so a frictionless scene
//! compiles without history, pair table or rotation.

use crate::contact::{Contact, ContactLaw, Friction, PairStates, PairTable, contacts};
use crate::force::{ForceBuffers, KernelReport};
use crate::grains::{Grains, Permutation};
use crate::integrate::{drift, kick};
use crate::neighbors::{CellGrid, NeighborList};
use bumpalo::Bump;
use std::marker::PhantomData;
use std::sync::Mutex;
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
    pub last: KernelReport,
    buffers: ForceBuffers,
    /// Per-rebuild scratch; in a Mutex only so that a World can be shared read-only across
    /// threads (rebuilds reach it through `get_mut`, never locking).
    arena: Mutex<Bump>,
    scratch: Vec<f64>,
    tag_scratch: Vec<u32>,
    perm: Permutation,
    _friction: PhantomData<F>,
}

impl<F: Friction> Clone for World<F> {
    /// A copy of the state; scratch (arena, buffers) starts empty, which changes no result.
    fn clone(&self) -> Self {
        World {
            grains: self.grains.clone(),
            neighbors: self.neighbors.clone(),
            pairs: self.pairs.clone(),
            table: self.table.clone(),
            dyn_: self.dyn_,
            step: self.step,
            counters: self.counters,
            last: self.last,
            buffers: ForceBuffers::default(),
            arena: Mutex::new(Bump::new()),
            scratch: Vec::new(),
            tag_scratch: Vec::new(),
            perm: Permutation::default(),
            _friction: PhantomData,
        }
    }
}

impl<F: Friction> World<F> {
    /// A world at step 0: sorted, listed, with the forces of the initial state evaluated.
    pub fn new(grains: Grains, dyn_: Dynamics) -> World<F> {
        let mut w = World {
            grains,
            neighbors: NeighborList::default(),
            pairs: PairStates::default(),
            table: PairTable::default(),
            dyn_,
            step: 0,
            counters: Counters::default(),
            last: KernelReport::default(),
            buffers: ForceBuffers::default(),
            arena: Mutex::new(Bump::new()),
            scratch: Vec::new(),
            tag_scratch: Vec::new(),
            perm: Permutation::default(),
            _friction: PhantomData,
        };
        w.rebuild(true);
        w.compute_forces();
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
            last: KernelReport::default(),
            buffers: ForceBuffers::default(),
            arena: Mutex::new(Bump::new()),
            scratch: Vec::new(),
            tag_scratch: Vec::new(),
            perm: Permutation::default(),
            _friction: PhantomData,
        }
    }

    /// Time step.
    pub fn dt(&self) -> f64 {
        self.dyn_.law.dt
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) {
        let dt = self.dt();
        let t0 = Instant::now();
        kick::<F>(&mut self.grains, 0.5 * dt);
        let max_sq = drift(&mut self.grains, dt, self.dyn_.width);
        let t1 = Instant::now();
        self.counters.t_integrate += t1 - t0;
        let half_skin = 0.5 * self.dyn_.skin;
        if max_sq > half_skin * half_skin {
            let every = self.dyn_.sort_every_rebuilds;
            let sort = every > 0 && self.counters.rebuilds_since_sort + 1 >= every;
            self.rebuild(sort);
        }
        self.compute_forces();
        let t2 = Instant::now();
        kick::<F>(&mut self.grains, 0.5 * dt);
        self.counters.t_integrate += t2.elapsed();
        self.step += 1;
    }

    /// Runs `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    fn compute_forces(&mut self) {
        let t = Instant::now();
        let d = self.dyn_;
        self.last =
            self.buffers.compute::<F>(&mut self.grains, &self.neighbors, &mut self.pairs, &d.law, d.width, d.gravity);
        self.counters.t_force += t.elapsed();
    }

    /// Rebuilds the neighbour list, re-sorting the storage into Morton order first when
    /// `sort`; contact histories go through the pair table keyed by tags.
    pub fn rebuild(&mut self, sort: bool) {
        let t = Instant::now();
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
        self.neighbors.build(
            &mut self.grains,
            self.dyn_.width,
            self.dyn_.skin,
            self.arena.get_mut().unwrap_or_else(|e| e.into_inner()),
        );
        if F::ON {
            self.table.restore(&self.neighbors, &self.grains.tag, &mut self.pairs);
        }
        self.counters.rebuilds += 1;
        self.counters.t_neighbor += t.elapsed();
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

//! The complete state of a world as plain data, for checkpoints: everything a continuation
//! needs to be bit-identical to not stopping (grain columns in storage order, the neighbour
//! list, the per-slot pair states, the step and rebuild counters). The file format is
//! `crate::io::checkpoint`'s; this module only copies the state out and checks it back in.

use crate::engine::contact::friction::Friction;
use crate::engine::contact::history::PairStates;
use crate::engine::grains::Grains;
use crate::engine::neighbors::NeighborList;
use crate::engine::world::{Counters, Dynamics, World};
use std::time::Duration;

/// A world's state as plain columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorldState {
    /// Steps done.
    pub step: u64,
    /// Simulated time less `step * dt` ([`World::time_offset`]).
    pub time_offset: f64,
    /// Neighbour rebuilds done.
    pub rebuilds: u64,
    /// Morton re-sorts done.
    pub sorts: u64,
    /// Rebuilds since the last re-sort.
    pub rebuilds_since_sort: u64,
    /// Builds counted by the neighbour list.
    pub builds: u64,
    /// The 15 per-grain f64 columns in [`Grains::f64_columns_mut`] order, storage order.
    pub columns: Vec<Vec<f64>>,
    /// Tag of each storage row.
    pub tag: Vec<u32>,
    /// CSR row starts of the half neighbour list (`n + 1`).
    pub offsets: Vec<u32>,
    /// Partner row of each listed pair.
    pub partner: Vec<u32>,
    /// Tangential displacement of each listed pair (empty without friction).
    pub s: Vec<f64>,
    /// Sliding flag of each listed pair (empty without friction).
    pub sliding: Vec<u8>,
    /// Normal force of each listed pair at the last force evaluation.
    pub f_n: Vec<f64>,
}

/// Why a state cannot be a world.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct BadState(pub &'static str);

impl<F: Friction> World<F> {
    /// A copy of the whole state.
    pub fn to_state(&self) -> WorldState {
        let mut g = self.grains.clone();
        WorldState {
            step: self.step,
            time_offset: self.time_offset,
            rebuilds: self.counters.rebuilds,
            sorts: self.counters.sorts,
            rebuilds_since_sort: self.counters.rebuilds_since_sort as u64,
            builds: self.neighbors.builds,
            columns: g.f64_columns_mut().into_iter().map(|c| c.clone()).collect(),
            tag: g.tag.clone(),
            offsets: self.neighbors.offsets.clone(),
            partner: self.neighbors.partner.clone(),
            s: self.pairs.s.clone(),
            sliding: self.pairs.sliding.clone(),
            f_n: self.pairs.f_n.clone(),
        }
    }

    /// The world of a saved state under `dynamics`, without rebuild or force evaluation, so
    /// that the continuation is bit-identical. Refuses a state whose columns, tags, list or
    /// pair states do not fit together.
    pub fn from_state(st: WorldState, dynamics: Dynamics) -> Result<World<F>, BadState> {
        let n = st.tag.len();
        let mut g = Grains::default();
        if st.columns.len() != g.f64_columns_mut().len() || st.columns.iter().any(|c| c.len() != n) {
            return Err(BadState("grain columns of unequal length"));
        }
        for (col, saved) in g.f64_columns_mut().into_iter().zip(st.columns) {
            *col = saved;
        }
        g.tag = st.tag;
        g.row_of = vec![u32::MAX; n];
        for (row, &t) in g.tag.iter().enumerate() {
            match g.row_of.get_mut(t as usize) {
                Some(slot) if *slot == u32::MAX => *slot = row as u32,
                _ => return Err(BadState("tags are not a permutation of 0..n")),
            }
        }
        let listed = st.partner.len();
        // A half list in CSR form: offsets from 0 to the pair count, never decreasing, and
        // the partners of row i above i and below n.
        let rows_ok = st.offsets.windows(2).enumerate().all(|(i, w)| {
            w[0] <= w[1]
                && st.partner.get(w[0] as usize..w[1] as usize).is_some_and(|p| p.iter().all(|&j| j as usize > i))
        });
        if st.offsets.len() != n + 1
            || st.offsets.first() != Some(&0)
            || st.offsets.last().map(|&o| o as usize) != Some(listed)
            || st.partner.iter().any(|&j| j as usize >= n)
            || !rows_ok
        {
            return Err(BadState("neighbour list does not fit the grains"));
        }
        if F::ON && (st.s.len() != listed || st.sliding.len() != listed) {
            return Err(BadState("pair states do not fit the neighbour list"));
        }
        let neighbors = NeighborList::from_csr(st.offsets, st.partner, st.builds);
        let counters = Counters {
            rebuilds: st.rebuilds,
            sorts: st.sorts,
            rebuilds_since_sort: st.rebuilds_since_sort as u32,
            t_force: Duration::ZERO,
            t_neighbor: Duration::ZERO,
            t_integrate: Duration::ZERO,
        };
        let pairs = PairStates { s: st.s, sliding: st.sliding, f_n: st.f_n };
        Ok(World::from_parts(g, neighbors, pairs, dynamics, st.step, counters).with_time_offset(st.time_offset))
    }
}

//! Contact histories: the per-slot pair state parallel to the neighbour list (what the hot
//! loop reads and writes), and the hashed pair table keyed by the two permanent tags that
//! carries it across neighbour rebuilds and Morton re-sorts. Knows nothing of the law.

use crate::engine::grains::Tag;
use crate::engine::neighbors::NeighborList;
use rustc_hash::FxHashMap;

/// State parallel to the neighbour-list slots: the tangential displacement `s`, whether the
/// contact slid, and the normal force the kernel used at the last force evaluation (so that
/// reports satisfy `|f_t| <= mu f_n` exactly as the dynamics did). The flags and normal forces
/// are those of a run's last evaluation: the evaluations inside a run write `s` only (no one
/// reads the others before the run ends). Empty in a frictionless scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairStates {
    /// Tangential elastic displacement `s` of each slot, along `t` (length units).
    pub s: Vec<f64>,
    /// 1 where the slot's contact slid (at the Coulomb limit), 0 otherwise.
    pub sliding: Vec<u8>,
    /// Normal force `f_n` of each slot at the last force evaluation (compression positive, force units).
    pub f_n: Vec<f64>,
}

impl PairStates {
    /// Heap bytes held by the per-slot states (from their capacities).
    pub fn memory_bytes(&self) -> usize {
        (self.s.capacity() + self.f_n.capacity()) * size_of::<f64>() + self.sliding.capacity()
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
        st.f_n.clear();
        for (_, i, j) in nl.slot_rows() {
            let (s, sl) = self.map.get(&pair_key(tags[i], tags[j])).copied().unwrap_or((0.0, 0));
            st.s.push(s);
            st.sliding.push(sl);
        }
        // Rebuilds happen between two force evaluations, which rewrite every touching slot.
        st.f_n.resize(st.s.len(), 0.0);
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

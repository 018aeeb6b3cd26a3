//! Force evaluation over the half neighbour list: the scalar reference kernel, run on a fixed
//! split of the rows into [`CHUNKS`] parts, each accumulating into its own buffer; the
//! buffers are summed in a fixed order. The split depends on the list only, never on the
//! thread count, so 1 and 2 threads give bit-identical forces.
//!
//! Total force on a mobile grain: contacts + gravity `(0, -m g)` + external load.
//! Fixed grains keep the contact forces only: their sum is the force on the bottom.

use crate::contact::{ContactLaw, Friction, PairKinematics, PairStates};
use crate::grains::Grains;
use crate::neighbors::NeighborList;

/// Fixed number of row chunks (and force buffers), independent of the thread count.
pub const CHUNKS: usize = 2;

/// What one force evaluation saw.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KernelReport {
    /// Contacts at the Coulomb limit.
    pub sliding: u32,
    /// Touching pairs.
    pub touching: u32,
    /// Largest `delta / min(r_i, r_j)`.
    pub max_overlap_fraction: f64,
}

impl KernelReport {
    fn merge(self, o: KernelReport) -> KernelReport {
        KernelReport {
            sliding: self.sliding + o.sliding,
            touching: self.touching + o.touching,
            max_overlap_fraction: self.max_overlap_fraction.max(o.max_overlap_fraction),
        }
    }
}

/// Per-chunk accumulators of force and torque.
#[derive(Clone, Debug, Default)]
pub struct ForceBuffers {
    fx: [Vec<f64>; CHUNKS],
    fy: [Vec<f64>; CHUNKS],
    tq: [Vec<f64>; CHUNKS],
}

/// Row where chunk `c` starts: rows are split so that chunks hold about equal numbers of slots.
fn chunk_starts(nl: &NeighborList) -> [usize; CHUNKS + 1] {
    let n = nl.offsets.len() - 1;
    let total = *nl.offsets.last().unwrap() as usize;
    let mut starts = [n; CHUNKS + 1];
    starts[0] = 0;
    for (c, st) in starts.iter_mut().enumerate().take(CHUNKS).skip(1) {
        let target = (total * c / CHUNKS) as u32;
        *st = nl.offsets.partition_point(|&o| o < target).min(n);
    }
    starts
}

/// The scalar kernel over rows `rows`, slots `slot0..`, writing into one buffer set.
#[allow(clippy::too_many_arguments)]
fn kernel_rows<F: Friction>(
    g: &Grains,
    nl: &NeighborList,
    rows: std::ops::Range<usize>,
    s: &mut [f64],
    sliding: &mut [u8],
    normal: &mut [f64],
    law: &ContactLaw,
    width: f64,
    fx: &mut [f64],
    fy: &mut [f64],
    tq: &mut [f64],
) -> KernelReport {
    let slot0 = nl.offsets[rows.start] as usize;
    let mut rep = KernelReport::default();
    let mut no_history = 0.0;
    for i in rows {
        for slot in nl.offsets[i] as usize..nl.offsets[i + 1] as usize {
            let j = nl.partner[slot] as usize;
            let k = PairKinematics::of(g, i, j, width, 0.5 * law.dt);
            let hist = if F::ON { &mut s[slot - slot0] } else { &mut no_history };
            let Some(f) = law.apply::<F>(&k, hist) else {
                if F::ON {
                    sliding[slot - slot0] = 0;
                    normal[slot - slot0] = 0.0;
                }
                continue;
            };
            let (tx, ty) = (-f.ny, f.nx);
            let px = f.fn_ * f.nx + f.ft * tx;
            let py = f.fn_ * f.ny + f.ft * ty;
            fx[i] += px;
            fy[i] += py;
            fx[j] -= px;
            fy[j] -= py;
            if F::ON {
                tq[i] -= k.ri * f.ft;
                tq[j] -= k.rj * f.ft;
                sliding[slot - slot0] = f.sliding as u8;
                normal[slot - slot0] = f.fn_;
                rep.sliding += f.sliding as u32;
            }
            rep.touching += 1;
            rep.max_overlap_fraction = rep.max_overlap_fraction.max(f.delta / k.ri.min(k.rj));
        }
    }
    rep
}

impl ForceBuffers {
    /// Evaluates all forces of the current state into `g.fx, g.fy, g.torque`.
    pub fn compute<F: Friction>(
        &mut self,
        g: &mut Grains,
        nl: &NeighborList,
        st: &mut PairStates,
        law: &ContactLaw,
        width: f64,
        gravity: f64,
    ) -> KernelReport {
        let n = g.len();
        let starts = chunk_starts(nl);
        for c in 0..CHUNKS {
            for buf in [&mut self.fx[c], &mut self.fy[c], &mut self.tq[c]] {
                buf.clear();
                buf.resize(n, 0.0);
            }
        }
        let split_slot = nl.offsets[starts[1]] as usize;
        let (s0, s1) = if F::ON { st.s.split_at_mut(split_slot) } else { (&mut [][..], &mut [][..]) };
        let (l0, l1) = if F::ON { st.sliding.split_at_mut(split_slot) } else { (&mut [][..], &mut [][..]) };
        let (n0, n1) = if F::ON { st.fn_.split_at_mut(split_slot) } else { (&mut [][..], &mut [][..]) };
        let [fx0, fx1] = &mut self.fx;
        let [fy0, fy1] = &mut self.fy;
        let [tq0, tq1] = &mut self.tq;
        let gr: &Grains = g;
        let (r0, r1) = rayon::join(
            || kernel_rows::<F>(gr, nl, starts[0]..starts[1], s0, l0, n0, law, width, fx0, fy0, tq0),
            || kernel_rows::<F>(gr, nl, starts[1]..starts[2], s1, l1, n1, law, width, fx1, fy1, tq1),
        );
        for k in 0..n {
            let weight = if g.inv_mass[k] > 0.0 { gravity / g.inv_mass[k] } else { 0.0 };
            g.fx[k] = fx0[k] + fx1[k] + g.ext_fx[k];
            g.fy[k] = fy0[k] + fy1[k] + g.ext_fy[k] - weight;
            if F::ON {
                g.torque[k] = tq0[k] + tq1[k];
            }
        }
        r0.merge(r1)
    }
}

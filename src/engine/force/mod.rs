//! Force evaluation over the half neighbour list, split into [`CHUNKS`] fixed runs of slots,
//! each accumulating into its own force buffers ([`accum`]); the integrator sums the buffers
//! in a fixed order. The kernels ([`kernel`]) and the lane arithmetic they share with the
//! integrator ([`lanes`]) live here.

pub mod accum;
pub mod kernel;
pub mod lanes;
pub mod shared_rows;

use crate::engine::contact::friction::Friction;
use crate::engine::force::accum::{Accum, CHUNKS, external_x_bit};
use crate::engine::force::kernel::{KernelCounts, KernelInput, KernelOut, LANES, simd_pairs_reporting};
use crate::engine::force::shared_rows::RowsMut;
use crate::engine::neighbors::NeighborList;

/// Slot where chunk `c` starts: halves of the list, cut at a multiple of [`LANES`].
pub fn chunk_slots(total: usize) -> [usize; CHUNKS + 1] {
    let mut starts = [total; CHUNKS + 1];
    starts[0] = 0;
    for (c, st) in starts.iter_mut().enumerate().take(CHUNKS).skip(1) {
        *st = ((total * c / CHUNKS) / LANES * LANES).min(total);
    }
    starts
}

/// Per row of `nl` (`ext_fx.len()` rows), bit `c` set when a slot of chunk `c` (`starts`,
/// from [`chunk_slots`]) has the row as `i` or `j`: the chunks whose force buffers can hold a
/// force on it (a buffer stays `+0` on every row its chunk does not reach); and
/// [`EXTERNAL_X`](accum::EXTERNAL_X) when the row's external force x `ext_fx` is not `+0`.
pub fn chunks_reaching_rows(nl: &NeighborList, starts: &[usize; CHUNKS + 1], ext_fx: &[f64], reached: &mut Vec<u8>) {
    reached.clear();
    reached.extend(ext_fx.iter().map(|&f| external_x_bit(f)));
    for c in 0..CHUNKS {
        for s in starts[c]..starts[c + 1] {
            reached[nl.rows[s] as usize] |= 1 << c;
            reached[nl.partner[s] as usize] |= 1 << c;
        }
    }
}

/// Forces of chunk `c` (slots `starts[c]..starts[c+1]`) into its accumulators, with the
/// chunk's slice of the pair states; `done_below` gets the kernel's progress reports
/// ([`simd_pairs_reporting`]); `PREFETCH` and `REPORT_CONTACTS` as there.
pub fn chunk_forces<F: Friction, const PREFETCH: bool, const REPORT_CONTACTS: bool>(
    inp: &KernelInput,
    slots: std::ops::Range<usize>,
    acc: RowsMut<Accum>,
    hist: (&mut [f64], &mut [u8], &mut [f64]),
    done_below: impl FnMut(usize),
) -> KernelCounts {
    let slot0 = slots.start;
    let mut out = KernelOut { acc, s: hist.0, sliding: hist.1, f_n: hist.2 };
    simd_pairs_reporting::<F, PREFETCH, REPORT_CONTACTS>(inp, slots, slot0, &mut out, done_below)
}

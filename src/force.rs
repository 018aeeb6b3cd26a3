//! Force evaluation over the half neighbour list, split into [`CHUNKS`] fixed runs of slots,
//! each accumulating into its own force buffers; the integrator sums the buffers in a fixed
//! order ([`crate::integrate`]). The split depends on the list only, never on the thread
//! count, so 1 and 2 threads give bit-identical forces.

use crate::contact::Friction;
use crate::kernel::{KernelCounts, KernelInput, KernelOut, LANES, simd_pairs};

/// Fixed number of slot chunks (and force buffers), independent of the thread count.
pub const CHUNKS: usize = 2;

/// Force and torque a chunk has put on one grain, `[fx, fy, torque, unused]`: the three a
/// contact updates share one half cache line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Accum(pub [f64; 4]);

/// Per-chunk accumulators over all grains. Zero between two force evaluations: the
/// integrator clears each entry as it sums it.
#[derive(Clone, Debug, Default)]
pub struct ForceBuffers {
    pub acc: [Vec<Accum>; CHUNKS],
}

impl ForceBuffers {
    /// Zeroed buffers for `n` grains.
    pub fn zeroed(n: usize) -> ForceBuffers {
        ForceBuffers { acc: std::array::from_fn(|_| vec![Accum::default(); n]) }
    }
}

/// Slot where chunk `c` starts: halves of the list, cut at a multiple of [`LANES`].
pub fn chunk_slots(total: usize) -> [usize; CHUNKS + 1] {
    let mut starts = [total; CHUNKS + 1];
    starts[0] = 0;
    for (c, st) in starts.iter_mut().enumerate().take(CHUNKS).skip(1) {
        *st = ((total * c / CHUNKS) / LANES * LANES).min(total);
    }
    starts
}

/// Forces of chunk `c` (slots `starts[c]..starts[c+1]`) into its accumulators, with the
/// chunk's slice of the pair states.
pub fn chunk_forces<F: Friction>(
    inp: &KernelInput,
    slots: std::ops::Range<usize>,
    acc: &mut [Accum],
    hist: (&mut [f64], &mut [u8], &mut [f64]),
) -> KernelCounts {
    let slot0 = slots.start;
    let mut out = KernelOut { acc, s: hist.0, sliding: hist.1, fn_: hist.2 };
    simd_pairs::<F>(inp, slots, slot0, &mut out)
}

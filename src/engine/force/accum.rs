//! Force accumulators: the fixed number of slot chunks and each chunk's per-grain
//! `[fx, fy, torque]` buffers. The split depends on the list only, never on the thread count,
//! so 1 and 2 threads give bit-identical forces.

/// Fixed number of slot chunks (and force buffers), independent of the thread count.
pub const CHUNKS: usize = 2;

/// Whether chunk `c` is set in the chunk bits `live` (bit `c` per chunk).
#[inline(always)]
pub fn has_chunk(live: u8, c: usize) -> bool {
    live & (1 << c) != 0
}

/// Bit of a row's chunk bits (bits `0..CHUNKS`: the chunks that reach it) set when the
/// row's external force x is not `+0`: the integrator reads `ext_fx` only for a lane group
/// with it, and adds `+0` (what the column holds) for the others.
pub const EXTERNAL_X: u8 = 1 << 7;
const _: () = assert!(CHUNKS < 7, "the chunk bits and EXTERNAL_X share one byte");

/// [`EXTERNAL_X`] for a row whose external force x is `fx`, 0 for `fx = +0`.
#[inline]
pub fn external_x_bit(fx: f64) -> u8 {
    if fx.to_bits() != 0 { EXTERNAL_X } else { 0 }
}

/// Force and torque a chunk has put on one grain, `[fx, fy, torque, unused]`: the three a
/// contact updates share one half cache line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Accum(pub [f64; 4]);

/// Per-chunk accumulators over all grains. Zero between two force evaluations: the
/// integrator clears each entry as it sums it, except chunk 0's on the rows of a fused
/// phase's part 1, which chunk 0 clears before it adds again (the world's `chunk0_past_cut`).
#[derive(Clone, Debug, Default)]
pub struct ForceBuffers {
    /// One `[fx, fy, torque]` buffer over all grains per slot chunk, indexed by storage row.
    pub acc: [Vec<Accum>; CHUNKS],
}

impl ForceBuffers {
    /// Zeroed buffers for `n` grains.
    pub fn zeroed(n: usize) -> ForceBuffers {
        ForceBuffers { acc: std::array::from_fn(|_| vec![Accum::default(); n]) }
    }
}

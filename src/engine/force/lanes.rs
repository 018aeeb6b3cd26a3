//! The arithmetic the per-grain and per-pair loops share, for one value (`f64`) or a vector
//! (`wide::f64x8`, one AVX-512 register; the integrator's [`GrainVector`] is `wide::f64x4`,
//! one AVX2 register, in a build with AVX2 and no AVX-512): the same IEEE operations in all,
//! so a loop written once over [`Lane`] gives bit-identical results on its vector body and
//! its scalar tail, in every width.

use crate::engine::contact::law::PackedGrain;
use crate::engine::force::accum::{Accum, CHUNKS, has_chunk};
use std::ops::{Add, Mul, Neg, Sub};
use wide::f64x8;

/// One value or a vector of values.
pub trait Lane: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> {
    /// Values per lane group.
    const WIDTH: usize;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// `col[k .. k + WIDTH]`, without a bounds check (the loops check their whole run once).
    ///
    /// # Safety
    /// `k + WIDTH <= col.len()`.
    unsafe fn load_unchecked(col: &[f64], k: usize) -> Self;
    /// Writes into `col[k .. k + WIDTH]`, without a bounds check.
    ///
    /// # Safety
    /// `k + WIDTH <= col.len()`.
    unsafe fn store_unchecked(self, col: &mut [f64], k: usize);
    /// Minimum image on a periodic axis of length `w`: `d - w` above `w/2`, `d + w` below `-w/2`
    /// (as [`crate::engine::neighbors::wrap_delta`]).
    fn wrap_delta(self, w: f64) -> Self;
    /// A coordinate after one drift brought back into `[0, w)`: `x - w` at `x >= w`, `x + w`
    /// below 0.
    fn wrap_into(self, w: f64) -> Self;
    /// `max(m, every lane)` by plain comparisons (a NaN lane is ignored).
    fn max_into(self, m: f64) -> f64;
}

/// The integrator's vector of consecutive grains: `f64x8` (one AVX-512 register, or four SSE2
/// ones without AVX2).
#[cfg(not(all(target_feature = "avx2", not(target_feature = "avx512f"))))]
pub type GrainVector = f64x8;
/// The integrator's vector of consecutive grains with AVX2 and no AVX-512: `f64x4`, one AVX2
/// register. An `f64x8` takes two of the 16 registers, and the integration's live values
/// no longer fit: half of its instructions addressed the stack on AMD Zen 3.
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
pub type GrainVector = wide::f64x4;

/// A lane group of consecutive grains, as the integrator reads and writes them: their
/// accumulators, the chunks that reach them, their packed records.
pub trait GrainLane: Lane {
    /// `[f_x, f_y, torque]` of grains `k .. k + WIDTH` summed over the accumulators of the
    /// chunks set in `live`, `(0 + a_0) + a_1 + ...` in chunk order, each accumulator read
    /// cleared to `+0` for the next force evaluation, except chunk 0's with `KEEP_CHUNK0`
    /// (read and left as they are: chunk 0 clears them itself before its next evaluation,
    /// so that its rows' cache lines are not written by two threads in one step). A chunk
    /// left out holds `+0` on these grains, so the sum is the one over every chunk bit for
    /// bit (`x + (+0)` is `x` unless `x` is `-0`, and a sum that starts at `+0` never is).
    ///
    /// # Safety
    /// `k + WIDTH` is at most the length of every buffer of `acc`.
    unsafe fn take_accums<const KEEP_CHUNK0: bool>(acc: &mut [&mut [Accum]; CHUNKS], live: u8, k: usize) -> [Self; 3];
    /// The chunks that reach any of grains `k .. k + WIDTH`: the union of their `reached` bits.
    ///
    /// # Safety
    /// `k + WIDTH <= reached.len()`.
    unsafe fn chunks_reaching(reached: &[u8], k: usize) -> u8;
    /// Writes eight fields as the `WIDTH` records from `records[k]`: `records[k + l].v[f]` =
    /// lane `l` of `fields[f]` (one 8x8 transpose for `f64x8`).
    ///
    /// # Safety
    /// `k + WIDTH <= records.len()`.
    unsafe fn records_into(fields: [Self; 8], records: &mut [PackedGrain], k: usize);
    /// The first four fields `[x, y, vx, vy]` of the `WIDTH` records from `records[k]`:
    /// lane `l` of field `f` is `records[k + l].v[f]` (the inverse of [`GrainLane::records_into`]
    /// on those fields).
    ///
    /// # Safety
    /// `k + WIDTH <= records.len()`.
    unsafe fn states_of_records(records: &[PackedGrain], k: usize) -> [Self; 4];
}

impl Lane for f64 {
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    unsafe fn load_unchecked(col: &[f64], k: usize) -> f64 {
        debug_assert!(k < col.len());
        // SAFETY: the caller's contract.
        unsafe { *col.get_unchecked(k) }
    }
    #[inline(always)]
    unsafe fn store_unchecked(self, col: &mut [f64], k: usize) {
        debug_assert!(k < col.len());
        // SAFETY: the caller's contract.
        unsafe { *col.get_unchecked_mut(k) = self }
    }
    #[inline(always)]
    fn wrap_delta(self, w: f64) -> f64 {
        crate::engine::neighbors::wrap_delta(self, w)
    }
    #[inline(always)]
    fn wrap_into(self, w: f64) -> f64 {
        if self >= w {
            self - w
        } else if self < 0.0 {
            self + w
        } else {
            self
        }
    }
    #[inline(always)]
    fn max_into(self, m: f64) -> f64 {
        if self > m { self } else { m }
    }
}

impl GrainLane for f64 {
    #[inline(always)]
    unsafe fn records_into(fields: [f64; 8], records: &mut [PackedGrain], k: usize) {
        debug_assert!(k < records.len());
        // SAFETY: the caller's contract.
        unsafe { records.get_unchecked_mut(k).v = fields }
    }
    #[inline(always)]
    unsafe fn states_of_records(records: &[PackedGrain], k: usize) -> [f64; 4] {
        debug_assert!(k < records.len());
        // SAFETY: the caller's contract.
        let v = unsafe { &records.get_unchecked(k).v };
        [v[0], v[1], v[2], v[3]]
    }
    #[inline(always)]
    unsafe fn take_accums<const KEEP_CHUNK0: bool>(acc: &mut [&mut [Accum]; CHUNKS], live: u8, k: usize) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for (c, a) in acc.iter_mut().enumerate() {
            if has_chunk(live, c) {
                debug_assert!(k < a.len());
                // SAFETY: the caller's contract.
                let e = unsafe { a.get_unchecked_mut(k) };
                let v = if KEEP_CHUNK0 && c == 0 { *e } else { std::mem::take(e) }.0;
                for (s, v) in sum.iter_mut().zip(v) {
                    *s += v;
                }
            }
        }
        sum
    }
    #[inline(always)]
    unsafe fn chunks_reaching(reached: &[u8], k: usize) -> u8 {
        debug_assert!(k < reached.len());
        // SAFETY: the caller's contract.
        unsafe { *reached.get_unchecked(k) }
    }
}

/// [`Lane`] for a `wide` vector of `$n` values.
macro_rules! vector_lane {
    ($v:ty, $n:literal) => {
        impl Lane for $v {
            const WIDTH: usize = $n;
            #[inline(always)]
            fn splat(v: f64) -> $v {
                <$v>::splat(v)
            }
            #[inline(always)]
            unsafe fn load_unchecked(col: &[f64], k: usize) -> $v {
                debug_assert!(k + $n <= col.len());
                // SAFETY: the caller's contract; `[f64; $n]` has the alignment of `f64`.
                <$v>::new(unsafe { col.as_ptr().add(k).cast::<[f64; $n]>().read() })
            }
            #[inline(always)]
            unsafe fn store_unchecked(self, col: &mut [f64], k: usize) {
                debug_assert!(k + $n <= col.len());
                // SAFETY: the caller's contract; `[f64; $n]` has the alignment of `f64`.
                unsafe { col.as_mut_ptr().add(k).cast::<[f64; $n]>().write(self.to_array()) }
            }
            #[inline(always)]
            fn wrap_delta(self, w: f64) -> $v {
                let half = <$v>::splat(0.5 * w);
                let wv = <$v>::splat(w);
                self.simd_gt(half).select(self - wv, self.simd_lt(-half).select(self + wv, self))
            }
            #[inline(always)]
            fn wrap_into(self, w: f64) -> $v {
                let wv = <$v>::splat(w);
                let zero = <$v>::ZERO;
                self.simd_ge(wv).select(self - wv, self.simd_lt(zero).select(self + wv, self))
            }
            #[inline(always)]
            fn max_into(self, m: f64) -> f64 {
                self.to_array().iter().fold(m, |m, &v| v.max_into(m))
            }
        }
    };
}

vector_lane!(f64x8, 8);
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
vector_lane!(wide::f64x4, 4);

/// [`GrainLane`] for eight grains (AVX-512, or no AVX2).
#[cfg(not(all(target_feature = "avx2", not(target_feature = "avx512f"))))]
impl GrainLane for f64x8 {
    #[inline(always)]
    unsafe fn records_into(fields: [f64x8; 8], records: &mut [PackedGrain], k: usize) {
        debug_assert!(k + 8 <= records.len());
        for (l, v) in transpose8(fields).into_iter().enumerate() {
            // SAFETY: the caller's contract.
            unsafe { records.get_unchecked_mut(k + l).v = v.to_array() };
        }
    }
    #[inline(always)]
    unsafe fn states_of_records(records: &[PackedGrain], k: usize) -> [f64x8; 4] {
        debug_assert!(k + 8 <= records.len());
        // SAFETY: the caller's contract.
        std::array::from_fn(|f| {
            f64x8::from(std::array::from_fn::<f64, 8, _>(|l| unsafe { records.get_unchecked(k + l).v[f] }))
        })
    }
    #[inline(always)]
    unsafe fn take_accums<const KEEP_CHUNK0: bool>(acc: &mut [&mut [Accum]; CHUNKS], live: u8, k: usize) -> [f64x8; 3] {
        // SAFETY: the caller's contract.
        unsafe { take_accums8::<KEEP_CHUNK0>(acc, live, k) }
    }
    #[inline(always)]
    unsafe fn chunks_reaching(reached: &[u8], k: usize) -> u8 {
        debug_assert!(k + 8 <= reached.len());
        // SAFETY: the caller's contract.
        let mut w = u64::from_le_bytes(unsafe { reached.as_ptr().add(k).cast::<[u8; 8]>().read() });
        w |= w >> 32;
        w |= w >> 16;
        w |= w >> 8;
        w as u8
    }
}

/// [`GrainLane`] for four grains with AVX2 (no AVX-512): 4x4 register transposes.
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
impl GrainLane for wide::f64x4 {
    #[inline(always)]
    unsafe fn records_into(fields: [wide::f64x4; 8], records: &mut [PackedGrain], k: usize) {
        use std::arch::x86_64::*;
        debug_assert!(k + 4 <= records.len());
        let f = fields.map(m256);
        let first = transpose4([f[0], f[1], f[2], f[3]]);
        let second = transpose4([f[4], f[5], f[6], f[7]]);
        for l in 0..4 {
            // SAFETY: AVX is enabled at compile time; record `k + l` is in bounds by the
            // caller's contract, and its eight values are written as two halves.
            unsafe {
                let p = records.get_unchecked_mut(k + l).v.as_mut_ptr();
                _mm256_storeu_pd(p, first[l]);
                _mm256_storeu_pd(p.add(4), second[l]);
            }
        }
    }
    #[inline(always)]
    unsafe fn states_of_records(records: &[PackedGrain], k: usize) -> [wide::f64x4; 4] {
        use std::arch::x86_64::*;
        debug_assert!(k + 4 <= records.len());
        // SAFETY: AVX is enabled at compile time; records `k .. k + 4` are in bounds by the
        // caller's contract, and the first half of each is read.
        let first = std::array::from_fn(|l| unsafe { _mm256_loadu_pd(records.get_unchecked(k + l).v.as_ptr()) });
        transpose4(first).map(from_m256)
    }
    #[inline(always)]
    unsafe fn take_accums<const KEEP_CHUNK0: bool>(
        acc: &mut [&mut [Accum]; CHUNKS],
        live: u8,
        k: usize,
    ) -> [wide::f64x4; 3] {
        // SAFETY: the caller's contract.
        let cols = transpose4(unsafe { take_grain_accums::<4, KEEP_CHUNK0>(acc, live, k) });
        [from_m256(cols[0]), from_m256(cols[1]), from_m256(cols[2])]
    }
    #[inline(always)]
    unsafe fn chunks_reaching(reached: &[u8], k: usize) -> u8 {
        debug_assert!(k + 4 <= reached.len());
        // SAFETY: the caller's contract.
        let mut w = u32::from_le_bytes(unsafe { reached.as_ptr().add(k).cast::<[u8; 4]>().read() });
        w |= w >> 16;
        w |= w >> 8;
        w as u8
    }
}

/// The 8x8 transpose of eight rows, `out[f]` lane `l` = `rows[l]` lane `f`: 24 register
/// shuffles with AVX-512 (unpack pairs, then swap 128-bit lanes twice); `wide`'s own
/// `f64x8::transpose` moves the 64 values one by one.
#[cfg(target_feature = "avx512f")]
#[inline(always)]
pub fn transpose8(rows: [f64x8; 8]) -> [f64x8; 8] {
    use std::arch::x86_64::*;
    // SAFETY: AVX-512F is enabled at compile time (this item's cfg); the loads and stores
    // touch only the local arrays.
    unsafe {
        let r: [__m512d; 8] = std::array::from_fn(|k| _mm512_loadu_pd(rows[k].as_array().as_ptr()));
        transpose_m512(r).map(|v| {
            let mut a = [0.0f64; 8];
            _mm512_storeu_pd(a.as_mut_ptr(), v);
            f64x8::from(a)
        })
    }
}

/// The register transpose behind [`transpose8`]: `out[f]` lane `l` = `r[l]` lane `f`.
#[cfg(target_feature = "avx512f")]
#[inline(always)]
pub fn transpose_m512(r: [std::arch::x86_64::__m512d; 8]) -> [std::arch::x86_64::__m512d; 8] {
    use std::arch::x86_64::*;
    // Two selectors of `_mm512_shuffle_f64x2`: 128-bit lanes (0, 2) or (1, 3) of each input.
    const EVEN: i32 = 0b10_00_10_00;
    const ODD: i32 = 0b11_01_11_01;
    // SAFETY: AVX-512F is enabled at compile time (this item's cfg); register operations only.
    unsafe {
        let lo = |a, b| _mm512_unpacklo_pd(a, b);
        let hi = |a, b| _mm512_unpackhi_pd(a, b);
        // Pairs: t0 = (r0, r1) even columns, t1 = odd columns, and so on.
        let t = [lo(r[0], r[1]), hi(r[0], r[1]), lo(r[2], r[3]), hi(r[2], r[3])];
        let t2 = [lo(r[4], r[5]), hi(r[4], r[5]), lo(r[6], r[7]), hi(r[6], r[7])];
        let mut out = [_mm512_setzero_pd(); 8];
        for parity in 0..2 {
            let (a, b) = (t[parity], t[parity + 2]);
            let (c, d) = (t2[parity], t2[parity + 2]);
            let (u0, u1) = (_mm512_shuffle_f64x2::<EVEN>(a, b), _mm512_shuffle_f64x2::<ODD>(a, b));
            let (u2, u3) = (_mm512_shuffle_f64x2::<EVEN>(c, d), _mm512_shuffle_f64x2::<ODD>(c, d));
            out[parity] = _mm512_shuffle_f64x2::<EVEN>(u0, u2);
            out[parity + 4] = _mm512_shuffle_f64x2::<ODD>(u0, u2);
            out[parity + 2] = _mm512_shuffle_f64x2::<EVEN>(u1, u3);
            out[parity + 6] = _mm512_shuffle_f64x2::<ODD>(u1, u3);
        }
        out
    }
}

/// The 32-byte accumulators `[f_x, f_y, torque, 0]` of grains `k .. k + N`, each summed as
/// one 4-wide vector over the chunks set in `live`, `(0 + a_0) + a_1` in chunk order (the
/// same additions, in the same order, as lane by lane: [`GrainLane::take_accums`] of `f64`),
/// and cleared to `+0` (chunk 0's left as they are with `KEEP_CHUNK0`).
///
/// # Safety
/// `k + N` is at most the length of every buffer of `acc`.
#[cfg(target_feature = "avx2")]
#[inline(always)]
unsafe fn take_grain_accums<const N: usize, const KEEP_CHUNK0: bool>(
    acc: &mut [&mut [Accum]; CHUNKS],
    live: u8,
    k: usize,
) -> [std::arch::x86_64::__m256d; N] {
    use std::arch::x86_64::*;
    // SAFETY: AVX2 (hence AVX) is enabled at compile time; every load and store touches one
    // whole `Accum` (32 bytes, 32-aligned) of grains `k .. k + N`, in bounds by the caller's
    // contract.
    unsafe {
        // A loop, not `array::from_fn`: the compiler left that closure out of line here.
        let mut rows = [_mm256_setzero_pd(); N];
        for (c, a) in acc.iter_mut().enumerate() {
            if has_chunk(live, c) {
                debug_assert!(k + N <= a.len());
                let p = a.as_mut_ptr().add(k).cast::<f64>();
                for (l, s) in rows.iter_mut().enumerate() {
                    *s = _mm256_add_pd(*s, _mm256_load_pd(p.add(4 * l)));
                    if !(KEEP_CHUNK0 && c == 0) {
                        _mm256_store_pd(p.add(4 * l), _mm256_setzero_pd());
                    }
                }
            }
        }
        rows
    }
}

/// [`GrainLane::take_accums`] for eight grains: [`take_grain_accums`], then one transpose
/// into `[f_x, f_y, torque]` vectors.
///
/// # Safety
/// `k + 8` is at most the length of every buffer of `acc`.
#[cfg(target_feature = "avx512f")]
#[inline(always)]
unsafe fn take_accums8<const KEEP_CHUNK0: bool>(acc: &mut [&mut [Accum]; CHUNKS], live: u8, k: usize) -> [f64x8; 3] {
    use std::arch::x86_64::*;
    // SAFETY: AVX-512F is enabled at compile time; the accumulators by the caller's
    // contract, then register operations and stores into a local array only.
    unsafe {
        let cols = transpose_m512(take_grain_accums::<8, KEEP_CHUNK0>(acc, live, k).map(|s| _mm512_zextpd256_pd512(s)));
        std::array::from_fn(|f| {
            let mut a = [0.0f64; 8];
            _mm512_storeu_pd(a.as_mut_ptr(), cols[f]);
            f64x8::from(a)
        })
    }
}

/// [`GrainLane::take_accums`] for eight grains without AVX2: lane by lane.
///
/// # Safety
/// `k + 8` is at most the length of every buffer of `acc`.
#[cfg(not(target_feature = "avx2"))]
#[inline(always)]
unsafe fn take_accums8<const KEEP_CHUNK0: bool>(acc: &mut [&mut [Accum]; CHUNKS], live: u8, k: usize) -> [f64x8; 3] {
    // SAFETY: the caller's contract, lane by lane.
    let lanes: [[f64; 3]; 8] = std::array::from_fn(|l| unsafe { f64::take_accums::<KEEP_CHUNK0>(acc, live, k + l) });
    std::array::from_fn(|f| f64x8::new(std::array::from_fn(|l| lanes[l][f])))
}

/// The 8x8 transpose of eight rows with AVX2 (no AVX-512): four 4x4 register transposes of
/// the rows' 256-bit halves (32 shuffles). `wide`'s element-wise `f64x8::transpose` moves the
/// 64 values one by one through memory, and on AMD Zen 3 its loads wait on the stores they
/// partly overlap (store-to-load forwarding fails): it was a third of a paper-1600 step.
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
#[inline(always)]
pub fn transpose8(rows: [f64x8; 8]) -> [f64x8; 8] {
    let h = rows.map(halves);
    // Block (a, b) of the result: fields 4a..4a+4 of rows 4b..4b+4, transposed.
    let block = |a: usize, b: usize| transpose4(std::array::from_fn(|l| h[4 * b + l][a]));
    let (b00, b01, b10, b11) = (block(0, 0), block(0, 1), block(1, 0), block(1, 1));
    std::array::from_fn(|f| if f < 4 { from_halves([b00[f], b01[f]]) } else { from_halves([b10[f - 4], b11[f - 4]]) })
}

/// The 4x4 transpose of four 256-bit rows, `out[f]` lane `l` = `r[l]` lane `f` (four
/// unpacks, four 128-bit lane permutes).
#[cfg(target_feature = "avx2")]
#[inline(always)]
pub fn transpose4(r: [std::arch::x86_64::__m256d; 4]) -> [std::arch::x86_64::__m256d; 4] {
    use std::arch::x86_64::*;
    // SAFETY: AVX is enabled at compile time (this item's cfg); register operations only.
    unsafe {
        // t0 = (r0.0, r1.0, r0.2, r1.2), t1 = (r0.1, r1.1, r0.3, r1.3), t2 and t3 from r2, r3.
        let (t0, t1) = (_mm256_unpacklo_pd(r[0], r[1]), _mm256_unpackhi_pd(r[0], r[1]));
        let (t2, t3) = (_mm256_unpacklo_pd(r[2], r[3]), _mm256_unpackhi_pd(r[2], r[3]));
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }
}

/// The two 256-bit halves of `v`: lanes 0-3 and 4-7.
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
#[inline(always)]
pub fn halves(v: f64x8) -> [std::arch::x86_64::__m256d; 2] {
    use std::arch::x86_64::*;
    let a = v.as_array();
    // SAFETY: AVX is enabled at compile time; both loads read inside `a` (eight values).
    unsafe { [_mm256_loadu_pd(a.as_ptr()), _mm256_loadu_pd(a.as_ptr().add(4))] }
}

/// The vector whose lanes 0-3 are `h[0]` and 4-7 are `h[1]`.
#[cfg(target_feature = "avx2")]
#[inline(always)]
pub fn from_halves(h: [std::arch::x86_64::__m256d; 2]) -> f64x8 {
    use std::arch::x86_64::*;
    let mut a = [0.0f64; 8];
    // SAFETY: AVX is enabled at compile time; both stores write inside `a` (eight values).
    unsafe {
        _mm256_storeu_pd(a.as_mut_ptr(), h[0]);
        _mm256_storeu_pd(a.as_mut_ptr().add(4), h[1]);
    }
    f64x8::from(a)
}

/// The 256-bit register of `v`.
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
#[inline(always)]
fn m256(v: wide::f64x4) -> std::arch::x86_64::__m256d {
    // SAFETY: AVX is enabled at compile time; the load reads `v`'s four values.
    unsafe { std::arch::x86_64::_mm256_loadu_pd(v.as_array().as_ptr()) }
}

/// The `f64x4` of a 256-bit register.
#[cfg(all(target_feature = "avx2", not(target_feature = "avx512f")))]
#[inline(always)]
fn from_m256(v: std::arch::x86_64::__m256d) -> wide::f64x4 {
    let mut a = [0.0f64; 4];
    // SAFETY: AVX is enabled at compile time; the store writes inside `a` (four values).
    unsafe { std::arch::x86_64::_mm256_storeu_pd(a.as_mut_ptr(), v) };
    wide::f64x4::from(a)
}

/// The 8x8 transpose of eight rows (neither AVX-512 nor AVX2: `wide`'s element-wise
/// transpose).
#[cfg(not(target_feature = "avx2"))]
#[inline(always)]
pub fn transpose8(rows: [f64x8; 8]) -> [f64x8; 8] {
    f64x8::transpose(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transpose8_swaps_rows_and_columns() {
        let rows: [f64x8; 8] =
            std::array::from_fn(|r| f64x8::from(std::array::from_fn::<f64, 8, _>(|c| (10 * r + c) as f64)));
        let cols = transpose8(rows);
        for (f, col) in cols.iter().enumerate() {
            for (l, &v) in col.as_array().iter().enumerate() {
                assert_eq!(v, (10 * l + f) as f64, "column {f} lane {l}");
            }
        }
    }

    /// The grain vector's type and width.
    type G = GrainVector;
    const W: usize = <G as Lane>::WIDTH;

    /// The lanes of `v`.
    fn lanes(v: G) -> Vec<f64> {
        let mut out = vec![0.0; W];
        // SAFETY: `out` holds `W` values.
        unsafe { v.store_unchecked(&mut out, 0) };
        out
    }

    /// `L::take_accums` of grains `k ..` on copies of the two chunk buffers `bufs`: the sums,
    /// and the buffers after.
    fn taken<L: GrainLane>(bufs: &[Vec<Accum>; 2], live: u8, k: usize) -> ([L; 3], [Vec<Accum>; 2]) {
        taken_keeping::<L, false>(bufs, live, k)
    }

    /// [`taken`], chunk 0's accumulators left as they are with `KEEP_CHUNK0`.
    fn taken_keeping<L: GrainLane, const KEEP_CHUNK0: bool>(
        bufs: &[Vec<Accum>; 2],
        live: u8,
        k: usize,
    ) -> ([L; 3], [Vec<Accum>; 2]) {
        let [mut a0, mut a1] = bufs.clone();
        assert!(k + L::WIDTH <= a0.len().min(a1.len()));
        // SAFETY: asserted just above.
        let sums = unsafe { L::take_accums::<KEEP_CHUNK0>(&mut [&mut a0[..], &mut a1[..]], live, k) };
        (sums, [a0, a1])
    }

    #[test]
    fn accumulator_sums_match_lane_by_lane_and_clear_what_they_read() {
        let bufs = [
            (0..9).map(|g| Accum([g as f64 + 0.1, -(g as f64), 0.5 * g as f64, 0.0])).collect::<Vec<_>>(),
            (0..9).map(|g| Accum([1e-17 * g as f64, -0.0, 3.0, 0.0])).collect(),
        ];
        let (v, after) = taken::<G>(&bufs, 0b11, 1);
        for l in 0..W {
            let (s, _) = taken::<f64>(&bufs, 0b11, 1 + l);
            for f in 0..3 {
                assert_eq!(lanes(v[f])[l].to_bits(), s[f].to_bits(), "field {f} lane {l}");
            }
        }
        for (c, a) in after.iter().enumerate() {
            for (g, e) in a.iter().enumerate() {
                if (1..1 + W).contains(&g) {
                    assert_eq!(e.0.map(f64::to_bits), [0u64; 4], "grain {g} of chunk {c} cleared to +0");
                } else {
                    assert_eq!(*e, bufs[c][g], "grain {g} of chunk {c} is not read and stays");
                }
            }
        }
        let (_, after) = taken::<f64>(&bufs, 0b10, 3);
        assert_eq!(after[0], bufs[0], "a chunk left out is not touched");
        assert_eq!(after[1][3], Accum::default(), "the chunk read is cleared on its grain");
        assert_eq!(after[1][4], bufs[1][4], "and on no other");
    }

    #[test]
    fn keeping_chunk_0_gives_the_same_sums_and_clears_only_the_other_chunks() {
        let bufs = [
            (0..9).map(|g| Accum([g as f64 + 0.3, 1e-300 * g as f64, -2.5, 0.0])).collect::<Vec<_>>(),
            (0..9).map(|g| Accum([-(g as f64), 7.0, 1e-17 * g as f64, 0.0])).collect(),
        ];
        for live in [0b01u8, 0b10, 0b11] {
            let (cleared, _) = taken::<G>(&bufs, live, 1);
            let (kept, after) = taken_keeping::<G, true>(&bufs, live, 1);
            let (one_cleared, _) = taken::<f64>(&bufs, live, 4);
            let (one_kept, one_after) = taken_keeping::<f64, true>(&bufs, live, 4);
            for f in 0..3 {
                assert_eq!(
                    lanes(kept[f]).iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    lanes(cleared[f]).iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    "live {live:b} field {f}"
                );
                assert_eq!(one_kept[f].to_bits(), one_cleared[f].to_bits(), "one lane, live {live:b} field {f}");
            }
            assert_eq!(after[0], bufs[0], "chunk 0 is left as it is");
            assert_eq!(one_after[0], bufs[0], "chunk 0 is left as it is, one lane");
            for g in 0..9 {
                let read = live & 0b10 != 0 && (1..1 + W).contains(&g);
                let expect = if read { Accum::default() } else { bufs[1][g] };
                assert_eq!(after[1][g], expect, "live {live:b}: chunk 1 on grain {g}");
            }
        }
    }

    #[test]
    fn a_chunk_left_out_at_plus_zero_changes_no_bit() {
        // Sums that are -0, +0, tiny and cancelling: leaving out a chunk that holds +0 there
        // gives the sum over both chunks bit for bit, in both lane widths.
        let vals = [-0.0, 0.0, 5e-324, -1.5, 1.5, 1e300];
        let a0: Vec<Accum> = (0..9).map(|g| Accum([vals[g % 6], -vals[(g + 1) % 6], vals[(g + 2) % 6], 0.0])).collect();
        let zero: Vec<Accum> = vec![Accum::default(); 9];
        for (live, bufs) in [(0b01u8, [a0.clone(), zero.clone()]), (0b10, [zero.clone(), a0.clone()])] {
            let (both, _) = taken::<G>(&bufs, 0b11, 1);
            let (one, _) = taken::<G>(&bufs, live, 1);
            for l in 0..W {
                for f in 0..3 {
                    assert_eq!(lanes(one[f])[l].to_bits(), lanes(both[f])[l].to_bits(), "vector {live:b} {f} {l}");
                    let (s1, s2) = (taken::<f64>(&bufs, live, 1 + l).0, taken::<f64>(&bufs, 0b11, 1 + l).0);
                    assert_eq!(s1[f].to_bits(), s2[f].to_bits(), "scalar {live:b} {f} {l}");
                }
            }
        }
        let (none, _) = taken::<f64>(&[a0, zero], 0, 0);
        assert_eq!(none.map(f64::to_bits), [0.0f64.to_bits(); 3], "no chunk: +0");
    }

    #[test]
    fn chunks_reaching_is_the_union_of_a_lane_group() {
        let reached = [0u8, 0, 1, 0, 0, 0, 0, 0, 2, 0];
        for k in 0..=reached.len() - W {
            let union = reached[k..k + W].iter().fold(0, |u, &b| u | b);
            // SAFETY: `k + W` is at most the ten rows.
            assert_eq!(unsafe { G::chunks_reaching(&reached, k) }, union, "rows {k}..{}", k + W);
        }
        // SAFETY: row 8 of ten.
        assert_eq!(unsafe { f64::chunks_reaching(&reached, 8) }, 2);
    }

    #[test]
    fn records_hold_lane_l_of_every_field() {
        let cols: Vec<Vec<f64>> = (0..8).map(|f| (0..W).map(|l| (f * 8 + l) as f64).collect()).collect();
        // SAFETY: every column holds `W` values.
        let fields: [G; 8] = std::array::from_fn(|f| unsafe { G::load_unchecked(&cols[f], 0) });
        let mut records = vec![PackedGrain::default(); W + 2];
        // SAFETY: records 1 to W of W + 2.
        unsafe { G::records_into(fields, &mut records, 1) };
        for (l, r) in records[1..1 + W].iter().enumerate() {
            assert_eq!(r.v, std::array::from_fn(|f| (f * 8 + l) as f64));
        }
        assert_eq!([records[0].v, records[W + 1].v], [[0.0; 8]; 2], "the records around are not written");
    }

    #[test]
    fn states_of_records_are_lane_l_of_the_first_four_fields() {
        let records: Vec<PackedGrain> =
            (0..W + 2).map(|k| PackedGrain { v: std::array::from_fn(|f| (100 * k + f) as f64) }).collect();
        // SAFETY: records 1 to W of W + 2.
        let states = unsafe { G::states_of_records(&records, 1) };
        for (f, s) in states.into_iter().enumerate() {
            assert_eq!(lanes(s), (1..1 + W).map(|k| (100 * k + f) as f64).collect::<Vec<_>>(), "field {f}");
        }
        // SAFETY: record 3 of W + 2.
        assert_eq!(unsafe { f64::states_of_records(&records, 3) }, [300.0, 301.0, 302.0, 303.0]);
    }
}

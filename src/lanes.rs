//! The arithmetic the per-grain and per-pair loops share, for one value (`f64`) or eight
//! (`wide::f64x8`, one AVX-512 register): the same IEEE operations in both, so a loop written
//! once over [`Lane`] gives bit-identical results on its vector body and its scalar tail.

use std::ops::{Add, Mul, Neg, Sub};
use wide::f64x8;

/// One value or a vector of values.
pub trait Lane: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> {
    /// Values per lane group.
    const WIDTH: usize;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// `col[k .. k + WIDTH]`.
    fn load(col: &[f64], k: usize) -> Self;
    /// Writes into `col[k .. k + WIDTH]`.
    fn store(self, col: &mut [f64], k: usize);
    /// Minimum image on a periodic axis of length `w`: `d - w` above `w/2`, `d + w` below `-w/2`
    /// (as [`crate::neighbors::wrap_delta`]).
    fn wrap_delta(self, w: f64) -> Self;
    /// A coordinate after one drift brought back into `[0, w)`: `x - w` at `x >= w`, `x + w`
    /// below 0.
    fn wrap_into(self, w: f64) -> Self;
    /// `max(m, every lane)` by plain comparisons (a NaN lane is ignored).
    fn max_into(self, m: f64) -> f64;
    /// Lane `l` from `f(l)`.
    fn gather(f: impl Fn(usize) -> f64) -> Self;
    /// Lane `l`.
    fn lane(self, l: usize) -> f64;
}

impl Lane for f64 {
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn load(col: &[f64], k: usize) -> f64 {
        col[k]
    }
    #[inline(always)]
    fn store(self, col: &mut [f64], k: usize) {
        col[k] = self;
    }
    #[inline(always)]
    fn wrap_delta(self, w: f64) -> f64 {
        crate::neighbors::wrap_delta(self, w)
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
    #[inline(always)]
    fn gather(f: impl Fn(usize) -> f64) -> f64 {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
}

impl Lane for f64x8 {
    const WIDTH: usize = 8;
    #[inline(always)]
    fn splat(v: f64) -> f64x8 {
        f64x8::splat(v)
    }
    #[inline(always)]
    fn load(col: &[f64], k: usize) -> f64x8 {
        f64x8::from(&col[k..k + 8])
    }
    #[inline(always)]
    fn store(self, col: &mut [f64], k: usize) {
        col[k..k + 8].copy_from_slice(self.as_array());
    }
    #[inline(always)]
    fn wrap_delta(self, w: f64) -> f64x8 {
        let half = f64x8::splat(0.5 * w);
        let wv = f64x8::splat(w);
        self.simd_gt(half).select(self - wv, self.simd_lt(-half).select(self + wv, self))
    }
    #[inline(always)]
    fn wrap_into(self, w: f64) -> f64x8 {
        let wv = f64x8::splat(w);
        let zero = f64x8::ZERO;
        self.simd_ge(wv).select(self - wv, self.simd_lt(zero).select(self + wv, self))
    }
    #[inline(always)]
    fn max_into(self, m: f64) -> f64 {
        self.to_array().iter().fold(m, |m, &v| v.max_into(m))
    }
    #[inline(always)]
    fn gather(f: impl Fn(usize) -> f64) -> f64x8 {
        f64x8::new(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.as_array()[l]
    }
}

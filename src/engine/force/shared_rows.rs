//! Per-grain columns that a force kernel shares **row by row** with an integration running
//! beside it (on the other thread, or in the kernel's own progress calls): the kernel reads
//! the records of (and adds forces onto) the rows its remaining slots reach, while rows it
//! is done with are integrated. A slice over the kernel's whole row range would claim every
//! row of it for as long as the kernel runs; these views claim only the rows actually read
//! or written, one element at a time.

use std::marker::PhantomData;

/// Read access to `len` consecutive rows of a column.
#[derive(Clone, Copy)]
pub struct RowsRef<'a, T> {
    ptr: *const T,
    len: usize,
    _rows: PhantomData<&'a [T]>,
}

/// Read and write access to `len` consecutive rows of a column.
pub struct RowsMut<'a, T> {
    ptr: *mut T,
    len: usize,
    _rows: PhantomData<&'a mut [T]>,
}

// SAFETY: the views are pointers to `T` values used with the borrow rules of `&[T]` and
// `&mut [T]` on each row they touch (their constructors' contracts).
unsafe impl<T: Sync> Send for RowsRef<'_, T> {}
unsafe impl<T: Sync> Sync for RowsRef<'_, T> {}
unsafe impl<T: Send> Send for RowsMut<'_, T> {}

/// Asks the cache for the line holding `*p` ahead of its use (no effect on any value; an
/// address outside the allocation is harmless: a prefetch never faults).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `prefetcht0` reads nothing the program sees and never faults (SSE, part of
    // the x86_64 baseline).
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast::<i8>())
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

impl<'a, T> From<&'a [T]> for RowsRef<'a, T> {
    fn from(rows: &'a [T]) -> Self {
        RowsRef { ptr: rows.as_ptr(), len: rows.len(), _rows: PhantomData }
    }
}

impl<'a, T> From<&'a mut [T]> for RowsMut<'a, T> {
    fn from(rows: &'a mut [T]) -> Self {
        RowsMut { ptr: rows.as_mut_ptr(), len: rows.len(), _rows: PhantomData }
    }
}

impl<'a, T> RowsRef<'a, T> {
    /// The rows `ptr .. ptr + len`.
    ///
    /// # Safety
    /// They are allocated and initialised for `'a`, and nothing writes a row while this view
    /// (or a copy of it) reads that row.
    pub(crate) unsafe fn from_raw(ptr: *const T, len: usize) -> Self {
        RowsRef { ptr, len, _rows: PhantomData }
    }

    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Row `k` (panics past the end).
    #[inline(always)]
    pub(crate) fn get(&self, k: usize) -> &'a T {
        assert!(k < self.len, "row {k} of {}", self.len);
        // SAFETY: in bounds; the constructor's contract.
        unsafe { &*self.ptr.add(k) }
    }

    /// Row `offset / size_of::<T>()` of a column whose row `first` is this view's row 0,
    /// without a bounds check: at `(ptr - first) + offset` bytes, whose `ptr - first` a loop
    /// computes once. `offset` is the row's byte offset in the column, `row * size_of::<T>()`
    /// (a caller holding a fraction of it lets the addressing mode scale it: no shift per
    /// access).
    ///
    /// # Safety
    /// `offset = row * size_of::<T>()` for a row with `first <= row < first + len()`.
    #[inline(always)]
    pub(crate) unsafe fn get_unchecked_at_bytes(&self, first: usize, offset: usize) -> &'a T {
        // SAFETY: the caller's contract and the constructor's: the address is row
        // `row - first` of the view (the wrapping steps leave the allocation at most between).
        unsafe { &*self.ptr.wrapping_sub(first).wrapping_byte_add(offset) }
    }

    /// Prefetches the row at `offset` (as in [`RowsRef::get_unchecked_at_bytes`]) into L1;
    /// any offset is allowed.
    #[inline(always)]
    pub(crate) fn prefetch_at_bytes(&self, first: usize, offset: usize) {
        prefetch(self.ptr.wrapping_sub(first).wrapping_byte_add(offset));
    }
}

impl<T> RowsMut<'_, T> {
    /// Prefetches the row at `offset` (as in [`RowsRef::get_unchecked_at_bytes`]) into L1;
    /// any offset is allowed.
    #[inline(always)]
    pub(crate) fn prefetch_at_bytes(&self, first: usize, offset: usize) {
        prefetch(self.ptr.wrapping_sub(first).wrapping_byte_add(offset));
    }

    /// The rows `ptr .. ptr + len`.
    ///
    /// # Safety
    /// They are allocated and initialised for the view's lifetime, and nothing else reads or
    /// writes a row while this view reads or writes that row.
    pub(crate) unsafe fn from_raw(ptr: *mut T, len: usize) -> Self {
        RowsMut { ptr, len, _rows: PhantomData }
    }

    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Row `k`, writable (panics past the end).
    #[inline(always)]
    pub(crate) fn get_mut(&mut self, k: usize) -> &mut T {
        assert!(k < self.len, "row {k} of {}", self.len);
        // SAFETY: in bounds; the constructor's contract; `&mut self` keeps it unique.
        unsafe { &mut *self.ptr.add(k) }
    }

    /// [`RowsRef::get_unchecked_at_bytes`], writable (for the AVX-512 and AVX2 scatters, its
    /// only users).
    ///
    /// # Safety
    /// As [`RowsRef::get_unchecked_at_bytes`].
    #[cfg(target_feature = "avx2")]
    #[inline(always)]
    pub(crate) unsafe fn get_unchecked_mut_at_bytes(&mut self, first: usize, offset: usize) -> &mut T {
        // SAFETY: the caller's contract and the constructor's (the address is row
        // `row - first` of the view); `&mut self` keeps it unique.
        unsafe { &mut *self.ptr.wrapping_sub(first).wrapping_byte_add(offset) }
    }
}

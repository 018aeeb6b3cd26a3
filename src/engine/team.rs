//! Two threads stepping one world in lockstep, without a deadlock when the second one never
//! comes.
//!
//! A run of steps is a sequence of **phases** (integrate, forces, ...), each split into a
//! fixed number of **parts** that touch disjoint data. The leader publishes a phase; the
//! leader and, if it is there, the helper claim its parts one by one (one atomic word holds
//! the phase's generation, its id, its number of parts and the next unclaimed part); the
//! leader waits until every part is finished before it publishes the next phase.
//!
//! The helper is the second half of a `rayon::join`: if no other thread is free (a sweep
//! that keeps both cores busy with other points), nobody runs it, the leader claims every
//! part itself, and the helper later finds the run over and returns at once. Which thread
//! ran a part never changes what the part computes, so results do not depend on the
//! thread count.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// Phase id that tells the helper the run is over.
const QUIT: u64 = 0xff;

/// Spins before a waiting thread starts yielding its core.
const SPINS_BEFORE_YIELD: u32 = 1 << 14;

/// The shared state of one run: `state = generation << 24 | phase << 16 | parts << 8 | next_part`,
/// and the count of finished parts, on separate cache lines (the helper polls the one while
/// the leader counts on the other).
#[derive(Default)]
pub struct Crew {
    state: CacheLine<AtomicU64>,
    finished: CacheLine<AtomicU32>,
}

/// A value alone on its (pair of) cache line(s): the adjacent-line prefetcher fetches two.
#[derive(Default)]
#[repr(align(128))]
pub struct CacheLine<T>(T);

impl<T> std::ops::Deref for CacheLine<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

fn unpack(s: u64) -> (u64, u64, u64, u64) {
    (s >> 24, (s >> 16) & 0xff, (s >> 8) & 0xff, s & 0xff)
}

/// Waits politely: spins first, then yields the core.
#[derive(Default)]
pub struct Backoff(u32);

impl Backoff {
    /// One wait: a spin-loop hint for the first [`SPINS_BEFORE_YIELD`] calls, then a yield.
    pub fn snooze(&mut self) {
        if self.0 < SPINS_BEFORE_YIELD {
            self.0 += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

impl Crew {
    /// Claims the next part of the phase published as `s`; `None` when all are taken or the
    /// phase changed meanwhile.
    fn claim(&self, mut s: u64) -> Option<(u64, usize)> {
        loop {
            let (_, phase, parts, next) = unpack(s);
            if phase == QUIT || next >= parts {
                return None;
            }
            match self.state.compare_exchange_weak(s, s + 1, Ordering::AcqRel, Ordering::Acquire) {
                Ok(_) => return Some((phase, next as usize)),
                Err(now) if now >> 24 == s >> 24 => s = now,
                Err(_) => return None,
            }
        }
    }

    /// Leader: runs phase `phase` (`< 255`) in `parts` parts with `work(phase, part)`, and
    /// returns once every part is finished (by either thread). The leader always runs part
    /// 0 itself (published as claimed), so with a helper present each thread keeps the same
    /// part, and its rows in its own cache, from phase to phase.
    pub fn run_phase(&self, phase: u8, parts: u8, work: &(dyn Fn(u8, usize) + Sync)) {
        debug_assert!((phase as u64) < QUIT);
        let generation = (self.state.load(Ordering::Relaxed) >> 24) + 1;
        self.finished.store(0, Ordering::Relaxed);
        let first = (parts > 0) as u64;
        self.state.store(generation << 24 | (phase as u64) << 16 | (parts as u64) << 8 | first, Ordering::Release);
        if parts > 0 {
            work(phase, 0);
            self.finished.fetch_add(1, Ordering::AcqRel);
        }
        while let Some((ph, part)) = self.claim(self.state.load(Ordering::Acquire)) {
            work(ph as u8, part);
            self.finished.fetch_add(1, Ordering::AcqRel);
        }
        let mut b = Backoff(0);
        while self.finished.load(Ordering::Acquire) < parts as u32 {
            b.snooze();
        }
    }

    /// Leader: ends the run; a helper that is there (or comes later) returns.
    pub fn finish(&self) {
        let generation = (self.state.load(Ordering::Relaxed) >> 24) + 1;
        self.state.store(generation << 24 | QUIT << 16, Ordering::Release);
    }

    /// Helper: claims and runs parts of published phases until the run is over.
    pub fn help(&self, work: &(dyn Fn(u8, usize) + Sync)) {
        let mut b = Backoff(0);
        loop {
            let s = self.state.load(Ordering::Acquire);
            if unpack(s).1 == QUIT {
                return;
            }
            match self.claim(s) {
                Some((ph, part)) => {
                    work(ph as u8, part);
                    self.finished.fetch_add(1, Ordering::AcqRel);
                    b = Backoff(0);
                }
                None => b.snooze(),
            }
        }
    }
}

/// Runs `lead(&crew)` as the leader with a helper on the other thread of the current rayon
/// pool when `parallel`, there is one, and it is free; alone otherwise.
pub fn with_crew<R: Send>(
    parallel: bool,
    work: &(dyn Fn(u8, usize) + Sync),
    lead: impl FnOnce(&Crew) -> R + Send,
) -> R {
    let crew = Crew::default();
    if !parallel || rayon::current_num_threads() < 2 {
        let r = lead(&crew);
        crew.finish();
        return r;
    }
    let (r, ()) = rayon::join(
        || {
            let r = lead(&crew);
            crew.finish();
            r
        },
        || crew.help(work),
    );
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    /// Every part of every phase runs exactly once, in phase order, with 1 and 2 threads.
    #[test]
    fn every_part_runs_once_per_phase() {
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let counts: Vec<AtomicUsize> = (0..64).map(|_| AtomicUsize::new(0)).collect();
            let work = |phase: u8, part: usize| {
                // Phase p must see every part of phase p - 1 done.
                if phase > 0 {
                    for q in 0..4 {
                        assert_eq!(counts[(phase as usize - 1) * 4 + q].load(Ordering::SeqCst), 1);
                    }
                }
                counts[phase as usize * 4 + part].fetch_add(1, Ordering::SeqCst);
            };
            pool.install(|| {
                with_crew(true, &work, |crew| {
                    for phase in 0..16u8 {
                        crew.run_phase(phase, 4, &work);
                    }
                })
            });
            assert!(counts.iter().all(|c| c.load(Ordering::SeqCst) == 1), "{threads} threads");
        }
    }

    /// Two crews at once on a 2-thread pool (a sweep's case): both threads are leaders, no
    /// helper can start until a leader is done, and both runs still finish, each part once.
    #[test]
    fn busy_pool_does_not_deadlock() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let run = || {
            let counts: Vec<AtomicUsize> = (0..400).map(|_| AtomicUsize::new(0)).collect();
            let work = |phase: u8, part: usize| {
                counts[phase as usize * 2 + part].fetch_add(1, Ordering::SeqCst);
            };
            with_crew(true, &work, |crew| {
                for phase in 0..200u8 {
                    crew.run_phase(phase, 2, &work);
                }
            });
            counts.iter().all(|c| c.load(Ordering::SeqCst) == 1)
        };
        let (a, b) = pool.install(|| rayon::join(run, run));
        assert!(a && b);
    }
}

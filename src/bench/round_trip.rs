//! How far apart the machine's cores are: the round trip of one cache line between two
//! threads, which `granresp bench` measures right before each run on two threads or more.
//!
//! Two threads stepping one world hand each other a few hundred cache lines a step (the
//! rows near the cut between their halves, and the phase signals), so on a shared virtual
//! machine the two-thread rate depends on where the host has put the two virtual CPUs: on
//! the machine PERF.md describes, a round trip of about 110 ns (the same core complex) gave
//! 1.95-1.97x on `paper-6400`, one of about 470 ns 1.73-1.76x, with the same code and each
//! core at full speed (PERF.md, session 22). Recorded beside the speed-up, round by round,
//! it tells a slow placement from a slow change.
//!
//! The same measurement as `tools/perf/pingpong.c`, without pinning: two spinning threads
//! on a two-CPU machine run on the two CPUs.

use crate::engine::team::{Backoff, CacheLine};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Blocks of one measurement; it reports the median block, so that a block in which the
/// scheduler ran a third thread on one of the CPUs (a pool worker still spinning after the
/// last run) does not enter it.
const BLOCKS: usize = 15;
/// Round trips of one block: 15 blocks take about 2 ms at 110 ns, 7 ms at 470 ns.
const TRIPS_PER_BLOCK: u64 = 1_000;
/// Longest a measurement runs: on a machine with one CPU every hand-over waits for the
/// scheduler, and the measurement ends early with the blocks done so far (at least one).
const LONGEST: Duration = Duration::from_millis(200);
/// Nanoseconds of a round trip of one cache line between two threads: one side writes an
/// odd count and waits for the next even one, the other answers each odd count with the
/// following even one; the median over [`BLOCKS`] blocks (or as many as [`LONGEST`] allows)
/// of a block's mean over [`TRIPS_PER_BLOCK`] round trips.
pub fn core_round_trip_ns() -> f64 {
    let line = CacheLine::<AtomicU64>::default();
    // Waits until the line holds `want`, spinning then yielding ([`Backoff`], as the two
    // threads of a world wait for each other); false when the other side has given up (the
    // line holds `u64::MAX`).
    let wait_for = |want: u64| {
        let mut b = Backoff::default();
        loop {
            match line.load(Ordering::Acquire) {
                v if v == want => return true,
                u64::MAX => return false,
                _ => b.snooze(),
            }
        }
    };
    std::thread::scope(|s| {
        s.spawn(|| {
            let mut k = 1;
            while wait_for(k) {
                line.store(k + 1, Ordering::Release);
                k += 2;
            }
        });
        let start = Instant::now();
        let mut trips = 0;
        let mut blocks = Vec::with_capacity(BLOCKS);
        while blocks.len() < BLOCKS && (blocks.is_empty() || start.elapsed() < LONGEST) {
            let block = Instant::now();
            for _ in 0..TRIPS_PER_BLOCK {
                line.store(2 * trips + 1, Ordering::Release);
                wait_for(2 * trips + 2);
                trips += 1;
            }
            blocks.push(block.elapsed().as_secs_f64() * 1e9 / TRIPS_PER_BLOCK as f64);
        }
        line.store(u64::MAX, Ordering::Release);
        blocks.sort_by(f64::total_cmp);
        blocks[blocks.len() / 2]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A round trip moves the line to the other core and back: at least two cache-to-cache
    /// transfers (each some 20 ns or more on any server core; a context switch when both
    /// threads share one CPU), and less than a tenth of a second even when every hand-over
    /// waits for a busy scheduler's time slice (a few ms). A side that did not wait for the
    /// other's count would read its own line from L1, a few ns a trip.
    #[test]
    fn a_round_trip_takes_between_ten_nanoseconds_and_a_tenth_of_a_second() {
        let ns = core_round_trip_ns();
        assert!(ns.is_finite() && (10.0..1e8).contains(&ns), "{ns} ns");
    }
}

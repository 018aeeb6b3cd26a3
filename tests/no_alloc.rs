//! No allocation in the step loop: after a warm-up, steps, neighbour rebuilds and Morton
//! re-sorts reuse their buffers (arena, scratch vectors, pair table), so stepping a layer
//! allocates nothing. A counting global allocator sees every allocation of this process.

use granresp::engine::AnyWorld;
use granresp::protocol::layer::Layer;
use granresp::scene::Scene;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_rebuilding_and_resorting_allocate_nothing() {
    let scene = Scene::preset("paper-100").unwrap();
    let layer = Layer::prepare(&scene, 4).unwrap();
    let AnyWorld::Frictional(mut w) = layer.world else { unreachable!() };
    // One thread: the test measures the engine, not the thread pool's own bookkeeping.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        // Fall onto the bottom, then warm the buffers up with a few forced rebuilds.
        w.run(20_000);
        for _ in 0..3 {
            w.rebuild(true);
            w.run(10);
        }
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let rebuilds = w.counters().rebuilds;
        for k in 0..2_000 {
            w.step();
            if k % 10 == 0 {
                w.rebuild(k % 20 == 0);
            }
        }
        let allocated = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert!(w.counters().rebuilds - rebuilds >= 200);
        assert_eq!(allocated, 0, "{allocated} allocations in 2000 steps with 200 rebuilds");
    });
}

//! A/B timing on a shared machine: steps a bench layer and reports particle-steps per second
//! of this thread's CPU time (from /proc/thread-self/schedstat, immune to the descheduling a
//! loaded host inflicts on wall time) and of wall time.
//! `cargo run --release --example step_cpu -- LAYER.ckpt STEPS REPEAT THREADS [COPIES]`
//! (`COPIES`: the layer tiled that many times in x, as `granresp bench --sizes 25600,102400`).
//! One line per run: CPU and wall rates, the stage times of the run, listed and touching pairs.
//! With more than one thread only the wall rate means anything (the helper's CPU time is not
//! counted).
use granresp::engine::any_world::AnyWorld;
use granresp::io::checkpoint;
use std::time::Instant;

fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat").unwrap().split_whitespace().next().unwrap().parse().unwrap()
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let layer = checkpoint::load(std::path::Path::new(&a[0])).unwrap();
    let steps: u64 = a[1].parse().unwrap();
    let repeat: usize = a[2].parse().unwrap();
    let threads: usize = a[3].parse().unwrap();
    let AnyWorld::Frictional(w) = layer.world else { panic!("frictional layer expected") };
    let copies: usize = a.get(4).map_or(1, |c| c.parse().unwrap());
    let w = if copies > 1 { granresp::bench::layers::tiled(&w, copies).unwrap() } else { w };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let n = w.grains().len() as f64;
    for _ in 0..repeat {
        let mut c = w.clone();
        let k0 = *c.counters();
        let (cpu, wall) = pool.install(|| {
            let (c0, t0) = (cpu_ns(), Instant::now());
            c.run(steps);
            (cpu_ns() - c0, t0.elapsed().as_secs_f64())
        });
        let k = c.counters();
        println!(
            "cpu {:.2} wall {:.2} M pst/s; force {:.3} s, integrate {:.3} s, neighbour {:.3} s; {} listed pairs, {} touching",
            n * steps as f64 / (cpu as f64 * 1e-9) / 1e6,
            n * steps as f64 / wall / 1e6,
            (k.t_force - k0.t_force).as_secs_f64(),
            (k.t_integrate - k0.t_integrate).as_secs_f64(),
            (k.t_neighbor - k0.t_neighbor).as_secs_f64(),
            c.listed_pairs(),
            c.last_counts().touching
        );
    }
}

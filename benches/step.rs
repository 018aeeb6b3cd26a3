//! Criterion benches of the kernels that `granresp bench` tracks, on the same dense static
//! layers and with the same operations (`granresp::bench::layers`; layers cached under
//! `target/bench-layers/`, deposited on first use, minutes for paper-6400):
//! - 20 full steps (`World::run`), 1 and 2 threads (particle-steps per second), paper-1600
//!   and paper-6400;
//! - one force evaluation alone, 1 and 2 threads;
//! - one neighbour rebuild, and one Morton sort + rebuild;
//! - the linear response on paper-1600: stiffness assembly, Cholesky factorization, and the
//!   solve of a unit load on every surface grain.
//!
//! A World runs on as many threads as the rayon pool it is called in.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use granresp::bench::layers::{self, Kernel, LinearBench};
use granresp::engine::Frictional;
use granresp::engine::World;
use granresp::stress::stiffness::LinearNetwork;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

/// Presets of the engine benches.
const PRESETS: [&str; 2] = ["paper-1600", "paper-6400"];
/// Preset of the linear-response benches.
const LINEAR_PRESET: &str = "paper-1600";
/// Steps per iteration of the step bench (`World::run`, as production runs step).
const STEPS_PER_ITER: u64 = 20;
/// Thread counts of the step and force benches.
const THREADS: [usize; 2] = [1, 2];

/// The static frictional bench layer of a preset (seed 1), deposited once and cached.
fn static_layer(preset: &str) -> World<Frictional> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-layers");
    layers::load_or_deposit(&dir, preset, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step_dense_static");
    for preset in PRESETS {
        let layer = static_layer(preset);
        group.throughput(Throughput::Elements(STEPS_PER_ITER * layer.grains().len() as u64));
        for t in THREADS {
            let pool = pool(t);
            let mut w = layer.clone();
            group.bench_function(BenchmarkId::new(format!("{t} thread"), preset), |b| {
                pool.install(|| b.iter(|| Kernel::Run(STEPS_PER_ITER).apply(black_box(&mut w))))
            });
        }
    }
    group.finish();
}

/// The force evaluation alone ([`Kernel::Forces`]: pair forces and their sum onto the grains).
fn bench_force(c: &mut Criterion) {
    let mut group = c.benchmark_group("force_dense_static");
    for preset in PRESETS {
        let layer = static_layer(preset);
        group.throughput(Throughput::Elements(layer.grains().len() as u64));
        for t in THREADS {
            let pool = pool(t);
            let mut w = layer.clone();
            group.bench_function(BenchmarkId::new(format!("{t} thread"), preset), |b| {
                pool.install(|| b.iter(|| Kernel::Forces.apply(black_box(&mut w))))
            });
        }
    }
    group.finish();
}

fn bench_rebuild(c: &mut Criterion) {
    let pool = pool(1);
    let mut group = c.benchmark_group("neighbor_rebuild");
    for preset in PRESETS {
        let mut w = static_layer(preset);
        group.throughput(Throughput::Elements(w.grains().len() as u64));
        group.bench_function(BenchmarkId::new("rebuild", preset), |b| {
            pool.install(|| b.iter(|| Kernel::Rebuild { sort: false }.apply(black_box(&mut w))))
        });
        group.bench_function(BenchmarkId::new("sort+rebuild", preset), |b| {
            pool.install(|| b.iter(|| Kernel::Rebuild { sort: true }.apply(black_box(&mut w))))
        });
    }
    group.finish();
}

/// Assembly and factorization are timed by `LinearNetwork` itself (one call does both), so
/// their benches report those inner timings through `iter_custom`.
fn bench_linear(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    let pool = pool(1);
    let w = static_layer(LINEAR_PRESET);
    let mut group = c.benchmark_group("linear_response");
    group.sample_size(20);
    let inner = |iters: u64, part: fn(&LinearNetwork) -> f64| {
        let mut total = Duration::ZERO;
        for _ in 0..iters {
            let net = LinearNetwork::assemble(black_box(&w)).unwrap();
            total += Duration::from_secs_f64(part(&net));
        }
        total
    };
    group.bench_function(BenchmarkId::new("assembly", LINEAR_PRESET), |b| {
        pool.install(|| b.iter_custom(|iters| inner(iters, LinearNetwork::assembly_seconds)))
    });
    group.bench_function(BenchmarkId::new("cholesky", LINEAR_PRESET), |b| {
        pool.install(|| b.iter_custom(|iters| inner(iters, LinearNetwork::factor_seconds)))
    });
    let lb = LinearBench::new(&w).unwrap();
    group.bench_function(BenchmarkId::new("solve all surface grains", LINEAR_PRESET), |b| {
        pool.install(|| b.iter(|| black_box(&lb).solve().unwrap()))
    });
    group.finish();
}

criterion_group!(benches, bench_step, bench_force, bench_rebuild, bench_linear);
criterion_main!(benches);

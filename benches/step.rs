//! Criterion benches of the engine on a dense static layer: one full step (particle-steps
//! per second, single thread) and one neighbour rebuild on its own.
//!
//! The static layers are deposited once and cached under `target/bench-layers/`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use granresp::contact::Frictional;
use granresp::engine::{AnyWorld, World};
use granresp::io::checkpoint;
use granresp::layer::Layer;
use granresp::protocol::run_to_equilibrium;
use granresp::scene::Scene;
use std::hint::black_box;
use std::path::PathBuf;

/// A static frictional layer of a preset (seed 1), deposited once and cached.
fn static_layer(preset: &str) -> World<Frictional> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-layers");
    let path = dir.join(format!("{preset}.ckpt"));
    let layer = match checkpoint::load(&path) {
        Ok(l) => l,
        Err(_) => {
            let scene = Scene::preset(preset).unwrap();
            let mut layer = Layer::prepare(&scene, 1).unwrap();
            if let AnyWorld::Frictional(w) = &mut layer.world {
                run_to_equilibrium(w, &scene, 0.0, &mut |_| {}).expect("bench layer deposits");
            }
            std::fs::create_dir_all(&dir).unwrap();
            checkpoint::save(&layer, &path).unwrap();
            layer
        }
    };
    match layer.world {
        AnyWorld::Frictional(w) => w,
        AnyWorld::Frictionless(_) => unreachable!("paper presets are frictional"),
    }
}

fn bench_step(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut group = c.benchmark_group("step_dense_static");
    for preset in ["paper-1600", "paper-6400"] {
        let mut w = static_layer(preset);
        group.throughput(Throughput::Elements(w.grains.len() as u64));
        group.bench_function(BenchmarkId::new("1 thread", preset), |b| {
            pool.install(|| b.iter(|| black_box(&mut w).step()))
        });
    }
    group.finish();
}

fn bench_rebuild(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut group = c.benchmark_group("neighbor_rebuild");
    for preset in ["paper-1600", "paper-6400"] {
        let mut w = static_layer(preset);
        group.throughput(Throughput::Elements(w.grains.len() as u64));
        group.bench_function(BenchmarkId::new("rebuild", preset), |b| {
            pool.install(|| b.iter(|| black_box(&mut w).rebuild(false)))
        });
        group.bench_function(BenchmarkId::new("sort+rebuild", preset), |b| {
            pool.install(|| b.iter(|| black_box(&mut w).rebuild(true)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_step, bench_rebuild);
criterion_main!(benches);

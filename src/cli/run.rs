//! `granresp run`: plain dynamics of explicit grains (a grain table), for a fixed number of steps.

use super::{make_out_dir, read_scene, thread_pool, write_run_outputs};
use anyhow::{Context, Result};
use granresp::io::grain_table::{grain_table_string, read_grain_table};
use granresp::io::summary::{RunFacts, summarize};
use granresp::process::cpu_seconds;
use granresp::protocol::layer::Layer;
use granresp::protocol::realization_rng;
use granresp::with_world;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene TOML (physics and numerics; `layer.width` must be set for explicit grains).
    #[arg(long)]
    scene: PathBuf,
    /// Grain table CSV with header id,x,y,r,vx,vy,omega,fixed.
    #[arg(long)]
    grains: PathBuf,
    /// Steps to run.
    #[arg(long)]
    steps: u64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Write a line of energy.csv every this many steps.
    #[arg(long, default_value_t = 100)]
    energy_every: u64,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = 1)]
    threads: usize,
}

pub fn run(a: RunArgs) -> Result<()> {
    let scene = read_scene(&a.scene)?;
    anyhow::ensure!(
        scene.layer.width > 0.0,
        "{}: layer.width: must be set (> 0) for a run of explicit grains",
        a.scene.display()
    );
    anyhow::ensure!(a.energy_every > 0, "--energy-every: must be at least 1");
    let records = read_grain_table(&a.grains)?;
    let mut layer = Layer::from_records(&scene, 0, realization_rng(0), &records)
        .with_context(|| format!("{}", a.scene.display()))?;
    make_out_dir(&a.out)?;
    let pool = thread_pool(a.threads)?;
    let start = Instant::now();
    let mut energy = String::from("step,time,kinetic,elastic,potential\n");
    pool.install(|| {
        with_world!(&mut layer.world, w => {
            let mut line = |w: &granresp::engine::World<_>| {
                let _ = writeln!(energy, "{},{:?},{:?},{:?},{:?}", w.step_count(), w.step_count() as f64 * w.dt(),
                    w.kinetic_energy(), w.elastic_energy(), w.potential_energy());
            };
            line(w);
            let mut done = 0;
            while done < a.steps {
                let n = a.energy_every.min(a.steps - done);
                w.run(n);
                done += n;
                line(w);
            }
        })
    });
    let summary = summarize(
        &layer,
        RunFacts {
            command: &format!("run {} --grains {}", a.scene.display(), a.grains.display()),
            steps: a.steps,
            wall_s: start.elapsed().as_secs_f64(),
            cpu_s: cpu_seconds(),
            threads: a.threads,
            criteria: None,
        },
    );
    let final_table = with_world!(&layer.world, w => grain_table_string(&w.grains().records_by_tag()));
    write_run_outputs(&a.out, &[("final.csv", final_table), ("energy.csv", energy)], &summary)
}

//! `granresp deposit` (and `demo`): rain a layer until static and write it.

use super::progress::Progress;
use super::{make_out_dir, read_scene, thread_pool, write_run_outputs};
use anyhow::{Context, Result, bail};
use granresp::io::checkpoint;
use granresp::io::contact_table::contact_table_string;
use granresp::io::grain_table::grain_table_string;
use granresp::io::summary::{RunFacts, summarize};
use granresp::process::cpu_seconds;
use granresp::protocol::layer::Layer;
use granresp::protocol::{RunError, Tolerances};
use granresp::scene::Scene;
use granresp::with_world;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct DepositArgs {
    /// A preset scene: paper-100, paper-400, paper-1600, paper-3600, paper-6400.
    #[arg(long, conflicts_with_all = ["scene", "resume"])]
    preset: Option<String>,
    /// A scene TOML file (see `granresp scene --preset paper-400`).
    #[arg(long, conflicts_with = "resume")]
    scene: Option<PathBuf>,
    /// Continue an unfinished deposition from its checkpoint (its scene and seed are used).
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Seed of the realization.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Override equilibrium.max_steps for this run.
    #[arg(long)]
    max_steps: Option<u64>,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
}

impl DepositArgs {
    /// The built-in default job of `granresp demo`.
    pub fn demo(out: PathBuf, threads: usize) -> DepositArgs {
        DepositArgs {
            preset: Some("paper-400".into()),
            scene: None,
            resume: None,
            seed: 1,
            out,
            threads,
            max_steps: None,
            quiet: false,
        }
    }
}

pub fn deposit(a: DepositArgs) -> Result<()> {
    let (mut layer, label) = match (&a.preset, &a.scene, &a.resume) {
        (Some(p), None, None) => (Layer::prepare(&Scene::preset(p)?, a.seed)?, format!("deposit {p} seed {}", a.seed)),
        (None, Some(f), None) => {
            (Layer::prepare(&read_scene(f)?, a.seed)?, format!("deposit {} seed {}", f.display(), a.seed))
        }
        (None, None, Some(c)) => {
            let l = checkpoint::load(c)?;
            let label = format!("deposit --resume {} (seed {})", c.display(), l.seed);
            (l, label)
        }
        _ => bail!("deposit: give exactly one of --preset, --scene or --resume"),
    };
    // An override of this invocation only: the saved scene keeps its own step budget.
    let mut tol = Tolerances::deposition(&layer.scene);
    if let Some(m) = a.max_steps {
        anyhow::ensure!(m > 0, "--max-steps: must be at least 1");
        tol.equilibrium.max_steps = m;
    }
    make_out_dir(&a.out)?;
    let pool = thread_pool(a.threads)?;
    let mut progress = Progress::new(&label, a.quiet);
    let start = Instant::now();
    let result = pool.install(|| layer.settle(&tol, &mut |s| progress.update(s)));
    progress.finish();
    let outcome = match result {
        Ok(o) => o,
        Err(e @ RunError::NotStatic { .. }) => {
            let path = a.out.join("unfinished.ckpt");
            checkpoint::save(&layer, &path).with_context(|| format!("{}: cannot write", path.display()))?;
            bail!(
                "{e}; state saved, continue with: granresp deposit --resume {} --out {}",
                path.display(),
                a.out.display()
            );
        }
        Err(e) => return Err(e.into()),
    };
    let summary = summarize(
        &layer,
        RunFacts {
            command: &label,
            steps: outcome.steps,
            wall_s: start.elapsed().as_secs_f64(),
            cpu_s: cpu_seconds(),
            threads: a.threads,
            criteria: Some(outcome.criteria),
        },
    );
    let ckpt = a.out.join("layer.ckpt");
    checkpoint::save(&layer, &ckpt).with_context(|| format!("{}: cannot write", ckpt.display()))?;
    let (grains, contacts) = with_world!(&layer.world, w => (
        grain_table_string(&w.grains().records_by_tag()),
        contact_table_string(w.grains(), &w.contacts()),
    ));
    println!("  wrote {}", ckpt.display());
    write_run_outputs(&a.out, &[("grains.csv", grains), ("contacts.csv", contacts)], &summary)
}
